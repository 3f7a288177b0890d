#pragma once
// Draws a Frame the way the experiment's high-speed camera saw the flume: particles as discs of
// their true diameter l0, the flume rotated back to the lab frame (bed sloping down to the
// right), a light background, a scale bar and a time stamp: the run's time, and the time since
// the impact from the impact's own frame on.
//
// Colours by kind: water translucent blue, pumice (Kind::Rigid) warm tan with every body a
// slightly different shade so bodies can be told apart, walls and dummies dark grey. Or by
// velocity magnitude / pressure with a colour bar.
#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "render/image.hpp"
#include "sim/frame.hpp"

namespace surge::render {

class OffscreenContext;

struct RenderOptions {
    int width = 1280;  // [px], 16..8192, even for a video
    int height = 720;
    // "highspeed": a fixed window_length wide window with the force meter (meter_x) 85 % across,
    // "overview": the whole domain, "follow": a window_length wide window on the flow front.
    std::string camera = "highspeed";
    std::string color_by = "kind";  // "kind", "velocity" (|v|), "pressure"
    double window_length = 0.4;     // [m] horizontal width of the highspeed / follow views
    // Colour scale for velocity [m/s] or pressure [Pa]. Both 0: estimated from the scene
    // (free-fall speed / hydrostatic pressure over the domain's height), so every frame of a
    // video uses the same scale.
    double color_min = 0.0;
    double color_max = 0.0;
};

// Empty when the options can be used for this scene, else a message naming the bad option. The
// CLI calls this before simulating so a typo does not cost a run.
// `key`, when given, receives the case parameter the problem is in ("render.width", ...; "" for
// one of the scene's own). `video`: the frames also go into an H.264 video, which needs even
// sides; PNG frames and pictures take any size in range.
std::string validate(const RenderOptions& options, const sim::SceneInfo& scene,
                     std::string* key = nullptr, bool video = true);

// "highspeed" when the scene has a force meter (meter_x != 0) and is more than twice as long
// as the camera's window (a flume whose meter is far from where the flow starts), else
// "overview" (a tank the window would show most of anyway, the dam break's column left out of
// it): a camera that validate() accepts for any non-empty scene, for cases that choose none.
std::string default_camera(const sim::SceneInfo& scene, double window_length);

// The visible rectangle in the lab frame [m].
struct ViewWindow {
    double center_x = 0.0;
    double center_y = 0.0;
    double half_width = 0.0;
    double half_height = 0.0;
};

// Labels of a colour bar: values at a round step (1, 2, 2.5 or 5 times a power of ten) giving
// at most six intervals over [lo, hi], and the decimals that print the step exactly. With
// extend_hi the range's top is raised to the next label (an automatic range), so the bar ends
// at a label; otherwise [lo, hi] is kept and the labels are the round values inside it.
struct ColorTicks {
    double lo = 0.0, hi = 1.0;
    std::vector<double> values;
    int decimals = 0;
};
ColorTicks color_ticks(double lo, double hi, bool extend_hi);
// The scale colour_by = "velocity" or "pressure" draws with, one for every frame of a run:
// [color_min, color_max] when given, else 0 to the free-fall speed sqrt(2 g H) or the
// hydrostatic pressure rho g H over the scene's height H, raised to a round label.
ColorTicks color_scale(const RenderOptions& options, const sim::SceneInfo& scene);

// Flume frame -> lab frame: rotate by -slope, so gravity g(sin th, -cos th) points straight down.
Eigen::Vector2d to_lab(const sim::Vec& flume, double slope_rad);

class ParticleRenderer {
public:
    // Adds its renderer to the context's window. Throws std::invalid_argument when
    // validate(options, scene) fails.
    ParticleRenderer(OffscreenContext& context, const RenderOptions& options,
                     const sim::SceneInfo& scene);
    ~ParticleRenderer();
    ParticleRenderer(const ParticleRenderer&) = delete;
    ParticleRenderer& operator=(const ParticleRenderer&) = delete;

    // Updates the scene to this frame and renders it into the context; read the picture with
    // OffscreenContext::read_rgb.
    void draw(const sim::Frame& frame);

    // Pixel coordinates (x right, y up from the bottom row, as in Image) of a flume position in
    // the last drawn view.
    Eigen::Vector2d pixel_of(const sim::Vec& flume) const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// One-off convenience for the tests: a context, one frame, the picture. Throws. (surge render
// draws through RenderSink, as a run does.)
Image render_image(const sim::Frame& frame, const RenderOptions& options,
                   const sim::SceneInfo& scene);

// The colours used for kind colouring, exposed so tests can check pixels against them.
struct KindColors {
    static constexpr double water[4] = {0.16, 0.42, 0.85, 0.6};  // RGBA, translucent
    static constexpr double pumice[3] = {0.78, 0.60, 0.40};
    static constexpr double wall[3] = {0.30, 0.30, 0.30};
    static constexpr double dummy[3] = {0.22, 0.22, 0.22};
    static constexpr double background[3] = {0.95, 0.95, 0.93};
};

}  // namespace surge::render
