// Text drawn into an image (render/text_image.hpp): a line whose glyphs reach below the text's
// box, as '|' does at some sizes, is drawn whole where it is put, not read outside the text's
// image (which crashed the Pareto plot's key).
#include "render/text_image.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>

namespace surge::render {
namespace {

// The columns and rows that hold a pixel darker than the white background.
struct Inked {
    int x_min = 1 << 30, x_max = -1, y_min = 1 << 30, y_max = -1;
};
Inked inked(const Image& img) {
    Inked k;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x)
            if (img.pixel(x, y)[0] < 128) {
                k.x_min = std::min(k.x_min, x);
                k.x_max = std::max(k.x_max, x);
                k.y_min = std::min(k.y_min, y);
                k.y_max = std::max(k.y_max, y);
            }
    return k;
}

TEST(TextImage, GlyphsBelowTheBoxAreDrawnWhereTheTextIsPut) {
    for (const int px : {12, 13, 14, 15, 16, 20}) {
        for (const bool serif : {true, false}) {
            TextStyle style;
            style.font_px = px;
            style.serif = serif;
            const std::string text = "1  run-0: 1.34 s, |error| 0.273; l0 = 0.00179";
            const TextSize size = text_size(text, style);
            ASSERT_GT(size.width, 0) << px;
            Image img(size.width + 40, size.height + 40);
            std::fill(img.rgb.begin(), img.rgb.end(), 255);
            const TextSize drawn = draw_text(img, 20, 20, text, style);
            EXPECT_EQ(drawn.width, size.width);
            EXPECT_EQ(drawn.height, size.height);
            const Inked k = inked(img);
            // The ink lies in the text's box put at (20, 20), a pixel of antialiasing aside.
            EXPECT_GE(k.x_min, 19) << px << (serif ? " serif" : " sans");
            EXPECT_LE(k.x_max, 20 + size.width) << px;
            EXPECT_GE(k.y_min, 19) << px;
            EXPECT_LE(k.y_max, 20 + size.height) << px;
            EXPECT_GT(k.x_max - k.x_min, size.width / 2) << px;
        }
    }
}

}  // namespace
}  // namespace surge::render
