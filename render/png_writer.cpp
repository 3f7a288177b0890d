// PNG read/write with libpng's simplified (png_image) API: no setjmp error handling to get
// wrong from C++, and bottom-up rows through a negative row stride.
#include "render/png_writer.hpp"

#include <png.h>

#include <stdexcept>

namespace surge::render {

void write_png(const std::string& path, const Image& image, PngSpeed speed) {
    if (image.width <= 0 || image.height <= 0 ||
        image.rgb.size() != static_cast<std::size_t>(image.width) * image.height * 3) {
        throw std::runtime_error("cannot write " + path + ": empty or inconsistent image");
    }
    png_image png{};
    png.version = PNG_IMAGE_VERSION;
    png.width = static_cast<png_uint_32>(image.width);
    png.height = static_cast<png_uint_32>(image.height);
    png.format = PNG_FORMAT_RGB;
    if (speed == PngSpeed::Fast) png.flags = PNG_IMAGE_FLAG_FAST;
    // Negative stride: the buffer holds the bottom row first, as OpenGL returns it.
    const png_int_32 stride = -3 * image.width;
    if (!png_image_write_to_file(&png, path.c_str(), 0, image.rgb.data(), stride, nullptr)) {
        const std::string why = png.message;
        png_image_free(&png);
        throw std::runtime_error("cannot write PNG " + path + ": " + why);
    }
}

Image read_png(const std::string& path) {
    png_image png{};
    png.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_file(&png, path.c_str())) {
        throw std::runtime_error("cannot read PNG " + path + ": " + png.message);
    }
    png.format = PNG_FORMAT_RGB;
    Image image(static_cast<int>(png.width), static_cast<int>(png.height));
    const png_int_32 stride = -3 * image.width;
    if (!png_image_finish_read(&png, nullptr, image.rgb.data(), stride, nullptr)) {
        const std::string why = png.message;
        png_image_free(&png);
        throw std::runtime_error("cannot read PNG " + path + ": " + why);
    }
    return image;
}

}  // namespace surge::render
