#pragma once
// An off-screen vtkChartXY: a vtkContextActor in a plain renderer on the OSMesa-backed generic
// window. Not vtkContextView: its constructor makes a default render window, which on this VTK
// is an X window object, and the process must never create one (the GLX shim answers GLX calls
// as if no X existed). Used by the load plot and the benchmark's Pareto plot.
#include <vtkChartXY.h>
#include <vtkContextActor.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>

#include <string>

#include "render/image.hpp"
#include "render/offscreen_context.hpp"

namespace surge::render {

class ChartCanvas {
public:
    // Creates its own OSMesa context on the calling thread; throws like OffscreenContext.
    ChartCanvas(int width, int height);
    ~ChartCanvas();
    ChartCanvas(const ChartCanvas&) = delete;
    ChartCanvas& operator=(const ChartCanvas&) = delete;

    vtkChartXY* chart() { return chart_; }
    // Renders the chart and writes it as PNG (compact encoding).
    void write(const std::string& path);
    // Renders the chart into an image (rows bottom-up), e.g. a panel of a larger picture.
    Image image();

private:
    OffscreenContext context_;
    vtkSmartPointer<vtkRenderer> renderer_;
    vtkSmartPointer<vtkContextActor> actor_;
    vtkSmartPointer<vtkChartXY> chart_;
};

}  // namespace surge::render
