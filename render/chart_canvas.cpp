#include "render/chart_canvas.hpp"

#include <vtkContextScene.h>
#include <vtkGenericOpenGLRenderWindow.h>

#include "render/png_writer.hpp"

namespace surge::render {

ChartCanvas::ChartCanvas(int width, int height) : context_(width, height) {
    renderer_ = vtkSmartPointer<vtkRenderer>::New();
    renderer_->SetBackground(1.0, 1.0, 1.0);
    actor_ = vtkSmartPointer<vtkContextActor>::New();
    renderer_->AddActor(actor_);
    context_.window()->AddRenderer(renderer_);
    chart_ = vtkSmartPointer<vtkChartXY>::New();
    actor_->GetScene()->AddItem(chart_);
}

ChartCanvas::~ChartCanvas() { context_.window()->RemoveRenderer(renderer_); }

void ChartCanvas::write(const std::string& path) { write_png(path, image(), PngSpeed::Small); }

Image ChartCanvas::image() {
    // Drawn twice: a chart whose time axis starts within ~1 % of its span below 0 (a tank
    // loaded from the first sample: the axis from -0.002 s) gets a shift from vtkChartXY in its
    // first paint, after the plots have cached their points unshifted, so every curve and
    // marker landed one sample left of the ticks. The second paint draws the shifted cache.
    context_.render();
    context_.render();
    Image image;
    context_.read_rgb(image);
    return image;
}

}  // namespace surge::render
