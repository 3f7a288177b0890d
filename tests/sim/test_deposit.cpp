// The settled-deposit checkpoint: keyed by what settling depends on, so downstream parameters
// (contact models, end time, outputs) reuse it and an upstream one (density, seed) does not.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "sim/case_file.hpp"
#include "sim/deposit.hpp"
#include "sim/scene.hpp"
#include "tests/sim/test_dir.hpp"

namespace fs = std::filesystem;
using namespace surge::sim;

namespace {
fs::path deposit_case() {
    const fs::path dir = surge::test::test_dir("case");
    std::ofstream(dir / "case.toml")
        << "[particles]\nl0 = 0.006\n[flume]\nlength = 0.3\nheight = 0.3\ngate_x = 0.2\n"
           "[bodies]\ncount = 3\nregion_x0 = 0.02\nregion_x1 = 0.18\nregion_y0 = 0.01\n"
           "region_y1 = 0.1\n[deposit]\nsettle = true\nmax_time = 0.25\ncache_dir = \""
        << surge::test::test_dir("cache", false).string()
        << "\"\n[[fluid_block]]\nshape = \"rect\"\nx0 = 0.0\nx1 = 0.2\ny1 = 0.08\n";
    return dir;
}
}  // namespace

TEST(Deposit, KeyFollowsUpstreamParametersOnly) {
    const std::string d = deposit_case().string();
    auto key = [&](const std::vector<std::string>& sets) {
        const Case c = load_case(d, sets);
        return deposit_key(c, build_scene(c));
    };
    const std::string k = key({});
    EXPECT_EQ(k, key({"dem.body_body=false", "time.end=9"}));
    EXPECT_EQ(k, key({"dem.body_floor=false", "render.enabled=false"}));
    EXPECT_NE(k, key({"bodies.density=1200"}));
    EXPECT_NE(k, key({"bodies.seed=7"}));
    EXPECT_NE(k, key({"floor.mu=0.5"}));
    // Every digit counts: a stiffness 1e-12 off settles to other bits.
    EXPECT_NE(k, key({"dem.k_n=1000.000000001"}));
}

// The file holds the settled positions by particle index: a scene generated otherwise from the
// same parameters (two particles swapped, a body turned) gets a key of its own.
TEST(Deposit, KeyFollowsTheSceneAsBuilt) {
    const Case c = load_case(deposit_case().string());
    const Scene scene = build_scene(c);
    const std::string k = deposit_key(c, scene);
    EXPECT_EQ(k, deposit_key(c, build_scene(c)));
    Scene swapped = scene;
    std::swap(swapped.particles.x[0], swapped.particles.x[1]);
    EXPECT_NE(k, deposit_key(c, swapped));
    Scene turned = scene;
    ASSERT_GT(turned.bodies.count(), 0u);
    turned.bodies.angle[0] += 0.1;
    EXPECT_NE(k, deposit_key(c, turned));
}

TEST(Deposit, SettlesOnceThenReusesTheCheckpoint) {
    surge::test::test_dir("cache");  // empty
    const Case c = load_case(deposit_case().string());
    Scene a = build_scene(c);
    const Vec start = a.bodies.xc[0];
    const DepositInfo first = prepare_deposit(c, a, 1, false);
    EXPECT_TRUE(first.used);
    EXPECT_FALSE(first.reused);
    EXPECT_GT(first.settle_time, 0.2);
    EXPECT_LT(a.bodies.xc[0].y(), start.y());  // the body sank while settling
    ASSERT_TRUE(fs::exists(first.file));

    Scene b = build_scene(c);
    const DepositInfo second = prepare_deposit(c, b, 1, false);
    EXPECT_TRUE(second.reused);
    EXPECT_EQ(second.settle_time, first.settle_time);
    for (std::size_t i = 0; i < a.particles.size(); ++i)
        ASSERT_EQ(a.particles.x[i], b.particles.x[i]) << "particle " << i;

    Scene f = build_scene(c);
    EXPECT_FALSE(prepare_deposit(c, f, 1, true).reused);  // --fresh

    // A damaged cache file (one byte in the middle changed, in the velocities, or bytes appended)
    // is not this deposit: it is settled again, to the same state, and the file rewritten whole.
    std::string bytes;
    {
        std::ifstream in(first.file, std::ios::binary);
        bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    for (const std::string& damaged :
         {bytes.substr(0, bytes.size() / 2) + "x" + bytes.substr(bytes.size() / 2 + 1),
          bytes + "junk"}) {
        std::ofstream(first.file, std::ios::binary | std::ios::trunc) << damaged;
        Scene d = build_scene(c);
        const DepositInfo again = prepare_deposit(c, d, 1, false);
        EXPECT_FALSE(again.reused);
        for (std::size_t i = 0; i < a.particles.size(); ++i)
            ASSERT_EQ(a.particles.x[i], d.particles.x[i]) << "particle " << i;
    }
    Scene e = build_scene(c);
    EXPECT_TRUE(prepare_deposit(c, e, 1, false).reused);  // the rewritten file is whole
}

// A stop flag set (Ctrl-C in surge run) ends the settling before its next step: nothing is
// cached, and the next run settles the deposit whole.
TEST(Deposit, AStopFlagEndsTheSettlingAndCachesNothing) {
    const Case c = load_case(deposit_case().string());
    fs::remove(fs::path(c.params.str("deposit.cache_dir")) /
               ("deposit-" + deposit_key(c, build_scene(c)) + ".bin"));
    Scene a = build_scene(c);
    const volatile std::sig_atomic_t stop = 1;
    const DepositInfo info = prepare_deposit(c, a, 1, true, &stop);
    EXPECT_TRUE(info.interrupted);
    EXPECT_FALSE(fs::exists(info.file)) << info.file;
    Scene b = build_scene(c);
    const DepositInfo whole = prepare_deposit(c, b, 1, true);
    EXPECT_FALSE(whole.interrupted);
    EXPECT_TRUE(fs::exists(whole.file));
}

// The key leaves out every downstream parameter, so the settled state must not depend on any of
// them either: a case with a smaller dt_max (debris_floor_friction), or with f_fric or f_col off
// (debris_collision, debris_original), settles exactly the deposit its base case settles.
TEST(Deposit, SettlingIgnoresEveryDownstreamParameter) {
    const fs::path cache = surge::test::test_dir("cache");
    // Heavy bodies, so that they reach the bed within the settling time and the bed's DEM
    // matters.
    const std::string heavy = "bodies.density=2500";
    const Case c = load_case(deposit_case().string(), {heavy});
    Scene a = build_scene(c);
    ASSERT_FALSE(prepare_deposit(c, a, 1, true).reused);
    const std::vector<std::vector<std::string>> overrides = {
        {"time.dt_max=5e-4", "time.courant=0.15"},
        {"dem.body_floor=false"},
        {"dem.body_body=false", "dem.body_floor=false"},
        {"dem.torque=true", "dem.substep_mode=fixed", "dem.fixed_substeps=20"},
    };
    for (const auto& o : overrides) {
        SCOPED_TRACE(o.front());
        fs::remove_all(cache);
        std::vector<std::string> set = o;
        set.push_back(heavy);
        const Case d = load_case(deposit_case().string(), set);
        Scene b = build_scene(d);
        EXPECT_EQ(deposit_key(c, build_scene(c)), deposit_key(d, b));
        ASSERT_FALSE(prepare_deposit(d, b, 1, true).reused);
        for (std::size_t i = 0; i < a.particles.size(); ++i)
            ASSERT_EQ(a.particles.x[i], b.particles.x[i]) << "particle " << i;
    }
}
