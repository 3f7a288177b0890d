// surge run without --threads takes OMP_NUM_THREADS, else the core count; the outputs are those
// of any other team (sim/thread_tuner.hpp, default_threads).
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
    setenv("OMP_NUM_THREADS", "3", 1);  // the child surge inherits it
    const auto a =
        test::run_surge("run " + kDamBreak + " --out a --no-render --end-time 0.02", dir);
    if (old)
        setenv("OMP_NUM_THREADS", saved.c_str(), 1);
    else
        unsetenv("OMP_NUM_THREADS");
    const auto b = test::run_surge(
        "run " + kDamBreak + " --out b --no-render --end-time 0.02 --threads 1", dir);
    ASSERT_EQ(a.code, 0) << a.output;
    ASSERT_EQ(b.code, 0) << b.output;
    const auto ja = nlohmann::json::parse(test::slurp(dir / "a/summary.json"));
    const auto jb = nlohmann::json::parse(test::slurp(dir / "b/summary.json"));
    EXPECT_EQ(ja["threads"].get<int>(), 3);
    EXPECT_EQ(jb["threads"].get<int>(), 1);
    EXPECT_EQ(test::slurp(dir / "a/probes.csv"), test::slurp(dir / "b/probes.csv"));
    EXPECT_EQ(test::slurp(dir / "a/load.csv"), test::slurp(dir / "b/load.csv"));
}

}  // namespace
}  // namespace surge::cli
