#include "sim/run.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "sim/deposit.hpp"
#include "sim/probes.hpp"
#include "sim/scene.hpp"
#include "sim/solver.hpp"
#include "sim/summary.hpp"
#include "sim/thread_tuner.hpp"

namespace fs = std::filesystem;

namespace surge::sim {

void write_file_atomic(const std::string& path, const std::string& content) {
    // A name of this process's own, so two writers of one path each rename a whole file.
    const std::string tmp = path + "." + std::to_string(::getpid()) + ".tmp";
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw std::runtime_error(path + ": cannot write (directory missing or not writable)");
    f << content;
    f.close();  // the last bytes are flushed here: a failure must not replace the old file
    std::error_code ec;
    if (!f) {
        fs::remove(tmp, ec);
        throw std::runtime_error(path + ": write failed (disk full?)");
    }
    fs::rename(tmp, path, ec);
    if (ec) {
        const std::string why = ec.message();
        fs::remove(tmp, ec);
        throw std::runtime_error(path + ": cannot replace it: " + why);
    }
}

namespace {

// What a particle file (frame) carries, all finite: position, velocity, pressure.
bool all_finite(const Particles& P) {
    for (std::size_t i = 0; i < P.size(); ++i)
        if (!P.x[i].allFinite() || !P.v[i].allFinite() || !std::isfinite(P.p[i])) return false;
    return true;
}

// On a terminal a bar redrawn in place; into a file or a pipe (a log, nohup, CI) a line every
// 30 s, so a long run is never silent.
class Progress {
public:
    Progress(bool on, double t_end) : on_(on && isatty(2)), shown_(on), t_end_(t_end) {}
    void update(double t, int threads) {
        if (!shown_) return;
        const auto now = std::chrono::steady_clock::now();
        const auto every = on_ ? std::chrono::milliseconds(200) : std::chrono::milliseconds(30000);
        if (now - last_ < every && (!on_ || t < t_end_)) return;  // the bar's end always drawn
        if (!on_ && last_ == Clock::time_point{}) {  // the first line comes 30 s in, not at once
            last_ = now;
            return;
        }
        last_ = now;
        const double el = std::chrono::duration<double>(now - start_).count();
        const double f = std::clamp(t / t_end_, 0.0, 1.0);
        const double eta = f > 0 ? el * (1 - f) / f : 0;
        if (!on_) {
            std::fprintf(stderr, "surge: t = %.3f / %.3f s (%.0f %%), elapsed %.0f s, ETA %.0f s\n",
                         t, t_end_, 100 * f, el, eta);
            return;
        }
        const int w = 30, filled = static_cast<int>(f * w);
        std::string bar(filled, '#');
        bar.resize(w, ' ');
        std::fprintf(stderr,
                     "\r[%s] %3.0f%%  t = %.3f / %.3f s  elapsed %.0f s  ETA %.0f s  "
                     "threads %d ",
                     bar.c_str(), 100 * f, t, t_end_, el, eta, threads);
    }
    void done() {
        if (on_) std::fprintf(stderr, "\n");
    }
    // A line of its own (below the bar, which the next update() draws again).
    void note(const std::string& line) {
        if (!shown_) return;
        std::fprintf(stderr, "%s%s\n", on_ ? "\n" : "", line.c_str());
    }

private:
    using Clock = std::chrono::steady_clock;
    bool on_;     // the bar (a terminal)
    bool shown_;  // notes and the 30 s lines (also when stderr is a file)
    double t_end_;
    Clock::time_point start_ = Clock::now(), last_{};
};

// The particles as the renderer and the particle files see them: a removed gate's particles take
// part in nothing and are left out, so no gate is drawn after it has opened.
std::shared_ptr<Frame> make_frame(const Scene& scene, std::int64_t step, int index, double t) {
    const Particles& P = scene.particles;
    auto f = std::make_shared<Frame>();
    f->step = step;
    f->index = index;
    f->time = t;
    const std::size_t n = P.size();
    f->x.reserve(n);
    f->v.reserve(n);
    f->p.reserve(n);
    f->kind.reserve(n);
    f->body.reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
        if (P.wall[i] >= 0 && scene.walls[P.wall[i]].open) continue;
        f->x.push_back(P.x[i]);
        f->v.push_back(P.v[i]);
        f->p.push_back(static_cast<float>(P.p[i]));
        f->kind.push_back(P.kind[i]);
        f->body.push_back(P.body[i]);
    }
    return f;
}

// The checkpoint's particle state as CSV (id, kind, body, position, velocity, pressure), and
// the bodies' state when there are any: for looking at the last good state of a run that went
// unstable (ParaView: CSV reader + Table To Points).
void write_checkpoint(const fs::path& dir, const SolverSnapshot& s) {
    fs::create_directories(dir);
    std::ostringstream csv;
    csv << "id,kind,body,x_m,y_m,vx_m_s,vy_m_s,p_Pa\n";
    const Particles& P = s.particles;
    for (std::size_t i = 0; i < P.size(); ++i)
        csv << i << "," << kind_name(P.kind[i]) << "," << P.body[i] << "," << fmt(P.x[i].x()) << ","
            << fmt(P.x[i].y()) << "," << fmt(P.v[i].x()) << "," << fmt(P.v[i].y()) << ","
            << fmt(P.p[i]) << "\n";
    write_file_atomic((dir / "last.csv").string(), csv.str());
    if (s.bodies.count() == 0) return;
    std::ostringstream b;
    b << "body,xc_m,yc_m,vx_m_s,vy_m_s,angle_rad,omega_rad_s\n";
    for (std::size_t k = 0; k < s.bodies.count(); ++k)
        b << k << "," << fmt(s.bodies.xc[k].x()) << "," << fmt(s.bodies.xc[k].y()) << ","
          << fmt(s.bodies.vc[k].x()) << "," << fmt(s.bodies.vc[k].y()) << ","
          << fmt(s.bodies.angle[k]) << "," << fmt(s.bodies.omega[k]) << "\n";
    write_file_atomic((dir / "last_bodies.csv").string(), b.str());
}

// The adaptive step shrinks with the fastest particle's speed (time.courant l0 / u_max). Far
// too small a Courant number (1e-12 for 0.2), or a speed that grew without tripping a check,
// makes it collapse, and the run would then take years at the ETA's pace: stopped as unstable
// once the rest of the run needs more steps than a run may take (kMaxSteps, as load_case
// refuses them before a run).
void check_step_collapse(const Solver& solver, const Params& P, double t_end) {
    const double dt = solver.next_dt();
    const double left = t_end - solver.time();
    if (!(dt > 0) || left / dt <= kMaxSteps) return;
    const double u = solver.stats().max_speed;
    std::ostringstream os;
    os.precision(4);
    os << "unstable at step " << solver.stats().steps << ", t = " << solver.time()
       << " s: the time step fell to " << dt << " s";
    if (P.str("time.dt_mode") == "adaptive" && u > 0)
        os << " (time.courant = " << P.real("time.courant") << " x l0 / the fastest particle's "
           << u << " m/s)";
    os << ", so the remaining " << left << " s need about " << left / dt << " steps, over the "
       << kMaxSteps << " a run may take. Try: "
       << (P.str("time.dt_mode") == "adaptive"
               ? "a larger time.courant (0.2 is the default), or look at what moves at that speed"
               : "a larger time.dt");
    throw InstabilityError(os.str(), "time_step", solver.stats().steps, solver.time());
}

}  // namespace

