// surge run when the run goes unstable: with stability.on_instability = "stop" it exits 3 with
// the diagnostic and leaves the last checkpoint; with "reduce_dt" it retries with a smaller time
// step, says so, and exits 0. The dam break at a fixed dt of 1-2 ms (its case uses at most
// 0.5 ms) is the unstable run (docs/stability.md).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "cli_test_util.hpp"

namespace surge::cli {
namespace {

namespace fs = std::filesystem;
using test::kDamBreak;

TEST(RunStability, StopExitsThreeAndLeavesTheCheckpoint) {
    const auto dir = test::fresh_dir();
    const auto r = test::run_surge("run " + kDamBreak +
                                       " --out out --no-render --set time.dt_mode=fixed"
                                       " --set time.dt=2e-3",
                                   dir);
    EXPECT_EQ(r.code, 3) << r.output;
    EXPECT_THAT(r.output, HasSubstr("unstable at step"));
    EXPECT_THAT(r.output, HasSubstr("Try:"));
    EXPECT_THAT(r.output, HasSubstr("checkpoint/last.csv"));
    EXPECT_TRUE(fs::exists(dir / "out/checkpoint/last.csv"));
    const auto j = nlohmann::json::parse(test::slurp(dir / "out/summary.json"));
    EXPECT_EQ(j["status"], "unstable");
    EXPECT_EQ(j["stability"]["checkpoint"]["file"], "checkpoint/last.csv");
}

// A Courant number of 1e-12 (for 0.2) passes the table's (0, 5]: the adaptive step then
// collapses to ~1e-15 s once the water moves, and the run went on at an ETA of hours while it
// advanced by microseconds. It stops as unstable at once, with or without retries (halving a
// collapsed step does not help). And a particle thrown far in one step is named with where it
// started and how fast, not only with where the walls put it back.
TEST(RunStability, ACollapsedTimeStepStopsTheRunAtOnce) {
    const auto dir = test::fresh_dir();
    for (const char* retry : {"stop", "reduce_dt"}) {
        const auto r = test::run_surge("run " + kDamBreak +
                                           " --out out --no-render --set time.courant=1e-12"
                                           " --set stability.on_instability=" +
                                           std::string(retry),
                                       dir);
        EXPECT_EQ(r.code, 3) << r.output;
        EXPECT_THAT(r.output, HasSubstr("the time step fell to"));
        EXPECT_THAT(r.output,
                    HasSubstr("over the 1e+08 a run may take. Try: a larger time.courant"));
        EXPECT_THAT(r.output, Not(HasSubstr("retry 1 of")));
        const auto j = nlohmann::json::parse(test::slurp(dir / "out/summary.json"));
        EXPECT_EQ(j["status"], "unstable");
        EXPECT_LT(j["steps"].get<long>(), 100) << "stopped once the water moved";
    }
    const auto far = test::run_surge("run " + kDamBreak +
                                         " --out out --no-render --set time.courant=5"
                                         " --set time.dt_max=0.05",
                                     dir);
    EXPECT_EQ(far.code, 3) << far.output;
    EXPECT_THAT(far.output, HasSubstr("l0 in one step, from ("));
    EXPECT_THAT(far.output, HasSubstr("m/s at the step's start"));
}

// Bodies flung by springs too stiff for their one DEM sub-step a step (1000 N/mm, fixed 1
// sub-step: a body particle thrown at 9.6 m/s) stop the run (exit 3, a diagnostic naming the
// rigid particle), and the checkpoint holds the bodies too. (The DEM's own guard, sub-steps
// that stop once a body is flung 50 l0 within one step, is DemSubsteps.AFlungBodyEndsTheSubSteps:
// bodies 1e-8 as dense as air died of std::bad_alloc here before it; the density's range now
// starts at air's.)
TEST(RunStability, BodiesFlungApartInTheSubStepsStopWithADiagnostic) {
    const auto dir = test::fresh_dir();
    const auto r = test::run_surge(std::string("run '") + SURGE_SOURCE_DIR +
                                       "/cases/stress/bodies_tank' --out out --no-render"
                                       " --end-time 0.1 --set dem.substep_mode=fixed"
                                       " --set dem.fixed_substeps=1 --set dem.k_n=1e6"
                                       " --set dem.k_s=1e6 --set floor.k=1e6",
                                   dir);
    EXPECT_EQ(r.code, 3) << r.output;
    EXPECT_THAT(r.output, HasSubstr("(rigid)"));
    EXPECT_THAT(r.output, HasSubstr("Try:"));
    // The checkpoint has the bodies too: one row per body of the tank's 10, with its header,
    // and summary.json names both files.
    const std::string bodies = test::slurp(dir / "out/checkpoint/last_bodies.csv");
    EXPECT_EQ(bodies.rfind("body,xc_m,yc_m,vx_m_s,vy_m_s,angle_rad,omega_rad_s\n", 0), 0u)
        << bodies.substr(0, 200);
    EXPECT_EQ(std::count(bodies.begin(), bodies.end(), '\n'), 11) << bodies;
    EXPECT_TRUE(fs::is_regular_file(dir / "out/checkpoint/last.csv"));
    const auto j = nlohmann::json::parse(test::slurp(dir / "out/summary.json"));
    EXPECT_EQ(j["stability"]["checkpoint"]["bodies_file"], "checkpoint/last_bodies.csv");
    EXPECT_EQ(j["stability"]["checkpoint"]["file"], "checkpoint/last.csv");
}

// The failed step's state goes to the particle files as a last frame, stamped with the time
// that step reached: the frames' times keep increasing (it used to repeat the last frame's).
TEST(RunStability, TheLastFrameOfAnUnstableRunHasItsOwnTime) {
    const auto dir = test::fresh_dir();
    const auto r = test::run_surge("run " + kDamBreak +
                                       " --out out --no-render --set output.vtp=true"
                                       " --set time.dt_mode=fixed --set time.dt=2e-3",
                                   dir);
    ASSERT_EQ(r.code, 3) << r.output;
    const std::string pvd = test::slurp(dir / "out/particles.pvd");
    std::vector<double> times;
    const std::string key = "timestep=\"";
    for (auto at = pvd.find(key); at != std::string::npos; at = pvd.find(key, at + 1))
        times.push_back(std::stod(pvd.substr(at + key.size())));
    ASSERT_GE(times.size(), 2u) << pvd;
    for (std::size_t k = 1; k < times.size(); ++k)
        EXPECT_GT(times[k], times[k - 1]) << "frame " << k << "\n" << pvd;
    const auto j = nlohmann::json::parse(test::slurp(dir / "out/summary.json"));
    const std::string event = j["stability"]["events"][0];
    const auto t_at = event.find("t = ");
    ASSERT_NE(t_at, std::string::npos) << event;
    EXPECT_NEAR(times.back(), std::stod(event.substr(t_at + 4)), 1e-9) << event;
    EXPECT_GT(times.back(), j["stability"]["checkpoint"]["time_s"].get<double>());
}

TEST(RunStability, ReduceDtRetriesSaysSoAndExitsZero) {
    const auto dir = test::fresh_dir();
    const auto r = test::run_surge("run " + kDamBreak +
                                       " --out out --no-render --end-time 0.12"
                                       " --set time.dt_mode=fixed --set time.dt=1e-3"
                                       " --set stability.on_instability=reduce_dt",
                                   dir);
    EXPECT_EQ(r.code, 0) << r.output;
    EXPECT_THAT(r.output, HasSubstr("retry 1 of 4"));
    EXPECT_THAT(r.output, HasSubstr("was retried from a checkpoint with a smaller time step"));
    EXPECT_FALSE(fs::exists(dir / "out/checkpoint"));
    const auto j = nlohmann::json::parse(test::slurp(dir / "out/summary.json"));
    EXPECT_EQ(j["status"], "completed");
    EXPECT_EQ(j["stability"]["outcome"], "completed_after_retries");
    EXPECT_GE(j["stability"]["retries"].size(), 1u);
}

// At a fixed 2 ms the dam break needs two halvings (docs/stability.md); allowed one, the run
// retries once, goes unstable again and stops as an unstable run does, saying it retried.
TEST(RunStability, RetriesRunningOutStopTheRunAfterThem) {
    const auto dir = test::fresh_dir();
    const auto r = test::run_surge("run " + kDamBreak +
                                       " --out out --no-render"
                                       " --set time.dt_mode=fixed --set time.dt=2e-3"
                                       " --set stability.on_instability=reduce_dt"
                                       " --set stability.max_retries=1",
                                   dir);
    EXPECT_EQ(r.code, 3) << r.output;
    EXPECT_THAT(r.output, HasSubstr("retry 1 of 1"));
    EXPECT_THAT(r.output, HasSubstr("after 1 retry with a smaller time step"));
    const auto j = nlohmann::json::parse(test::slurp(dir / "out/summary.json"));
    EXPECT_EQ(j["status"], "unstable");
    EXPECT_EQ(j["stability"]["outcome"], "stopped_after_retries");
    EXPECT_EQ(j["stability"]["retries"].size(), 1u);
    EXPECT_TRUE(fs::is_regular_file(dir / "out/checkpoint/last.csv"));
}

// Water that runs off a flume without an end wall ends the run as "open_end", said as what it
// is, and reduce_dt does not retry it: a smaller step keeps none of it in.
TEST(RunStability, WaterOffAnOpenEndStopsWithoutRetries) {
    const auto dir = test::fresh_dir();
    const auto r = test::run_surge(
        "run " + kDamBreak +
            " --out out --no-render --end-time 0.3 --set flume.end_wall=false --set "
            "flume.length=0.15 --set load.wall=upstream --set stability.on_instability=reduce_dt",
        dir);
    EXPECT_EQ(r.code, 3) << r.output;
    EXPECT_THAT(r.output,
                HasSubstr("left the domain through the flume's open end (flume.end_wall = "
                          "false)"));
    EXPECT_THAT(r.output, Not(HasSubstr("retry 1 of")));
    const auto j = nlohmann::json::parse(test::slurp(dir / "out/summary.json"));
    EXPECT_EQ(j["stability"]["quantity"], "open_end");
}

// Two plus-bodies meeting head-on at 5 m/s each on the paper's soft springs (1 N/mm) end up
// inside each other: a member pair stops within one diameter only when closing below ~1.9 m/s
// (D sqrt(k / m_eff)). That ran to
// its end with exit 0 (members 0.99 D deep); it stops now as "body_overlap", naming the bodies
// and the springs, and reduce_dt does not retry it (a halved step gives the same overlap). At the
// case's own 0.5 m/s the same springs hold (about 0.3 D), and the check can be switched off.
TEST(RunStability, BodiesPassingIntoEachOtherStopTheRun) {
    const auto dir = test::fresh_dir();
    std::string toml = test::slurp(fs::path(SURGE_SOURCE_DIR) / "cases/restitution/case.toml");
    auto replace = [&](const std::string& from, const std::string& to) {
        const auto at = toml.find(from);
        ASSERT_NE(at, std::string::npos) << from;
        toml.replace(at, from.size(), to);
    };
    replace("vx = 0.5\n", "vx = 5.0\n");
    replace("vx = -0.5\n", "vx = -5.0\n");
    fs::create_directories(dir / "fast");
    std::ofstream(dir / "fast/case.toml") << toml;
    const std::string soft = " --no-render --set dem.k_n=1000 --set dem.k_s=1000";
    const auto r = test::run_surge(
        "run fast --out out" + soft + " --set stability.on_instability=reduce_dt", dir);
    EXPECT_EQ(r.code, 3) << r.output;
    EXPECT_THAT(r.output, HasSubstr("bodies 0 and 1"));
    EXPECT_THAT(r.output, HasSubstr("pass into each other"));
    EXPECT_THAT(r.output, HasSubstr("stability.max_body_overlap = 0.95"));
    EXPECT_THAT(r.output, HasSubstr("Try: stiffer springs (dem.k_n and dem.k_s)"));
    EXPECT_THAT(r.output, Not(HasSubstr("retry 1 of")));
    const auto j = nlohmann::json::parse(test::slurp(dir / "out/summary.json"));
    EXPECT_EQ(j["stability"]["quantity"], "body_overlap");
    EXPECT_GT(j["dem"]["body_overlap_max_over_diameter"].get<double>(), 0.95);

    const auto off =
        test::run_surge("run fast --out off" + soft + " --set stability.max_body_overlap=0", dir);
    EXPECT_EQ(off.code, 0) << off.output;
    const auto jo = nlohmann::json::parse(test::slurp(dir / "off/summary.json"));
    EXPECT_GT(jo["dem"]["body_overlap_max_over_diameter"].get<double>(), 0.95);
    // The fastest speed of the run is the bodies' 5 m/s before they meet (it was the last
    // step's, here the stuck pair falling at ~1.2 m/s after 0.12 s).
    EXPECT_GE(jo["solver"]["max_speed_m_s"].get<double>(), 4.9);
    EXPECT_LT(jo["solver"]["max_speed_time_s"].get<double>(), 0.01);
    EXPECT_LT(jo["solver"]["speed_last_m_s"].get<double>(), 2.0);

    const auto slow = test::run_surge(
        std::string("run '") + SURGE_SOURCE_DIR + "/cases/restitution' --out slow" + soft, dir);
    EXPECT_EQ(slow.code, 0) << slow.output;
    const auto js = nlohmann::json::parse(test::slurp(dir / "slow/summary.json"));
    const double ratio = js["dem"]["body_overlap_max_over_diameter"].get<double>();
    EXPECT_GT(ratio, 0.1);
    EXPECT_LT(ratio, 0.5);
}

// A pressure solve that fails again after one halving (ppe.max_iterations = 1: the residual
// does not depend on dt) stops there, and the remedy names the iterations, not the step.
TEST(RunStability, APressureSolveThatFailsAgainIsNotRetriedFurther) {
    const auto dir = test::fresh_dir();
    const auto r = test::run_surge("run " + kDamBreak +
                                       " --out out --no-render --end-time 0.1 --set "
                                       "ppe.max_iterations=1 --set stability.on_instability="
                                       "reduce_dt --set stability.max_retries=30",
                                   dir);
    EXPECT_EQ(r.code, 3) << r.output;
    EXPECT_THAT(r.output, HasSubstr("retry 1 of 30"));
    EXPECT_THAT(r.output, Not(HasSubstr("retry 2 of")));
    EXPECT_THAT(r.output, HasSubstr("Try: a larger ppe.max_iterations"));
    EXPECT_THAT(r.output, HasSubstr("a halved time step did not make it converge"));
    EXPECT_THAT(r.output, Not(HasSubstr("preconditioner = \"ic\"")));
}

// A still tank with time.dt_max = 1 s: the first step took the whole second (the Courant limit
// saw no speed yet) and the water fell through the bed. Gravity's own limit, sqrt(courant l0 /
// g), keeps it in.
TEST(RunStability, AStillTankWithALongDtMaxStaysStill) {
    const auto dir = test::fresh_dir();
    const auto r = test::run_surge(std::string("run '") + SURGE_SOURCE_DIR +
                                       "/cases/hydrostatic' --out out --no-render --end-time 0.3"
                                       " --set time.courant=0.01 --set time.dt_max=1"
                                       " --set probes.interval=0.1 --set output.interval=0.1",
                                   dir);
    EXPECT_EQ(r.code, 0) << r.output;
    const auto j = nlohmann::json::parse(test::slurp(dir / "out/summary.json"));
    EXPECT_LE(j["solver"]["dt_max_s"].get<double>(), std::sqrt(0.01 * 0.005 / 9.81) * 1.0001);
    EXPECT_NEAR(j["load"]["final_load_N"].get<double>(), 19.62, 0.1 * 19.62);
}

// A step the viscosity's limit sets (fluid.viscosity = 1 with time.diffusion_number = 5) is
// not helped by a smaller Courant number: the remedy names the diffusion number.
TEST(RunStability, AViscosityLimitedStepIsToldTheDiffusionNumber) {
    const auto dir = test::fresh_dir();
    const auto r = test::run_surge(std::string("run '") + SURGE_SOURCE_DIR +
                                       "/cases/hydrostatic' --out out --no-render --end-time 0.05"
                                       " --set fluid.viscosity=1 --set time.diffusion_number=5",
                                   dir);
    EXPECT_EQ(r.code, 3) << r.output;
    EXPECT_THAT(r.output, HasSubstr("Try: a smaller time.diffusion_number"));
    // Followed, it completes.
    const auto ok = test::run_surge(std::string("run '") + SURGE_SOURCE_DIR +
                                        "/cases/hydrostatic' --out out --no-render --end-time "
                                        "0.05 --set fluid.viscosity=1 --set "
                                        "time.diffusion_number=0.5",
                                    dir);
    EXPECT_EQ(ok.code, 0) << ok.output;
}

// The settled deposit is cached and reused by the next run of the same set-up; --fresh settles
// it again; a damaged cache file fails its checksum and is settled again, not read. A settling
// cut short by deposit.max_time says so (settled false, with the energy it reached).
TEST(DepositCache, ReusedBySameSetUpAndSettledAgainWhenAskedOrDamaged) {
    const auto dir = test::fresh_dir();
    const std::string run = std::string("run '") + SURGE_SOURCE_DIR +
                            "/cases/stress/bodies_tank' --out out --no-render --end-time 0.02 "
                            "--set deposit.settle=true --set deposit.max_time=0.05 "
                            "--set deposit.cache_dir=cache";
    std::string said;  // what the last run printed
    auto deposit = [&](const std::string& extra) {
        const auto r = test::run_surge(run + extra, dir);
        EXPECT_EQ(r.code, 0) << r.output;
        said = r.output;
        return nlohmann::json::parse(test::slurp(dir / "out/summary.json"))["deposit"];
    };
    const auto first = deposit("");
    EXPECT_EQ(first["reused_checkpoint"], false);
    EXPECT_EQ(first["settled"], false);  // 0.05 s is too short to come to rest
    EXPECT_GT(first["ke_per_body_J"].get<double>(), 1e-6);
    EXPECT_DOUBLE_EQ(first["settle_time_s"].get<double>(), 0.05);
    const fs::path file = dir / first["file"].get<std::string>();
    ASSERT_TRUE(fs::is_regular_file(file)) << file;
    // The run says what it does before the (possibly long) settling, and what came of it.
    EXPECT_THAT(said, HasSubstr("surge: bodies_tank: 1200 fluid and 50 body particles"));
    EXPECT_THAT(said, HasSubstr("the deposit: settled now (up to deposit.max_time = 0.05 s "
                                "simulated), to be cached, once settled, as cache/deposit-"));
    // 0.05 s of settling leaves the bodies moving: said so, not "settled".
    EXPECT_THAT(said, HasSubstr("the deposit's settling ran deposit.max_time = 0.05 s (in "));
    EXPECT_THAT(said, HasSubstr(") without coming under deposit.ke_per_body ("));
    EXPECT_THAT(said, Not(HasSubstr("the deposit settled")));
    const auto second = deposit("");
    EXPECT_EQ(second["reused_checkpoint"], true);
    EXPECT_THAT(said, HasSubstr("the deposit was reused"));
    // What the reuse saved: the first run's settling, as it took then.
    EXPECT_GT(first["settle_wall_time_s"].get<double>(), 0.0);
    EXPECT_EQ(first["settle_wall_time_saved_s"].get<double>(), 0.0);
    EXPECT_EQ(second["settle_wall_time_s"].get<double>(), 0.0);
    EXPECT_DOUBLE_EQ(second["settle_wall_time_saved_s"].get<double>(),
                     first["settle_wall_time_s"].get<double>());
    EXPECT_THAT(said, HasSubstr("s when cached)"));
    EXPECT_EQ(second["key"], first["key"]);
    const auto fresh = deposit(" --fresh");
    EXPECT_EQ(fresh["reused_checkpoint"], false);
    test::write_text(file, "not a deposit");
    const auto damaged = deposit("");
    EXPECT_EQ(damaged["reused_checkpoint"], false);
    EXPECT_THAT(said,
                HasSubstr("settled now (the cached file fails its size, checksum or key check"));
    EXPECT_GT(fs::file_size(file), 100u);  // written again, whole
    EXPECT_EQ(deposit("")["reused_checkpoint"], true);
}

// Bodies dropped from 0.34-0.40 m into the small pool blow up while the deposit settles (the
// energy check): an unstable run like any other, exit 3 and the diagnostic in summary.json,
// not an uncaught exception.
TEST(RunStability, AnInstabilityWhileSettlingTheDepositExitsThree) {
    const auto dir = test::fresh_dir();
    const auto r = test::run_surge(std::string("run '") + SURGE_SOURCE_DIR +
                                       "/cases/stress/bodies_tank' --out out --no-render "
                                       "--end-time 0.02 --set deposit.settle=true "
                                       "--set deposit.max_time=0.4 --set flume.height=1 "
                                       "--set bodies.region_y0=0.34 --set bodies.region_y1=0.40 "
                                       "--set deposit.cache_dir=cache",
                                   dir);
    EXPECT_EQ(r.code, 3) << r.output;
    EXPECT_THAT(r.output, HasSubstr("while settling the deposit"));
    EXPECT_THAT(r.output, Not(HasSubstr("terminate called")));
    const auto j = nlohmann::json::parse(test::slurp(dir / "out/summary.json"));
    EXPECT_EQ(j["status"], "unstable");
    EXPECT_EQ(j["stability"]["quantity"], "energy");
    EXPECT_TRUE(j["stability"]["checkpoint"].is_null());
    EXPECT_FALSE(fs::exists(dir / ".out.partial"));
}

// A retry halves the step actually taken, also when the step was cut to land on the 2 ms
// load samples: a fixed 4 ms step runs as 2 ms steps, and halving the 4 ms alone would give
// 2 ms again and the same failure (it took two retries). After one retry: 1 ms steps.
TEST(RunStability, ARetryHalvesTheStepTakenNotOnlyTheOneAskedFor) {
    const auto dir = test::fresh_dir();
    const auto r = test::run_surge("run " + kDamBreak +
                                       " --out out --no-render --end-time 0.1"
                                       " --set time.dt_mode=fixed --set time.dt=4e-3"
                                       " --set output.interval=4e-3"
                                       " --set stability.on_instability=reduce_dt",
                                   dir);
    ASSERT_EQ(r.code, 0) << r.output;
    const auto j = nlohmann::json::parse(test::slurp(dir / "out/summary.json"));
    ASSERT_EQ(j["stability"]["retries"].size(), 1u) << r.output;
    EXPECT_THAT(j["stability"]["retries"][0]["message"].get<std::string>(),
                HasSubstr("dt = 0.002 s"));
    EXPECT_NEAR(j["solver"]["dt_min_s"].get<double>(), 1e-3, 1e-12);
    EXPECT_NEAR(j["solver"]["dt_max_s"].get<double>(), 2e-3, 1e-12);
}

}  // namespace
}  // namespace surge::cli
