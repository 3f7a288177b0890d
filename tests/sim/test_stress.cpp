// Stability stress tests (issue "Fast and accurate"; the limits found are in docs/stability.md).
// Each test pushes one knob of a small scene and asserts what must hold at every value: the run
// either completes with bounded error, or the solver stops with an InstabilityError that names
// the quantity that failed and a remedy; never NaN in the state or the outputs, never a hang.
//
// Suites named Stress* are the long sweeps, labelled "stress" (`ctest -L stress`, not in
// ./test.sh); the Stability* suite is the short subset in the default suite (label "sim"):
// checkpoint and restore, on_instability = "stop" / "reduce_dt", PPE non-convergence, and one
// knob pushed past its limit. Each sweep prints one "[stress]" line per value: the numbers in
// docs/stability.md come from these lines.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <numeric>
#include <set>
#include <sstream>

#include "sim/case_file.hpp"
#include "sim/run.hpp"
#include "sim/scene.hpp"
#include "sim/solver.hpp"
#include "tests/sim/run_files.hpp"
#include "tests/sim/test_dir.hpp"

using ::testing::HasSubstr;
using ::testing::Not;

namespace fs = std::filesystem;
using namespace surge::sim;

namespace {

const std::string kCases = std::string(SURGE_SOURCE_DIR) + "/cases/";

// What one run did.
struct Outcome {
    bool completed = false;
    std::string quantity, message;  // of the InstabilityError, when it stopped
    double time = 0;                // simulated time reached [s]
    std::int64_t steps = 0;
    bool finite = true;  // every mobile position, velocity and pressure finite at the end
    double body_min_y = 0, body_max_y = 0;  // lowest / highest body centre [m]
    double body_min_x = 0, body_max_x = 0;  // [m]
    double body_mean_x = 0;                 // [m]
    double body_max_speed = 0;              // [m/s]
    double max_overlap = 0;                 // largest DEM overlap of the run [l0]
    double substeps_mean = 0;               // DEM sub-steps per MPS step
    double wall_s = 0;
};

// The quantities InstabilityError::quantity() may name.
const std::set<std::string> kQuantities = {"non_finite", "displacement", "left_domain", "energy",
                                           "ppe_not_converged"};

// Steps a scene with the solver until t_end or an instability. max_steps guards against a run
// whose adaptive dt collapses (that would be a hang, and fails the test).
Outcome simulate(const Case& c, double t_end, std::int64_t max_steps = 400000) {
    const auto start = std::chrono::steady_clock::now();
    Scene s = build_scene(c);
    Solver sol(s, SolverConfig::from(c.params, 1));
    Outcome o;
    try {
        while (sol.time() < t_end - 1e-12 && sol.stats().steps < max_steps)
            sol.step(t_end - sol.time());
        o.completed = sol.time() >= t_end - 1e-12;
        if (!o.completed) o.message = "step limit reached";
    } catch (const InstabilityError& e) {
        o.quantity = e.quantity();
        o.message = e.what();
    }
    o.time = sol.time();
    o.steps = sol.stats().steps;
    const Particles& P = s.particles;
    for (std::size_t i = 0; i < P.size(); ++i)
        if (is_mobile(P.kind[i]) &&
            (!P.x[i].allFinite() || !P.v[i].allFinite() || !std::isfinite(P.p[i])))
            o.finite = false;
    const RigidBodies& b = s.bodies;
    if (b.count() > 0) {
        o.body_min_y = o.body_min_x = 1e300;
        o.body_max_y = o.body_max_x = -1e300;
        for (std::size_t k = 0; k < b.count(); ++k) {
            o.body_min_y = std::min(o.body_min_y, b.xc[k].y());
            o.body_max_y = std::max(o.body_max_y, b.xc[k].y());
            o.body_min_x = std::min(o.body_min_x, b.xc[k].x());
            o.body_max_x = std::max(o.body_max_x, b.xc[k].x());
            o.body_max_speed = std::max(o.body_max_speed, b.vc[k].norm());
            o.body_mean_x += b.xc[k].x() / b.count();
        }
    }
    if (const DemSubstepper* d = sol.dem()) {
        o.max_overlap = d->stats().max_overlap_ratio;
        o.substeps_mean = o.steps ? double(d->stats().substeps_total) / o.steps : 0.0;
    }
    o.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return o;
}

std::string join(const std::vector<std::string>& sets) {
    std::string s;
    for (const auto& x : sets) s += (s.empty() ? "" : " ") + x;
    return s;
}

void print(const std::vector<std::string>& sets, const Outcome& o, const std::string& extra = "") {
    std::printf("[stress] %-62s %-19s t = %7.4f s, %6lld steps, %6.1f s wall%s%s\n",
                join(sets).c_str(), o.completed ? "completed" : o.quantity.c_str(), o.time,
                static_cast<long long>(o.steps), o.wall_s, extra.empty() ? "" : ", ",
                extra.c_str());
    if (!o.completed) std::printf("[stress]     %s\n", o.message.c_str());
    std::fflush(stdout);
}

// What every run must satisfy, whatever the knob: a finished run has a finite state; a stopped
// one stopped with a diagnostic naming step, time, quantity and remedy.
void expect_sane(const Outcome& o, const std::string& what) {
    if (o.completed) {
        EXPECT_TRUE(o.finite) << what << ": completed with a non-finite state";
        return;
    }
    EXPECT_EQ(kQuantities.count(o.quantity), 1u) << what << ": " << o.message;
    EXPECT_THAT(o.message, HasSubstr("unstable at step")) << what << ": " << o.message;
    EXPECT_THAT(o.message, HasSubstr("Try:")) << what << ": " << o.message;
}

// Bodies that completed a run in the pool are still in it: above the bed (a plus body's centre
// rests at 1.5 l0; 0.5 l0 means a member went through) and inside the end walls.
void expect_bodies_in_pool(const Outcome& o, const Case& c, const std::string& what) {
    if (!o.completed) return;
    const double l0 = c.params.real("particles.l0"), L = c.params.real("flume.length");
    EXPECT_GT(o.body_min_y, 0.5 * l0) << what;
    EXPECT_GT(o.body_min_x, 0.0) << what;
    EXPECT_LT(o.body_max_x, L) << what;
}

// Prints one line for a run of the bodies scene and checks it.
void check_bodies_run(const std::vector<std::string>& sets, const Case& c, const Outcome& o) {
    char extra[96];
    std::snprintf(extra, sizeof extra, "overlap %.3f l0, v %.3f m/s, lowest centre %.2f l0",
                  o.max_overlap, o.body_max_speed, o.body_min_y / c.params.real("particles.l0"));
    print(sets, o, extra);
    expect_sane(o, join(sets));
    expect_bodies_in_pool(o, c, join(sets));
}

// ---- CSV files of a run (read with tests/sim/run_files.hpp)

using surge::test::read_csv;
using surge::test::read_json;

// The outcome docs/stability.md records for a value away from its limit: completed, or stopped
// on `quantity`. Values near a limit (marked borderline there) are not asserted.
void expect_outcome(const Outcome& o, const std::string& quantity, const std::string& what) {
    if (quantity.empty()) {
        EXPECT_TRUE(o.completed) << what << ": " << o.message;
    } else {
        EXPECT_FALSE(o.completed) << what << ": expected a stop on " << quantity;
        EXPECT_EQ(o.quantity, quantity) << what << ": " << o.message;
    }
}

fs::path out_dir(const std::string& name) { return surge::test::test_dir(name); }

// Records the index and time of every frame the run sends, and keeps the first and the last.
class FrameLog : public FrameSink {
public:
    std::vector<int> index;
    std::vector<double> time;
    std::shared_ptr<const Frame> first, last;
    std::string name() const override { return "frame-log"; }
    void begin(const SceneInfo&) override {}
    void consume(std::shared_ptr<const Frame> f) override {
        index.push_back(f->index);
        time.push_back(f->time);
        if (!first) first = f;
        last = f;
    }
    bool finish(const RunRecord&) override { return true; }
};

// Times in column 0 strictly increase, and every value is finite.
void expect_clean_series(const std::vector<std::vector<double>>& rows, const std::string& what) {
    ASSERT_FALSE(rows.empty()) << what;
    for (std::size_t i = 0; i < rows.size(); ++i) {
        for (double v : rows[i]) EXPECT_TRUE(std::isfinite(v)) << what << " row " << i;
        if (i > 0) {
            EXPECT_GT(rows[i][0], rows[i - 1][0]) << what << ": times not increasing at row " << i;
        }
    }
}

// RMS of the dam-break front Z = x / a against Martin & Moyce (1952) at their times T, over the
// reference points the run reached (as in Validation.DamBreakFrontAgainstMartinMoyce).
double dam_break_front_rms(const Case& c, const fs::path& out) {
    const auto ref = read_csv(kCases + "dam_break/reference/martin_moyce_1952.csv", nullptr);
    const auto front = read_csv(out / "probes.csv", nullptr);
    const double a = c.fluid[0].x1, g = c.params.real("physics.gravity");
    double se = 0;
    int n = 0;
    for (const auto& rr : ref) {
        const double t = rr[0] / std::sqrt(2 * g / a);
        std::size_t k = 1;
        while (k < front.size() && front[k][0] < t) ++k;
        if (k >= front.size()) break;
        const double f = (t - front[k - 1][0]) / (front[k][0] - front[k - 1][0]);
        const double z = (front[k - 1][1] + f * (front[k][1] - front[k - 1][1])) / a;
        se += (z - rr[1]) * (z - rr[1]);
        ++n;
    }
    return n ? std::sqrt(se / n) : NAN;
}

// Mean height of the highest fluid particle in each lattice column with x in [x0, x1].
double surface_height(const Frame& f, double l0, double x0, double x1) {
    std::map<long, double> top;
    for (std::size_t i = 0; i < f.x.size(); ++i) {
        if (f.kind[i] != Kind::Fluid || f.x[i].x() < x0 || f.x[i].x() > x1) continue;
        const long col = std::lround(f.x[i].x() / l0);
        top[col] = top.count(col) ? std::max(top[col], f.x[i].y()) : f.x[i].y();
    }
    double s = 0;
    for (const auto& [col, y] : top) s += y;
    return top.empty() ? NAN : s / top.size();
}

// Mean and standard deviation of column `col` over rows with t in [t0, t1).
std::pair<double, double> window_stats(const std::vector<std::vector<double>>& rows, int col,
                                       double t0, double t1) {
    std::vector<double> v;
    for (const auto& r : rows)
        if (r[0] >= t0 && r[0] < t1) v.push_back(r[col]);
    if (v.empty()) return {NAN, NAN};
    const double mean = std::accumulate(v.begin(), v.end(), 0.0) / v.size();
    double var = 0;
    for (double x : v) var += (x - mean) * (x - mean);
    return {mean, std::sqrt(var / v.size())};
}

// The stress scene with bodies (cases/stress/bodies_tank) and its variants.
const std::string kTank = "stress/bodies_tank";
// Bodies released above the water surface (0.14 m): their lowest start is `height` above it.
std::vector<std::string> dropped_from(double height) {
    const double y0 = 0.14 + height;
    std::ostringstream a, b, h;
    a << "bodies.region_y0=" << y0;
    b << "bodies.region_y1=" << y0 + 0.06;
    h << "flume.height=" << std::max(1.0, y0 + 0.6);  // walls high enough for the splash
    return {h.str(), a.str(), b.str()};
}

}  // namespace

