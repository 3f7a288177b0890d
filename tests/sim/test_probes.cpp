// Load sampling (load.sampling): a sample is the load averaged over the steps since the
// previous sample ('mean') or the load at the sample time ('instant').
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "sim/case_file.hpp"
#include "sim/probes.hpp"
#include "sim/run.hpp"
#include "tests/sim/run_files.hpp"
#include "tests/sim/test_dir.hpp"

namespace fs = std::filesystem;
using namespace surge::sim;

// The paper's smoothing (an 11-sample centred moving average): a single spike of height 11
// becomes a plateau of height 1 over the 11 samples centred on it, a linear ramp is unchanged
// everywhere (also at the ends), and near the ends the window shrinks symmetrically: the first
// sample is itself, the second the mean of three.
TEST(LoadAverage, ElevenSampleCentredWindow) {
    std::vector<double> spike(41, 0.0);
    spike[20] = 11.0;
    const std::vector<double> a = moving_average(spike, 11);
    ASSERT_EQ(a.size(), spike.size());
    for (std::size_t i = 0; i < a.size(); ++i)
        EXPECT_NEAR(a[i], (i >= 15 && i <= 25) ? 1.0 : 0.0, 1e-12) << "sample " << i;

    std::vector<double> ramp(30), ends = {6.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 3.0};
    for (std::size_t i = 0; i < ramp.size(); ++i) ramp[i] = 2.0 + 0.5 * static_cast<double>(i);
    const std::vector<double> r = moving_average(ramp, 11);
    for (std::size_t i = 0; i < r.size(); ++i) EXPECT_NEAR(r[i], ramp[i], 1e-12) << i;

    const std::vector<double> e = moving_average(ends, 11);
    EXPECT_DOUBLE_EQ(e[0], 6.0);                    // a window of 1
    EXPECT_DOUBLE_EQ(e[1], 2.0);                    // of 3: (6 + 0 + 0) / 3
    EXPECT_DOUBLE_EQ(e[4], 6.0 / 9.0 + 3.0 / 9.0);  // of 9, the whole vector
    EXPECT_DOUBLE_EQ(e[8], 3.0);
    EXPECT_DOUBLE_EQ(e[7], 1.0);
}

// The load figures of a curve whose answers are known: a ramp from 0 at t = 1 s to P at 2 s,
// then P until 5 s. Impact: the first sample above the threshold; peak P at 2 s; rise
// 10 % -> 90 % of P: 0.8 s, also when 10 % of P lies under the threshold (P = 2 N against
// 0.5 N: the 10 % crossing comes before the impact); final: P.
TEST(LoadFigures, RampGivesItsKnownImpactPeakRiseAndFinal) {
    for (const double P : {10.0, 2.0}) {
        std::vector<double> t, avg;
        for (int i = 0; i <= 500; ++i) {
            const double ti = 0.01 * i;
            t.push_back(ti);
            avg.push_back(ti < 1 ? 0.0 : ti < 2 ? P * (ti - 1) : P);
        }
        const LoadFigures f = load_figures(t, avg, 0.5);
        const double ramp_at = 1.0 + 0.5 / P;  // where the ramp passes the threshold
        EXPECT_GT(f.impact_time, ramp_at - 1e-9) << P;
        EXPECT_LT(f.impact_time, ramp_at + 0.01 + 1e-9) << P;
        EXPECT_DOUBLE_EQ(f.peak_load, P);
        EXPECT_NEAR(f.peak_time, 2.0, 1e-9);
        EXPECT_NEAR(f.peak_time_after_impact, 2.0 - f.impact_time, 1e-12);
        EXPECT_NEAR(f.rise_time, 0.8, 0.01 + 1e-9) << P;
        EXPECT_DOUBLE_EQ(f.final_load, P);
    }
    // Never above the threshold: no impact, no peak, no rise.
    const LoadFigures none = load_figures({0.0, 1.0, 2.0}, {0.1, 0.2, 0.1}, 0.5);
    EXPECT_LT(none.impact_time, 0);
    EXPECT_LT(none.peak_time, 0);
    EXPECT_LT(none.peak_time_after_impact, 0);
    EXPECT_LT(none.rise_time, 0);
    EXPECT_NEAR(none.final_load, 0.1, 1e-12);
}

