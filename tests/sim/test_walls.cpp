// Frames (renderer, particle files) leave out a gate once it has been removed.
// Walls hold the fluid out (mps.wall_no_penetration): a film one particle thick on the paper's
// 8-degree bed must run down the slope instead of sinking into the notches of the bed's particle
// lattice. The no-slip bed's drag on a film resolved by 6 and 12 particles, against the analytic
// start-up of a laminar film (Walls.ResolvedFilm...).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "sim/case_file.hpp"
#include "sim/run.hpp"
#include "sim/scene.hpp"
#include "sim/solver.hpp"
#include "tests/sim/test_dir.hpp"

namespace fs = std::filesystem;
using namespace surge::sim;

namespace {

struct FilmResult {
    double mean_advance = 0;  // mean x displacement of the fluid [m]
    double stuck_share = 0;   // share of fluid particles that moved less than l0
    double min_y = 0;         // lowest fluid centre over the run [m]
};

FilmResult run_film(bool no_penetration, const char* slip = "no_slip") {
    const fs::path dir = surge::test::test_dir(std::string(no_penetration ? "on-" : "off-") + slip);
    std::ofstream(dir / "case.toml")
        << "[physics]\nslope_deg = 8.0\n[particles]\nl0 = 0.007\n"
           "[fluid]\nviscosity = 5.0e-5\n[flume]\nlength = 2.0\nheight = 0.1\n"
           "[mps]\nwall_no_penetration = "
        << (no_penetration ? "true" : "false") << "\nwall_slip = \"" << slip
        << "\"\n[time]\nend = 1.0\n"
           "[[fluid_block]]\nshape = \"rect\"\nx0 = 0.1\nx1 = 0.8\ny0 = 0.0\ny1 = 0.007\n";
    const Case c = load_case(dir.string());
    Scene s = build_scene(c);
    Solver sol(s, SolverConfig::from(c.params, 1));
    std::vector<Vec> x0;
    for (std::size_t i = 0; i < s.particles.size(); ++i)
        if (s.particles.kind[i] == Kind::Fluid) x0.push_back(s.particles.x[i]);
    FilmResult r;
    r.min_y = 1e9;
    while (sol.time() < 1.0) {
        sol.step(1.0 - sol.time());
        for (std::size_t i = 0; i < s.particles.size(); ++i)
            if (s.particles.kind[i] == Kind::Fluid) r.min_y = std::min(r.min_y, s.particles.x[i].y());
    }
    std::size_t k = 0;
    int stuck = 0;
    for (std::size_t i = 0; i < s.particles.size(); ++i)
        if (s.particles.kind[i] == Kind::Fluid) {
            const double dx = s.particles.x[i].x() - x0[k++].x();
            r.mean_advance += dx;
            if (dx < c.params.real("particles.l0")) ++stuck;
        }
    r.mean_advance /= static_cast<double>(k);
    r.stuck_share = static_cast<double>(stuck) / static_cast<double>(k);
    return r;
}

// A laminar film of depth h on a bed at slope th, at rest at t = 0, with no slip at y = 0 and
// no stress at the surface y = h: u_t = nu u_yy + g sin th. Its velocity is the steady
// (Nusselt) profile less the decaying modes sin(lam_n y / h), lam_n = (2n - 1) pi / 2:
//   u(y, t) = (g sin th / nu) [h y - y^2 / 2 - sum_n (2 h^2 / lam_n^3) sin(lam_n y / h)
//             exp(-lam_n^2 nu t / h^2)],
// whose depth mean is (g sin th h^2 / nu) [1/3 - sum_n (2 / lam_n^4) exp(-lam_n^2 nu t / h^2)]
// and whose mean advance from rest is the integral of that over time.
constexpr double kGSin8 = 9.81 * 0.13917310096006544;  // g sin(8 deg)
double film_u(double y, double t, double h, double nu) {
    double u = h * y - 0.5 * y * y;
    for (int n = 1; n <= 200; ++n) {
        const double lam = (2 * n - 1) * M_PI / 2;
        u -= 2 * h * h / (lam * lam * lam) * std::sin(lam * y / h) *
             std::exp(-lam * lam * nu * t / (h * h));
    }
    return kGSin8 / nu * u;
}
double film_mean_u(double t, double h, double nu) {
    double s = 1.0 / 3;
    for (int n = 1; n <= 200; ++n) {
        const double lam = (2 * n - 1) * M_PI / 2;
        s -= 2 / std::pow(lam, 4) * std::exp(-lam * lam * nu * t / (h * h));
    }
    return kGSin8 * h * h / nu * s;
}
double film_mean_advance(double t, double h, double nu) {
    double s = t / 3;
    for (int n = 1; n <= 200; ++n) {
        const double lam = (2 * n - 1) * M_PI / 2;
        const double rate = lam * lam * nu / (h * h);
        s -= 2 / std::pow(lam, 4) * (1 - std::exp(-rate * t)) / rate;
    }
    return kGSin8 * h * h / nu * s;
}

}  // namespace

