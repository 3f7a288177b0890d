// RenderSink end to end, the way the step loop drives it: begin, frames through a tiny queue
// (so back pressure is exercised), finish; then every output is there and the video decodes.
#include "render/render_sink.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "image_compare.hpp"
#include "render/png_writer.hpp"
#include "test_scenes.hpp"

using ::testing::HasSubstr;

namespace surge::render {
namespace {

RenderSinkOptions small_sink(const std::filesystem::path& dir) {
    RenderSinkOptions o;
    o.out_dir = dir.string();
    o.case_name = "sinktest";
    o.render.width = 320;
    o.render.height = 180;
    o.queue_capacity = 1;
    o.video_options.fps = 30.0;
    o.sheet.times = {-0.01, 0.0, 0.01};
    o.sheet.thumb_width = 160;
    o.plot.width = 400;
    o.plot.height = 240;
    return o;
}

TEST(RenderSink, WritesFramesVideoContactSheetAndLoadPlot) {
    const auto dir = test::output_dir() / "sink";
    std::filesystem::remove_all(dir);
    const auto s = test::small_scene();
    RenderSink sink(small_sink(dir));
    EXPECT_EQ(sink.name(), "render");
    sink.begin(s.info);
    sim::RunRecord record;
    const int n = 12;
    const double impact = 0.06;
    for (int i = 0; i < n; ++i) {
        auto f = std::make_shared<sim::Frame>(s.frame);
        f->index = i;
        f->time = 0.01 * i;
        f->impact_time = f->time >= impact - 1e-12 ? impact : -1.0;
        f->peak_time = f->time >= 0.08 - 1e-12 ? 0.08 : -1.0;  // the largest load at 0.08 s
        for (std::size_t k = 0; k < f->x.size(); ++k) {
            if (f->kind[k] == sim::Kind::Fluid) f->x[k].x() += 0.002 * i;  // the flow advances
        }
        record.t.push_back(f->time);
        record.load.push_back(f->time >= impact ? 5.0 : 0.0);
        record.load_avg.push_back(f->time >= impact ? 4.0 : 0.0);
        sink.consume(std::move(f));
    }
    record.impact_time = impact;
    record.peak_time = 0.08;
    ASSERT_TRUE(sink.finish(record)) << sink.error();
    EXPECT_EQ(sink.frames_rendered(), static_cast<std::size_t>(n));

    for (int i = 0; i < n; ++i) {
        char name[40];
        std::snprintf(name, sizeof name, "frames/frame_%05d.png", i);
        ASSERT_TRUE(std::filesystem::exists(dir / name)) << name;
    }
    const Image first = read_png((dir / "frames/frame_00000.png").string());
    EXPECT_EQ(first.width, 320);
    EXPECT_EQ(first.height, 180);
    const VideoInfo info = probe_video((dir / "sinktest.mp4").string());
    EXPECT_EQ(info.codec, "h264");
    EXPECT_EQ(info.pixel_format, "yuv420p");  // the README's promise: plays everywhere
    EXPECT_EQ(info.width, 320);
    EXPECT_EQ(info.height, 180);
    EXPECT_EQ(info.frames, n);
    EXPECT_TRUE(std::filesystem::exists(dir / "contact_sheet.png"));
    // Around the peak: the frames that exist of -0.2 ... +0.4 s from 0.08 s (0.08 and 0.18 s
    // would be two; the run ends at 0.11 s, so one picture): a sheet is written.
    EXPECT_GT(read_png((dir / "peak_sheet.png").string()).width, 0);
    EXPECT_EQ(read_png((dir / "load.png").string()).width, 400);

    const auto t = sink.timings();
    auto get = [&](const std::string& key) {
        for (const auto& [k, v] : t) {
            if (k == key) return v;
        }
        return -1.0;
    };
    EXPECT_GT(get("render"), 0.0);
    EXPECT_GT(get("readback"), 0.0);
    EXPECT_GT(get("png"), 0.0);
    EXPECT_GT(get("encode"), 0.0);
    EXPECT_GE(get("queue_wait"), 0.0);
}

TEST(RenderSink, ReportsInvalidOptionsAtFinishWithoutBlocking) {
    const auto dir = test::output_dir() / "sink_invalid";
    const auto s = test::small_scene();
    RenderSinkOptions o = small_sink(dir);
    o.render.camera = "fisheye";
    RenderSink sink(o);
    sink.begin(s.info);
    for (int i = 0; i < 20; ++i) sink.consume(std::make_shared<sim::Frame>(s.frame));
    EXPECT_FALSE(sink.finish(sim::RunRecord{}));
    EXPECT_THAT(sink.error(), HasSubstr("fisheye"));
}

TEST(RenderSink, OnlyTheRequestedOutputs) {
    const auto dir = test::output_dir() / "sink_video_only";
    std::filesystem::remove_all(dir);
    const auto s = test::small_scene();
    RenderSinkOptions o = small_sink(dir);
    o.frames_png = false;
    o.contact_sheet = false;
    o.load_plot = false;
    RenderSink sink(o);
    sink.begin(s.info);
    for (int i = 0; i < 3; ++i) {
        auto f = std::make_shared<sim::Frame>(s.frame);
        f->index = i;
        sink.consume(f);
    }
    ASSERT_TRUE(sink.finish(sim::RunRecord{})) << sink.error();
    EXPECT_TRUE(std::filesystem::exists(dir / "sinktest.mp4"));
    EXPECT_FALSE(std::filesystem::exists(dir / "frames"));
    EXPECT_FALSE(std::filesystem::exists(dir / "contact_sheet.png"));
    EXPECT_FALSE(std::filesystem::exists(dir / "peak_sheet.png"));
    EXPECT_FALSE(std::filesystem::exists(dir / "load.png"));
}

// A run that ends without finish() (an exception in the step loop) destroys the sink with
// frames still queued: the render thread stops at once instead of drawing and encoding the
// rest (64 full-size frames take over a second; the queue is handed over in microseconds).
TEST(RenderSink, DestroyedWithoutFinishStopsCleanly) {
    const auto dir = test::output_dir() / "sink_abandoned";
    std::filesystem::remove_all(dir);
    const auto s = test::small_scene();
    RenderSinkOptions o = small_sink(dir);
    o.render.width = 1280;
    o.render.height = 720;
    const int n = 64;
    o.queue_capacity = n;  // consume() never waits: every frame is queued before the end
    {
        RenderSink sink(o);
        sink.begin(s.info);
        for (int i = 0; i < n; ++i) {
            auto f = std::make_shared<sim::Frame>(s.frame);
            f->index = i;
            f->time = 0.01 * i;
            sink.consume(std::move(f));
        }
    }  // destroyed here: joins its thread
    int pngs = 0;
    if (std::filesystem::exists(dir / "frames"))
        for (const auto& e : std::filesystem::directory_iterator(dir / "frames"))
            pngs += e.path().extension() == ".png";
    EXPECT_LT(pngs, n) << "the queued frames were drawn instead of dropped";
    // Nothing of finish()'s: no contact sheet or load plot from a run that did not end.
    EXPECT_FALSE(std::filesystem::exists(dir / "contact_sheet.png"));
    EXPECT_FALSE(std::filesystem::exists(dir / "load.png"));
}

}  // namespace
}  // namespace surge::render
