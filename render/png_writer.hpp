#pragma once
// PNG files from rendered images, through libpng's simplified API: it takes bottom-up rows
// directly (negative row stride), so a rendered Image is written without a flipped copy, and
// its fast mode writes a 1280x720 frame 2-3x faster than vtkPNGWriter, which matters for a PNG
// per frame.
#include <string>

#include "render/image.hpp"

namespace surge::render {

enum class PngSpeed {
    Fast,   // frame sequences: no filtering, light compression
    Small,  // figures and references: libpng's default filtering and compression
};

// Writes an RGB image; throws std::runtime_error naming the path when it can't.
void write_png(const std::string& path, const Image& image, PngSpeed speed = PngSpeed::Fast);

// Reads a PNG (any colour type; converted to 8-bit RGB, alpha composed on black) into an Image.
// Throws std::runtime_error on failure.
Image read_png(const std::string& path);

}  // namespace surge::render