// =============================================================================================
// Default suite: checkpoints, the two on_instability modes, PPE non-convergence.

// A run restored from a snapshot takes exactly the steps the original took: particles, bodies
// and the DEM contact history (bodies resting on the bed and on each other, shear springs
// loaded) all come back.
TEST(Stability, RestoredSnapshotRepeatsTheSameSteps) {
    const Case c = load_case(kCases + kTank, {"bodies.count=14"});
    Scene s = build_scene(c);
    Solver sol(s, SolverConfig::from(c.params, 1));
    while (sol.time() < 0.3) sol.step(0.3 - sol.time());  // bodies sinking, some in contact
    // The snapshot must hold a contact history for the replay to test it.
    ASSERT_NE(sol.dem(), nullptr);
    ASSERT_GT(sol.dem()->stats().contacts_last, 0) << "no contact at the snapshot";
    const SolverSnapshot snap = sol.snapshot();
    for (int k = 0; k < 40; ++k) sol.step(1.0);
    const Particles first = s.particles;
    const RigidBodies bodies_first = s.bodies;
    const double t_first = sol.time();
    const std::int64_t steps_first = sol.stats().steps;
    const std::int64_t contacts_first = sol.dem()->stats().contacts_last;
    EXPECT_GT(contacts_first, 0);

    sol.restore(snap);
    EXPECT_EQ(sol.time(), snap.time);
    for (int k = 0; k < 40; ++k) sol.step(1.0);
    EXPECT_EQ(sol.time(), t_first);
    EXPECT_EQ(sol.stats().steps, steps_first);
    ASSERT_EQ(s.particles.size(), first.size());
    std::size_t differ = 0;
    for (std::size_t i = 0; i < first.size(); ++i)
        if (s.particles.x[i] != first.x[i] || s.particles.v[i] != first.v[i] ||
            s.particles.p[i] != first.p[i])
            ++differ;
    EXPECT_EQ(differ, 0u) << "particles whose state differs after the replay";
    for (std::size_t b = 0; b < bodies_first.count(); ++b) {
        EXPECT_EQ(s.bodies.xc[b], bodies_first.xc[b]) << "body " << b;
        EXPECT_EQ(s.bodies.vc[b], bodies_first.vc[b]) << "body " << b;
        EXPECT_EQ(s.bodies.angle[b], bodies_first.angle[b]) << "body " << b;
        EXPECT_EQ(s.bodies.omega[b], bodies_first.omega[b]) << "body " << b;
    }
    EXPECT_EQ(sol.dem()->stats().contacts_last, contacts_first);
    // The time-step scale is not part of the state: it stays as set.
    sol.scale_dt(0.5);
    sol.restore(snap);
    EXPECT_EQ(sol.dt_scale(), 0.5);
    EXPECT_THROW(sol.scale_dt(0.0), std::invalid_argument);
}

