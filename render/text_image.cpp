#include "render/text_image.hpp"

#include <vtkImageData.h>
#include <vtkSmartPointer.h>
#include <vtkStdString.h>
#include <vtkTextProperty.h>
#include <vtkTextRenderer.h>

#include <cmath>
#include <stdexcept>

namespace surge::render {

namespace {

vtkSmartPointer<vtkTextProperty> property(const TextStyle& style) {
    auto p = vtkSmartPointer<vtkTextProperty>::New();
    p->SetFontSize(style.font_px);
    if (style.serif)
        p->SetFontFamilyToTimes();
    else
        p->SetFontFamilyToArial();
    p->SetColor(style.rgb[0], style.rgb[1], style.rgb[2]);
    return p;
}

vtkTextRenderer* text_renderer() {
    vtkTextRenderer* text = vtkTextRenderer::GetInstance();
    if (!text) throw std::runtime_error("VTK has no text renderer (FreeType)");
    return text;
}

}  // namespace

TextSize text_size(const std::string& text, const TextStyle& style) {
    auto image = vtkSmartPointer<vtkImageData>::New();
    int dims[2] = {0, 0};
    if (!text_renderer()->RenderString(property(style), vtkStdString(text), image, dims, 72))
        return {};
    return {dims[0], dims[1]};
}

TextSize draw_text(Image& image, int x0, int y0, const std::string& text, const TextStyle& style) {
    auto rendered = vtkSmartPointer<vtkImageData>::New();
    int dims[2] = {0, 0};
    if (!text_renderer()->RenderString(property(style), vtkStdString(text), rendered, dims, 72))
        return {};
    if (rendered->GetNumberOfScalarComponents() != 4) return {};
    // The image's extent need not start at 0: a glyph that reaches below the text's box (a '|'
    // at some sizes) starts it at -1. Its pixels are addressed in that extent, and drawn from
    // (x0, y0) on as the image's first column and row.
    int ext[6];
    rendered->GetExtent(ext);
    // RGBA, rows bottom-up like ours: alpha-blended in the style's colour.
    for (int y = ext[2]; y <= ext[3]; ++y) {
        for (int x = ext[0]; x <= ext[1]; ++x) {
            const int tx = x0 + x - ext[0], ty = y0 + y - ext[2];
            if (tx < 0 || ty < 0 || tx >= image.width || ty >= image.height) continue;
            const auto* src =
                static_cast<const unsigned char*>(rendered->GetScalarPointer(x, y, ext[4]));
            const double a = src[3] / 255.0;
            if (a <= 0.0) continue;
            std::uint8_t* dst = image.pixel(tx, ty);
            for (int c = 0; c < 3; ++c)
                dst[c] = static_cast<std::uint8_t>(
                    std::lround(dst[c] * (1.0 - a) + 255.0 * style.rgb[c] * a));
        }
    }
    return {dims[0], dims[1]};
}

}  // namespace surge::render