RunResult run_case(const Case& c, const RunOptions& opts, const std::vector<FrameSink*>& sinks) {
    using Clock = std::chrono::steady_clock;
    const auto wall_start = Clock::now();
    const Params& P = c.params;
    RunResult result;

    Scene scene = build_scene(c);
    // A deposit whose settling goes unstable ends the run as an unstable run (exit 3, the
    // diagnostic in summary.json), before a step of it: the scene is then the blown-up state.
    DepositInfo deposit;
    std::string settle_error, settle_quantity;
    const double t_end = opts.end_time > 0 ? opts.end_time : P.real("time.end");
    if (opts.progress) {
        std::size_t fluid = 0, rigid = 0;
        for (const Kind k : scene.particles.kind) {
            fluid += k == Kind::Fluid;
            rigid += k == Kind::Rigid;
        }
        std::fprintf(stderr, "surge: %s: %zu fluid and %zu body particles, to t = %g s\n",
                     c.name.c_str(), fluid, rigid, t_end);
    }
    // Said once the cache file has been tried, before the (possibly long) settling.
    const auto announce = [&](DepositCache cache, const std::string& file) {
        if (!opts.progress || cache == DepositCache::Usable) return;  // "was reused", below
        std::fprintf(stderr,
                     "surge: the deposit: settled now%s (up to deposit.max_time = %g s "
                     "simulated), to be cached, once settled, as %s\n",
                     opts.fresh                        ? " (--fresh)"
                     : cache == DepositCache::Unusable ? " (the cached file fails its size, "
                                                         "checksum or key check: damaged, or "
                                                         "written by another build)"
                                                       : "",
                     P.real("deposit.max_time"), file.c_str());
    };
    try {
        deposit = prepare_deposit(c, scene, opts.threads, opts.fresh, opts.stop, announce);
        if (deposit.interrupted) {
            result.interrupted = true;
            result.interrupted_settling = true;
            return result;  // before any sink began
        }
        if (opts.progress && deposit.used) {
            // Settled: its bodies' kinetic energy came under deposit.ke_per_body; else the
            // settling ran deposit.max_time and the state at its end is the deposit.
            const std::string cached =
                deposit.file.empty() ? "no file (see summary.json)" : deposit.file;
            auto g2 = [](double v) {
                char b[32];
                std::snprintf(b, sizeof b, "%.2g", v);
                return std::string(b);
            };
            const std::string secs = deposit.wall_time < 10
                                         ? g2(deposit.wall_time)  // "0.31", not "0"
                                         : std::to_string(std::lround(deposit.wall_time));
            const std::string criterion = g2(P.real("deposit.ke_per_body"));
            std::string what;
            if (deposit.reused)
                what = "the deposit was reused (" + deposit.file + "; its settling took " +
                       std::to_string(std::lround(deposit.saved_wall_time)) + " s when cached)";
            else if (deposit.settled)
                what = "the deposit settled in " + secs + " s (" + g2(deposit.ke_per_body) +
                       " J a body, under deposit.ke_per_body = " + criterion + " J), cached in " +
                       cached;
            else
                what = "the deposit's settling ran deposit.max_time = " +
                       format_value(ParamValue{P.real("deposit.max_time")}) + " s (in " + secs +
                       " s) without coming under deposit.ke_per_body (" +
                       g2(deposit.ke_per_body) + " J a body left, the criterion " + criterion +
                       " J); its end state is the deposit, cached in " + cached;
            std::fprintf(stderr, "surge: %s\n", what.c_str());
        }
    } catch (const InstabilityError& e) {
        settle_error = std::string(
                           "while settling the deposit (deposit.*; the settling takes "
                           "the parameter table's stability.* defaults, without "
                           "retries): ") +
                       e.what();
        settle_quantity = e.quantity();
    }
    Solver solver(scene, SolverConfig::from(P, opts.threads));
    const double sample_dt = P.real("probes.interval");
    const double frame_dt = P.real("output.interval");
    const int window = static_cast<int>(P.integer("load.average_window"));

    LoadProbe load;
    LoadSampler sampler;  // load.sampling: interval mean or instantaneous (sim/probes.hpp)
    sampler.mean = P.str("load.sampling") == "mean";
    const int wall = scene.wall_index(P.str("load.wall"));
    if (wall >= 0) load.face = scene.wall_face[wall];
    load.l0 = P.real("particles.l0");
    load.width = P.real("load.width");
    // The bodies' push on the load wall goes through the DEM's end-wall contact here, not
    // through the wall pressure as in the paper (no contact model there): it is added to the
    // load (load.include_contact). The DEM's surfaces: 0 the bed, then floor.end_walls.
    int contact_surface = -1;
    Vec contact_normal = Vec::Zero();  // the wall surface's normal, towards the bodies
    if (P.flag("load.include_contact")) {
        const FloorParams floor = floor_params(P);
        for (std::size_t i = 0; i < floor.end_walls.size(); ++i)
            if (floor.end_walls[i].wall == P.str("load.wall")) {
                contact_surface = static_cast<int>(i) + 1;
                contact_normal = Vec(floor.end_walls[i].facing, 0.0);
            }
    }
    const double contact_scale = P.real("load.width") / P.real("physics.thickness");
    auto wall_load = [&]() {
        double l = load.sample(scene.particles);
        const DemSubstepper* dem = solver.dem();
        if (contact_surface >= 0 && dem &&
            static_cast<std::size_t>(contact_surface) < dem->surface_forces().size())
            l += std::max(0.0, -dem->surface_forces()[contact_surface].dot(contact_normal)) *
                 contact_scale;
        return l;
    };
    std::vector<PointProbe> probes;
    for (const auto& s : c.probes) probes.push_back({s});

    RunRecord rec;
    std::vector<std::vector<double>> probe_values(probes.size());
    double impact_time = -1;
    const double threshold = P.real("load.impact_threshold");

    for (auto* s : sinks) s->begin(scene.info);
    Progress progress(opts.progress, t_end);
    StageTimer out_timer;

    // The impact is the first sample whose centred average (the one of load.csv and the
    // figures) exceeds the threshold. That average is known window / 2 samples later, so the
    // surge measures of the samples not yet judged wait in `pending` (oldest first).
    SurgeMeasures surge;
    std::deque<SurgeMeasures> pending;
    const std::size_t half_window = static_cast<std::size_t>(window / 2);
    // The largest centred average since the impact, as far as judged (the frames' peak_time):
    // the same sample as load_figures' peak unless that lies in the last window / 2 samples.
    double peak_avg = -1, peak_time = -1;
    const double l0 = P.real("particles.l0");
    const double bed_reach = 0.5 * P.real("dem.contact_diameter") * l0;  // the floor contact's
    auto sample = [&]() {
        auto t = out_timer.scope(Stage::Probes);
        const double l = sampler.take(wall_load());
        rec.t.push_back(solver.time());
        rec.load.push_back(l);
        if (impact_time < 0) {
            pending.push_back(surge_measures(scene, l0, 0.3, bed_reach));
            if (rec.load.size() > half_window) {
                const std::size_t i = rec.load.size() - 1 - half_window;
                if (centred_average(rec.load, i, window) > threshold) {
                    impact_time = rec.t[i];
                    surge = pending.front();
                    pending.clear();
                } else {
                    pending.pop_front();
                }
            }
        }
        if (impact_time >= 0 && rec.load.size() > half_window) {
            const std::size_t i = rec.load.size() - 1 - half_window;
            const double a = centred_average(rec.load, i, window);
            if (rec.t[i] >= impact_time && a > peak_avg) {
                peak_avg = a;
                peak_time = rec.t[i];
            }
        }
        for (std::size_t k = 0; k < probes.size(); ++k)
            probe_values[k].push_back(probes[k].sample(scene.particles));
    };
    int frame_index = 0;
    int frames_made = 0;          // frames made (held, then sent); a retry does not make them again
    double last_frame_time = -1;  // the time stamp of the last frame made
    // A frame is held until the records hold window / 2 samples after its own (10 ms by
    // default), so that it goes to the sinks with load.csv's centred average at its sample and
    // with the impact when that came at or before it (the overlay's time since impact on the
    // impact's own frame). `sample`: the index of the last record at the frame's time.
    struct HeldFrame {
        std::shared_ptr<Frame> frame;
        std::size_t sample;
    };
    std::deque<HeldFrame> held;  // oldest first
    // Sends the held frames whose average is final now, or all of them (`all`: the run ends,
    // stops or goes back to a checkpoint; their averages then over the records there are).
    auto release_frames = [&](bool all) {
        while (!held.empty() && (all || rec.load.size() > held.front().sample + half_window)) {
            auto t = out_timer.scope(Stage::Output);
            Frame& f = *held.front().frame;
            const std::size_t i = held.front().sample;
            f.load_avg = i < rec.load.size() ? centred_average(rec.load, i, window) : 0.0;
            f.impact_time = impact_time;
            f.peak_time = peak_time;
            std::shared_ptr<const Frame> sent = std::move(held.front().frame);
            held.pop_front();
            for (auto* s : sinks) s->consume(sent);
        }
    };
    // time: the frame's time stamp, the solver's time unless given (the failed step's state).
    auto emit_frame = [&](double time = -1) {
        if (sinks.empty()) return;
        if (frame_index < frames_made) {  // made before a retry went back past it
            ++frame_index;
            return;
        }
        frames_made = frame_index + 1;
        auto t = out_timer.scope(Stage::Output);
        last_frame_time = time >= 0 ? time : solver.time();
        auto f = make_frame(scene, solver.stats().steps, frame_index++, last_frame_time);
        f->load = rec.load.empty() ? 0 : rec.load.back();
        held.push_back({std::move(f), rec.load.empty() ? 0 : rec.load.size() - 1});
    };

    // A checkpoint: the whole state at an output frame, taken right after that frame was made (it
    // is held, then sent: release_frames), with how far the records had got. The last two are
    // kept and a retry goes back to the older one: the state one frame before the instability was
    // often already on its way there (dam break at a fixed dt = 1e-3 s: from the last frame, dt / 2
    // and dt / 4 failed again; from the one before, dt / 4 got through). The frame between the two
    // was sent before the retry and is not sent again, so the sinks see every frame once, in order.
    struct Checkpoint {
        SolverSnapshot state;
        std::size_t samples = 0;  // records (load, probes) up to and including its time
        long n_sample = 0, n_frame = 0;
        int frame_index = 0;
        double impact_time = -1;
        LoadSampler sampler;  // the load accumulated since the last sample
        SurgeMeasures surge;
        std::deque<SurgeMeasures> pending;
        double peak_avg = -1, peak_time = -1;
    };
    const bool reduce_dt = P.str("stability.on_instability") == "reduce_dt";
    const auto max_retries = static_cast<std::size_t>(P.integer("stability.max_retries"));
    std::deque<Checkpoint> checkpoints;  // oldest first, at most two
    std::vector<RetryRecord> retries;    // instabilities survived (sim/summary.hpp)
    std::vector<std::string> events;  // every instability message, survived or not
    std::string failed_quantity;
    long n_sample = 0, n_frame = 0;
    auto take_checkpoint = [&]() {
        if (checkpoints.size() == 2) checkpoints.pop_front();
        Checkpoint& cp = checkpoints.emplace_back();
        cp.state = solver.snapshot();
        cp.samples = rec.t.size();
        cp.n_sample = n_sample;
        cp.n_frame = n_frame;
        cp.frame_index = frame_index;
        cp.impact_time = impact_time;
        cp.sampler = sampler;
        cp.surge = surge;
        cp.pending = pending;
        cp.peak_avg = peak_avg;
        cp.peak_time = peak_time;
    };
    // Restores the older checkpoint and drops the newer one (it lies after the restored time).
    auto go_back_to_checkpoint = [&]() {
        checkpoints.resize(1);
        const Checkpoint& checkpoint = checkpoints.front();
        solver.restore(checkpoint.state);
        rec.t.resize(checkpoint.samples);
        rec.load.resize(checkpoint.samples);
        for (auto& v : probe_values) v.resize(checkpoint.samples);
        n_sample = checkpoint.n_sample;
        n_frame = checkpoint.n_frame;
        frame_index = checkpoint.frame_index;
        impact_time = checkpoint.impact_time;
        sampler = checkpoint.sampler;
        surge = checkpoint.surge;
        pending = checkpoint.pending;
        peak_avg = checkpoint.peak_avg;
        peak_time = checkpoint.peak_time;
    };

    // render.share_cores: only when the team takes every core and a sink works on a thread of
    // its own; then the step loop runs with one thread fewer while a frame is in hand.
    const bool share_cores = P.flag("render.share_cores") && opts.threads > 1 &&
                             opts.threads >= static_cast<int>(std::thread::hardware_concurrency()) &&
                             !sinks.empty();
    std::int64_t shared_steps = 0;
    ThreadTuner tuner(ThreadTuner::from(P, opts.threads));
    if (!settle_error.empty()) {
        events.push_back(settle_error);
        result.completed = false;
        failed_quantity = settle_quantity;
        result.message = settle_error;
    } else {
        // Sample and frame times are exact multiples of their intervals: the step is shortened
        // to land on the next one.
        sample();
        emit_frame();
        take_checkpoint();
        for (;;) {
            try {
                while (solver.time() < t_end - 1e-12) {
                    if (opts.stop && *opts.stop) {
                        progress.done();
                        result.interrupted = true;
                        result.time = solver.time();
                        return result;  // the sinks are dropped unfinished by their owner
                    }
                    const double t_next_sample = (n_sample + 1) * sample_dt;
                    const double t_next_frame = (n_frame + 1) * frame_dt;
                    const double target = std::min({t_next_sample, t_next_frame, t_end});
                    int team = tuner.team();  // parallel.adapt_threads
                    if (share_cores) {        // render.share_cores
                        const bool busy = std::any_of(sinks.begin(), sinks.end(),
                                                      [](const FrameSink* s) { return s->busy(); });
                        const int chosen = team;
                        if (busy) team = std::min(team, opts.threads - 1);
                        shared_steps += team < chosen;  // a thread fewer than the tuner's
                    }
                    solver.set_threads(team);
                    solver.step(target - solver.time());
                    tuner.record(team, solver.stats().step_seconds_last);
                    if (sampler.mean) {
                        auto t = out_timer.scope(Stage::Probes);
                        sampler.add(wall_load(), solver.stats().dt_last);
                    }
                    if (solver.time() >= t_next_sample - 1e-12) {
                        n_sample = std::lround(solver.time() / sample_dt);
                        sample();
                        release_frames(false);
                    }
                    if (solver.time() >= t_next_frame - 1e-12) {
                        n_frame = std::lround(solver.time() / frame_dt);
                        emit_frame();
                        take_checkpoint();
                    }
                    check_step_collapse(solver, P, t_end);
                    progress.update(solver.time(), team);
                }
                result.completed = true;
                break;
            } catch (const InstabilityError& e) {
                events.push_back(e.what());
                // A collapsed time step is not helped by halving it; nor is a pressure solve
                // that failed again after a halving (ppe.max_iterations too few: the same
                // residual at every dt, 19 retries down to dt x 2e-6 before, 2026-12-24).
                const bool ppe_again = e.quantity() == "ppe_not_converged" && !retries.empty() &&
                                       retries.back().quantity == "ppe_not_converged";
                // Water running off an open end is not an instability a smaller step cures, nor
                // are bodies too fast for their contact springs (the DEM's sub-steps already
                // resolve the contact; a halved step gives the same overlap).
                if (!reduce_dt || retries.size() >= max_retries || e.quantity() == "time_step" ||
                    e.quantity() == "open_end" || e.quantity() == "body_overlap" || ppe_again) {
                    result.completed = false;
                    failed_quantity = e.quantity();
                    result.message = e.what();
                    if (ppe_again)
                        result.message += " (a halved time step did not make it converge)";
                    if (!retries.empty())
                        result.message += " (after " + std::to_string(retries.size()) +
                                          (retries.size() == 1 ? " retry" : " retries") +
                                          " with a smaller time step, dt x " +
                                          fmt(solver.dt_scale()) + ")";
                    // The failed step's state, for whoever looks at what went wrong, at the
                    // time it was reached (the solver's clock stays at the step's start). Not
                    // when it holds a NaN or Inf: a particle file with one cannot be read back.
                    // Nor when it is the state of the last frame (a collapsed time step is
                    // found after a completed step, which may have ended on a frame time).
                    // It is held with the others until the impact of the records is known.
                    if (all_finite(scene.particles) && e.time() > last_frame_time)
                        emit_frame(e.time());
                    break;
                }
                // reduce_dt: back to the older checkpoint with half the time step. The frames
                // held go first, with the average and impact as far as the records got (an
                // impact in their last window / 2 samples is not known to them): a retry does
                // not send them again.
                release_frames(true);
                const std::int64_t discarded = e.step() - 1 - checkpoints.front().state.stats.steps;
                go_back_to_checkpoint();
                solver.scale_dt(0.5);
                retries.push_back({e.time(), e.step(), e.quantity(), e.what(), solver.time(),
                                   discarded, solver.dt_scale()});
                progress.note("surge: " + std::string(e.what()));
                progress.note("surge: retry " + std::to_string(retries.size()) + " of " +
                              std::to_string(max_retries) +
                              ": back to the checkpoint at t = " + fmt(solver.time()) +
                              " s with the time step halved (dt x " + fmt(solver.dt_scale()) + ")");
            }
        }
    }
    progress.done();
    result.time = solver.time();
    result.retries = static_cast<int>(retries.size());
    result.dt_scale = solver.dt_scale();

    // Centred average for the files and the figures (the frames had it at their samples).
    rec.load_avg = moving_average(rec.load, window);
    const LoadFigures lf = load_figures(rec.t, rec.load_avg, threshold);
    rec.impact_time = lf.impact_time;
    rec.peak_time = lf.peak_time;
    {
        const StillWaterLoad still = still_water_load(P, scene);
        rec.still_water_N = still.fluid;
        rec.still_water_with_bodies_N = still.with_bodies;
    }
    if (impact_time < 0 && lf.impact_time >= 0) {
        // An impact within the last window / 2 samples, which the run could not judge yet.
        const std::size_t i =
            std::find(rec.t.begin(), rec.t.end(), lf.impact_time) - rec.t.begin();
        impact_time = lf.impact_time;
        const std::size_t after = rec.t.size() - i;  // samples from the impact to the end
        if (after <= pending.size()) surge = pending[pending.size() - after];
    }
    // The frames of the run's last window / 2 samples (and of an unstable stop's), with the impact
    // now known.
    release_frames(true);

    std::vector<std::string> sink_errors;
    for (auto* s : sinks)
        if (!s->finish(rec)) sink_errors.push_back(s->name() + ": " + s->error());

    // ---- load.csv, probes.csv
    const fs::path out(opts.out_dir);
    std::vector<std::string> outputs;
    try {
        outputs = write_records(opts.out_dir, rec, probes, probe_values);
    } catch (const std::exception& e) {
        sink_errors.push_back(e.what());
    }

    // ---- checkpoint/last.csv: written when the run stopped unstable; a stale one from an
    // earlier run in the same folder is removed when this one completes.
    const fs::path checkpoint_dir = out / "checkpoint";
    try {
        if (!result.completed && !checkpoints.empty()) {  // none when the settling failed
            write_checkpoint(checkpoint_dir, checkpoints.back().state);
            result.checkpoint_path = (checkpoint_dir / "last.csv").string();
            outputs.push_back("checkpoint/last.csv");
            if (scene.bodies.count() > 0) outputs.push_back("checkpoint/last_bodies.csv");
        } else {
            std::error_code ec;
            fs::remove(checkpoint_dir / "last.csv", ec);
            fs::remove(checkpoint_dir / "last_bodies.csv", ec);
            fs::remove(checkpoint_dir, ec);  // only when empty
        }
    } catch (const std::exception& e) {
        sink_errors.push_back(std::string("checkpoint: ") + e.what());
    }

    // ---- summary.json
    const double wall_s = std::chrono::duration<double>(Clock::now() - wall_start).count();
    const SolverStats& st = solver.stats();
    nlohmann::ordered_json j;
    j["case"] = c.name;
    j["case_file"] = c.file;
    j["version"] = SURGE_VERSION;
    j["status"] = result.completed ? "completed" : "unstable";
    // "gate": the particles of the walls that open (counted in "wall" and "dummy"), which the
    // frames and particle files leave out from the opening on (make_frame).
    std::size_t gate_particles = 0;
    for (std::size_t i = 0; i < scene.particles.size(); ++i)
        if (const int w = scene.particles.wall[i]; w >= 0 && scene.walls[w].open_time >= 0.0)
            ++gate_particles;
    j["particles"] = {{"fluid", scene.count(Kind::Fluid)}, {"rigid", scene.count(Kind::Rigid)},
                      {"wall", scene.count(Kind::Wall)},   {"dummy", scene.count(Kind::Dummy)},
                      {"total", scene.particles.size()},   {"gate", gate_particles}};
    j["steps"] = st.steps;
    j["simulated_time_s"] = solver.time();
    j["end_time_s"] = t_end;
    if (opts.case_end_time > 0) j["case_end_time_s"] = opts.case_end_time;
    j["wall_time_s"] = wall_s;
    j["threads"] = opts.threads;
    // render.share_cores: steps run with a thread fewer while the renderer had a frame in hand.
    j["share_cores"] = {{"active", share_cores},
                        {"threads_while_rendering", share_cores ? opts.threads - 1 : opts.threads},
                        {"steps", shared_steps}};
    j["parallel"] = parallel_summary(tuner.stats());
    const double mobile = scene.count(Kind::Fluid) + scene.count(Kind::Rigid);
    // Throughput over the whole of Solver::step (stages_s leaves out what lies between them:
    // the gates, the bodies' wall condition, the stability checks; the cap is in "gradient");
    // the step loop's records and frames are not in it.
    const double step_s = st.step_seconds;
    j["steps_per_second"] = step_s > 0 ? st.steps / step_s : 0.0;
    j["particle_steps_per_second"] = step_s > 0 ? st.steps * mobile / step_s : 0.0;
    add_stages(j, solver, out_timer, sinks, frames_made);  // all sent by now
    j["solver"] = solver_summary(st, P, solver.time());
    if (solver.has_bodies()) j["dem"] = dem_summary(solver, scene, P);
    if (solver.has_bodies() && impact_time >= 0)
        j["surge"] = surge_summary(impact_time, surge, lf.rise_time);
    if (Json paper = paper_summary(P); !paper.is_null()) j["paper"] = paper;
    j["acceleration_cap"] = {{"cap_g", P.real("mps.accel_cap")},
                             {"capped_particle_steps", st.capped}};
    if (deposit.used) j["deposit"] = deposit_summary(deposit);
    {
        StabilityRecord sr;
        sr.completed = result.completed;
        sr.retries = retries;
        sr.events = events;
        sr.failed_quantity = failed_quantity;
        sr.has_checkpoint = !checkpoints.empty();
        sr.checkpoint_written = !result.checkpoint_path.empty();
        sr.has_bodies = scene.bodies.count() > 0;
        if (sr.has_checkpoint) {
            sr.checkpoint_time = checkpoints.back().state.time;
            sr.checkpoint_step = checkpoints.back().state.stats.steps;
        }
        sr.dt_scale = solver.dt_scale();
        sr.body_shape_error_over_l0 = body_shape_error_over_l0(scene, P.real("particles.l0"));
        j["stability"] = stability_summary(P, sr);
    }
    j["load"] = load_summary(P, lf, rec.t.size(), contact_surface >= 0 && solver.dem() != nullptr,
                             still_water_load(P, scene));
    for (std::size_t k = 0; k < probes.size(); ++k) {
        const auto& v = probe_values[k];
        j["probes"][probes[k].spec.name] = {{"kind", probes[k].spec.kind},
                                            {"last", v.empty() ? 0.0 : v.back()}};
    }
    for (auto* s : sinks)
        for (auto& o : s->outputs()) outputs.push_back(std::move(o));
    outputs.push_back("summary.json");
    j["outputs"] = outputs;
    j["output_errors"] = sink_errors;
    nlohmann::ordered_json params;
    for (const auto& [k, v] : P.values()) std::visit([&](const auto& x) { params[k] = x; }, v);
    j["parameters"] = params;
    try {
        write_file_atomic((out / "summary.json").string(), j.dump(2) + "\n");
    } catch (const std::exception& e) {
        sink_errors.push_back(e.what());
    }
    result.outputs_ok = sink_errors.empty();
    if (!sink_errors.empty()) {
        std::string m;
        for (const auto& e : sink_errors) m += (m.empty() ? "" : "; ") + e;
        result.message = result.message.empty() ? m : result.message + "; " + m;
    }
    return result;
}

}  // namespace surge::sim