// The mixed source's PND term stiffens as gamma / dt^2: the still tank at l0 = 10 mm with a fixed
// dt = 1e-5 s (100 times below its dt_max) with gamma at every step loads its wall with noise
// (measured -18 % on average, swinging 10-22 N) and exits 0. Held to the stiffness of
// mps.mixed_max_speed (20 m/s: here a weight of 4e-4 at every step), the load is the still
// water's, 0.5 rho g H^2 w = 19.62 N, within 5 % (measured -3.3 %) and steady.
TEST(Stability, ASmallTimeStepLeavesTheMixedSourcesPressureWhole) {
    const double still = 0.5 * 1000.0 * 9.81 * 0.2 * 0.2 * 0.1;
    auto run = [&](const std::string& cap, nlohmann::json& summary) {
        const Case c =
            load_case(kCases + "hydrostatic", {"particles.l0=0.01", "time.dt_mode=fixed",
                                               "time.dt=1e-5", "mps.mixed_max_speed=" + cap});
        const fs::path out = out_dir("small_dt_" + cap);
        RunOptions o;
        o.out_dir = out.string();
        o.end_time = 0.2;
        const RunResult r = run_case(c, o, {});
        EXPECT_TRUE(r.completed) << r.message;
        summary = read_json(out / "summary.json");
        return window_stats(read_csv(out / "load.csv", nullptr), 1, 0.1, 0.21);
    };
    nlohmann::json held, free;
    const auto [mean, sd] = run("20", held);
    const auto [mean0, sd0] = run("0", free);
    std::printf(
        "[small dt] wall load, second half: held %.2f N (sd %.3f), gamma at every step "
        "%.2f N (sd %.2f); still water %.2f N\n",
        mean, sd, mean0, sd0, still);
    EXPECT_NEAR(mean / still, 1.0, 0.05);
    EXPECT_LT(sd / mean, 0.02);
    EXPECT_EQ(held["solver"]["pnd_term_lowered_steps"], held["steps"]);
    EXPECT_NEAR(held["solver"]["pnd_weight_min"].get<double>(), std::pow(20 * 1e-5 / 0.01, 2),
                1e-12);
    // Without the hold the noise the stability tests look for, with exit 0.
    EXPECT_GT(sd0 / mean0, 0.05) << "gamma at every step no longer fails here: the test needs "
                                    "a smaller dt";
    EXPECT_EQ(free["solver"]["pnd_term_lowered_steps"], 0);
}

