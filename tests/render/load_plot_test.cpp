// load.png: a deterministic record drawn against a reference picture, and the bold average
// curve present in its colour.
#include "render/load_plot.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "image_compare.hpp"
#include "render/png_writer.hpp"

namespace surge::render {
namespace {

sim::RunRecord synthetic_record() {
    // A surge: nothing, a sharp rise at impact (t = 1 s), an overshoot, then a still-water
    // load; noise on the raw signal, averaged over 11 samples as the simulator does.
    sim::RunRecord r;
    r.impact_time = 1.0;
    for (int i = 0; i <= 400; ++i) {
        const double t = 0.01 * i;
        const double s = t < 1.0 ? 0.0
                                 : 10.0 + 6.0 * std::exp(-2.0 * (t - 1.8) * (t - 1.8)) -
                                       10.0 * std::exp(-8.0 * (t - 1.0));
        r.t.push_back(t);
        r.load.push_back(s + (t < 1.0 ? 0.0 : 1.5 * std::sin(37.0 * t)));
    }
    for (std::size_t i = 0; i < r.load.size(); ++i) {
        double sum = 0.0;
        int n = 0;
        for (int k = -5; k <= 5; ++k) {
            const long j = static_cast<long>(i) + k;
            if (j >= 0 && j < static_cast<long>(r.load.size())) sum += r.load[j], ++n;
        }
        r.load_avg.push_back(sum / n);
    }
    return r;
}

TEST(LoadPlot, MatchesReference) {
    LoadPlotOptions o;
    o.width = 600;
    o.height = 350;
    o.title = "synthetic surge";
    o.markers = {{"paper: peak 16 N", 1.8, 16.0}, {"paper: final 10 N", 3.0, 10.0}};
    const auto path = (test::output_dir() / "load_plot.png").string();
    write_load_plot(path, synthetic_record(), o);
    const Image img = read_png(path);
    EXPECT_EQ(img.width, 600);
    EXPECT_EQ(img.height, 350);
    EXPECT_TRUE(test::matches_reference(img, "load_plot"));

    // The moving average is drawn bold in (10, 50, 150): many pixels of that colour.
    int avg_pixels = 0;
    for (int y = 0; y < img.height; ++y) {
        for (int x = 0; x < img.width; ++x) {
            const std::uint8_t* p = img.pixel(x, y);
            if (std::abs(p[0] - 10) < 12 && std::abs(p[1] - 50) < 12 && std::abs(p[2] - 150) < 12)
                ++avg_pixels;
        }
    }
    EXPECT_GT(avg_pixels, 300);
}

// Pixels of a marker's colour (the first marker's: (200, 30, 30)); the bounding rows and
// columns they span go into the optional outputs.
int marker_pixels(const Image& img, int* x_span = nullptr, int* y_span = nullptr) {
    int n = 0, x0 = img.width, x1 = -1, y0 = img.height, y1 = -1;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const std::uint8_t* p = img.pixel(x, y);
            if (std::abs(p[0] - 200) < 20 && std::abs(p[1] - 30) < 20 && std::abs(p[2] - 30) < 20) {
                ++n;
                x0 = std::min(x0, x);
                x1 = std::max(x1, x);
                y0 = std::min(y0, y);
                y1 = std::max(y1, y);
            }
        }
    if (x_span) *x_span = x1 - x0 + 1;
    if (y_span) *y_span = y1 - y0 + 1;
    return n;
}

Image plot_with(const ReferencePoint& r, const char* name) {
    LoadPlotOptions o;
    o.width = 600;
    o.height = 350;
    o.markers = {r};
    const auto path = (test::output_dir() / name).string();
    write_load_plot(path, synthetic_record(), o);
    return read_png(path);
}

// The synthetic load peaks near 17 N. A reference above it (30 N) must be drawn as whole as one
// inside the curve's range (10 N): VTK's own range ended at the largest load, and a marker
// there lost its upper half.
TEST(LoadPlot, AReferenceAboveTheLoadIsDrawnWhole) {
    // (The counts include the legend's sample of the marker, the same in both.)
    const int inside = marker_pixels(plot_with({"ref", -0.5, 10.0}, "load_plot_ref10.png"));
    const int above = marker_pixels(plot_with({"ref", -0.5, 30.0}, "load_plot_ref30.png"));
    ASSERT_GT(inside, 20);
    EXPECT_GE(above, inside - 2) << "the 30 N marker is clipped";
}

// A reference without a time (the paper's "peak about 20 N") is a dashed level across the
// plot, not a point at the impact.
TEST(LoadPlot, AReferenceWithoutATimeIsALevelAcrossThePlot) {
    int x_span = 0, y_span = 0;
    const Image img =
        plot_with({"paper: peak (no time given)", 0.0, 14.0, true}, "load_plot_level.png");
    const int n = marker_pixels(img, &x_span, &y_span);
    EXPECT_GT(x_span, img.width / 2) << "the level spans the time axis";
    // The level's pixels lie in a thin band, apart from its legend entry's sample.
    int band = 0;
    std::vector<int> rows(img.height, 0);
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const std::uint8_t* p = img.pixel(x, y);
            if (std::abs(p[0] - 200) < 20 && std::abs(p[1] - 30) < 20 && std::abs(p[2] - 30) < 20)
                ++rows[y];
        }
    const auto top = std::max_element(rows.begin(), rows.end()) - rows.begin();
    for (long y = std::max(0L, static_cast<long>(top) - 3);
         y <= std::min<long>(img.height - 1, top + 3); ++y)
        band += rows[y];
    EXPECT_GT(band, 0.6 * n);
    EXPECT_GT(rows[top], img.width / 5) << "dashed, but across the plot";
}

