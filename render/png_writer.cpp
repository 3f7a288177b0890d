// PNG read/write with libpng's simplified (png_image) API: no setjmp error handling to get
// wrong from C++, and bottom-up rows through a negative row stride.
#include "render/png_writer.hpp"

#include <png.h>

#include <cstring>
#include <filesystem>
#include <fstream>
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
    // libpng says "Read Error" for a folder, a missing file and a text file alike.
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec))
        throw std::runtime_error("cannot read PNG " + path + ": a folder, not a PNG file");
    std::ifstream probe(path, std::ios::binary);
    if (!probe)
        throw std::runtime_error("cannot read PNG " + path + ": no such file (or unreadable)");
    char head[8] = {};
    if (!probe.read(head, 8) || std::memcmp(head, "\x89PNG\r\n\x1a\n", 8) != 0)
        throw std::runtime_error("cannot read PNG " + path +
                                 ": not a PNG file (it does not start with the PNG signature)");
    png_image png{};
    png.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_file(&png, path.c_str())) {
        throw std::runtime_error("cannot read PNG " + path + ": " + png.message);
    }
    // A damaged header can claim any size: read nothing past what a picture of this tool is.
    constexpr double kMaxPixels = 1e8;
    if (static_cast<double>(png.width) * png.height > kMaxPixels) {
        const std::string size = std::to_string(png.width) + "x" + std::to_string(png.height);
        png_image_free(&png);
        throw std::runtime_error("cannot read PNG " + path + ": its header claims " + size +
                                 " pixels, more than the 100 million this reads (damaged?)");
    }
    png.format = PNG_FORMAT_RGB;
    Image image(static_cast<int>(png.width), static_cast<int>(png.height));
    const png_int_32 stride = -3 * image.width;
    if (!png_image_finish_read(&png, nullptr, image.rgb.data(), stride, nullptr)) {
        const std::string why = png.message;
        png_image_free(&png);
        throw std::runtime_error("cannot read PNG " + path +
                                 ": its image data is truncated or damaged (libpng: " + why + ")");
    }
    return image;
}

}  // namespace surge::render