TEST(LoadSampling, MeanIsTheTimeAverageOverTheInterval) {
    // Four steps of one interval, the third a one-step spike (as an MPS pressure spike is).
    LoadSampler mean, instant;
    instant.mean = false;
    const double load[] = {10.0, 10.0, 100.0, 10.0};
    const double dt[] = {0.5e-3, 0.4e-3, 0.3e-3, 0.8e-3};
    for (int k = 0; k < 4; ++k) {
        mean.add(load[k], dt[k]);
        instant.add(load[k], dt[k]);
    }
    // (10 * 1.7 ms + 100 * 0.3 ms) / 2 ms
    EXPECT_NEAR(mean.take(10.0), 23.5, 1e-12);
    EXPECT_DOUBLE_EQ(instant.take(10.0), 10.0);
    // Each sample starts a new interval; with no step since the last one, the value now.
    EXPECT_DOUBLE_EQ(mean.take(7.0), 7.0);
    mean.add(4.0, 1e-3);
    EXPECT_DOUBLE_EQ(mean.take(0.0), 4.0);
}

namespace {
// load.csv of the still-water tank, 0.1 s at a fixed dt of 0.25 ms.
std::vector<std::vector<double>> tank_load(const std::string& sampling, double interval) {
    Case c = load_case(std::string(SURGE_SOURCE_DIR) + "/cases/hydrostatic");
    c.params.set("load.sampling", sampling, "test");
    c.params.set("probes.interval", interval, "test");
    c.params.set("time.dt_mode", std::string("fixed"), "test");
    c.params.set("time.dt", 2.5e-4, "test");
    const fs::path out = surge::test::test_dir(sampling + "-" + std::to_string(interval));
    RunOptions o;
    o.out_dir = out.string();
    o.threads = 1;
    o.end_time = 0.1;
    const RunResult r = run_case(c, o, {});
    EXPECT_TRUE(r.completed) << r.message;
    return surge::test::read_csv(out / "load.csv", nullptr);
}
}  // namespace

TEST(LoadSampling, MeanSampleIsTheAverageOfTheStepsLoads) {
    // The same run sampled every step (instant) and every 8 steps (mean): each mean sample is
    // the average of the 8 steps' loads before it, and it is not the instantaneous load.
    const auto every_step = tank_load("instant", 2.5e-4);
    const auto mean = tank_load("mean", 2e-3);
    const auto instant = tank_load("instant", 2e-3);
    ASSERT_EQ(every_step.size(), 401u);
    ASSERT_EQ(mean.size(), 51u);
    ASSERT_EQ(instant.size(), 51u);
    double differ = 0;
    for (std::size_t k = 1; k < mean.size(); ++k) {
        double avg = 0;
        for (std::size_t s = 8 * k - 7; s <= 8 * k; ++s) avg += every_step[s][1] / 8;
        EXPECT_NEAR(mean[k][0], every_step[8 * k][0], 1e-9);
        EXPECT_NEAR(mean[k][1], avg, 1e-6 * std::abs(avg) + 1e-9) << "sample " << k;
        EXPECT_NEAR(instant[k][1], every_step[8 * k][1], 1e-6 * std::abs(avg) + 1e-9);
        differ = std::max(differ, std::abs(mean[k][1] - instant[k][1]));
    }
    std::printf("largest difference between the mean and the instantaneous sample: %.3f N\n", differ);
    // The pressure oscillates from step to step while the water settles.
    EXPECT_GT(differ, 0.01);
}

// A body resting against the end wall on a frictionless 30-degree bed, no water: the wall holds
// it with M g sin(30) through the DEM end-wall contact, and the load probe, whose paper
// definition sums the wall pressure, must show that push too (load.include_contact).
TEST(LoadProbe, IncludesTheBodiesContactPushOnTheWall) {
    const fs::path dir = surge::test::test_dir();
    fs::create_directories(dir / "case");
    std::ofstream(dir / "case/case.toml") << "[physics]\nslope_deg = 30.0\nthickness = 0.1\n"
                                             "[particles]\nl0 = 0.01\n"
                                             "[flume]\nlength = 0.5\nheight = 0.2\n"
                                             "[time]\nend = 1.5\n"
                                             "[bodies]\nshape = \"plus\"\ndensity = 1140.0\n"
                                             "[[body]]\nx = 0.45\ny = 0.016\n"
                                             "[floor]\nmu = 0.0\n[load]\nwall = \"end\"\n";
    auto final_load = [&](bool contact) {
        Case c = load_case((dir / "case").string());
        c.params.set("load.include_contact", contact, "test");
        const fs::path out = dir / (contact ? "with" : "without");
        fs::create_directories(out);
        RunOptions o;
        o.out_dir = out.string();
        o.threads = 1;
        const RunResult r = run_case(c, o, {});
        EXPECT_TRUE(r.completed) << r.message;
        return surge::test::read_csv(out / "load.csv", nullptr).back()[1];
    };
    const double mass = 5 * 1140.0 * 0.01 * 0.01 * 0.1;  // five particles of l0^2 x thickness
    const double expected = mass * 9.81 * std::sin(30.0 * M_PI / 180.0);
    EXPECT_NEAR(final_load(true), expected, 0.01 * expected);
    EXPECT_DOUBLE_EQ(final_load(false), 0.0);  // no water: no wall pressure at all
}

