// PNG read/write with libpng's simplified (png_image) API: no setjmp error handling to get
// wrong from C++, and bottom-up rows through a negative row stride.
#include "render/png_writer.hpp"

#include <png.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <vector>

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

namespace {
// Whether the PNG at `path` stores 16-bit samples and says nothing of its colour encoding (no
// gAMA, sRGB, iCCP or cHRM chunk before its image data). libpng's simplified API takes such
// samples as linear light and gamma-encodes them when it reads them as 8 bits (0x8080 becomes
// 186, not 128); the tools that write them (a picture re-saved at 16 bits) mean the same
// encoding as 8-bit samples, so these are read as they are stored, scaled to 8 bits.
bool untagged_16_bit(std::ifstream& in) {
    auto be32 = [](const unsigned char* b) {
        return (std::uint32_t(b[0]) << 24) | (std::uint32_t(b[1]) << 16) |
               (std::uint32_t(b[2]) << 8) | std::uint32_t(b[3]);
    };
    bool sixteen = false;
    unsigned char head[8];
    for (int chunk = 0; chunk < 1000 && in.read(reinterpret_cast<char*>(head), 8); ++chunk) {
        const std::uint32_t length = be32(head);
        const std::string type(reinterpret_cast<char*>(head + 4), 4);
        if (type == "IHDR") {
            unsigned char ihdr[13];
            if (length != 13 || !in.read(reinterpret_cast<char*>(ihdr), 13)) return false;
            sixteen = ihdr[8] == 16;
            in.seekg(4, std::ios::cur);  // its CRC
            continue;
        }
        if (type == "IDAT" || type == "IEND") return sixteen;
        if (type == "gAMA" || type == "sRGB" || type == "iCCP" || type == "cHRM") return false;
        in.seekg(std::streamoff(length) + 4, std::ios::cur);
    }
    return false;
}
}  // namespace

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
    const bool raw16 = untagged_16_bit(probe);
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
    Image image(static_cast<int>(png.width), static_cast<int>(png.height));
    const png_int_32 stride = -3 * image.width;
    if (raw16) {
        // Read as 16-bit linear: libpng then leaves the stored samples as they are (an opaque
        // pixel's; a translucent one is composed onto black).
        png.format = PNG_FORMAT_LINEAR_RGB;
        std::vector<std::uint16_t> wide(image.rgb.size());
        if (!png_image_finish_read(&png, nullptr, wide.data(), stride, nullptr)) {
            const std::string why = png.message;
            png_image_free(&png);
            throw std::runtime_error("cannot read PNG " + path +
                                     ": its image data is truncated or damaged (libpng: " + why +
                                     ")");
        }
        for (std::size_t k = 0; k < wide.size(); ++k)
            image.rgb[k] = static_cast<std::uint8_t>((wide[k] * 255u + 32767u) / 65535u);
        return image;
    }
    png.format = PNG_FORMAT_RGB;
    if (!png_image_finish_read(&png, nullptr, image.rgb.data(), stride, nullptr)) {
        const std::string why = png.message;
        png_image_free(&png);
        throw std::runtime_error("cannot read PNG " + path +
                                 ": its image data is truncated or damaged (libpng: " + why + ")");
    }
    return image;
}

}  // namespace surge::render
