#pragma once
// Text drawn into an Image with VTK's FreeType text renderer, on the CPU: no GL context is
// needed (the contact sheets' captions and key, the Pareto plot's caption strip).
#include <string>

#include "render/image.hpp"

namespace surge::render {

struct TextStyle {
    int font_px = 16;
    double rgb[3] = {0.1, 0.1, 0.1};
    bool serif = false;  // Times (VTK's sans font draws '[' as '('), else Arial
};

// The text's size in pixels {width, height}; {0, 0} when it cannot be rendered.
struct TextSize {
    int width = 0, height = 0;
};
TextSize text_size(const std::string& text, const TextStyle& style);

// Blends the text into `image` with its bottom-left corner at (x, y) (y from the bottom, as
// every Image); returns its size. Throws std::runtime_error when VTK has no text renderer.
TextSize draw_text(Image& image, int x, int y, const std::string& text, const TextStyle& style);

}  // namespace surge::render
