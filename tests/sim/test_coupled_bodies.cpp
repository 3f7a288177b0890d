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

// dem.accel_cap reaches the DEM in units of g; off by default (the cap is the MPS step's).
TEST(CoupledBodies, DemAccelerationCapIsACaseKeyInUnitsOfG) {
    const Case plain = tank_with_body("dem_cap_off", 1140.0, 0.025);
    EXPECT_EQ(SolverConfig::from(plain.params, 1).dem.max_accel, 0.0);
    const fs::path dir = surge::test::test_dir("dem_cap_on");
    std::ofstream(dir / "case.toml") << "extends = \"" + fs::path(plain.file).parent_path().string() +
                                            "\"\n[dem]\naccel_cap = 10.0\n";
    const Case capped = load_case(dir.string());
    EXPECT_NEAR(SolverConfig::from(capped.params, 1).dem.max_accel, 98.1, 1e-9);
}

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
    // Target 2 %; measured 0.98 % low at this coarse l0 = 4 mm (2026-12-24; 1.75 % before the
    // PPE coarse level's changes, 2.1 % with re_grad = 2.1).
    EXPECT_NEAR(p_sum / p_n, 1.0, 0.02) << "pressure / (rho g h) away from the body";
}

class FloatingBody : public ::testing::TestWithParam<std::string> {};

namespace {
// Where Archimedes puts the water surface above the centre of a floating plus of five l0 x l0
// squares (a column of three, the middle row three wide), in l0, for a body `ratio` times as
// dense as water: it displaces 5 ratio l0^2, filled from the bottom square (1 wide) up
// through the middle row (3 wide) into the top square (1 wide).
double archimedes_surface_above_centre(double ratio) {
    const double a = 5 * ratio;
    if (a <= 1) return -1.5 + a;
    if (a <= 4) return -0.5 + (a - 1) / 3;
    return 0.5 + (a - 4);
}

// The floating body's centre and Archimedes' height for it, both averaged over the steps of
// the last 0.5 s of 2 s (the body bobs on the MPS pressure noise by ~0.15 l0 from one rounding
// to another at a single moment), in l0 above the tank's bed. The surface is the top fluid
// centres away from the body and the walls plus l0/2 (the particle's own half).
struct Floating {
    double centre = 0, archimedes = 0;
};
Floating float_body(double density, const std::string& ppe_density) {
    const Case c = tank_with_body("float_" + ppe_density + "_" + std::to_string(int(density)),
                                  density, 0.08, ppe_density);
    Scene s = build_scene(c);
    Solver sol(s, SolverConfig::from(c.params, 1));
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
    EXPECT_GT(n, 10);
    n = std::max(n, 1);
    Floating f;
    f.centre = centre / n / l0;
    f.archimedes = surface / n / l0 - archimedes_surface_above_centre(density / 1000.0);
    return f;
}
}  // namespace

// Bodies of 600 and 800 kg/m^3 float where Archimedes puts them: the surface 1/6 l0 and 1/2 l0
// above their centres (archimedes_surface_above_centre), so the lighter one's centre sits
// 1/3 l0 higher at the same surface. Each centre sits a little above its Archimedes height
// (the MPS surface particles' short PND); the difference between the two densities cancels
// that offset and leaves Archimedes' own slope. Measured 2026-12-25 (session 32): with
// mps.ppe_density = water (the cases'), +0.19 and +0.13 l0 from Archimedes' heights, the
// lighter 0.485 l0 higher against Archimedes' 0.428 (the measured surfaces 0.095 l0 apart:
// the tank still sloshes from the rise); with 'particle', +0.31 and +0.09 l0, 0.517 against
// 0.299: that weighting floats the lighter body too high, one reason the cases keep 'water'
// (docs/validation.md). Until then the test floated one 700 kg/m^3 body within 0.5 l0, which a
// body of 600-850 kg/m^3 met as well.
TEST_P(FloatingBody, LightBodiesFloatAtArchimedesHeight) {
    const Floating light = float_body(600.0, GetParam()), heavy = float_body(800.0, GetParam());
    const double rise = light.centre - heavy.centre, want = light.archimedes - heavy.archimedes;
    std::printf(
        "floating bodies (%s): 600 kg/m^3 centre %+.2f l0 from Archimedes' height, "
        "800 kg/m^3 %+.2f l0; the lighter %.3f l0 higher, Archimedes %.3f l0\n",
        GetParam().c_str(), light.centre - light.archimedes, heavy.centre - heavy.archimedes, rise,
        want);
    const bool water = GetParam() == "water";
    EXPECT_NEAR(light.centre, light.archimedes, water ? 0.3 : 0.5);
    EXPECT_NEAR(heavy.centre, heavy.archimedes, water ? 0.3 : 0.5);
    EXPECT_NEAR(rise, want, water ? 0.12 : 0.3);
    EXPECT_GT(rise, 0.2) << "the lighter body floats higher";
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