// The dam break at a fixed dt = 2 ms (4 times the case's dt_max) throws a particle more than a
// diameter in one step (docs/stability.md: at 0.048 s); the diagnostic names it and the
// remedy. It is the scheme's failure, not a flow that fast: water falling freely from rest
// reaches l0 / dt only at t = l0 / (g dt) = 0.091 s, and the run must stop before that.
TEST(Stability, DamBreakAtTooLargeFixedDtStopsOnDisplacement) {
    const std::vector<std::string> sets = {"time.dt_mode=fixed", "time.dt=2e-3"};
    const Case c = load_case(kCases + "dam_break", sets);
    const Outcome o = simulate(c, 0.2);
    print(sets, o);
    ASSERT_FALSE(o.completed);
    EXPECT_EQ(o.quantity, "displacement");
    const double l0 = c.params.real("particles.l0"), g = c.params.real("physics.gravity");
    EXPECT_LT(o.time, l0 / (g * 2e-3));
    EXPECT_THAT(o.message, HasSubstr("stability.max_step_displacement"));
    EXPECT_THAT(o.message, HasSubstr("time.dt in fixed mode"));
    expect_sane(o, "dt = 2e-3");
}

// CG capped at 2 iterations never converges on the hydrostatic tank: after
// stability.ppe_not_converged_steps (5) such steps in a row the run stops, naming the PPE;
// with the limit at 0 the failures are only counted.
TEST(Stability, PpeThatDoesNotConvergeStopsTheRun) {
    const Case c = load_case(kCases + "hydrostatic", {"ppe.max_iterations=2"});
    const Outcome o = simulate(c, 0.05);
    ASSERT_FALSE(o.completed);
    EXPECT_EQ(o.quantity, "ppe_not_converged") << o.message;
    EXPECT_EQ(o.steps, 4) << "stopped at the 5th consecutive failure";
    EXPECT_THAT(o.message, HasSubstr("ppe.max_iterations = 2"));

    const Case counted = load_case(kCases + "hydrostatic",
                                   {"ppe.max_iterations=2", "stability.ppe_not_converged_steps=0"});
    Scene s = build_scene(counted);
    Solver sol(s, SolverConfig::from(counted.params, 1));
    try {
        for (int k = 0; k < 8; ++k) sol.step(1.0);
    } catch (const InstabilityError& e) {
        EXPECT_NE(e.quantity(), "ppe_not_converged") << e.what();
    }
    EXPECT_GE(sol.stats().ppe_not_converged, 5);
}

// A position, velocity or pressure that is not finite stops the run at the end of that step,
// naming "non_finite" and a particle, before the next step builds its lists from it. The NaN is
// put into one fluid particle's velocity of the hydrostatic tank.
TEST(Stability, NonFiniteStateStopsTheRunNamingAParticle) {
    const Case c = load_case(kCases + "hydrostatic");
    Scene s = build_scene(c);
    Solver sol(s, SolverConfig::from(c.params, 1));
    for (int k = 0; k < 5; ++k) sol.step(1.0);
    const std::int64_t steps = sol.stats().steps;
    std::uint32_t victim = 0;
    while (s.particles.kind[victim] != Kind::Fluid) ++victim;
    victim += 800;  // in the bulk
    ASSERT_EQ(s.particles.kind[victim], Kind::Fluid);
    s.particles.v[victim].x() = std::numeric_limits<double>::quiet_NaN();
    try {
        sol.step(1.0);
        FAIL() << "a NaN velocity did not stop the run";
    } catch (const InstabilityError& e) {
        EXPECT_EQ(e.quantity(), "non_finite") << e.what();
        EXPECT_EQ(e.step(), steps + 1);
        const std::string m = e.what();
        EXPECT_THAT(m, HasSubstr("particle "));
        EXPECT_THAT(m, HasSubstr("not finite"));
        EXPECT_THAT(m, HasSubstr("Try: "));
    }
}

// A particle beyond the domain (the scene's bounding box, with 4 l0 of margin and room for
// splashes above) stops the run with "left_domain", even when it got there slowly: one fluid
// particle of the hydrostatic tank is put 30 tank heights above the water, where it falls
// freely within one step's displacement limit.
TEST(Stability, AParticleOutsideTheDomainStopsTheRun) {
    const Case c = load_case(kCases + "hydrostatic");
    Scene s = build_scene(c);
    Solver sol(s, SolverConfig::from(c.params, 1));
    for (int k = 0; k < 5; ++k) sol.step(1.0);
    std::uint32_t victim = 0;
    while (s.particles.kind[victim] != Kind::Fluid) ++victim;
    const double height = s.info.domain_max.y() - s.info.domain_min.y();
    s.particles.x[victim] = Vec(0.1, s.info.domain_max.y() + 30.0 * height);
    s.particles.v[victim] = Vec::Zero();
    try {
        sol.step(1.0);
        FAIL() << "a particle far above the domain did not stop the run";
    } catch (const InstabilityError& e) {
        EXPECT_EQ(e.quantity(), "left_domain") << e.what();
        const std::string m = e.what();
        EXPECT_THAT(m, HasSubstr("particle " + std::to_string(victim) + " (fluid)"));
        EXPECT_THAT(m, HasSubstr("left the domain"));
    }
}

