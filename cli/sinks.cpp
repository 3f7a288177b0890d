#include "cli/sinks.hpp"

#include <cmath>
#include <sstream>

#ifdef SURGE_HAVE_RENDER
#include "render/particle_renderer.hpp"
#include "render/render_sink.hpp"
#include "render/vtp_writer.hpp"
#endif

namespace surge::cli {

#ifdef SURGE_HAVE_RENDER
render::LoadPlotOptions load_plot_options(const sim::Params& P, const std::string& case_name) {
    render::LoadPlotOptions plot;
    plot.title = case_name;
    std::ostringstream lab;
    lab << "load, " << P.real("probes.interval") * 1e3 << " ms "
        << (P.str("load.sampling") == "mean" ? "means" : "samples");
    plot.samples_label = lab.str();
    plot.average_label = std::to_string(P.integer("load.average_window")) + "-sample average";
    plot.impact_threshold_N = P.real("load.impact_threshold");
    if (P.real("render.reference_peak_N") > 0) {
        // Without a time (0, as in summary.json's paper part) the peak is a level.
        const double t_peak = P.real("render.reference_peak_time_s");
        std::ostringstream label;
        label << "paper: peak";
        if (!(t_peak > 0))
            label << " ~" << P.real("render.reference_peak_N") << " N (no time given)";
        plot.markers.push_back(
            {label.str(), t_peak, P.real("render.reference_peak_N"), !(t_peak > 0)});
    }
    if (P.real("render.reference_final_N") > 0)
        plot.markers.push_back({"paper: final", std::nan(""), P.real("render.reference_final_N")});
    return plot;
}
#endif

#ifdef SURGE_HAVE_RENDER
namespace {
using ContactKey = std::vector<render::ContactSheetOptions::KeyEntry>;
// The renderer's options from the case, checked; throws sim::CaseError naming the key and
// where its value came from (the case file's line, --set, an option of surge render), as the
// table's own checks name theirs.
render::RenderSinkOptions render_options(const sim::Case& c, const sim::SceneInfo& scene,
                                         const std::string& out_dir,
                                         const std::string& camera_override) {
    const sim::Params& P = c.params;
    render::RenderSinkOptions o;
    o.out_dir = out_dir;
    o.case_name = c.name;
    o.render.width = static_cast<int>(P.integer("render.width"));
    o.render.height = static_cast<int>(P.integer("render.height"));
    std::string cam = camera_override.empty() ? P.str("render.camera") : camera_override;
    if (cam == "auto") cam = render::default_camera(scene, P.real("render.window_length"));
    o.render.camera = cam;
    o.render.color_by = P.str("render.color_by");
    o.render.color_min = P.real("render.color_min");
    o.render.color_max = P.real("render.color_max");
    o.render.window_length = P.real("render.window_length");
    o.frames_png = P.flag("render.frames_png");
    o.video = P.flag("render.video");
    o.video_options.fps = P.real("render.fps");
    o.raster_threads = static_cast<int>(P.integer("render.raster_threads"));
    o.sheet.times = sim::contact_sheet_times(c);
    o.peak_sheet.times = sim::peak_sheet_times(c);
    // The sheets' key to the colours by kind (a colour scale is drawn in every frame otherwise):
    // water as it shows, translucent over the background; a body of middle shade.
    if (o.render.color_by == "kind") {
        using K = render::KindColors;
        const double a = K::water[3];
        ContactKey key;
        key.push_back({"water",
                       {a * K::water[0] + (1 - a) * K::background[0],
                        a * K::water[1] + (1 - a) * K::background[1],
                        a * K::water[2] + (1 - a) * K::background[2]}});
        if (scene.body_count > 0)
            key.push_back(
                {"pumice", {1.06 * K::pumice[0], 1.06 * K::pumice[1], 1.06 * K::pumice[2]}});
        key.push_back({"wall", {K::wall[0], K::wall[1], K::wall[2]}});
        o.sheet.key = key;
        o.peak_sheet.key = key;
    }
    o.peak_sheet_enabled = !o.peak_sheet.times.empty();
    o.plot = load_plot_options(P, c.name);
    std::string key;
    if (const std::string err = render::validate(o.render, scene, &key, o.video); !err.empty()) {
        if (key.empty()) throw sim::CaseError(c.file + ": render: " + err);
        std::string where = P.source_of(key);
        if (where.empty()) where = c.file + " (" + key + " at its default)";
        std::string value;
        for (const auto& [k, v] : P.values())
            if (k == key) value = sim::format_value(v);
        if (key == "render.camera" && !camera_override.empty()) {
            where = "--camera";
            value = camera_override;
        }
        if (key == "render.color_max") {
            // The range is the two values together: each named with where it came from (a
            // --color-min given against a run's recorded color_max, say).
            auto named = [&](const std::string& k) {
                std::string src = P.source_of(k);
                if (src.empty()) src = "default";
                return k + " = " + sim::format_value(P.values().at(k)) + " (" + src + ")";
            };
            throw sim::CaseError(named("render.color_min") + " and " + named("render.color_max") +
                                 ": " + err);
        }
        throw sim::CaseError(where + ": " + key + " = " + value + ": " + err);
    }
    return o;
}
}  // namespace

void check_render_options(const sim::Case& c, const sim::SceneInfo& scene,
                          const std::string& camera_override) {
    render_options(c, scene, "", camera_override);
}
#endif

Sinks make_sinks(const sim::Case& c, const sim::SceneInfo& scene, const std::string& out_dir,
                 bool render, const std::string& camera_override) {
    Sinks s;
    const sim::Params& P = c.params;
    // (A frame interval that would write too many frames is refused with the case, before the
    // sinks: sim::kMaxFrames.)
#ifdef SURGE_HAVE_RENDER
    if (P.flag("output.vtp")) s.owned.push_back(std::make_unique<render::VtpSink>(out_dir));
    if (render && P.flag("render.enabled"))
        s.owned.push_back(std::make_unique<render::RenderSink>(
            render_options(c, scene, out_dir, camera_override)));
#else
    (void)scene;
    (void)out_dir;
    (void)camera_override;
    if (P.flag("output.vtp") || (render && P.flag("render.enabled")))
        throw sim::CaseError(c.file + ": output.vtp / render.enabled: this surge was built "
                             "without render/ (SURGE_BUILD_RENDER=OFF); use --no-render and "
                             "output.vtp = false");
#endif
    return s;
}

}  // namespace surge::cli
