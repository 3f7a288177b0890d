// Rigid bodies in water (passively moving solid model + DEM floor contact):
//   a pumice body (1140 kg/m^3) sinks and comes to rest on the bed; a body lighter than water
//   rises and floats; the pressure away from the resting body stays hydrostatic.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>

#include "sim/case_file.hpp"
#include "sim/scene.hpp"
#include "sim/solver.hpp"
#include "tests/sim/test_dir.hpp"

namespace fs = std::filesystem;
using namespace surge::sim;

namespace {

Case tank_with_body(const std::string& name, double density, double y,
                    const std::string& ppe_density = "water") {
    const fs::path dir = surge::test::test_dir(name);
    std::ofstream(dir / "case.toml")
        << "[particles]\nl0 = 0.004\n[mps]\nppe_density = \"" + ppe_density +
               "\"\n[flume]\nlength = 0.16\nheight = 0.2\n[bodies]\ndensity = " +
               std::to_string(density) +
               "\n[[fluid_block]]\nshape = \"rect\"\nx0 = 0.0\nx1 = 0.16\ny1 = 0.15\n"
               "[[body]]\nx = 0.08\ny = " +
               std::to_string(y) + "\n";
    return load_case(dir.string());
}

}  // namespace

TEST(CoupledBodies, PumiceSinksAndRestsOnTheBedWithHydrostaticPressureAround) {
    const Case c = tank_with_body("sink", 1140.0, 0.025);
    Scene s = build_scene(c);
    Solver sol(s, SolverConfig::from(c.params, 1));
    const double l0 = c.params.real("particles.l0");
    const double y0 = s.bodies.xc[0].y();
    double p_sum = 0, y_sum = 0;
    int p_n = 0, y_n = 0;
    while (sol.time() < 3.5) {
        sol.step(3.5 - sol.time());
        if (sol.time() > 2.5) {
            // The resting body bobs by ~0.1 l0 on the MPS pressure noise: average its height.
            y_sum += s.bodies.xc[0].y();
            ++y_n;
            // h below the initial free surface (0.15 m), as in the hydrostatic case; a band
            // 0.12 m deep (30 l0), away from the body (> 8 l0 sideways).
            const double level = 0.15;
            for (std::size_t i = 0; i < s.particles.size(); ++i) {
                const Vec& x = s.particles.x[i];
                if (s.particles.kind[i] != Kind::Fluid || std::abs(x.x() - 0.08) < 8 * l0 ||
                    x.x() < 4 * l0 || x.x() > 0.16 - 4 * l0 ||
                    std::abs(x.y() - 0.03) > 0.5 * l0)
                    continue;
                p_sum += s.particles.p[i] / (1000.0 * 9.81 * (level - x.y()));
                ++p_n;
            }
        }
    }
    // The plus shape's lowest particle rests on the bed surface (centre at 1.5 l0), within one
    // particle diameter: MPS keeps about a particle's width of water film under it.
    const double y_rest = y_sum / y_n;
    EXPECT_LT(y_rest, y0 - 0.5 * (y0 - 1.5 * l0));
    EXPECT_NEAR(y_rest, 1.5 * l0, 1.0 * l0);
    EXPECT_LT(s.bodies.vc[0].norm(), 0.05);
    ASSERT_GT(p_n, 100);
    std::printf("pumice at rest: centre %.1f mm above the bed, pressure away from it %.2f %% of "
                "rho g h\n", 1000 * y_rest, 100 * (p_sum / p_n - 1));
    // Target 2 %; measured 1.75 % low at this coarse l0 = 4 mm (2.1 % with re_grad = 2.1).
    EXPECT_NEAR(p_sum / p_n, 1.0, 0.02) << "pressure / (rho g h) away from the body";
}

class FloatingBody : public ::testing::TestWithParam<std::string> {};

TEST_P(FloatingBody, LightBodyRisesAndFloats) {
    const Case c = tank_with_body("float_" + GetParam(), 700.0, 0.08, GetParam());
    Scene s = build_scene(c);
    Solver sol(s, SolverConfig::from(c.params, 1));
    // Floating as Archimedes has it: a plus of five l0 x l0 squares (a column of three, the
    // middle row three wide) of 700 kg/m^3 displaces 0.7 x 5 = 3.5 l0^2 of water: the bottom
    // square (1) and 2.5 of the middle row's 3, so the water surface lies 1/3 l0 above the
    // body's centre. The surface is the top fluid centres away from the body plus l0/2 (the
    // particle's own half), averaged over those columns. The body bobs on the MPS pressure
    // noise (by ~0.15 l0 from one rounding to another at a single moment), so both are
    // averaged over the steps of the last 0.5 s. Measured 2026-12-24: the centre 0.11 l0 above
    // that with mps.ppe_density = water, 0.37 l0 with 'particle' (the PPE weighting the pairs by
    // their density; with the code of 2026-12-18, 0.32-0.37 l0 with 'water'); a 200 kg/m^3 body
    // would sit 0.83 l0 higher than this one, a 1000 kg/m^3 one 0.5 l0 lower.
    const double l0 = c.params.real("particles.l0");
    auto surface_now = [&] {
        std::map<long, double> top;  // column -> highest fluid centre
        for (std::size_t i = 0; i < s.particles.size(); ++i) {
            if (s.particles.kind[i] != Kind::Fluid) continue;
            const Vec& x = s.particles.x[i];
            if (std::abs(x.x() - s.bodies.xc[0].x()) < 6 * l0 || x.x() < 3 * l0 ||
                x.x() > 0.16 - 3 * l0)
                continue;  // next to the body or a wall
            const long col = std::lround(x.x() / l0);
            top[col] = std::max(top.count(col) ? top[col] : -1.0, x.y());
        }
        EXPECT_GT(top.size(), 10u);
        double sum = 0;
        for (const auto& [col, y] : top) sum += y;
        return sum / static_cast<double>(std::max<std::size_t>(top.size(), 1)) + 0.5 * l0;
    };
    double surface = 0, centre = 0;
    int n = 0;
    while (sol.time() < 2.0) {
        sol.step(2.0 - sol.time());
        if (sol.time() <= 1.5) continue;
        surface += surface_now();
        centre += s.bodies.xc[0].y();
        ++n;
    }
    ASSERT_GT(n, 10);
    surface /= n;
    centre /= n;
    const double want = surface - l0 / 3.0;
    std::printf("floating body: centre %.2f l0 above Archimedes' height\n", (centre - want) / l0);
    EXPECT_NEAR(centre, want, 0.5 * l0) << "surface " << surface << " m, centre " << centre
                                        << " m (means over the last 0.5 s)";
}