// on_instability = "stop": exit status unstable, outputs up to the instability, and the last
// checkpoint (the state at the last output frame) in checkpoint/last.csv, named in summary.json.
TEST(Stability, StopWritesOutputsSoFarAndTheLastCheckpoint) {
    const Case c = load_case(kCases + "dam_break", {"time.dt_mode=fixed", "time.dt=1e-3"});
    const fs::path out = out_dir("stop");
    RunOptions o;
    o.out_dir = out.string();
    const RunResult r = run_case(c, o, {});
    ASSERT_FALSE(r.completed);
    EXPECT_THAT(r.message, HasSubstr("unstable at step"));
    ASSERT_EQ(r.checkpoint_path, (out / "checkpoint" / "last.csv").string());
    ASSERT_TRUE(fs::exists(r.checkpoint_path));

    const auto j = read_json(out / "summary.json");
    EXPECT_EQ(j["status"], "unstable");
    const auto& st = j["stability"];
    EXPECT_EQ(st["outcome"], "stopped");
    EXPECT_EQ(st["quantity"], "displacement");
    EXPECT_EQ(st["checkpoint"]["file"], "checkpoint/last.csv");
    const double t_checkpoint = st["checkpoint"]["time_s"];
    const double t_stop = j["simulated_time_s"];
    EXPECT_LE(t_checkpoint, t_stop);
    EXPECT_GT(t_checkpoint, t_stop - 2 * c.params.real("output.interval"));
    ASSERT_EQ(st["events"].size(), 1u);

    // The checkpoint has every particle, finite.
    std::ifstream f(r.checkpoint_path);
    std::string line;
    std::getline(f, line);
    EXPECT_EQ(line, "id,kind,body,x_m,y_m,vx_m_s,vy_m_s,p_Pa");
    std::size_t rows = 0;
    while (std::getline(f, line)) {
        ++rows;
        EXPECT_THAT(line, Not(HasSubstr("nan")));
    }
    EXPECT_EQ(rows, static_cast<std::size_t>(j["particles"]["total"]));
    const auto load = read_csv(out / "load.csv", nullptr);
    expect_clean_series(load, "load.csv");
    EXPECT_LE(load.back()[0], t_stop + 1e-12);

    // A later run in the same folder that completes removes the stale checkpoint.
    const Case ok = load_case(kCases + "dam_break", {"time.end=0.01"});
    ASSERT_TRUE(run_case(ok, o, {}).completed);
    EXPECT_FALSE(fs::exists(out / "checkpoint"));
}

// on_instability = "reduce_dt": the same run goes back to a checkpoint with half the time step
// as often as needed (measured: twice, dt x 0.25) and completes; the records and frames have no
// duplicated or out-of-order times, and summary.json lists each retry.
TEST(Stability, ReduceDtRetriesFromTheCheckpointAndCompletes) {
    const Case c =
        load_case(kCases + "dam_break", {"time.dt_mode=fixed", "time.dt=1e-3",
                                         "stability.on_instability=reduce_dt", "time.end=0.12"});
    const fs::path out = out_dir("reduce_dt");
    RunOptions o;
    o.out_dir = out.string();
    FrameLog frames;
    const RunResult r = run_case(c, o, {&frames});
    ASSERT_TRUE(r.completed) << r.message;
    EXPECT_GE(r.retries, 1);
    EXPECT_EQ(r.dt_scale, std::pow(0.5, r.retries));
    EXPECT_FALSE(fs::exists(out / "checkpoint"));

    const auto j = read_json(out / "summary.json");
    EXPECT_EQ(j["status"], "completed");
    const auto& st = j["stability"];
    EXPECT_EQ(st["on_instability"], "reduce_dt");
    EXPECT_EQ(st["outcome"], "completed_after_retries");
    ASSERT_EQ(st["retries"].size(), static_cast<std::size_t>(r.retries));
    double scale = 1;
    for (const auto& retry : st["retries"]) {
        scale *= 0.5;
        EXPECT_EQ(retry["dt_scale"], scale);
        EXPECT_LT(retry["restart_time_s"].get<double>(), retry["time_s"].get<double>());
        EXPECT_GT(retry["steps_discarded"].get<int>(), 0);
        EXPECT_TRUE(kQuantities.count(retry["quantity"].get<std::string>())) << retry;
    }
    EXPECT_EQ(st["events"].size(), st["retries"].size());
    EXPECT_NEAR(j["simulated_time_s"].get<double>(), 0.12, 1e-9);

    // No duplicated or out-of-order times, one row per sample interval.
    const auto load = read_csv(out / "load.csv", nullptr);
    const auto probes = read_csv(out / "probes.csv", nullptr);
    expect_clean_series(load, "load.csv");
    expect_clean_series(probes, "probes.csv");
    const double ds = c.params.real("probes.interval");
    EXPECT_EQ(load.size(), static_cast<std::size_t>(std::lround(0.12 / ds)) + 1);
    EXPECT_EQ(probes.size(), load.size());
    for (std::size_t i = 0; i < load.size(); ++i) EXPECT_NEAR(load[i][0], i * ds, 1e-9);
    // Frames: each index once, in order, at increasing times.
    ASSERT_FALSE(frames.index.empty());
    for (std::size_t k = 0; k < frames.index.size(); ++k) {
        EXPECT_EQ(frames.index[k], static_cast<int>(k));
        if (k > 0) {
            EXPECT_GT(frames.time[k], frames.time[k - 1]);
        }
    }
}

// max_retries = 0 with reduce_dt behaves as "stop".
TEST(Stability, ReduceDtWithoutRetriesLeftStops) {
    const Case c = load_case(kCases + "dam_break",
                             {"time.dt_mode=fixed", "time.dt=2e-3",
                              "stability.on_instability=reduce_dt", "stability.max_retries=0"});
    const fs::path out = out_dir("no_retries");
    RunOptions o;
    o.out_dir = out.string();
    const RunResult r = run_case(c, o, {});
    EXPECT_FALSE(r.completed);
    EXPECT_EQ(r.retries, 0);
    EXPECT_TRUE(fs::exists(out / "checkpoint" / "last.csv"));
    EXPECT_EQ(read_json(out / "summary.json")["stability"]["outcome"], "stopped");
}

// =============================================================================================
// Stress sweeps (label "stress").

