// `surge run CASE`: validate everything, then simulate and write the outputs of the contract in
// README.md ("Outputs"). Bad input is reported (exit 2) before anything is written.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <string>

#include "cli/cli_util.hpp"
#include "cli/commands.hpp"
#include "cli/sinks.hpp"
#include "sim/case_file.hpp"
#include "sim/deposit.hpp"
#include "sim/probes.hpp"
#include "sim/run.hpp"
#include "sim/scene.hpp"
#include "sim/thread_tuner.hpp"

namespace fs = std::filesystem;

namespace surge::cli {
namespace {

// One line with the run's load figures (summary.json "load"), and the paper's beside them
// when the case gives them: what a user looks at first. Nothing when the summary has no
// load figures (a field missing or of another type).
std::string load_headline(const fs::path& summary_path) {
    nlohmann::json j;
    try {
        std::ifstream in(summary_path);
        j = nlohmann::json::parse(in);
        const auto& l = j.at("load");
        auto num = [](const nlohmann::json& o, const char* k) {
            return o.contains(k) && o[k].is_number() ? o[k].get<double>() : std::nan("");
        };
        auto fmt = [](const char* f, double v) {
            char b[64];
            std::snprintf(b, sizeof b, f, v);
            return std::string(b);
        };
        const double impact = num(l, "impact_time_s"), peak = num(l, "peak_load_N");
        if (!std::isfinite(impact) || !std::isfinite(peak)) return "";
        // The final load and, where the case has one, the analytic still-water load it settles
        // to (a range with bodies: from the water alone to the water and the bodies' weight).
        std::string final_text = "final " + fmt("%.1f", num(l, "final_load_N")) + " N";
        if (const std::string still = still_water_text(num(l, "still_water_N"),
                                                       num(l, "still_water_with_bodies_N"), 3, "-");
            !still.empty())
            final_text += " (still water " + still + " N)";
        std::string s = "load on the " + l.value("wall", std::string("end")) + " wall: ";
        if (impact < 0) {
            s += "no impact (the averaged load stayed under " +
                 fmt("%.3g", num(l, "impact_threshold_N")) + " N)";
            return s;
        }
        // One averaging window of samples, the span over which a load is judged.
        const double window = num(l, "sample_interval_s") * num(l, "average_window");
        if (impact <= window) {  // water against the wall from the start: no impact to time
            s += "loaded from the start (water against it), peak " + fmt("%.1f", peak) + " N, " +
                 final_text;
            return s;
        }
        s += "impact at " + fmt("%.3f", impact) + " s, peak " + fmt("%.1f", peak) + " N " +
             fmt("%.2f", num(l, "peak_time_after_impact_s")) + " s after impact, " + final_text +
             ", rise " + fmt("%.2f", num(l, "rise_time_s")) + " s";
        // A peak within the last averaging window is where the run stopped, not where the
        // load turned.
        const double end = num(j, "simulated_time_s");
        if (std::isfinite(end) &&
            end - (impact + num(l, "peak_time_after_impact_s")) <= window + 1e-9)
            s += " (the peak is at the run's end: the load was still rising)";
        if (j.contains("paper") && j["paper"].is_object()) {
            const auto& p = j["paper"];
            const double pp = num(p, "peak_load_N"), pt = num(p, "peak_time_after_impact_s"),
                         pf = num(p, "final_load_N");
            std::string ref;
            if (std::isfinite(pp))
                ref += "peak " + fmt("%.3g", pp) + " N" +
                       (std::isfinite(pt) ? " " + fmt("%.3g", pt) + " s after impact" : "");
            if (std::isfinite(pf))
                ref += (ref.empty() ? "" : ", ") + ("final " + fmt("%.3g", pf) + " N");
            if (!ref.empty()) s += " (paper: " + ref + ")";
        }
        return s;
    } catch (const std::exception&) {
        return "";
    }
}

struct RunArgs {
    std::string case_path;
    std::string out;
    std::vector<std::string> sets;
    int threads = 0;
    double end_time = -1;
    bool no_render = false;
    bool fresh = false;
    bool dry_run = false;
};

// The case and the case file of the run whose summary.json is in `dir`; empty when there is
// none, or it cannot be read (its outputs are replaced as any earlier outputs are).
struct EarlierRun {
    std::string name, file;
};
EarlierRun run_in(const fs::path& dir) {
    EarlierRun r;
    try {
        std::ifstream in(dir / "summary.json");
        if (!in) return r;
        const auto j = nlohmann::json::parse(in);
        if (j.contains("case") && j["case"].is_string()) r.name = j["case"].get<std::string>();
        if (j.contains("case_file") && j["case_file"].is_string())
            r.file = j["case_file"].get<std::string>();
    } catch (const std::exception&) {
    }
    return r;
}

// What replacing the run in `out` by this run of `c` means, when it is another case's or the
// same name from another case file (a case extending a named parent keeps its name); "" when
// it is a run of this case or none.
std::string replaces_other_run(const fs::path& out, const sim::Case& c) {
    const EarlierRun other = run_in(out);
    if (other.name.empty()) return "";
    if (other.name != c.name)
        return out.string() + " holds a run of " + other.name + "; this run of " + c.name +
               " replaces its outputs when it ends";
    std::error_code ec, ec2;
    if (other.file.empty() ||
        fs::weakly_canonical(other.file, ec) == fs::weakly_canonical(c.file, ec2))
        return "";
    return out.string() + " holds a run of " + other.name + " from " + other.file +
           "; this run of " + c.name + " from " + c.file + " replaces its outputs when it ends";
}

// A count with thousands separated by commas: 12,727.
std::string grouped(std::size_t n) {
    const std::string digits = std::to_string(n);
    std::string s;
    for (std::size_t i = 0; i < digits.size(); ++i) {
        if (i > 0 && (digits.size() - i) % 3 == 0) s += ',';
        s += digits[i];
    }
    return s;
}

// `surge run --dry-run`: what the run would do, from the case as loaded and checked (the same
// checks as a run's, the output folder's included), on standard output; nothing is simulated
// or written. The scene is built (particles, bodies placed) but not stepped.
int dry_run(const RunArgs& a, const sim::Case& c, const sim::Scene& scene, const fs::path& out,
            double case_end_time) {
    const sim::Params& P = c.params;
    std::ostringstream o;
    o << "surge run --dry-run: " << c.name << " (" << c.file
      << "); nothing is simulated or written\n";
    if (c.files.size() > 1) {
        o << "  files read:";
        for (const auto& f : c.files) o << " " << f;
        o << "\n";
    }
    std::size_t n[4] = {0, 0, 0, 0};  // fluid, rigid, wall, dummy
    for (const sim::Kind k : scene.particles.kind)
        ++n[k == sim::Kind::Fluid ? 0 : k == sim::Kind::Rigid ? 1 : k == sim::Kind::Wall ? 2 : 3];
    o << "  particles: " << grouped(n[0]) << " fluid, "
      << (scene.bodies.count() > 0
              ? grouped(n[1]) + " in " + grouped(scene.bodies.count()) + " bodies"
              : std::string("no bodies"))
      << ", " << grouped(n[2]) << " wall, " << grouped(n[3]) << " dummy ("
      << grouped(scene.particles.size()) << " in all)\n";
    const double t_end = P.real("time.end");
    std::string step_key;
    const double step = sim::largest_step(P, &step_key);
    o << "  time: to " << shortest(t_end) << " s";
    if (a.end_time > 0)
        o << " (--end-time; the case's own end is " << shortest(case_end_time) << " s)";
    if (P.str("time.dt_mode") == "fixed")
        o << "; fixed step " << shortest(P.real("time.dt")) << " s";
    else
        o << "; adaptive step (Courant " << shortest(P.real("time.courant")) << ", at most "
          << shortest(P.real("time.dt_max")) << " s)";
    o << ": at least " << grouped(static_cast<std::size_t>(std::ceil(t_end / step - 1e-9)))
      << " steps";
    if (step_key == "fluid.viscosity")
        o << " (the viscous limit holds the step under " << shortest(step) << " s)";
    else if (step_key != "time.dt" && step_key != "time.dt_max")
        o << " (every step ends on a " << step_key << " time, " << shortest(step) << " s apart)";
    o << "\n";
    const double frame_dt = P.real("output.interval"), sample_dt = P.real("probes.interval");
    const auto frames = static_cast<std::size_t>(std::floor(t_end / frame_dt + 1e-9)) + 1;
    const auto samples = static_cast<std::size_t>(std::floor(t_end / sample_dt + 1e-9)) + 1;
    o << "  frames: " << grouped(frames) << " (t = 0 and every " << shortest(frame_dt)
      << " s); load samples (rows of load.csv): " << grouped(samples) << " (t = 0 and every "
      << shortest(sample_dt) << " s)\n";
    // The analytic load the final one settles to, as summary.json will have it.
    const sim::StillWaterLoad still = sim::still_water_load(P, scene);
    o << "  load: on the " << P.str("load.wall") << " wall";
    if (const std::string t = still_water_text(still.fluid, still.with_bodies, 3, "-"); !t.empty())
        o << "; still water " << t << " N (once the water"
          << (scene.bodies.count() > 0 ? ", and at most the bodies' weight," : "")
          << " rests against it)";
    o << "\n";
    if (P.flag("deposit.settle") && scene.bodies.count() > 0) {
        const std::string file = sim::deposit_file(c, scene);
        o << "  deposit: ";
        const std::string settle =
            "settled first, up to deposit.max_time = " + shortest(P.real("deposit.max_time")) +
            " s simulated";
        const sim::DepositCache cache =
            a.fresh ? sim::DepositCache::Missing : sim::deposit_cache_state(c, scene);
        if (a.fresh)
            o << settle << " (--fresh), and cached as " << file << "\n";
        else if (cache == sim::DepositCache::Usable)
            o << "reused from " << file << "\n";
        else if (cache == sim::DepositCache::Unusable)
            o << settle << " (the cached " << file
              << " fails its size, checksum or key check: damaged, or written by another "
                 "build)\n";
        else
            o << settle << " (no cached deposit of this set-up: " << file << ")\n";
    }
    // The outputs, as the sinks and the records name them (summary.json "outputs").
    std::vector<std::string> outs = {"summary.json", "load.csv"};
    if (!c.probes.empty()) outs.push_back("probes.csv");
    if (P.flag("output.vtp")) {
        outs.push_back("particles/");
        outs.push_back("particles.pvd");
    }
    const bool pictures = !a.no_render && P.flag("render.enabled");
    if (pictures) {
        if (P.flag("render.frames_png")) outs.push_back("frames/ (" + grouped(frames) + " PNG)");
        if (P.flag("render.video")) outs.push_back(c.name + ".mp4");
        outs.push_back("contact_sheet.png");
        if (!sim::peak_sheet_times(c).empty())
            outs.push_back("peak_sheet.png (when the load has an impact)");
        outs.push_back("load.png");
    }
    o << "  outputs into " << out.string() << "/:";
    for (std::size_t i = 0; i < outs.size(); ++i) o << (i ? ", " : " ") << outs[i];
    o << (pictures ? "" : " (no pictures)") << "; checkpoint/ if it goes unstable\n";
    const std::set<std::string> previous = previous_outputs(out);
    if (!previous.empty()) {
        const std::string of = run_in(out).name;
        o << "  " << out.string() << " holds the outputs of an earlier "
          << (of.empty() ? std::string("run") : "run of " + of) << " (" << previous.size()
          << " entries): the run replaces them when it ends\n";
        if (const std::string note = replaces_other_run(out, c); !note.empty())
            o << "  " << note << "\n";
    }
    // The blocks and the file each kind came from: a case's blocks of one kind replace all of
    // those of the case it extends, which a list of the parameters alone would not show.
    auto blocks = [&](const char* kind, const auto& list) {
        o << "    [[" << kind << "]]: ";
        if (list.empty()) {
            o << "none\n";
            return;
        }
        std::string from = list.front().where;  // "file:line: [[kind]] #1"
        from = from.substr(0, from.find(": [["));
        from = from.substr(0, from.rfind(':'));
        o << list.size() << " from " << from << "\n";
    };
    o << "  blocks (a case's blocks of a kind replace all of those of the case it extends; "
         "kind = [] for none):\n";
    blocks("fluid_block", c.fluid);
    blocks("probe", c.probes);
    blocks("body", c.bodies);
    o << "  parameters set by the case or the command line (the rest at the defaults of "
         "`surge params`):\n";
    for (const auto& [k, v] : P.values())
        if (const std::string src = P.source_of(k); !src.empty()) {
            std::string text = sim::format_value(v);
            if (text.size() > 72) {  // a long text (case.paper_notes): its start
                std::size_t cut = 60;
                while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xC0) == 0x80) --cut;
                text = text.substr(0, cut) + "...\" (" + grouped(text.size()) + " bytes)";
            }
            o << "    " << k << " = " << text << "   (" << src << ")\n";
        }
    std::cout << o.str() << std::flush;
    return std::cout ? kExitOk : kExitOutputFailed;
}

