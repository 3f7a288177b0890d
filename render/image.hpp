#pragma once
// The one pixel buffer type passed between the renderer, PNG writer, video encoder and contact
// sheet. Rows are bottom-up (row 0 is the bottom of the picture) because that is what OpenGL
// produces; every writer flips once at its own end instead of every stage copying.
#include <algorithm>
#include <cstdint>
#include <vector>

namespace surge::render {

struct Image {
    int width = 0;
    int height = 0;
    std::vector<std::uint8_t> rgb;  // width * height * 3 bytes, bottom-up rows

    Image() = default;
    Image(int w, int h) : width(w), height(h), rgb(static_cast<std::size_t>(w) * h * 3, 0) {}

    // (x, y) with y counted from the bottom, as in OpenGL.
    const std::uint8_t* pixel(int x, int y) const {
        return rgb.data() + (static_cast<std::size_t>(y) * width + x) * 3;
    }
    std::uint8_t* pixel(int x, int y) {
        return rgb.data() + (static_cast<std::size_t>(y) * width + x) * 3;
    }
};

// Copies `from` into `to` with its bottom-left corner at (x0, y0) of `to`, x0 and y0 >= 0; what
// falls outside `to` is left out.
inline void paste(const Image& from, Image& to, int x0, int y0) {
    const int w = std::min(from.width, to.width - x0);
    for (int y = 0; y < from.height && y0 + y < to.height && w > 0; ++y)
        std::copy_n(from.pixel(0, y), 3 * w, to.pixel(x0, y0 + y));
}

}  // namespace surge::render
