#pragma once
// The renderer as a FrameSink: frames go through a small bounded queue to a render thread that
// owns the OpenGL context, so rendering and encoding overlap the simulation, and the step loop
// waits (back pressure) only when the renderer falls behind by a full queue.
//
// Outputs in out_dir: frames/frame_%05d.png, <case_name>.mp4, contact_sheet.png,
// peak_sheet.png (runs with an impact), load.png. No
// OpenGL context exists unless a RenderSink is made and begun.
#include <cstddef>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "render/contact_sheet.hpp"
#include "render/load_plot.hpp"
#include "render/particle_renderer.hpp"
#include "render/video_encoder.hpp"
#include "sim/frame.hpp"

namespace surge::render {

struct RenderSinkOptions {
    std::string out_dir = ".";
    std::string case_name = "run";  // the video is <out_dir>/<case_name>.mp4
    RenderOptions render;
    bool frames_png = true;
    bool video = true;
    bool contact_sheet = true;
    bool load_plot = true;
    VideoOptions video_options;  // fps: playback rate of the captured frames
    ContactSheetOptions sheet;
    // peak_sheet.png: the same around the peak load (with contact_sheet, and an impact).
    bool peak_sheet_enabled = true;
    ContactSheetOptions peak_sheet{ContactSheetOptions::Anchor::Peak};
    LoadPlotOptions plot;
    std::size_t queue_capacity = 8;  // frames waiting for the render thread
    // llvmpipe's rasterizer threads (prefer_raster_threads); 0: on the render thread.
    int raster_threads = 0;
};

class RenderSink : public sim::FrameSink {
public:
    explicit RenderSink(RenderSinkOptions options);
    // Stops the render thread (dropping queued frames) if finish() was not called.
    ~RenderSink() override;
    RenderSink(const RenderSink&) = delete;
    RenderSink& operator=(const RenderSink&) = delete;

    std::string name() const override { return "render"; }
    // Validates the options for this scene and starts the render thread. An invalid option is
    // reported by finish()/error(); frames are then accepted and dropped.
    void begin(const sim::SceneInfo& info) override;
    // Queues the frame; blocks while the queue is full.
    void consume(std::shared_ptr<const sim::Frame> frame) override;
    // A frame is queued or being drawn, written or encoded.
    bool busy() const override;
    // Renders what is queued, closes the video, writes contact_sheet.png and load.png. False
    // when any requested output could not be written (see error()).
    bool finish(const sim::RunRecord& record) override;
    std::string error() const override;
    std::vector<std::string> outputs() const override;
    // Mean milliseconds per frame: "render", "readback", "png", "encode", "contact_sheet", and
    // "queue_wait" (time the step loop was blocked per frame).
    std::vector<std::pair<std::string, double>> timings() const override;

    // Frames rendered so far (read by the tests).
    std::size_t frames_rendered() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace surge::render