TEST(Walls, ThinFilmRunsDownTheSlope) {
    const FilmResult on = run_film(true);
    const FilmResult off = run_film(false);
    const double startup = film_mean_advance(1.0, 0.007, 5.0e-5);
    const double frictionless = 0.5 * kGSin8;  // g sin th t^2 / 2 in 1 s
    std::printf(
        "film 1 l0 thick, 1 s: mean advance %.3f m (a film 1 l0 deep with no slip at the "
        "bed's face: %.3f m; frictionless %.3f m), %.0f %% moved < l0, lowest centre "
        "%+.4f m; without the condition %.3f m, %.0f %% stuck, lowest %+.4f m\n",
        on.mean_advance, startup, frictionless, 100 * on.stuck_share, on.min_y, off.mean_advance,
        100 * off.stuck_share, off.min_y);
    EXPECT_GE(on.min_y, 0.0) << "no fluid centre below the bed face";
    EXPECT_LT(on.stuck_share, 0.05);
    // The condition is what holds the film out: without it centres sink into the bed's
    // lattice (measured -0.0043 m, 0.6 l0) and some stay there.
    EXPECT_LT(off.min_y, -0.25 * 0.007) << "without the condition no centre sank into the bed";
    EXPECT_GT(off.stuck_share, on.stuck_share);
    // Between the analytic bounds: a film 1 l0 deep started from rest with no slip at the bed's
    // face advances 0.285 m in 1 s (1 s is 1.0 viscous times h^2 / nu: film_mean_advance), one
    // the bed did not drag 0.683 m. The MPS bed's no-slip plane lies below its face (the resolved
    // films below: 0.56-0.87 l0), which for a film one particle deep is most of its depth:
    // measured 0.460 m, 1.61 times the face's figure. One held back by the lattice's notches
    // would advance less than the face's figure; one the bed hardly dragged, over 0.8 times the
    // frictionless slide (free slip: 0.58 m, the next test).
    EXPECT_GT(on.mean_advance, startup);
    EXPECT_LT(on.mean_advance, 0.8 * frictionless);
}

// mps.wall_slip = free_slip leaves the walls out of the viscosity term, so nothing but the
// pressure acts on the film along the bed. Oracle: a block sliding without friction down the
// 8-degree bed advances g sin(th) t^2 / 2 = 0.683 m in 1 s. The wall particles' pressure still
// pushes on the film over the bumps of the bed's lattice: measured 0.58 m (re_grad 3.1; 0.54 m
// with 2.1; the collision model and the acceleration cap make no difference), so the bound is
// 80-100 % of the frictionless slide.
TEST(Walls, FreeSlipFilmSlidesNearlyAsFarAsWithoutFriction) {
    const FilmResult free = run_film(true, "free_slip");
    const FilmResult drag = run_film(true, "no_slip");
    const double frictionless = 0.5 * kGSin8;
    std::printf("film 1 l0 thick, 1 s: free slip advances %.3f m (frictionless slide %.3f m), no "
                "slip %.3f m; lowest centre %+.4f m\n",
                free.mean_advance, frictionless, drag.mean_advance, free.min_y);
    EXPECT_GT(free.mean_advance, 0.8 * frictionless);
    EXPECT_LT(free.mean_advance, frictionless);
    // free_slip_bed leaves the bed alone out of the viscosity term: the film, which never comes
    // within reach of an end wall, slides exactly as with free slip everywhere.
    EXPECT_EQ(run_film(true, "free_slip_bed").mean_advance, free.mean_advance);
    EXPECT_LT(drag.mean_advance, 0.8 * free.mean_advance) << "the no-slip bed drags the film";
    EXPECT_GE(free.min_y, 0.0);
}