// Flow depth at the front (summary.json surge.front_depth_m): the stack of particles on the bed,
// not the highest particle around. Oracle: the stack built by hand.
TEST(SurgeMeasures, FrontDepthIsTheStackOnTheBedNotTheSpray) {
    const double l0 = 0.01;
    Scene s;
    auto& P = s.particles;
    // A wall particle under the bed: not part of the flow.
    P.add(Vec(0.105, -0.5 * l0), Kind::Wall);
    // A column of four fluid particles on the bed at x = 0.105 m, a body's particle on top.
    for (int k = 0; k < 4; ++k) P.add(Vec(0.105, (0.5 + k) * l0), Kind::Fluid);
    P.add(Vec(0.106, 4.5 * l0), Kind::Rigid, 0);
    // A drop 3 l0 above that stack, in the same column: spray, not flow.
    P.add(Vec(0.104, 7.5 * l0), Kind::Fluid);
    // A film one particle thick nearer the front, and a particle in flight over it.
    P.add(Vec(0.16, 0.5 * l0), Kind::Fluid);
    P.add(Vec(0.18, 0.4 * l0), Kind::Fluid);
    P.add(Vec(0.18, 9.0 * l0), Kind::Fluid);
    EXPECT_NEAR(flow_depth(s, 0.0, 0.2, l0), 5.0 * l0, 1e-12);
    // The film alone: one particle deep.
    EXPECT_NEAR(flow_depth(s, 0.15, 0.2, l0), 1.0 * l0, 1e-12);
    // Nothing on the bed, only a particle in flight: no flow.
    Scene air;
    air.particles.add(Vec(0.18, 9.0 * l0), Kind::Fluid);
    EXPECT_EQ(flow_depth(air, 0.0, 0.2, l0), 0.0);
    // The same through surge_measures, whose window ends at the foremost particle (0.18 m).
    const SurgeMeasures m = surge_measures(s, l0, 0.3, 0.5 * l0);
    EXPECT_DOUBLE_EQ(m.front_x, 0.18);
    EXPECT_NEAR(m.front_depth, 5.0 * l0, 1e-12);
}

// Share of bodies on the bed (summary.json surge.bodies_on_bed_share): a member's centre within
// the floor contact's reach of the bed's face (l0/2 at dem.contact_diameter = 1). Oracle: two
// bodies placed by hand.
TEST(SurgeMeasures, BodiesOnTheBedAreThoseWithinTheFloorContactsReach) {
    const double l0 = 0.01;
    Scene s;
    const std::vector<Vec> bar = {Vec(-l0, 0), Vec(0, 0), Vec(l0, 0)};
    // Lowest members 0.45 l0 above the face (in contact) and 0.55 l0 (not).
    s.bodies.add(s.particles, bar, Vec(0.1, 0.45 * l0), 0.0, 1140.0, 0.01);
    s.bodies.add(s.particles, bar, Vec(0.2, 0.55 * l0), 0.0, 1140.0, 0.01);
    s.particles.add(Vec(0.25, 0.5 * l0), Kind::Fluid);
    const SurgeMeasures m = surge_measures(s, l0, 0.3, 0.5 * l0);
    EXPECT_DOUBLE_EQ(m.bodies_on_bed_share, 0.5);
    EXPECT_DOUBLE_EQ(m.front_body_share, 1.0);
    // With the DEM's members 1.2 l0 across, the bed reaches 0.6 l0: both are on it.
    EXPECT_DOUBLE_EQ(surge_measures(s, l0, 0.3, 0.6 * l0).bodies_on_bed_share, 1.0);
}