// Without --threads the team is OpenMP's: OMP_NUM_THREADS, else the cores. A value OpenMP does
// not take as one whole number (libgomp says only "Invalid value", or reads "4,2" as nested
// teams), or one over --threads' limit, is said with the team the run takes instead.
void omp_num_threads_note(int threads) {
    const char* env = std::getenv("OMP_NUM_THREADS");
    if (!env) return;
    const std::string v = env;
    long n = 0;
    const auto [end, err] = std::from_chars(v.data(), v.data() + v.size(), n);
    if (err == std::errc() && end == v.data() + v.size() && n >= 1 && n <= sim::kMaxThreads) return;
    std::cerr << "surge run: OMP_NUM_THREADS=" << v << ": expected a whole number from 1 to "
              << sim::kMaxThreads << " (or --threads N); the run takes " << threads
              << (threads == 1 ? " thread" : " threads") << "\n";
}

// The outputs never go among a case's files: an --out that is the folder of the case or of a
// case it extends, or its reference/ data or a folder inside that, is refused ("" when it is
// none of these). A folder of its own inside a case folder (out/ under it, as `surge run .`
// from inside the case gives) is the user's choice.
std::string output_among_case_files(const fs::path& out, const sim::Case& c) {
    std::error_code ec;
    // Resolved and without a trailing "/" ("mine/a/.." with no a gives "/.../mine/").
    auto resolved = [&ec](const fs::path& p) {
        fs::path r = fs::weakly_canonical(fs::absolute(p, ec), ec);
        if (!r.has_filename() && r.has_relative_path()) r = r.parent_path();
        return r;
    };
    const fs::path o = resolved(out);
    if (ec) return "";  // a path that cannot be resolved is judged by the output checks
    auto within = [&o](const fs::path& folder) {
        const auto [fe, oe] = std::mismatch(folder.begin(), folder.end(), o.begin(), o.end());
        return fe == folder.end() ? (oe == o.end() ? 0 : 1) : -1;  // 0 the folder, 1 inside
    };
    for (const auto& f : c.files) {
        std::string where = fs::path(f).parent_path().string();
        if (where.empty()) where = ".";  // a bare case.toml: the current folder
        const fs::path folder = resolved(where);
        if (ec) continue;
        const std::string expected =
            "; expected a folder of its own (the default is out/" + c.name + ")";
        if (within(folder) == 0)
            return "--out " + out.string() + ": is the case folder " + where + " (of " + f +
                   "): the run's outputs would sit among the case's files" + expected;
        if (within(folder / "reference") >= 0)
            return "--out " + out.string() + ": is in the reference data of the case folder " +
                   where + " (of " + f + ")" + expected;
    }
    return "";
}