// mps.wall_slip = free_slip_bed keeps the end walls no slip: water falling along the end wall
// (a column 0.1 m wide and 0.2 m high released against it, nu = 1e-3 m^2/s) is dragged there
// as with no slip everywhere, not as with free slip. The speed normal to the bed of the fluid
// within 1.5 l0 of the end wall's face and over 0.06 m above the bed (out of the bed's reach,
// sqrt(nu t) = 0.01 m) after 0.1 s.
namespace {
double fall_along_end_wall(const char* slip) {
    const fs::path dir = surge::test::test_dir(std::string("end-") + slip);
    std::ofstream(dir / "case.toml")
        << "[particles]\nl0 = 0.005\n[fluid]\nviscosity = 1.0e-3\n[flume]\nlength = 0.3\n"
           "height = 0.3\n[mps]\nwall_slip = \""
        << slip
        << "\"\n[time]\nend = 0.1\n[[fluid_block]]\nshape = \"rect\"\nx0 = 0.2\nx1 = 0.3\n"
           "y0 = 0.0\ny1 = 0.2\n";
    const Case c = load_case(dir.string());
    Scene s = build_scene(c);
    Solver sol(s, SolverConfig::from(c.params, 1));
    while (sol.time() < 0.1 - 1e-12) sol.step(0.1 - sol.time());
    double v = 0;
    int n = 0;
    for (std::size_t i = 0; i < s.particles.size(); ++i)
        if (s.particles.kind[i] == Kind::Fluid && s.particles.x[i].x() > 0.3 - 1.5 * 0.005 &&
            s.particles.x[i].y() > 0.06) {
            v += s.particles.v[i].y();
            ++n;
        }
    EXPECT_GT(n, 10) << slip;
    return v / std::max(n, 1);
}
}  // namespace

TEST(Walls, FreeSlipOnTheBedKeepsTheEndWallsNoSlip) {
    const double no = fall_along_end_wall("no_slip"), free = fall_along_end_wall("free_slip"),
                 bed = fall_along_end_wall("free_slip_bed");
    std::printf(
        "falling along the end wall after 0.1 s: %.4f m/s with no slip, %.4f with "
        "free slip, %.4f with free slip on the bed only\n",
        no, free, bed);
    // Measured: -0.226 m/s with no slip, -0.460 with free slip, -0.224 on the bed only.
    EXPECT_LT(free, 1.2 * no) << "free slip lets the water next to the end wall fall faster";
    EXPECT_NEAR(bed, no, 0.05 * std::abs(no)) << "the end wall drags as with no slip";
}

namespace {
struct FilmProfile {
    double mean_u = 0, mean_u_analytic = 0;  // depth-mean speed along the bed [m/s]
    std::vector<double> y, u, u_analytic;    // per lattice layer, bed upwards
};

// A film `layers` particles deep, 1.6 m long, on the 8-degree bed, released from rest with
// nu = 1e-3 m^2/s; after 0.5 s (0.28 viscous times h^2 / nu) the speed along the bed of the
// particles in the middle 0.6 m of the film, layer by layer, against film_u at their mean
// height. The film's ends reach in at most sqrt(g h cos th) t = 0.32 m by then.
FilmProfile run_resolved_film(int layers, double l0) {
    const double nu = 1e-3, t_end = 0.5, h = layers * l0;
    const fs::path dir = surge::test::test_dir("layers-" + std::to_string(layers));
    std::ofstream(dir / "case.toml")
        << "[physics]\nslope_deg = 8.0\n[particles]\nl0 = " << l0 << "\n[fluid]\nviscosity = " << nu
        << "\n[flume]\nlength = 3.0\nheight = 0.2\n[time]\nend = " << t_end
        << "\n[[fluid_block]]\nshape = \"rect\"\nx0 = 0.2\nx1 = 1.8\ny0 = 0.0\ny1 = " << h << "\n";
    const Case c = load_case(dir.string());
    Scene s = build_scene(c);
    Solver sol(s, SolverConfig::from(c.params, 1));
    while (sol.time() < t_end - 1e-12) sol.step(t_end - sol.time());
    const auto& P = s.particles;
    double xmin = 1e9, xmax = -1e9;
    for (std::size_t i = 0; i < P.size(); ++i)
        if (P.kind[i] == Kind::Fluid) {
            xmin = std::min(xmin, P.x[i].x());
            xmax = std::max(xmax, P.x[i].x());
        }
    const double xc = 0.5 * (xmin + xmax);
    std::vector<double> su(layers, 0), sy(layers, 0);
    std::vector<int> n(layers, 0);
    for (std::size_t i = 0; i < P.size(); ++i)
        if (P.kind[i] == Kind::Fluid && std::abs(P.x[i].x() - xc) < 0.3) {
            const int k = std::clamp(static_cast<int>(P.x[i].y() / l0), 0, layers - 1);
            su[k] += P.v[i].x();
            sy[k] += P.x[i].y();
            ++n[k];
        }
    FilmProfile f;
    int total = 0;
    for (int k = 0; k < layers; ++k) {
        if (n[k] == 0) continue;
        f.y.push_back(sy[k] / n[k]);
        f.u.push_back(su[k] / n[k]);
        f.u_analytic.push_back(film_u(f.y.back(), t_end, h, nu));
        f.mean_u += su[k];
        total += n[k];
    }
    f.mean_u /= total;
    f.mean_u_analytic = film_mean_u(t_end, h, nu);
    return f;
}
}  // namespace