// The still-water load (summary.json load.still_water_N): the wall holds the water's weight
// along the bed, rho g sin(theta) A x width, when the pool against it is a triangle; a level
// tank gives 0.5 rho g H^2 x width; a pool that reaches the upstream wall is a trapezoid; the
// bodies raise the upper figure by their weight in water; no reference without an end wall to
// pool against. The areas are the particles' count x l0^2, the oracle's the blocks' own.
TEST(StillWaterLoad, TriangleTankTrapezoidBodiesAndNone) {
    const double rho = 1000, g = 9.81, w = 0.1;
    {  // water_slope's reservoir: the paper's 10.93 N for a wall normal to the bed
        const Case c = load_case(std::string(SURGE_SOURCE_DIR) + "/cases/water_slope", {});
        const Scene s = build_scene(c);
        const StillWaterLoad f = still_water_load(c.params, s);
        const double th = 8.0 * M_PI / 180.0, A = s.count(Kind::Fluid) * 0.007 * 0.007;
        EXPECT_NEAR(A, 0.5 * 1.067 * 0.15, 0.02 * 0.5 * 1.067 * 0.15);
        EXPECT_NEAR(f.fluid, rho * g * std::sin(th) * A * w, 1e-9);
        EXPECT_NEAR(f.fluid, 10.93, 0.25);
        EXPECT_EQ(f.with_bodies, f.fluid);  // no bodies
    }
    {  // the hydrostatic tank: level, 0.2 m of water in 0.2 m
        const Case c = load_case(std::string(SURGE_SOURCE_DIR) + "/cases/hydrostatic", {});
        const StillWaterLoad f = still_water_load(c.params, build_scene(c));
        EXPECT_NEAR(f.fluid, 0.5 * rho * g * 0.2 * 0.2 * w, 1e-6);
    }
    {  // the tank tilted by 8 degrees: the triangle (0.75 m long) does not fit in its 0.2 m
        const Case c = load_case(std::string(SURGE_SOURCE_DIR) + "/cases/hydrostatic",
                                 {"physics.slope_deg=8"});
        const Scene s = build_scene(c);
        const double th = 8.0 * M_PI / 180.0, L = 0.2;
        const double A = s.count(Kind::Fluid) * 0.005 * 0.005;
        const double h = A / L + 0.5 * L * std::tan(th);
        EXPECT_NEAR(still_water_load(c.params, s).fluid, 0.5 * rho * g * std::cos(th) * h * h * w,
                    1e-9);
        // By hand, from the block alone (0.2 x 0.2 m of water): the horizontal surface meets
        // the downstream wall 0.1 tan(8 deg) above the mean depth, h = 0.21405 m normal to the
        // bed, and the wall holds 0.5 rho g cos(8 deg) h^2 w = 22.256 N.
        EXPECT_NEAR(still_water_load(c.params, s).fluid, 22.256, 0.01);
    }
    {  // 80 bodies: their weight as water on top of the water's
        const Case c = load_case(std::string(SURGE_SOURCE_DIR) + "/cases/debris_surge",
                                 {"deposit.settle=false"});
        const Scene s = build_scene(c);
        const double th = 8.0 * M_PI / 180.0, l2 = 0.007 * 0.007;
        const StillWaterLoad f = still_water_load(c.params, s);
        const double Aw = s.count(Kind::Fluid) * l2, Ab = s.count(Kind::Rigid) * l2;
        EXPECT_EQ(s.count(Kind::Rigid), 400);
        EXPECT_NEAR(f.fluid, rho * g * std::sin(th) * Aw * w, 1e-9);
        EXPECT_NEAR(f.with_bodies, g * std::sin(th) * (rho * Aw + 1140.0 * Ab) * w, 1e-9);
    }
    {  // the load on the upstream wall, which the water runs away from
        const Case c =
            load_case(std::string(SURGE_SOURCE_DIR) + "/cases/water_slope", {"load.wall=upstream"});
        EXPECT_TRUE(std::isnan(still_water_load(c.params, build_scene(c)).fluid));
    }
    {  // level and open upstream: the water runs off
        const Case c = load_case(std::string(SURGE_SOURCE_DIR) + "/cases/hydrostatic",
                                 {"flume.upstream_wall=false"});
        EXPECT_TRUE(std::isnan(still_water_load(c.params, build_scene(c)).fluid));
    }
}
