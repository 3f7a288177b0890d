// load.png: a deterministic record drawn against a reference picture, and the bold average
// curve present in its colour.
#include "render/load_plot.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "image_compare.hpp"
#include "render/png_writer.hpp"

namespace surge::render {
namespace {

sim::RunRecord synthetic_record() {
    // A surge: nothing, a sharp rise at impact (t = 1 s), an overshoot, then a still-water
    // load; noise on the raw signal, averaged over 11 samples as the simulator does.
    sim::RunRecord r;
    r.impact_time = 1.0;
    r.completed = true;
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

TEST(LoadPlot, WritesAPlotForARunWithoutImpactOrSamples) {
    const auto path = (test::output_dir() / "load_plot_empty.png").string();
    sim::RunRecord empty;
    write_load_plot(path, empty, LoadPlotOptions{});
    EXPECT_EQ(read_png(path).width, LoadPlotOptions{}.width);
}

}  // namespace
}  // namespace surge::render