int run(const RunArgs& a) {
    sim::Case c;
    double case_end_time = -1;  // the case's own, before --end-time
    try {
        c = sim::load_case(a.case_path, a.sets, a.end_time);  // --end-time replaces time.end
        // Two flags that say opposite things: refused, rather than one of them quietly winning.
        if (a.end_time > 0 && c.params.source_of("time.end") == "--set" &&
            c.params.real("time.end") != a.end_time)
            throw sim::CaseError("--end-time " + shortest(a.end_time) +
                                 " and --set time.end=" + shortest(c.params.real("time.end")) +
                                 " both set the run's end: expected one of them");
        if (a.no_render && c.params.source_of("render.enabled") == "--set" &&
            c.params.flag("render.enabled"))
            throw sim::CaseError(
                "--no-render and --set render.enabled=true: expected one of them (--no-render "
                "switches every image output off)");
        case_end_time = c.params.real("time.end");
        // What the run does, in the parameters summary.json records (and a re-render or a
        // report reads): the end it runs to, and no images when --no-render says so.
        if (a.end_time > 0) c.params.set("time.end", a.end_time, "--end-time");
        if (a.no_render) c.params.set("render.enabled", false, "--no-render");
    } catch (const sim::CaseError& e) {
        std::cerr << "surge run: " << e.what() << "\n";
        return kExitBadInput;
    }
    // A fixed step longer than the load's sampling interval cannot be kept: each step is
    // shortened to land on the next sample (sim/run.cpp). Said, so the dt in the statistics
    // and a diagnostic is not a surprise.
    if (c.params.str("time.dt_mode") == "fixed" &&
        c.params.real("time.dt") > c.params.real("probes.interval") * (1 + 1e-9))
        std::cerr << "surge run: time.dt = " << sim::format_value(c.params.values().at("time.dt"))
                  << " s is longer than probes.interval = "
                  << sim::format_value(c.params.values().at("probes.interval"))
                  << " s: each step is shortened to land on the next load sample, so the run "
                     "steps at most probes.interval\n";
    const fs::path out = a.out.empty() ? fs::path("out") / c.name : fs::path(a.out);
    if (const std::string err = output_among_case_files(out, c); !err.empty()) {
        std::cerr << "surge run: " << err << "\n";
        return kExitBadInput;
    }
    // The video's name is the case's: a file of the user's of that name is refused as any
    // other output's name is.
    std::vector<std::string> video;
    if (c.params.flag("render.enabled") && c.params.flag("render.video"))
        video.push_back(c.name + ".mp4");
    if (a.dry_run) {
        std::string err = check_output_dir(out, /*pictures_only=*/false, video);
        if (err.empty()) err = check_output_dir_creatable(out);
        if (!err.empty()) {
            std::cerr << "surge run: " << err << "\n";
            return kExitBadInput;
        }
        try {
            const sim::Scene scene = sim::build_scene(c);
#ifdef SURGE_HAVE_RENDER
            // The renderer's options are checked as a run checks them; no sink is made.
            if (!a.no_render && c.params.flag("render.enabled"))
                check_render_options(c, scene.info);
#else
            // A build without render/ refuses pictures and particle files, as a run does.
            (void)make_sinks(c, scene.info, "", !a.no_render);
#endif
            return dry_run(a, c, scene, out, case_end_time);
        } catch (const sim::CaseError& e) {
            std::cerr << "surge run: " << e.what() << "\n";
            return kExitBadInput;
        }
    }
    StagedOutput staged;  // written beside `out`, moved into it when the run ends
    staged.also_writes = video;
    if (const std::string err = begin_staged_output(out, staged); !err.empty()) {
        std::cerr << "surge run: " << err << "\n";
        return kExitBadInput;
    }
    // A run of another case there is replaced when this one ends: said now, while Ctrl-C
    // still leaves it as it is.
    if (const std::string note = replaces_other_run(out, c); !note.empty())
        std::cerr << "surge run: " << note << "\n";
    // Sinks are built (and their options checked) before anything is simulated.
    Sinks sinks;
    try {
        const sim::Scene scene = sim::build_scene(c);
        sinks = make_sinks(c, scene.info, staged.staging.string(), !a.no_render);
    } catch (const sim::CaseError& e) {
        discard_staged_output(staged);
        std::cerr << "surge run: " << e.what() << "\n";
        return kExitBadInput;
    } catch (const std::exception& e) {
        discard_staged_output(staged);
        std::cerr << "surge run: cannot start the renderer: " << e.what() << "\n";
        return kExitBadInput;
    }
    sim::RunOptions opts;
    opts.out_dir = staged.staging.string();
    opts.threads = a.threads > 0 ? a.threads : sim::default_threads();
    if (a.threads <= 0) omp_num_threads_note(opts.threads);
    opts.end_time = a.end_time;
    if (a.end_time > 0) opts.case_end_time = case_end_time;
    opts.progress = true;
    opts.fresh = a.fresh;
    sim::RunResult r;
    // Ctrl-C (or a kill) stops the run, or the deposit's settling, between two steps; a second
    // one, a second or more later, ends the process at once. Caught until the staging folder
    // of a stopped run is gone.
    std::optional<StopOnSignal> stop_on_signal(std::in_place, /*one_shot=*/true);
    opts.stop = &g_stop_signal;
    r = sim::run_case(c, opts, sinks.list());
    if (r.interrupted) {
        const int sig = g_stop_signal;
        sinks = Sinks();  // dropped unfinished: no video or sheet of a run cut short
        discard_staged_output(staged);
        std::error_code ec;
        const bool earlier = fs::is_regular_file(out / "summary.json", ec);
        std::cerr << "surge run: interrupted "
                  << (r.interrupted_settling
                          ? std::string("while the deposit settled (nothing cached)")
                          : "at t = " + shortest(r.time) + " s")
                  << " (" << strsignal(sig) << "); nothing written"
                  << (earlier ? ", the previous outputs in " + out.string() + " are as they were"
                              : "")
                  << "\n";
        // Ends as the signal would have ended it, so the caller sees the signal.
        stop_on_signal.reset();
        g_stop_signal = 0;
        std::signal(sig, SIG_DFL);
        std::raise(sig);
        return kExitOutputFailed;
    }
    stop_on_signal.reset();
    sinks = Sinks();  // every file closed before the outputs move
    if (const std::string err = commit_staged_output(staged); !err.empty()) {
        std::cerr << "surge run: " << err << "\n";
        return kExitOutputFailed;
    }
    if (!r.completed) {
        std::cerr << "surge run: " << r.message << "\n"
                  << "surge run: outputs so far are in " << out.string() << "\n";
        if (!r.checkpoint_path.empty())
            std::cerr << "surge run: the state at the last output frame before it is in "
                      << (out / "checkpoint" / "last.csv").string() << "\n";
        return kExitUnstable;
    }
    if (r.retries > 0)
        std::cerr << "surge run: went unstable " << r.retries << " time(s) and was retried from "
                  << "a checkpoint with a smaller time step (dt x " << r.dt_scale
                  << " from then on); see \"stability\" in summary.json\n";
    if (!r.outputs_ok) {
        std::cerr << "surge run: the simulation finished but an output failed: " << r.message
                  << "\n";
        return kExitOutputFailed;
    }
    std::cerr << "surge run: " << c.name << " done; outputs in " << out.string() << "\n";
    if (const std::string h = load_headline(out / "summary.json"); !h.empty())
        std::cerr << "surge run: " << h << "\n";
    return kExitOk;
}

}  // namespace

