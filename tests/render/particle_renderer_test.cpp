// The particle renderer: pictures of fixed scenes against references, and oracles that do not
// depend on a reference: a lone water disc has the water colour over its true diameter and
// background outside it, and the bed slopes down to the right.
#include "render/particle_renderer.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "image_compare.hpp"
#include "render/offscreen_context.hpp"
#include "test_scenes.hpp"

using ::testing::HasSubstr;

namespace surge::render {
namespace {

using test::matches_reference;

RenderOptions small_options(const std::string& camera, const std::string& color_by) {
    RenderOptions o;
    o.width = 320;
    o.height = 180;
    o.camera = camera;
    o.color_by = color_by;
    return o;
}

std::array<int, 3> expected_water_rgb() {
    // Water is drawn with alpha over the background: c * a + bg * (1 - a).
    const auto& w = KindColors::water;
    const auto& bg = KindColors::background;
    std::array<int, 3> rgb;
    for (int c = 0; c < 3; ++c) {
        rgb[c] = static_cast<int>(std::lround(255.0 * (w[c] * w[3] + bg[c] * (1.0 - w[3]))));
    }
    return rgb;
}

std::array<int, 3> background_rgb() {
    const auto& bg = KindColors::background;
    return {static_cast<int>(std::lround(255 * bg[0])), static_cast<int>(std::lround(255 * bg[1])),
            static_cast<int>(std::lround(255 * bg[2]))};
}

::testing::AssertionResult pixel_near(const Image& img, int x, int y, std::array<int, 3> want,
                                      int tol) {
    if (x < 0 || y < 0 || x >= img.width || y >= img.height) {
        return ::testing::AssertionFailure() << "pixel (" << x << ", " << y << ") outside image";
    }
    const std::uint8_t* p = img.pixel(x, y);
    for (int c = 0; c < 3; ++c) {
        if (std::abs(int(p[c]) - want[c]) > tol) {
            return ::testing::AssertionFailure()
                   << "pixel (" << x << ", " << y << ") is (" << int(p[0]) << ", " << int(p[1])
                   << ", " << int(p[2]) << "), want (" << want[0] << ", " << want[1] << ", "
                   << want[2] << ") +- " << tol;
        }
    }
    return ::testing::AssertionSuccess();
}

TEST(ParticleRenderer, HighspeedKindColoursMatchReference) {
    const auto s = test::small_scene();
    const Image img = render_image(s.frame, small_options("highspeed", "kind"), s.info);
    EXPECT_TRUE(matches_reference(img, "highspeed_kind"));
}

TEST(ParticleRenderer, OverviewVelocityMatchesReference) {
    const auto s = test::small_scene();
    const Image img = render_image(s.frame, small_options("overview", "velocity"), s.info);
    EXPECT_TRUE(matches_reference(img, "overview_velocity"));
}

TEST(ParticleRenderer, FollowPressureMatchesReference) {
    const auto s = test::small_scene();
    RenderOptions o = small_options("follow", "pressure");
    o.window_length = 0.25;
    const Image img = render_image(s.frame, o, s.info);
    EXPECT_TRUE(matches_reference(img, "follow_pressure"));
}

TEST(ParticleRenderer, SameFrameGivesIdenticalPixels) {
    const auto s = test::small_scene();
    const RenderOptions o = small_options("highspeed", "kind");
    const Image a = render_image(s.frame, o, s.info);
    const Image b = render_image(s.frame, o, s.info);
    EXPECT_EQ(a.rgb, b.rgb);
}

TEST(ParticleRenderer, LoneWaterDiscHasWaterColourOverItsDiameter) {
    auto s = test::small_scene();
    // A droplet well above everything else, in the middle of the view.
    sim::Vec drop;
    drop << 0.80, 0.10;
    test::add(s.frame, drop.x(), drop.y(), sim::Kind::Fluid);
    RenderOptions o = small_options("highspeed", "kind");
    o.width = 640;
    o.height = 360;
    OffscreenContext context(o.width, o.height);
    ParticleRenderer renderer(context, o, s.info);
    renderer.draw(s.frame);
    Image img;
    context.read_rgb(img);

    const Eigen::Vector2d c = renderer.pixel_of(drop);
    const double px_per_m = o.width / o.window_length;
    const double r = 0.5 * s.info.l0 * px_per_m;  // true radius in pixels
    ASSERT_GT(r, 4.0) << "the test needs a disc several pixels wide";
    // Pixel (i, j) covers [i, i+1) x [j, j+1): sample at pixel centres.
    auto sample = [&](double dx, double dy) {
        return std::array<int, 2>{static_cast<int>(std::floor(c.x() + dx)),
                                  static_cast<int>(std::floor(c.y() + dy))};
    };
    const auto water = expected_water_rgb();
    const auto bg = background_rgb();
    for (double f : {0.0, 0.5, 0.75}) {
        for (auto [dx, dy] : {std::pair{1.0, 0.0}, {-1.0, 0.0}, {0.0, 1.0}, {0.0, -1.0}}) {
            const auto p = sample(f * r * dx, f * r * dy);
            EXPECT_TRUE(pixel_near(img, p[0], p[1], water, 3))
                << "inside the disc at " << f << " r";
        }
    }
    for (double f : {1.35, 2.0, 4.0}) {
        for (auto [dx, dy] : {std::pair{1.0, 0.0}, {-1.0, 0.0}, {0.0, 1.0}, {0.0, -1.0}}) {
            const auto p = sample(f * r * dx, f * r * dy);
            EXPECT_TRUE(pixel_near(img, p[0], p[1], bg, 0)) << "outside the disc at " << f << " r";
        }
    }
}

TEST(ParticleRenderer, BedSlopesDownToTheRightInTheLabFrame) {
    const auto s = test::small_scene();
    const RenderOptions o = small_options("highspeed", "kind");
    OffscreenContext context(o.width, o.height);
    ParticleRenderer renderer(context, o, s.info);
    renderer.draw(s.frame);
    Image img;
    context.read_rgb(img);
    // Two bed (wall) particles 0.2 m apart along the flume: the downstream one is lower by
    // 0.2 sin(8 deg) in the lab frame, and the picture has wall colour at both places.
    sim::Vec up, down;
    up << 0.7035, -0.0035;
    down << 0.9035, -0.0035;
    const Eigen::Vector2d pu = renderer.pixel_of(up);
    const Eigen::Vector2d pd = renderer.pixel_of(down);
    const double px_per_m = o.width / o.window_length;
    EXPECT_NEAR(pu.y() - pd.y(), 0.2 * std::sin(s.info.slope_rad) * px_per_m, 1e-6);
    const auto& w = KindColors::wall;
    const std::array<int, 3> wall = {static_cast<int>(std::lround(255 * w[0])),
                                     static_cast<int>(std::lround(255 * w[1])),
                                     static_cast<int>(std::lround(255 * w[2]))};
    EXPECT_TRUE(pixel_near(img, int(pu.x()), int(pu.y()), wall, 6));
    EXPECT_TRUE(pixel_near(img, int(pd.x()), int(pd.y()), wall, 6));
}

TEST(ParticleRenderer, PumiceBodiesGetDifferentShades) {
    auto s = test::small_scene();
    RenderOptions o = small_options("highspeed", "kind");
    o.width = 640;
    o.height = 360;
    OffscreenContext context(o.width, o.height);
    ParticleRenderer renderer(context, o, s.info);
    renderer.draw(s.frame);
    Image img;
    context.read_rgb(img);
    // Centre particle of each body (every fifth rigid particle starts a body).
    std::vector<std::array<int, 3>> shades;
    for (std::size_t i = 0; i < s.frame.x.size(); ++i) {
        if (s.frame.kind[i] != sim::Kind::Rigid ||
            (i > 0 && s.frame.body[i] == s.frame.body[i - 1]))
            continue;
        const Eigen::Vector2d p = renderer.pixel_of(s.frame.x[i]);
        if (p.x() < 0 || p.y() < 0 || p.x() >= o.width || p.y() >= o.height) continue;
        const std::uint8_t* c = img.pixel(int(p.x()), int(p.y()));
        shades.push_back({c[0], c[1], c[2]});
        // Warm: red above green above blue.
        EXPECT_GT(c[0], c[1]);
        EXPECT_GT(c[1], c[2]);
    }
    ASSERT_GE(shades.size(), 2u);
    for (std::size_t i = 0; i < shades.size(); ++i)
        for (std::size_t j = i + 1; j < shades.size(); ++j)
            EXPECT_NE(shades[i], shades[j]) << "bodies " << i << " and " << j;
}

TEST(ParticleRenderer, EmptyFrameIsBackground) {
    const auto s = test::small_scene();
    RenderOptions o = small_options("follow", "velocity");  // follow: no front to track either
    const Image img = render_image(sim::Frame{}, o, s.info);
    // Every pixel between the scale bar and its label (bottom 12 %) and the time stamp and
    // colour bar (top 20 %).
    int other = 0;
    for (int y = o.height * 15 / 100; y < o.height * 78 / 100; ++y)
        for (int x = 0; x < o.width; ++x) other += !pixel_near(img, x, y, background_rgb(), 0);
    EXPECT_EQ(other, 0);
}

// The colour bar's labels: round steps, at most six intervals, an automatic range ending at a
// label, a given range kept as it is.
TEST(ColorTicks, RoundStepsAndAnAutomaticRangeEndingAtALabel) {
    struct Want {
        double lo, hi;
        bool extend;
        double want_hi;
        std::vector<double> values;
        int decimals;
    };
    const Want cases[] = {
        {0.0, 2.02, true, 2.5, {0.0, 0.5, 1.0, 1.5, 2.0, 2.5}, 1},  // a dam break's free fall
        {0.0, 2050.0, true, 2500.0, {0, 500, 1000, 1500, 2000, 2500}, 0},
        {0.0, 1.0, false, 1.0, {0.0, 0.2, 0.4, 0.6, 0.8, 1.0}, 1},
        {-3.0, 7.0, false, 7.0, {-2, 0, 2, 4, 6}, 0},
        {0.0, 15.0, true, 15.0, {0, 2.5, 5, 7.5, 10, 12.5, 15}, 1},
        {0.0, 0.25, true, 0.25, {0, 0.05, 0.1, 0.15, 0.2, 0.25}, 2},
        {0.0, 3.1, true, 4.0, {0, 1, 2, 3, 4}, 0},  // a step of 0.5 would give 7 intervals
    };
    for (const Want& w : cases) {
        const ColorTicks t = color_ticks(w.lo, w.hi, w.extend);
        SCOPED_TRACE(testing::Message() << "[" << w.lo << ", " << w.hi << "]");
        EXPECT_DOUBLE_EQ(t.lo, w.lo);
        EXPECT_NEAR(t.hi, w.want_hi, 1e-12);
        ASSERT_EQ(t.values.size(), w.values.size());
        for (std::size_t k = 0; k < w.values.size(); ++k)
            EXPECT_NEAR(t.values[k], w.values[k], 1e-9 * (w.hi - w.lo)) << k;
        EXPECT_EQ(t.decimals, w.decimals);
        EXPECT_LE(t.values.size(), 7u);  // at most six intervals
    }
    // No range: no labels, nothing divided by zero.
    EXPECT_TRUE(color_ticks(1.0, 1.0, true).values.empty());
}

TEST(Validate, AcceptsTheDefaultsForASceneWithAMeter) {
    const auto s = test::small_scene();
    EXPECT_EQ(validate(RenderOptions{}, s.info), "");
    EXPECT_EQ(validate(small_options("overview", "pressure"), s.info), "");
    EXPECT_EQ(validate(small_options("follow", "velocity"), s.info), "");
}

TEST(Validate, RejectsOddAndOutOfRangeSizes) {
    const auto s = test::small_scene();
    RenderOptions o;
    o.width = 1279;
    EXPECT_THAT(validate(o, s.info), HasSubstr("even"));
    o = RenderOptions{};
    o.height = 721;
    EXPECT_THAT(validate(o, s.info), HasSubstr("height"));
    o = RenderOptions{};
    o.width = 8;
    EXPECT_THAT(validate(o, s.info), HasSubstr("[16, 8192]"));
    o = RenderOptions{};
    o.height = 10000;
    EXPECT_NE(validate(o, s.info), "");
    // Each side within range, the frame beyond H.264's largest; 8K UHD is within it.
    o = RenderOptions{};
    o.width = 8192;
    o.height = 8192;
    EXPECT_THAT(validate(o, s.info), HasSubstr("more than H.264 video allows"));
    o.height = 4320;
    EXPECT_EQ(validate(o, s.info), "");
}

TEST(Validate, OddSizesNeedNoEvenSidesWithoutAVideo) {
    const auto s = test::small_scene();
    RenderOptions o;
    o.width = 161;
    o.height = 91;
    EXPECT_THAT(validate(o, s.info), HasSubstr("even for the video"));
    EXPECT_EQ(validate(o, s.info, nullptr, false), "");
    // The range and the pixel bound hold with or without a video.
    o.width = 15;
    EXPECT_THAT(validate(o, s.info, nullptr, false), HasSubstr("[16, 8192]"));
    o.width = 8191;
    o.height = 8191;
    EXPECT_THAT(validate(o, s.info, nullptr, false), HasSubstr("more than the renderer takes"));
    // A picture of odd sides is drawn at that size.
    o = small_options("overview", "kind");
    o.width = 161;
    o.height = 91;
    const Image image = render_image(s.frame, o, s.info);
    EXPECT_EQ(image.width, 161);
    EXPECT_EQ(image.height, 91);
}

TEST(Validate, RejectsUnknownNames) {
    const auto s = test::small_scene();
    RenderOptions o;
    o.camera = "fisheye";
    EXPECT_THAT(validate(o, s.info), HasSubstr("fisheye"));
    o = RenderOptions{};
    o.color_by = "temperature";
    EXPECT_THAT(validate(o, s.info), HasSubstr("temperature"));
}

TEST(Validate, RejectsAHighspeedWindowOutsideTheScene) {
    auto s = test::small_scene();
    RenderOptions o;
    s.info.meter_x = 0.0;  // no force meter
    EXPECT_THAT(validate(o, s.info), HasSubstr("force meter"));
    s = test::small_scene();
    s.info.meter_x = 25.0;  // far downstream of every particle
    EXPECT_THAT(validate(o, s.info), HasSubstr("outside"));
    s = test::small_scene();
    o.window_length = -1.0;
    EXPECT_THAT(validate(o, s.info), HasSubstr("window_length"));
}

TEST(Validate, DefaultCameraIsValidWithAndWithoutAMeter) {
    auto s = test::small_scene();
    RenderOptions o;
    const double length = s.info.domain_max.x() - s.info.domain_min.x();
    o.window_length = 0.4 * length;
    o.camera = default_camera(s.info, o.window_length);
    EXPECT_EQ(o.camera, "highspeed");
    EXPECT_EQ(validate(o, s.info), "");
    // A tank no longer than the window is seen whole (the dam break: 0.4 m in a 0.4 m window,
    // whose highspeed view would leave the column out).
    o.window_length = 0.6 * length;
    EXPECT_EQ(default_camera(s.info, o.window_length), "overview");
    s.info.meter_x = 0.0;
    o.window_length = 0.4 * length;
    o.camera = default_camera(s.info, o.window_length);
    EXPECT_EQ(o.camera, "overview");
    EXPECT_EQ(validate(o, s.info), "");
}

TEST(Validate, ConstructorThrowsWithTheSameMessage) {
    const auto s = test::small_scene();
    RenderOptions o = small_options("fisheye", "kind");
    OffscreenContext context(o.width, o.height);
    try {
        ParticleRenderer r(context, o, s.info);
        FAIL() << "expected std::invalid_argument";
    } catch (const std::invalid_argument& e) {
        EXPECT_EQ(std::string(e.what()), validate(o, s.info));
    }
}

}  // namespace
}  // namespace surge::render