// Courant number up to 1 in the dam break, with the case's dt_max (5e-4 s) and with dt_max
// raised to 2e-3 s so that the Courant number governs: runs that complete keep the front within
// a bounded RMS of Martin & Moyce.
TEST(StressTime, CourantNumberUpToOne) {
    struct Run {
        const char* courant;
        const char* dt_max;
        const char* expect;  // docs/stability.md: "" completes, a quantity, or "?" borderline
    };
    for (const Run run :
         {Run{"0.2", "5e-4", ""}, Run{"0.5", "5e-4", ""}, Run{"1.0", "5e-4", ""},
          Run{"0.1", "2e-3", ""}, Run{"0.2", "2e-3", ""}, Run{"0.3", "2e-3", ""},
          Run{"0.4", "2e-3", "?"}, Run{"0.6", "2e-3", ""}, Run{"1.0", "2e-3", "displacement"}}) {
        const std::vector<std::string> sets = {std::string("time.courant=") + run.courant,
                                               std::string("time.dt_max=") + run.dt_max};
        const Case c = load_case(kCases + "dam_break", sets);
        const fs::path out = out_dir(std::string("courant_") + run.courant + "_" + run.dt_max);
        RunOptions o;
        o.out_dir = out.string();
        const auto start = std::chrono::steady_clock::now();
        const RunResult r = run_case(c, o, {});
        Outcome oc;
        oc.completed = r.completed;
        oc.message = r.message;
        const auto j = read_json(out / "summary.json");
        oc.time = j["simulated_time_s"];
        oc.steps = j["steps"];
        if (!r.completed) oc.quantity = j["stability"]["quantity"];
        oc.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        const double rms = dam_break_front_rms(c, out);
        char extra[64];
        std::snprintf(extra, sizeof extra, "front RMS %.3f", rms);
        print(sets, oc, extra);
        expect_sane(oc, join(sets));
        expect_clean_series(read_csv(out / "load.csv", nullptr), "load.csv");
        if (r.completed) {
            EXPECT_LT(rms, 0.5) << join(sets);
        }
        if (std::string(run.expect) != "?") expect_outcome(oc, run.expect, join(sets));
    }
}

// A fixed dt too large: the dam break (case dt_max 5e-4 s) and the hydrostatic tank.
TEST(StressTime, FixedDtTooLarge) {
    for (const char* dt : {"2.5e-4", "5e-4", "1e-3", "2e-3"}) {
        const std::vector<std::string> sets = {"time.dt_mode=fixed", std::string("time.dt=") + dt};
        const Case c = load_case(kCases + "dam_break", sets);
        const Outcome o = simulate(c, c.params.real("time.end"));
        print(sets, o, "dam_break");
        expect_sane(o, dt);
        const double v = std::stod(dt);
        expect_outcome(o, v < 1e-3 ? "" : "displacement", "dam break, " + join(sets));
    }
    for (const char* dt : {"1e-3", "2e-3", "4e-3", "8e-3"}) {
        const std::vector<std::string> sets = {"time.dt_mode=fixed", std::string("time.dt=") + dt};
        const Case c = load_case(kCases + "hydrostatic", sets);
        const Outcome o = simulate(c, 1.0);
        print(sets, o, "hydrostatic");
        expect_sane(o, dt);
        // 4 ms is borderline (docs/stability.md): it broke at 0.70 s and at 0.34 s with
        // earlier code and completes the 1 s since the PPE's coarse level changed (2026-12-24),
        // a change of rounding alone; it is printed, not asserted.
        if (std::string(dt) == "4e-3") continue;
        const double v = std::stod(dt);
        expect_outcome(o, v < 4e-3 ? "" : "displacement", "hydrostatic, " + join(sets));
    }
}

// DEM springs from 1 N/mm (paper) to 1000 N/mm, body-body and bed, with the adaptive sub-steps
// and the paper's fixed 100: bodies settle on the bed without going through it.
TEST(StressDem, SpringsUpTo1000NPerMmFixedAndAdaptiveSubsteps) {
    for (const char* mode : {"adaptive", "fixed"})
        for (const char* k : {"1e3", "1e4", "1e5", "1e6"}) {
            const std::vector<std::string> sets = {
                std::string("dem.substep_mode=") + mode, std::string("dem.k_n=") + k,
                std::string("dem.k_s=") + k, std::string("floor.k=") + k};
            const Case c = load_case(kCases + kTank, sets);
            const Outcome o = simulate(c, 1.0);
            char extra[96];
            std::snprintf(extra, sizeof extra, "%.0f sub-steps/step, overlap %.3f l0, v %.3f m/s",
                          o.substeps_mean, o.max_overlap, o.body_max_speed);
            print(sets, o, extra);
            expect_sane(o, join(sets));
            expect_bodies_in_pool(o, c, join(sets));
            EXPECT_TRUE(o.completed) << join(sets) << ": " << o.message;
            if (o.completed) {
                EXPECT_LT(o.max_overlap, 0.5) << join(sets);
            }
        }
}

// Too few fixed sub-steps for a stiff spring: at k = 1000 N/mm the body-body contact's period
// is t_c = pi sqrt(m_eff / k) = 0.37 ms; symplectic Euler needs h < 2 / omega = 0.24 ms.
TEST(StressDem, FixedSubstepsTooFewForStiffSprings) {
    for (const char* n : {"100", "10", "5", "4", "3", "2", "1"}) {
        const std::vector<std::string> sets = {"dem.substep_mode=fixed",
                                               std::string("dem.fixed_substeps=") + n,
                                               "dem.k_n=1e6", "dem.k_s=1e6", "floor.k=1e6"};
        const Case c = load_case(kCases + kTank, sets);
        const Outcome o = simulate(c, 1.0);
        check_bodies_run(sets, c, o);
        // 100, 10 and 5 complete, 1 stops (a body's particle thrown more than l0 in a step,
        // or the energy check first); 4, 3 and 2 are borderline (2 stopped on energy here and
        // completed through the CLI, whose steps land on sample times: docs/stability.md).
        const int substeps = std::stoi(n);
        if (substeps >= 5) expect_outcome(o, "", join(sets));
        if (substeps == 1) {
            EXPECT_FALSE(o.completed) << join(sets);
            EXPECT_TRUE(o.quantity == "displacement" || o.quantity == "energy")
                << join(sets) << ": " << o.quantity;
        }
        // The remedy names the sub-steps, judged by the longest step so far (the step where
        // the check fires may be one cut short to land on a sample time).
        if (substeps <= 2 && !o.completed) {
            EXPECT_THAT(o.message, HasSubstr("more DEM sub-steps"));
        }
    }
}

