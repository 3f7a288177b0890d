// Contact-sheet selection: the frames nearest the requested times after impact, the even-spread
// fallback when the run ends too early or has no impact, and a bounded number of held copies.
#include "render/contact_sheet.hpp"

#include <gtest/gtest.h>

#include <tuple>

#include "image_compare.hpp"

namespace surge::render {
namespace {

// Feeds frames every dt from 0 to t_end; the impact at t_impact becomes known from the first
// frame at or after it, as the simulator reports it.
void feed(ContactSheet& sheet, double dt, double t_end, double t_impact) {
    Image img(64, 36);
    for (int i = 0; i * dt <= t_end + 1e-12; ++i) {
        const double t = i * dt;
        std::fill(img.rgb.begin(), img.rgb.end(), static_cast<std::uint8_t>(i % 256));
        sheet.offer(t, (t_impact >= 0.0 && t >= t_impact - 1e-12) ? t_impact : -1.0, img);
    }
}

TEST(ContactSheet, PicksTheFramesAtTheRequestedTimesAfterImpact) {
    ContactSheetOptions o;
    o.times = {-0.2, -0.1, 0.0, 0.05};
    o.thumb_width = 32;
    ContactSheet sheet(o, 64, 36);
    feed(sheet, 0.01, 1.0, 0.5);
    const auto t = sheet.chosen_times(0.5);
    ASSERT_EQ(t.size(), 4u);
    EXPECT_NEAR(t[0], 0.30, 1e-9);
    EXPECT_NEAR(t[1], 0.40, 1e-9);
    EXPECT_NEAR(t[2], 0.50, 1e-9);
    EXPECT_NEAR(t[3], 0.55, 1e-9);
}

TEST(ContactSheet, FallsBackToAnEvenSpreadWhenTheRunEndsTooEarly) {
    ContactSheetOptions o;
    o.times = {0.0, 0.1, 0.2};
    o.thumb_width = 32;
    ContactSheet sheet(o, 64, 36);
    feed(sheet, 0.01, 0.55, 0.5);  // ends 0.05 s after impact, before 0.1 and 0.2
    const auto t = sheet.chosen_times(0.5);
    ASSERT_EQ(t.size(), 3u);
    EXPECT_NEAR(t.front(), 0.0, 1e-9);
    EXPECT_NEAR(t[1], 0.27, 0.04);
    EXPECT_NEAR(t.back(), 0.55, 0.04);
}

TEST(ContactSheet, FallsBackToAnEvenSpreadWithoutImpact) {
    ContactSheetOptions o;
    o.times = {-0.1, 0.0, 0.1, 0.2, 0.3};
    o.thumb_width = 32;
    ContactSheet sheet(o, 64, 36);
    feed(sheet, 0.001, 10.0, -1.0);
    const auto t = sheet.chosen_times(-1.0);
    ASSERT_EQ(t.size(), 5u);
    // The spread holds 20..40 frames over 10 s: within 0.25 s of even spacing.
    for (std::size_t k = 0; k < t.size(); ++k) EXPECT_NEAR(t[k], 2.5 * k, 0.26) << k;
    // 10,001 frames offered; held: the spread (<= 40) and the last 0.1 s (the negative target)
    // + 0.05 s (for particle files that learnt the impact late: contact_sheet.cpp) + 2 frames
    // of history kept while no impact is known.
    EXPECT_LE(sheet.held(), 40u + 153u);
}

// peak_sheet.png: the anchor is the largest load so far, so it moves while the load climbs;
// each new maximum picks its frames again from the kept history. Oracle: the frame times.
TEST(ContactSheet, AroundThePeakFollowsTheLargestLoadSoFar) {
    ContactSheetOptions o;
    o.anchor = ContactSheetOptions::Anchor::Peak;
    o.times = {-0.3, -0.1, 0.0, 0.2};
    o.thumb_width = 32;
    ContactSheet sheet(o, 64, 36);
    Image img(64, 36);
    // Frames every 0.02 s to 1.2 s; maxima judged at 0.36 s (known from then on), at 0.70 s,
    // and a smaller load later that changes nothing.
    for (int i = 0; i <= 60; ++i) {
        const double t = 0.02 * i;
        const double peak = t < 0.36 - 1e-9 ? -1.0 : t < 0.70 - 1e-9 ? 0.36 : 0.70;
        std::fill(img.rgb.begin(), img.rgb.end(), static_cast<std::uint8_t>(i));
        sheet.offer(t, peak, img);
    }
    const auto t = sheet.chosen_times(0.70);
    ASSERT_EQ(t.size(), 4u);
    EXPECT_NEAR(t[0], 0.40, 1e-9);
    EXPECT_NEAR(t[1], 0.60, 1e-9);
    EXPECT_NEAR(t[2], 0.70, 1e-9);
    EXPECT_NEAR(t[3], 0.90, 1e-9);
    // Held: the history (0.3 + 0.05 s + 2 frames), the spread and the picks, not every frame.
    EXPECT_LE(sheet.held(), 18u + 32u + 4u);
}

TEST(ContactSheet, AroundAPeakNearTheEndShowsTheFramesThatExist) {
    ContactSheetOptions o;
    o.anchor = ContactSheetOptions::Anchor::Peak;
    o.times = {-0.2, -0.1, 0.0, 0.1, 0.2};
    o.thumb_width = 32;
    ContactSheet sheet(o, 64, 36);
    Image img(64, 36);
    for (int i = 0; i <= 50; ++i) {  // to 1.0 s, the peak at 0.92 s
        const double t = 0.02 * i;
        sheet.offer(t, t < 0.92 - 1e-9 ? 0.5 : 0.92, img);
    }
    const auto t = sheet.chosen_times(0.92);
    ASSERT_EQ(t.size(), 3u);  // no frame within half an interval of 1.02 or 1.12 s
    EXPECT_NEAR(t[0], 0.72, 1e-9);
    EXPECT_NEAR(t[1], 0.82, 1e-9);
    EXPECT_NEAR(t[2], 0.92, 1e-9);
    EXPECT_GT(sheet.compose(0.92).width, 3 * 32);
}

TEST(ContactSheet, ComposesAStripWithRoomForLabels) {
    ContactSheetOptions o;
    o.times = {-0.02, 0.0, 0.02};
    o.thumb_width = 64;
    ContactSheet sheet(o, 64, 36);
    feed(sheet, 0.01, 0.1, 0.05);
    const Image img = sheet.compose(0.05);
    EXPECT_GT(img.width, 3 * 64);
    EXPECT_GT(img.height, 36);
    EXPECT_THROW(ContactSheet(o, 64, 36).compose(-1.0), std::runtime_error);
}

// Six pictures go in two rows of three, four in two of two, three in one row; a key adds a
// strip under them, with its colours drawn as given.
TEST(ContactSheet, RowsOfThreeAndAKeyUnderThem) {
    for (const auto& [n, cols, rows] : {std::tuple{6, 3, 2}, {4, 2, 2}, {3, 3, 1}, {5, 3, 2}}) {
        for (const bool key : {false, true}) {
            ContactSheetOptions o;
            o.times.clear();
            for (int k = 0; k < n; ++k) o.times.push_back(0.1 * k);
            o.thumb_width = 64;  // the frame's width: 64 x 36 pictures
            if (key) o.key = {{"water", {0.2, 0.4, 0.9}}, {"wall", {0.3, 0.3, 0.3}}};
            ContactSheet sheet(o, 64, 36);
            feed(sheet, 0.01, 1.0, 0.2);
            const Image img = sheet.compose(0.2);
            // Cells of the picture (64 x 36) plus gaps (4 px) and a caption strip.
            const int gap = 4, cell_w = 64 + gap;
            EXPECT_EQ(img.width, cols * cell_w + gap) << n;
            const int caption = (img.height - gap) / rows - 36 - gap;  // without a key
            if (!key) {
                EXPECT_EQ((img.height - gap) % rows, 0) << n;
                EXPECT_GT(caption, 10) << n;
            } else {
                // The key's first square, water's colour, at the bottom left.
                const int strip = img.height - gap - rows * (36 + gap);
                ASSERT_GT(strip, 0) << n;
                bool found = false;
                for (int y = 0; y < strip && !found; ++y)
                    for (int x = 0; x < 40 && !found; ++x) {
                        const std::uint8_t* p = img.pixel(x, y);
                        found = p[0] == 51 && p[1] == 102 && p[2] == 230;
                    }
                EXPECT_TRUE(found) << n;
            }
        }
    }
}

TEST(ContactSheet, ComposedSheetMatchesReference) {
    ContactSheetOptions o;
    o.times = {-0.02, 0.0, 0.02, 0.04};
    o.thumb_width = 96;
    ContactSheet sheet(o, 64, 36);
    Image img(64, 36);
    for (int i = 0; i <= 10; ++i) {
        // A bar moving right: each picture is different and shows where it is in time.
        std::fill(img.rgb.begin(), img.rgb.end(), 235);
        for (int y = 8; y < 28; ++y) {
            for (int x = 4 * i; x < 4 * i + 10 && x < 64; ++x) {
                std::uint8_t* p = img.pixel(x, y);
                p[0] = 40, p[1] = 100, p[2] = 220;
            }
        }
        const double t = 0.01 * i;
        sheet.offer(t, t >= 0.05 - 1e-12 ? 0.05 : -1.0, img);
    }
    EXPECT_TRUE(test::matches_reference(sheet.compose(0.05), "contact_sheet"));
}

}  // namespace
}  // namespace surge::render