void add_run_command(CLI::App& app, int& exit_code) {
    auto args = std::make_shared<RunArgs>();
    auto* cmd = app.add_subcommand("run", "Simulate a case and write its outputs");
    cmd->add_option("case", args->case_path, "Case folder or case.toml")->required();
    cmd->add_option("--out", args->out, "Output directory (default out/<case name>)")
        ->check(folder_path());
    cmd->add_option("--set", args->sets,
                    "Override a parameter: key=value (repeatable, one pair each)")
        ->allow_extra_args(false);
    cmd->add_option("--threads", args->threads,
                    "OpenMP threads (default: OMP_NUM_THREADS, else the core count; the "
                    "outputs are the same with any number)")
        ->check(whole_number(1, 256));
    cmd->add_option("--end-time", args->end_time, "Stop at this simulated time [s]")
        ->check(positive_seconds());
    cmd->add_flag("--no-render", args->no_render, "Switch every image output off");
    cmd->add_flag("--fresh", args->fresh, "Settle the deposit again instead of reusing the cache");
    cmd->add_flag("--dry-run", args->dry_run,
                  "Check the case and the output folder, say what the run would do (particles, "
                  "steps, frames, the deposit, the outputs, the parameters set), and stop: "
                  "nothing is simulated or written");
    cmd->callback([args, &exit_code] { exit_code = run(*args); });
}

}  // namespace surge::cli