// The no-slip bed's drag on a film the lattice resolves, against the analytic start-up of a
// laminar film from rest (film_u, no slip at the bed's face y = 0). The wall particles at zero
// velocity put the MPS bed's no-slip plane below its face: fitting the analytic film with its
// no-slip plane at -d to the depth-mean speeds gives d = 0.79 l0 (6 layers, l0 = 7 mm) and
// 0.87 l0 (12 layers, 3.5 mm), 0.56-0.78 l0 with nu = 5e-4 to 2e-3: a slip of the order of l0
// that the films' speed shows as an error of first order in l0 (measured +19.1 % at 6 layers,
// +11.1 % at 12). So at the paper's l0 = 7 mm a flow a few particles deep is dragged less than
// a no-slip bed at its face would drag it, not more.
TEST(Walls, ResolvedFilmStartsUpAsTheAnalyticLaminarFilm) {
    const FilmProfile f6 = run_resolved_film(6, 0.007), f12 = run_resolved_film(12, 0.0035);
    for (const FilmProfile* f : {&f6, &f12}) {
        std::printf(
            "film %zu layers, 0.5 s: depth-mean speed %.4f m/s against %.4f analytic "
            "(%+.1f %%)\n",
            f->u.size(), f->mean_u, f->mean_u_analytic, 100 * (f->mean_u / f->mean_u_analytic - 1));
        for (std::size_t k = 0; k < f->u.size(); ++k)
            std::printf("  y %.4f m: u %.4f m/s, analytic %.4f\n", f->y[k], f->u[k],
                        f->u_analytic[k]);
    }
    ASSERT_EQ(f6.u.size(), 6u);
    ASSERT_EQ(f12.u.size(), 12u);
    const double e6 = f6.mean_u / f6.mean_u_analytic - 1,
                 e12 = f12.mean_u / f12.mean_u_analytic - 1;
    // The bed drags (a frictionless film: g sin th t = 0.68 m/s, +67 %), and hardly more than
    // no slip at its face would (its slip is of the order of l0: the error is positive).
    EXPECT_GT(e6, -0.05);
    EXPECT_GT(e12, -0.05);
    EXPECT_LT(e6, 0.25);
    EXPECT_LT(e12, 0.15);
    // Converging: halving l0 takes at least 30 % off the error (measured 42 %).
    EXPECT_LT(e12, 0.7 * e6);
    // A shear profile: the speed grows from the bed up, and the top layer, least touched by
    // the bed's slip, is within 10 % of the analytic speed there (measured +6.6 %, +6.5 %).
    for (const FilmProfile* f : {&f6, &f12}) {
        for (std::size_t k = 1; k < f->u.size(); ++k) EXPECT_GT(f->u[k], f->u[k - 1]) << k;
        EXPECT_NEAR(f->u.back() / f->u_analytic.back(), 1.0, 0.10);
    }
}

namespace {
class GateFrames : public FrameSink {
public:
    double gate_x = 0;
    int first_in_gate = -1, last_in_gate = -1;
    std::string name() const override { return "test"; }
    void begin(const SceneInfo&) override {}
    void consume(std::shared_ptr<const Frame> f) override {
        int n = 0;  // wall/dummy particles in the gate's columns (upstream face at gate_x)
        for (std::size_t i = 0; i < f->x.size(); ++i)
            if ((f->kind[i] == Kind::Wall || f->kind[i] == Kind::Dummy) && f->x[i].y() > 0 &&
                f->x[i].x() > gate_x && f->x[i].x() < gate_x + 0.05)
                ++n;
        if (first_in_gate < 0) first_in_gate = n;
        last_in_gate = n;
    }
    bool finish(const RunRecord&) override { return true; }
};
}  // namespace

TEST(Walls, OpenedGateIsLeftOutOfTheFrames) {
    const fs::path dir = surge::test::test_dir();
    std::ofstream(dir / "case.toml")
        << "[particles]\nl0 = 0.01\n[flume]\nlength = 0.6\nheight = 0.2\ngate_x = 0.2\n"
           "gate_open_time = 0.05\n[time]\nend = 0.1\n[output]\ninterval = 0.02\n"
           "[[fluid_block]]\nshape = \"rect\"\nx0 = 0.0\nx1 = 0.2\ny1 = 0.1\n";
    const Case c = load_case(dir.string());
    RunOptions o;
    o.out_dir = (dir / "out").string();
    GateFrames sink;
    sink.gate_x = 0.2;
    const RunResult r = run_case(c, o, {&sink});
    ASSERT_TRUE(r.completed) << r.message;
    EXPECT_GT(sink.first_in_gate, 20) << "the closed gate is in the first frame";
    EXPECT_EQ(sink.last_in_gate, 0) << "the removed gate is not drawn";
}