// Restitution close to 0 and 1, body-body and bed, bodies dropped 0.2 m into the water so that
// they hit the bed and each other at speed (without the acceleration cap, which with a drop
// from 0.2 m trips the energy check at the water entry; see DroppedFromHeightIntoWater).
TEST(StressDem, RestitutionNearZeroAndOne) {
    for (const char* e : {"0.01", "0.2", "0.9", "1.0"}) {
        std::vector<std::string> sets = dropped_from(0.2);
        sets.push_back("mps.accel_cap=0");
        sets.push_back(std::string("dem.restitution=") + e);
        sets.push_back(std::string("floor.restitution=") + e);
        const Case c = load_case(kCases + kTank, sets);
        const Outcome o = simulate(c, 1.5);
        check_bodies_run(sets, c, o);
        expect_outcome(o, "", join(sets));
    }
}

// Bed friction from 0 to 10 (paper 10) and beyond, bodies generated on the bed of the paper's
// 8-degree slope (they slide for mu < tan 8 deg = 0.14).
TEST(StressDem, FloorFrictionZeroToTen) {
    for (const char* mu : {"0", "0.1", "1", "10", "100"}) {
        const std::vector<std::string> sets = {"physics.slope_deg=8", "bodies.region_y0=0.003",
                                               "bodies.region_y1=0.035",
                                               std::string("floor.mu=") + mu};
        const Case c = load_case(kCases + kTank, sets);
        const Outcome o = simulate(c, 1.5);
        char extra[96];
        std::snprintf(extra, sizeof extra, "bodies x %.3f..%.3f m, mean %.3f m, v %.3f m/s",
                      o.body_min_x, o.body_max_x, o.body_mean_x, o.body_max_speed);
        print(sets, o, extra);
        expect_sane(o, join(sets));
        expect_bodies_in_pool(o, c, join(sets));
        expect_outcome(o, "", join(sets));
    }
}

// The paper's 10 G acceleration cap switched off: settling bodies, and bodies hitting the
// water from up to 2 m.
TEST(StressBodies, AccelerationCapOff) {
    for (double h : {-1.0, 0.2, 0.5, 2.0}) {
        std::vector<std::string> sets = {"mps.accel_cap=0"};
        if (h > 0)
            for (const auto& s : dropped_from(h)) sets.push_back(s);
        const Case c = load_case(kCases + kTank, sets);
        const Outcome o = simulate(c, h > 0 ? 0.6 + std::sqrt(2 * h / 9.81) : 1.0);
        check_bodies_run(sets, c, o);
        expect_outcome(o, "", join(sets));
    }
}

// Bodies dropped from height h into the water (entry speed sqrt(2 g h), 0.6 to 6.3 m/s) with
// the paper's 10 G acceleration cap.
TEST(StressBodies, DroppedFromHeightIntoWater) {
    for (double h : {0.02, 0.05, 0.1, 0.15, 0.2, 0.5, 2.0}) {
        const std::vector<std::string> sets = dropped_from(h);
        const Case c = load_case(kCases + kTank, sets);
        const Outcome o = simulate(c, 0.6 + std::sqrt(2 * h / 9.81));
        check_bodies_run(sets, c, o);
        // Up to 0.15 m the run completes; from 0.2 m the 10 G cap holds the bodies back at
        // the entry and the splash gains energy (docs/stability.md).
        expect_outcome(o, h <= 0.15 ? "" : "energy", join(sets));
    }
}

// Dense packing: more and more bodies generated in the case's region (it holds about 36), then
// in the whole pool (about 58), up to what fits.
TEST(StressBodies, DensePacking) {
    const std::vector<std::string> pool = {"bodies.region_x0=0.01", "bodies.region_x1=0.41",
                                           "bodies.region_y0=0.005", "bodies.region_y1=0.135"};
    for (int n : {10, 20, 30, 36, 45, 55, 60}) {
        std::vector<std::string> sets = {"bodies.count=" + std::to_string(n)};
        if (n > 36) sets.insert(sets.end(), pool.begin(), pool.end());
        Case c;
        try {
            c = load_case(kCases + kTank, sets);
            build_scene(c);
        } catch (const CaseError& e) {
            std::printf("[stress] %-62s does not fit: %s\n", join(sets).c_str(), e.what());
            EXPECT_THAT(std::string(e.what()), HasSubstr("bodies.count"));
            continue;
        }
        const Outcome o = simulate(c, 1.0);
        check_bodies_run(sets, c, o);
        expect_outcome(o, "", join(sets));
    }
}

