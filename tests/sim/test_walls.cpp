// Frames (renderer, particle files) leave out a gate once it has been removed.
// Walls hold the fluid out (mps.wall_no_penetration): a film one particle thick on the paper's
// 8-degree bed must run down the slope instead of sinking into the notches of the bed's particle
// lattice. Oracle: a gravity-driven laminar film of depth h with no slip at the bed has the mean
// speed u = g sin(th) h^2 / (3 nu) (Nusselt); for h = l0 = 7 mm and nu = 5e-5 m^2/s, 0.45 m/s.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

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

}  // namespace

TEST(Walls, ThinFilmRunsDownTheSlope) {
    const FilmResult on = run_film(true);
    const FilmResult off = run_film(false);
    const double nusselt = 9.81 * std::sin(8.0 * M_PI / 180.0) * 0.007 * 0.007 / (3 * 5.0e-5);
    std::printf("film 1 l0 thick, 1 s: mean advance %.3f m (Nusselt film %.3f m), %.0f %% moved "
                "< l0, lowest centre %+.4f m; without the condition %.3f m, %.0f %% stuck, "
                "lowest %+.4f m\n",
                on.mean_advance, nusselt, 100 * on.stuck_share, on.min_y, off.mean_advance,
                100 * off.stuck_share, off.min_y);
    EXPECT_GE(on.min_y, 0.0) << "no fluid centre below the bed face";
    EXPECT_LT(on.stuck_share, 0.05);
    // The condition is what holds the film out: without it centres sink into the bed's
    // lattice (measured -0.0043 m, 0.6 l0) and some stay there.
    EXPECT_LT(off.min_y, -0.25 * 0.007) << "without the condition no centre sank into the bed";
    EXPECT_GT(off.stuck_share, on.stuck_share);
    // The Nusselt film of thickness h = l0 moves at g sin th h^2 / (3 nu); started from rest it
    // gets there over the viscous time h^2 / nu (1 s here), so in 1 s it advances a little
    // less than that speed times 1 s. A film one particle thick has no exact thickness (the
    // centres lie l0/2 above the bed's face; the surface particles' PND is short), so the
    // bound is 0.5-1.25 times the Nusselt advance, a thickness within about +-12 % of l0 at
    // the top: measured 1.03 (0.460 m). A film the bed did not drag would slide 0.683 m (g sin
    // th t^2 / 2, 1.53 times), one held back by the lattice's notches less than half.
    EXPECT_GT(on.mean_advance, 0.5 * nusselt);
    EXPECT_LT(on.mean_advance, 1.25 * nusselt);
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
    const double frictionless = 0.5 * 9.81 * std::sin(8.0 * M_PI / 180.0);
    std::printf("film 1 l0 thick, 1 s: free slip advances %.3f m (frictionless slide %.3f m), no "
                "slip %.3f m; lowest centre %+.4f m\n",
                free.mean_advance, frictionless, drag.mean_advance, free.min_y);
    EXPECT_GT(free.mean_advance, 0.8 * frictionless);
    EXPECT_LT(free.mean_advance, frictionless);
    EXPECT_LT(drag.mean_advance, 0.8 * free.mean_advance) << "the no-slip bed drags the film";
    EXPECT_GE(free.min_y, 0.0);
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
