// render::read_png on PNGs other tools write: 16-bit samples with and without a colour tag.
#include <gtest/gtest.h>
#include <png.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "render/png_writer.hpp"

namespace surge::render {
namespace {

namespace fs = std::filesystem;

fs::path out_dir() {
    const fs::path d = fs::path(SURGE_TEST_OUTPUT_DIR) / "png";
    fs::create_directories(d);
    return d;
}

// A 4 x 3 16-bit RGB picture of one value, as libpng writes it (tagged linear: gAMA 1.0).
std::vector<unsigned char> sixteen_bit_png(std::uint16_t value) {
    png_image png{};
    png.version = PNG_IMAGE_VERSION;
    png.width = 4;
    png.height = 3;
    png.format = PNG_FORMAT_LINEAR_RGB;
    const std::vector<std::uint16_t> samples(4 * 3 * 3, value);
    png_alloc_size_t size = 0;
    EXPECT_TRUE(png_image_write_get_memory_size(png, size, 0, samples.data(), 0, nullptr));
    std::vector<unsigned char> bytes(size);
    EXPECT_TRUE(png_image_write_to_memory(&png, bytes.data(), &size, 0, samples.data(), 0, nullptr))
        << png.message;
    bytes.resize(size);
    return bytes;
}

// The same bytes without their colour chunks (gAMA, sRGB, cHRM, iCCP), as a tool that writes
// 16-bit samples in the 8-bit encoding leaves them. Each chunk: length, type, data, CRC.
std::vector<unsigned char> untagged(const std::vector<unsigned char>& png) {
    std::vector<unsigned char> out(png.begin(), png.begin() + 8);
    for (std::size_t at = 8; at + 12 <= png.size();) {
        const std::uint32_t length = (std::uint32_t(png[at]) << 24) |
                                     (std::uint32_t(png[at + 1]) << 16) |
                                     (std::uint32_t(png[at + 2]) << 8) | png[at + 3];
        const std::string type(png.begin() + at + 4, png.begin() + at + 8);
        const std::size_t end = at + 12 + length;
        if (type != "gAMA" && type != "sRGB" && type != "cHRM" && type != "iCCP")
            out.insert(out.end(), png.begin() + at, png.begin() + end);
        at = end;
    }
    return out;
}

void write(const fs::path& f, const std::vector<unsigned char>& bytes) {
    std::ofstream(f, std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()),
               static_cast<std::streamsize>(bytes.size()));
}

TEST(Png, UntaggedSixteenBitSamplesReadAsStored) {
    const fs::path dir = out_dir();
    for (const auto& [value, eight] :
         std::vector<std::pair<std::uint16_t, int>>{{0x8080, 128}, {0x4040, 64}, {0xffff, 255}}) {
        const auto tagged = sixteen_bit_png(value);
        const auto plain = untagged(tagged);
        ASSERT_LT(plain.size(), tagged.size()) << "libpng wrote no colour chunk to take out";
        write(dir / "plain16.png", plain);
        const Image im = read_png((dir / "plain16.png").string());
        ASSERT_EQ(im.width, 4);
        ASSERT_EQ(im.height, 3);
        for (const std::uint8_t v : im.rgb) ASSERT_EQ(v, eight) << std::hex << value;
        // Tagged linear light (gAMA 1.0), the samples are light and are encoded for 8 bits:
        // half the light is sRGB 188, not 128.
        write(dir / "linear16.png", tagged);
        const Image lin = read_png((dir / "linear16.png").string());
        if (value == 0x8080) EXPECT_NEAR(lin.rgb[0], 188, 2);
        if (value == 0xffff) EXPECT_EQ(lin.rgb[0], 255);
    }
}

}  // namespace
}  // namespace surge::render