// Very coarse and very fine particles in the hydrostatic tank (H = 0.2 m: 10 to 80 particles
// deep; 5 deep is refused by the case check): bottom pressure over the second second against
// rho g (H - y). At l0 = 2.5 mm the case's dt_max = 1 ms is too long: the run completes, no
// check fires, but the pressure is noise (measured scatter ~100 %, mean -11 %); it is printed,
// not asserted (a limit the stability checks do not see; docs/stability.md). With dt_max
// scaled with l0 (0.5 ms) it is as good as at 5 mm.
TEST(StressResolution, VeryCoarseAndVeryFineL0) {
    try {
        load_case(kCases + "hydrostatic", {"particles.l0=0.04"});
        ADD_FAILURE() << "l0 = 0.04 m (a fifth of the tank) was accepted";
    } catch (const CaseError& e) {
        std::printf("[stress] particles.l0=0.04 refused: %s\n", e.what());
        EXPECT_THAT(std::string(e.what()), HasSubstr("particles.l0")) << e.what();
    }
    struct Run {
        const char* l0;
        const char* dt_max;  // "" = the case's 1e-3 s
    };
    // Each within 10 % of rho g h with a scatter under 5 % (measured 2026-12-25: -2.6 % / 3.8 %
    // at 0.02 m, -1.3 / 1.7 % at 0.01, +0.75 / 1.1 % at 0.0025 with the case's dt_max 1e-3 s,
    // +0.60 / 1.4 % with 5e-4 s). At 0.0025 m and 1e-3 s the first builds' pressure was noise
    // (scatter 33-105 %, the mean -11 %), which no check caught then: docs/stability.md.
    for (const Run run : {Run{"0.02", ""}, Run{"0.01", ""}, Run{"0.005", ""}, Run{"0.0025", ""},
                          Run{"0.0025", "5e-4"}}) {
        std::vector<std::string> sets = {std::string("particles.l0=") + run.l0};
        if (*run.dt_max) sets.push_back(std::string("time.dt_max=") + run.dt_max);
        const Case c = load_case(kCases + "hydrostatic", sets);
        const fs::path out = out_dir(std::string("l0_") + run.l0 + "_" + run.dt_max);
        RunOptions o;
        o.out_dir = out.string();
        const auto start = std::chrono::steady_clock::now();
        const RunResult r = run_case(c, o, {});
        const auto j = read_json(out / "summary.json");
        Outcome oc;
        oc.completed = r.completed;
        oc.message = r.message;
        oc.time = j["simulated_time_s"];
        oc.steps = j["steps"];
        if (!r.completed) oc.quantity = j["stability"]["quantity"];
        oc.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        const auto probes = read_csv(out / "probes.csv", nullptr);
        const auto [mean, sd] = window_stats(probes, 1, 1.0, 2.1);
        const double expected = 1000.0 * 9.81 * (0.2 - 0.02);
        char extra[96];
        std::snprintf(extra, sizeof extra, "p_bottom %+.2f %%, scatter %.1f %%",
                      100 * (mean / expected - 1), 100 * sd / mean);
        print(sets, oc, extra);
        expect_sane(oc, join(sets));
        expect_clean_series(probes, "probes.csv");
        EXPECT_TRUE(r.completed) << join(sets) << ": " << r.message;
        EXPECT_NEAR(mean / expected, 1.0, 0.10) << join(sets);
        EXPECT_LT(sd / mean, 0.05) << join(sets) << ": the bottom pressure's scatter";
    }
}

// The hydrostatic tank for 60 s: no drift of the mean bottom pressure or the wall load between
// the first 10 s (after the 2 s start-up the validation test also leaves out) and the last 10 s,
// and no growth of their noise; the free surface stays within half a particle of where it was.
TEST(StressHydrostatic, SixtySecondsWithoutDriftOrNoiseGrowth) {
    const std::vector<std::string> sets = {"time.end=60", "output.interval=0.5"};
    const Case c = load_case(kCases + "hydrostatic", sets);
    const fs::path out = out_dir("hydrostatic_60s");
    RunOptions o;
    o.out_dir = out.string();
    const auto start = std::chrono::steady_clock::now();
    FrameLog frames;
    const RunResult r = run_case(c, o, {&frames});
    ASSERT_TRUE(r.completed) << r.message;
    const double l0 = c.params.real("particles.l0");
    const double surface0 = surface_height(*frames.first, l0, 0.04, 0.16);
    const double surface1 = surface_height(*frames.last, l0, 0.04, 0.16);
    std::printf("[stress] hydrostatic 60 s: free surface %.5f -> %.5f m (%+.2f l0)\n", surface0,
                surface1, (surface1 - surface0) / l0);
    EXPECT_LT(std::abs(surface1 - surface0), 0.5 * l0) << "free surface drift";
    const auto probes = read_csv(out / "probes.csv", nullptr);
    const auto load = read_csv(out / "load.csv", nullptr);
    expect_clean_series(probes, "probes.csv");
    const auto [p0, s0] = window_stats(probes, 1, 2.0, 12.0);
    const auto [p1, s1] = window_stats(probes, 1, 50.0, 60.1);
    const auto [load0, load0_sd] = window_stats(load, 1, 2.0, 12.0);
    const auto [load1, load1_sd] = window_stats(load, 1, 50.0, 60.1);
    const double expected = 1000.0 * 9.81 * (0.2 - 0.02);
    std::printf(
        "[stress] hydrostatic 60 s (%.0f s wall): bottom p %.1f -> %.1f Pa (%+.2f %%, "
        "rho g h %.1f), std %.1f -> %.1f Pa; wall load %.3f -> %.3f N (%+.2f %%), std "
        "%.3f -> %.3f N\n",
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), p0, p1,
        100 * (p1 / p0 - 1), expected, s0, s1, load0, load1, 100 * (load1 / load0 - 1), load0_sd,
        load1_sd);
    EXPECT_NEAR(p1 / p0, 1.0, 0.01) << "bottom pressure drift";
    EXPECT_NEAR(p1 / expected, 1.0, 0.02);
    EXPECT_NEAR(load1 / load0, 1.0, 0.02) << "wall load drift";
    EXPECT_LT(s1, 1.5 * s0) << "bottom pressure noise grew";
    EXPECT_LT(load1_sd, 1.5 * load0_sd) << "wall load noise grew";
}