// A load drawn at its time whatever the impact time: a still-water tank loads its wall from
// the first sample, so its impact is the second sample (t = 0.002 s), and the time axis starts
// one sample before it. A one-sample spike at t = 0.1 s must fall at 0.098 s after that impact,
// as it falls at 0.0978 s after an impact at 0.0022 s: within a pixel of each other.
TEST(LoadPlot, ASampleIsDrawnAtItsTimeWhateverTheImpactTime) {
    auto spike_column = [](double impact, const char* name) {
        sim::RunRecord r;
        r.impact_time = impact;
        for (int i = 0; i <= 100; ++i) {
            r.t.push_back(0.002 * i);
            r.load.push_back(i == 50 ? 30.0 : 10.0);
        }
        r.load_avg = r.load;
        LoadPlotOptions o;
        o.width = 1200;
        o.height = 700;
        const auto path = (test::output_dir() / name).string();
        write_load_plot(path, r, o);
        const Image img = read_png(path);
        // The bold average's colour, (10, 50, 150): the column where it reaches highest.
        for (int y = img.height - 1; y >= 0; --y)
            for (int x = 0; x < img.width; ++x) {
                const std::uint8_t* p = img.pixel(x, y);
                if (std::abs(p[0] - 10) < 12 && std::abs(p[1] - 50) < 12 &&
                    std::abs(p[2] - 150) < 12 && x > 80 && x < 800)  // not the key
                    return x;
            }
        return -1;
    };
    const int at_2ms = spike_column(0.002, "load_plot_impact_2ms.png");
    const int at_2_2ms = spike_column(0.0022, "load_plot_impact_2_2ms.png");
    const int at_4ms = spike_column(0.004, "load_plot_impact_4ms.png");
    ASSERT_GT(at_2ms, 0);
    EXPECT_NEAR(at_2ms, at_2_2ms, 1);
    EXPECT_NEAR(at_2ms, at_4ms, 1);
}

TEST(LoadPlot, WritesAPlotForARunWithoutImpactOrSamples) {
    const auto path = (test::output_dir() / "load_plot_empty.png").string();
    sim::RunRecord empty;
    write_load_plot(path, empty, LoadPlotOptions{});
    EXPECT_EQ(read_png(path).width, LoadPlotOptions{}.width);
}

// A run stopped at its first step has one load sample: it is drawn as a point, and VTK says
// nothing on stderr (a line through one point printed four "ERR| vtkContext2D" lines).
TEST(LoadPlot, OneSampleIsAPointWithoutVtkErrors) {
    sim::RunRecord one;
    one.t = {0.002};
    one.load = {3.0};
    one.load_avg = {3.0};
    const auto path = (test::output_dir() / "load_plot_one.png").string();
    testing::internal::CaptureStderr();
    write_load_plot(path, one, LoadPlotOptions{});
    write_load_overlay((test::output_dir() / "loads_one.png").string(),
                       {{"one sample", {0.0}, {3.0}}, {"two", {0.0, 0.1}, {1.0, 2.0}}}, "");
    const std::string err = testing::internal::GetCapturedStderr();
    EXPECT_EQ(err, "");
    int dark_blue = 0;  // the averaged load's colour, (10, 50, 150), at its marker
    const Image img = read_png(path);
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const std::uint8_t* p = img.pixel(x, y);
            dark_blue +=
                std::abs(p[0] - 10) < 12 && std::abs(p[1] - 50) < 12 && std::abs(p[2] - 150) < 12;
        }
    EXPECT_GT(dark_blue, 10);
}

}  // namespace
}  // namespace surge::render
