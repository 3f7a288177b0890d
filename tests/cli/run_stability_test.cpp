// surge run when the run goes unstable: with stability.on_instability = "stop" it exits 3 with
// the diagnostic and leaves the last checkpoint; with "reduce_dt" it retries with a smaller time
// step, says so, and exits 0. The dam break at a fixed dt of 1-2 ms (its case uses at most
// 0.5 ms) is the unstable run (docs/stability.md).
#include <gtest/gtest.h>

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
    EXPECT_NE(r.output.find("unstable at step"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("Try:"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("checkpoint/last.csv"), std::string::npos) << r.output;
    EXPECT_TRUE(fs::exists(dir / "out/checkpoint/last.csv"));
    const auto j = nlohmann::json::parse(test::slurp(dir / "out/summary.json"));
    EXPECT_EQ(j["status"], "unstable");
    EXPECT_EQ(j["stability"]["checkpoint"]["file"], "checkpoint/last.csv");
}

TEST(RunStability, ReduceDtRetriesSaysSoAndExitsZero) {
    const auto dir = test::fresh_dir();
    const auto r = test::run_surge("run " + kDamBreak +
                                       " --out out --no-render --end-time 0.12"
                                       " --set time.dt_mode=fixed --set time.dt=1e-3"
                                       " --set stability.on_instability=reduce_dt",
                                   dir);
    EXPECT_EQ(r.code, 0) << r.output;
    EXPECT_NE(r.output.find("retry 1 of 4"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("was retried from a checkpoint with a smaller time step"),
              std::string::npos)
        << r.output;
    EXPECT_FALSE(fs::exists(dir / "out/checkpoint"));
    const auto j = nlohmann::json::parse(test::slurp(dir / "out/summary.json"));
    EXPECT_EQ(j["status"], "completed");
    EXPECT_EQ(j["stability"]["outcome"], "completed_after_retries");
    EXPECT_GE(j["stability"]["retries"].size(), 1u);
}

}  // namespace
}  // namespace surge::cli