INSTANTIATE_TEST_SUITE_P(CoupledBodies, FloatingBody, ::testing::Values("water", "particle"));

TEST(CoupledBodies, ShapeIsPreservedInTheCoupledStep) {
    const Case c = tank_with_body("shape", 1140.0, 0.05);
    Scene s = build_scene(c);
    Solver sol(s, SolverConfig::from(c.params, 1));
    std::vector<std::uint32_t> m(s.bodies.members.begin(), s.bodies.members.end());
    ASSERT_EQ(m.size(), 5u);
    auto dist = [&](std::size_t a, std::size_t b) {
        return (s.particles.x[m[a]] - s.particles.x[m[b]]).norm();
    };
    double d0[5][5];
    for (std::size_t a = 0; a < 5; ++a)
        for (std::size_t b = 0; b < 5; ++b) d0[a][b] = dist(a, b);
    while (sol.time() < 0.5) sol.step(0.5 - sol.time());
    for (std::size_t a = 0; a < 5; ++a)  // all ten member distances
        for (std::size_t b = a + 1; b < 5; ++b)
            EXPECT_NEAR(dist(a, b) / d0[a][b], 1.0, 1e-9) << a << "-" << b;
}

// Bodies generated inside the impounded water keep its volume (the paper drops them into it,
// Sec. 4.1): the paper's reservoir holds as many fluid particles with 20, 80 or 100 bodies as
// without, the displaced ones on top of it (higher than the clear water's surface), and with
// bodies.displace_water = false the bodies take their room from the water.
TEST(CoupledBodies, BodiesDisplaceTheWaterInsteadOfRemovingIt) {
    auto fluid = [](int bodies, bool displace, double* top = nullptr) {
        Case c = load_case(std::string(SURGE_SOURCE_DIR) + "/cases/debris_surge");
        c.params.set("bodies.count", std::int64_t{bodies}, "test");
        c.params.set("bodies.displace_water", displace, "test");
        const Scene s = build_scene(c);
        double ymax = 0;
        for (std::size_t i = 0; i < s.particles.size(); ++i)
            if (s.particles.kind[i] == Kind::Fluid)
                ymax = std::max(ymax, s.particles.x[i].y() * std::cos(8.0 * M_PI / 180.0) -
                                          s.particles.x[i].x() * std::sin(8.0 * M_PI / 180.0));
        if (top) *top = ymax;
        return s.count(Kind::Fluid);
    };
    double clear_top = 0, top80 = 0;
    const int clear = fluid(0, true, &clear_top);
    EXPECT_EQ(fluid(20, true), clear);
    EXPECT_EQ(fluid(80, true, &top80), clear);
    EXPECT_EQ(fluid(100, true), clear);
    EXPECT_GT(top80, clear_top) << "the displaced water went nowhere above the surface";
    EXPECT_LT(fluid(80, false), clear - 400) << "bodies.displace_water = false keeps the old loss";
}

// Without the bed in the DEM only the wall particles' pressure holds a body up, and a heavy one
// sinks into the bed (as bodies driven into a corner by others' contacts did): the walls hold
// the bodies out as wholes, as they hold the fluid (mps.wall_no_penetration).
TEST(CoupledBodies, WallsHoldAHeavyBodyOutWithoutTheBedInTheDem) {
    const fs::path dir = surge::test::test_dir();
    std::ofstream(dir / "case.toml") << "[particles]\nl0 = 0.004\n"
                                        "[flume]\nlength = 0.16\nheight = 0.2\n"
                                        "[bodies]\ndensity = 8000.0\n"
                                        "[dem]\nbody_floor = false\nbody_body = false\n"
                                        "[floor]\nend_walls = false\n"
                                        "[[fluid_block]]\nshape = \"rect\"\nx0 = 0.0\nx1 = 0.16\n"
                                        "y1 = 0.1\n"
                                        "[[body]]\nx = 0.08\ny = 0.05\n";
    const Case c = load_case(dir.string());
    Scene s = build_scene(c);
    Solver sol(s, SolverConfig::from(c.params, 1));
    double lowest = 1.0;
    while (sol.time() < 0.8) {
        sol.step(0.8 - sol.time());
        for (auto k = s.bodies.member_off[0]; k < s.bodies.member_off[1]; ++k)
            lowest = std::min(lowest, s.particles.x[s.bodies.members[k]].y());
    }
    EXPECT_GE(lowest, 0.0) << "a member's centre went below the bed face";
    EXPECT_GT(sol.stats().body_wall_penetrations, 0) << "the body never reached the bed";
}
