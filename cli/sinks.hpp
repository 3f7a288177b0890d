#pragma once
// The output sinks a case asks for (renderer, particle files), built and checked before the
// simulation starts so a bad option costs no run.
#include <memory>
#include <string>
#include <vector>

#include "sim/case_file.hpp"
#include "sim/frame.hpp"

#ifdef SURGE_HAVE_RENDER
#include "render/load_plot.hpp"
#endif

namespace surge::cli {

struct Sinks {
    std::vector<std::unique_ptr<sim::FrameSink>> owned;
    std::vector<sim::FrameSink*> list() const {
        std::vector<sim::FrameSink*> v;
        for (const auto& s : owned) v.push_back(s.get());
        return v;
    }
};

// Throws sim::CaseError for a bad option (naming the key); `render` false drops image outputs.
Sinks make_sinks(const sim::Case& c, const sim::SceneInfo& scene, const std::string& out_dir,
                 bool render, const std::string& camera_override = "");

#ifdef SURGE_HAVE_RENDER
// The checks make_sinks makes of the renderer's options, without making a sink (no GL
// context, no file): for `surge run --dry-run`. Throws sim::CaseError naming the key.
void check_render_options(const sim::Case& c, const sim::SceneInfo& scene,
                          const std::string& camera_override = "");
// load.png's title, legend labels and the paper's markers (render.reference_*), from a case's
// parameters: the run's renderer and `surge report` (for a run made without rendering) draw
// the same plot.
render::LoadPlotOptions load_plot_options(const sim::Params& P, const std::string& case_name);
#endif

}  // namespace surge::cli
