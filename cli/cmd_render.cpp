// `surge render RUN_DIR`: re-renders a finished run from its particle files (particles.pvd and
// particles/*.vtp, written when the case had output.vtp = true) without simulating: a different
// camera, colouring or size costs seconds instead of a run.
//
// The look is the run's own: the parameters saved in summary.json are loaded back into a Case
// and the renderer is built by the same make_sinks() as `surge run`'s, so colours, camera window,
// contact-sheet times, reference markers and video settings match; the options here override
// only what they name. load.csv and summary.json's impact time go into the RunRecord so load.png
// and the contact sheet's times relative to the impact come out as in the run.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "cli/cli_util.hpp"
#include "cli/commands.hpp"
#include "cli/run_folder.hpp"
#include "cli/sinks.hpp"
#include "sim/run.hpp"

#ifdef SURGE_HAVE_RENDER
#include "render/particle_renderer.hpp"
#include "render/vtp_writer.hpp"
#endif

namespace fs = std::filesystem;
using nlohmann::json;

namespace surge::cli {
namespace {

struct PvdEntry {
    double time = 0.0;
    fs::path file;
};

#ifdef SURGE_HAVE_RENDER
// The DataSet entries of particles.pvd in time order, their files relative to it. A file cut
// short is refused (render::read_pvd_collection), so that the frames it still lists are not
// rendered as if they were the whole run.
std::vector<PvdEntry> read_pvd(const fs::path& pvd) {
    std::vector<PvdEntry> out;
    for (const auto& d : render::read_pvd_collection(pvd.string())) {
        PvdEntry e;
        e.file = pvd.parent_path() / d.file;
        if (!d.timestep.empty()) {
            std::size_t used = 0;
            try {
                e.time = std::stod(d.timestep, &used);
            } catch (const std::exception&) {
                used = 0;
            }
            if (used == 0 || used != d.timestep.size() || !std::isfinite(e.time))
                throw std::runtime_error(pvd.string() + ": DataSet file=\"" + d.file +
                                         "\": timestep=\"" + d.timestep +
                                         "\": expected a finite number of seconds");
        }
        // A run writes its frames in time order, each to its own file: an entry out of order,
        // or a file listed twice, is a collection edited or damaged since, whose frames would
        // be drawn in an order (or as often) as the run never had them.
        // (Equal times are taken: a failed step's frame, just after the last one, may print
        // as the same %.9g after a collapsed time step.)
        if (!out.empty() && !d.timestep.empty() && e.time < out.back().time)
            throw std::runtime_error(
                pvd.string() + ": DataSet file=\"" + d.file + "\": timestep=\"" + d.timestep +
                "\" is earlier than the entry before it (" + shortest(out.back().time) +
                " s): expected the run's frames in increasing time");
        for (const auto& o : out)
            if (o.file.lexically_normal() == e.file.lexically_normal())
                throw std::runtime_error(pvd.string() + ": DataSet file=\"" + d.file +
                                         "\": listed twice: expected each frame's file once");
        out.push_back(std::move(e));
    }
    return out;
}

// The velocity or pressure scale the frames were drawn with ([lo, hi]; null for colours by
// kind): an automatic one is the renderer's own, not the 0 0 of the parameters.
json color_scale_drawn(const sim::Case& c, const sim::SceneInfo& scene) {
    render::RenderOptions o;
    o.color_by = c.params.str("render.color_by");
    if (o.color_by == "kind") return nullptr;
    o.color_min = c.params.real("render.color_min");
    o.color_max = c.params.real("render.color_max");
    const render::ColorTicks t = render::color_scale(o, scene);
    return json::array({t.lo, t.hi});
}
#endif

int render(const RenderArgs& a) {
#ifndef SURGE_HAVE_RENDER
    (void)a;
    std::cerr << "surge render: this surge was built without render/ (SURGE_BUILD_RENDER=OFF)\n";
    return kExitBadInput;
#else
    const fs::path dir(a.run_dir);
    if (!fs::is_directory(dir)) {
        std::cerr << "surge render: " << dir.string()
                  << (fs::exists(dir) ? ": not a folder (expected a run's output folder)\n"
                                      : ": no such run directory\n");
        return kExitBadInput;
    }
    const fs::path pvd = dir / "particles.pvd";
    if (!fs::is_regular_file(pvd)) {
        std::cerr << "surge render: " << dir.string()
                  << ": no particles.pvd, so the run saved no particle files to render from; "
                     "run the case again with --set output.vtp=true\n";
        return kExitBadInput;
    }

    // Everything is read and checked before the first file is written.
    std::vector<PvdEntry> frames;
    json summary = json::object();
    sim::Case c;
    sim::SceneInfo scene;
    sim::RunRecord record;
    Sinks sinks;
    const fs::path out = a.out.empty() ? dir : fs::path(a.out);
    std::string camera = a.camera;
    try {
        frames = read_pvd(pvd);
        if (frames.empty()) throw std::runtime_error(pvd.string() + ": lists no particle files");
        for (const auto& f : frames)
            if (std::error_code ec; !fs::is_regular_file(f.file, ec))
                throw std::runtime_error(f.file.string() + ": listed in particles.pvd but " +
                                         (fs::exists(f.file, ec) ? "not a file" : "missing"));
        scene = render::read_vtp_scene(frames.front().file.string());
        if (!(scene.domain_max.x() > scene.domain_min.x()) ||
            !(scene.domain_max.y() > scene.domain_min.y()) || !(scene.l0 > 0.0))
            throw std::runtime_error(frames.front().file.string() +
                                     ": domain_min, domain_max, l0: expected a non-empty scene "
                                     "(domain_max above domain_min, l0 > 0)");

        const fs::path summary_path = dir / "summary.json";
        if (fs::is_regular_file(summary_path)) {
            try {
                summary = json::parse(read_file(summary_path));
            } catch (const json::exception& e) {
                throw std::runtime_error(summary_path.string() + ": not valid JSON (" +
                                         error_text(e) + ")");
            }
            if (!summary.is_object())
                throw std::runtime_error(summary_path.string() +
                                         ": expected a JSON object (a run's summary), found " +
                                         summary.type_name());
        } else {
            std::cerr << "surge render: " << summary_path.string()
                      << ": missing; using default render settings and no impact time\n";
        }
        c.file = summary_path.string();
        c.dir = dir.string();
        const std::string fallback =
            scene.case_name.empty() ? dir.filename().string() : scene.case_name;
        c.name = fallback;
        if (summary.is_object() && summary.contains("case")) {
            // The video is written as <case>.mp4 in the folder: the name must be one file's.
            if (summary["case"].is_string() && is_plain_name(summary["case"].get<std::string>()))
                c.name = summary["case"].get<std::string>();
            else
                std::cerr << "surge render: " << summary_path.string()
                          << ": \"case\" = " << summary["case"].dump()
                          << " is not a plain case name; using '" << fallback << "'\n";
        }
        int skipped = 0;
        if (summary.contains("parameters") && summary["parameters"].is_object())
            load_parameters(summary["parameters"], c.params, c.file, skipped);
        else if (summary.is_object())  // said, as a missing summary.json is
            std::cerr << "surge render: " << summary_path.string() << ": "
                      << (summary.contains("parameters")
                              ? std::string("\"parameters\" is a ") +
                                    summary["parameters"].type_name() + ", not an object"
                              : std::string("no \"parameters\""))
                      << "; using default render settings\n";
        if (skipped > 0)
            std::cerr << "surge render: ignoring " << skipped
                      << " parameter(s) in summary.json that this surge does not know\n";
        // Rendering only: the particle files being read must not be written again.
        const std::string src = "surge render";
        c.params.set("output.vtp", false, src);
        c.params.set("render.enabled", true, src);
        if (a.width > 0) c.params.set("render.width", std::int64_t{a.width}, "--width");
        if (a.height > 0) c.params.set("render.height", std::int64_t{a.height}, "--height");
        if (!a.color_by.empty()) c.params.set("render.color_by", a.color_by, "--color-by");
        if (a.color_min) c.params.set("render.color_min", *a.color_min, "--color-min");
        if (a.color_max) c.params.set("render.color_max", *a.color_max, "--color-max");
        if ((a.color_min || a.color_max) && c.params.str("render.color_by") == "kind")
            std::cerr << "surge render: --color-min/--color-max set the velocity or pressure "
                         "scale; the colours are by kind (add --color-by velocity or "
                         "pressure)\n";
        if (camera.empty()) camera = c.params.str("render.camera");
        if (camera == "auto")
            camera = render::default_camera(scene, c.params.real("render.window_length"));
        make_sinks(c, scene, out.string(), true, camera);  // checks the options; writes nothing
        try {
            record = load_record(dir, summary, "surge render");
        } catch (const json::exception& e) {  // a field of the wrong type
            throw std::runtime_error((dir / "summary.json").string() + ": " + error_text(e));
        }
    } catch (const std::exception& e) {
        std::cerr << "surge render: " << e.what() << "\n";
        return kExitBadInput;
    }
    // The pictures are written beside the output folder and moved in when all are done, so a
    // file that turns out unreadable halfway leaves the previous pictures whole.
    StagedOutput staged;
    staged.pictures_only = true;
    if (c.params.flag("render.video")) staged.also_writes.push_back(c.name + ".mp4");
    const bool out_existed = fs::exists(out);
    {
        // A folder inside the run's (`--out RUN/frames`) would put the pictures among the
        // run's own outputs, where the next run there removes them, or into its frames/.
        std::error_code ec;
        const fs::path out_abs = fs::weakly_canonical(fs::absolute(out, ec), ec);
        const fs::path run_abs = fs::weakly_canonical(fs::absolute(dir, ec), ec);
        const auto [end, rest] =
            std::mismatch(run_abs.begin(), run_abs.end(), out_abs.begin(), out_abs.end());
        if (end == run_abs.end() && rest != out_abs.end()) {
            std::cerr << "surge render: --out " << out.string() << " is inside the run folder "
                      << dir.string()
                      << ": the pictures would go among that run's outputs; give a folder of "
                         "its own, or no --out to render into "
                      << dir.string() << "\n";
            return kExitBadInput;
        }
    }
    // Another run's folder would end with this run's pictures beside that run's summary and
    // load (as `surge report` refuses to write over another run's).
    if (std::error_code ec;
        is_surge_record(out / "summary.json") && !fs::equivalent(out, dir, ec)) {
        std::cerr << "surge render: " << out.string()
                  << " holds another run (its summary.json); the pictures of " << dir.string()
                  << " would mix with that run's: give another --out, or none to render into "
                  << dir.string() << "\n";
        return kExitBadInput;
    }
    if (const std::string err = begin_staged_output(out, staged); !err.empty()) {
        std::cerr << "surge render: " << err << "\n";
        return kExitBadInput;
    }
    try {
        sinks = make_sinks(c, scene, staged.staging.string(), true, camera);
    } catch (const std::exception& e) {
        discard_staged_output(staged);
        std::cerr << "surge render: " << e.what() << "\n";
        return kExitBadInput;
    }

    for (auto* s : sinks.list()) s->begin(scene);
    // The renderer works on its own thread, so reading the next file overlaps drawing this one.
    // Every particle file holds every particle of the run (summary.json's count, where it has
    // one), less an opened gate's from its opening on (summary.json's particles.gate; up to all
    // of the walls and dummies where a summary has no such count): a file with fewer or more
    // is damaged, though VTK reads it.
    long total_particles = -1, gate_particles = -1, wall_particles = 0;
    if (const auto it = summary.find("particles"); it != summary.end() && it->is_object()) {
        auto count = [&](const char* key) -> long {
            const auto t = it->find(key);
            return t != it->end() && t->is_number_unsigned() ? t->get<long>() : -1;
        };
        total_particles = count("total");
        gate_particles = count("gate");
        wall_particles = std::max(0L, count("wall")) + std::max(0L, count("dummy"));
    }
    const long fewest = total_particles - (gate_particles >= 0 ? gate_particles : wall_particles);
    for (const auto& f : frames) {
        try {
            auto read = std::make_shared<sim::Frame>(render::read_vtp_frame(f.file.string()));
            const long n = static_cast<long>(read->x.size());
            if (total_particles >= 0 && n != total_particles &&
                !(gate_particles > 0 && n == fewest) &&
                !(gate_particles < 0 && n >= fewest && n < total_particles))
                throw std::runtime_error(
                    f.file.string() + ": " + std::to_string(n) + " particles, but the run has " +
                    std::to_string(total_particles) +
                    (gate_particles > 0 ? " (" + std::to_string(fewest) + " once its gate opened)"
                                        : std::string()) +
                    " (summary.json): truncated or damaged?");
            read->peak_time = record.peak_time;  // the run's peak, known here from the start
            std::shared_ptr<const sim::Frame> frame = std::move(read);
            for (auto* s : sinks.list()) s->consume(frame);
        } catch (const std::exception& e) {
            std::cerr << "surge render: " << e.what();
            if (out_existed)
                std::cerr << "; the previous pictures in " << out.string()
                          << " are left as they were";
            std::cerr << "\n";
            sinks = Sinks();  // stops the render thread
            discard_staged_output(staged);
            return kExitBadInput;  // a damaged particle file, found when its turn came
        }
    }
    bool ok = true;
    std::vector<std::string> written;
    for (auto* s : sinks.list()) {
        if (!s->finish(record)) {
            std::cerr << "surge render: " << s->name() << ": " << s->error() << "\n";
            ok = false;
        }
        for (auto& o : s->outputs()) written.push_back(std::move(o));
    }
    sinks = Sinks();  // every file closed before the pictures move
    // render.json says how these pictures were made: summary.json keeps the run's own look,
    // which a re-render with other options no longer matches (surge report reads both).
    try {
        const json info = {{"surge_version", SURGE_VERSION},
                           {"source", fs::absolute(dir).lexically_normal().string()},
                           {"frames", frames.size()},
                           {"camera", camera},
                           {"color_by", c.params.str("render.color_by")},
                           {"color_min", c.params.real("render.color_min")},
                           {"color_max", c.params.real("render.color_max")},
                           {"color_scale", color_scale_drawn(c, scene)},
                           {"width", c.params.integer("render.width")},
                           {"height", c.params.integer("render.height")},
                           {"outputs", written}};
        sim::write_file_atomic((staged.staging / "render.json").string(), info.dump(2) + "\n");
    } catch (const std::exception& e) {
        std::cerr << "surge render: render.json: " << e.what() << "\n";
        ok = false;
    }
    if (const std::string err = commit_staged_output(staged); !err.empty()) {
        std::cerr << "surge render: " << err << "\n";
        return kExitOutputFailed;
    }
    if (!ok) return kExitOutputFailed;
    std::cerr << "surge render: " << frames.size() << " frames of " << c.name << " (camera "
              << camera << ", colour by " << c.params.str("render.color_by") << ", "
              << c.params.integer("render.width") << "x" << c.params.integer("render.height")
              << ") -> " << out.string() << "\n";
    return kExitOk;
#endif
}

}  // namespace

int render_run(const RenderArgs& args) { return render(args); }

void add_render_command(CLI::App& app, int& exit_code) {
    auto args = std::make_shared<RenderArgs>();
    auto* cmd = app.add_subcommand(
        "render", "Re-render a finished run from its particle files (output.vtp = true)");
    cmd->add_option("run_dir", args->run_dir, "Folder of the run (holds particles.pvd)")
        ->required();
    // The choices of the parameters these options override (sim/params.cpp).
    auto choices = [](const char* key) { return sim::find_param(key)->choices; };
    cmd->add_option("--camera", args->camera,
                    "auto, highspeed, overview or follow (default: the run's render.camera)")
        ->check(CLI::IsMember(choices("render.camera")));
    cmd->add_option("--color-by", args->color_by,
                    "kind, velocity or pressure (default: the run's render.color_by)")
        ->check(CLI::IsMember(choices("render.color_by")));
    cmd->add_option("--color-min", args->color_min,
                    "Bottom of the velocity [m/s] or pressure [Pa] colour scale (default: the "
                    "run's render.color_min; with --color-max 0 and this 0: automatic)");
    cmd->add_option("--color-max", args->color_max,
                    "Top of the colour scale (default: the run's render.color_max)");
    cmd->add_option("--width", args->width,
                    "Frame width in pixels, even for a run with a video (default: the run's)")
        ->check(whole_number(16, 8192));
    cmd->add_option("--height", args->height,
                    "Frame height in pixels, even for a run with a video (default: the run's)")
        ->check(whole_number(16, 8192));
    cmd->add_option("--out", args->out, "Output directory (default RUN_DIR, overwriting images)")
        ->check(folder_path());
    cmd->callback([args, &exit_code] { exit_code = render_run(*args); });
}

}  // namespace surge::cli
