// surge run without --threads takes OMP_NUM_THREADS, else the core count; the outputs are those
// of any other team (sim/thread_tuner.hpp, default_threads).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <nlohmann/json.hpp>

#include "cli_test_util.hpp"

namespace surge::cli {
namespace {

using test::kDamBreak;

TEST(RunThreads, WithoutTheOptionTheTeamIsOmpNumThreadsAndTheOutputsAreTheSame) {
    const auto dir = test::fresh_dir();
    const char* old = std::getenv("OMP_NUM_THREADS");
    const std::string saved = old ? old : "";
    const char* old_policy = std::getenv("OMP_WAIT_POLICY");
    const std::string saved_policy = old_policy ? old_policy : "";
    setenv("OMP_NUM_THREADS", "3", 1);  // the child surge inherits it
    // test.sh's passive policy would run the CG on one thread (sim/pressure_poisson.cpp):
    // active, the CG's team is the run's and its block sums are what is compared.
    setenv("OMP_WAIT_POLICY", "active", 1);
    const auto a =
        test::run_surge("run " + kDamBreak + " --out a --no-render --end-time 0.02", dir);
    if (old)
        setenv("OMP_NUM_THREADS", saved.c_str(), 1);
    else
        unsetenv("OMP_NUM_THREADS");
    if (old_policy)
        setenv("OMP_WAIT_POLICY", saved_policy.c_str(), 1);
    else
        unsetenv("OMP_WAIT_POLICY");
    const auto b = test::run_surge(
        "run " + kDamBreak + " --out b --no-render --end-time 0.02 --threads 1", dir);
    ASSERT_EQ(a.code, 0) << a.output;
    ASSERT_EQ(b.code, 0) << b.output;
    const auto ja = nlohmann::json::parse(test::slurp(dir / "a/summary.json"));
    const auto jb = nlohmann::json::parse(test::slurp(dir / "b/summary.json"));
    EXPECT_EQ(ja["threads"].get<int>(), 3);
    EXPECT_EQ(jb["threads"].get<int>(), 1);
    // Every step is counted by the team it ran with, and run a took more than one thread.
    std::int64_t counted = 0, multi = 0;
    for (const auto& [team, n] : ja["parallel"]["steps_by_team"].items()) {
        counted += n.get<std::int64_t>();
        if (std::stoi(team) > 1) multi += n.get<std::int64_t>();
    }
    EXPECT_EQ(counted, ja["steps"].get<std::int64_t>());
    EXPECT_GT(multi, 0) << ja["parallel"].dump();
    EXPECT_EQ(test::slurp(dir / "a/probes.csv"), test::slurp(dir / "b/probes.csv"));
    EXPECT_EQ(test::slurp(dir / "a/load.csv"), test::slurp(dir / "b/load.csv"));
}

// An OMP_NUM_THREADS that OpenMP does not take as one whole number, or one over --threads'
// limit, is said with the team the run takes instead (libgomp's own line names no remedy, and
// 1000 became 256 silently); with --threads it is not the run's, and not said.
TEST(RunThreads, AnOmpNumThreadsTheRunCannotTakeIsSaid) {
    const auto dir = test::fresh_dir();
    const char* old = std::getenv("OMP_NUM_THREADS");
    const std::string saved = old ? old : "";
    // The child surge inherits the variable.
    auto with = [&](const char* value, const std::string& out, const std::string& more = "") {
        setenv("OMP_NUM_THREADS", value, 1);
        const auto r = test::run_surge("run " + kDamBreak +
                                           " --no-render --end-time 0.002 --set "
                                           "output.interval=0.002 --out " +
                                           out + more,
                                       dir);
        if (old)
            setenv("OMP_NUM_THREADS", saved.c_str(), 1);
        else
            unsetenv("OMP_NUM_THREADS");
        return r;
    };
    const auto bad = with("abc", "a");
    ASSERT_EQ(bad.code, 0) << bad.output;
    EXPECT_THAT(bad.output, HasSubstr("surge run: OMP_NUM_THREADS=abc: expected a whole number "
                                      "from 1 to 256 (or --threads N); the run takes "));
    const auto big = with("1000", "b");
    ASSERT_EQ(big.code, 0) << big.output;
    EXPECT_THAT(big.output, HasSubstr("OMP_NUM_THREADS=1000: expected a whole number from 1 to "
                                      "256 (or --threads N); the run takes 256 threads"));
    const auto good = with("2", "c");
    ASSERT_EQ(good.code, 0) << good.output;
    EXPECT_THAT(good.output, Not(HasSubstr("OMP_NUM_THREADS")));
    const auto given = with("abc", "d", " --threads 1");
    EXPECT_THAT(given.output, Not(HasSubstr("surge run: OMP_NUM_THREADS")));
}

}  // namespace
}  // namespace surge::cli
