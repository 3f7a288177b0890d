// Regression tests of the paper's cases at a coarse, fast setting (issue "reproduce the paper").
// Oracles are analytic or the paper's reported behaviour, never our own earlier output:
//   water_slope: the final load equals the still-water load of the reservoir's volume pooled
//                against the wall, rho g cos(theta) h^2 / 2 x width with h from the volume
//                (the paper's Sec. 3 reservoir: h = 0.15 m -> 10.93 N);
//   debris models (suite PaperDebris*, label "slow", ~2 min): each contact model runs to the
//                wall and stays stable with every body rigid (asserted); the orderings the
//                paper reports are printed as held or not, none asserted: at the paper's
//                resolution most do not hold (cases/debris_surge/README.md), and asserting a
//                miss would make the test a record of our own output.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "sim/case_file.hpp"
#include "sim/paper_orderings.hpp"
#include "sim/run.hpp"
#include "tests/sim/run_files.hpp"
#include "tests/sim/test_dir.hpp"

namespace fs = std::filesystem;
using namespace surge::sim;

namespace {

nlohmann::json run_and_read(const std::string& case_dir, const std::string& name,
                            const std::vector<std::string>& overrides) {
    const fs::path out = surge::test::test_dir(name);
    const Case c = load_case(std::string(SURGE_SOURCE_DIR) + "/cases/" + case_dir, overrides);
    RunOptions opts;
    opts.out_dir = out.string();
    const RunResult r = run_case(c, opts, {});
    EXPECT_TRUE(r.completed) << case_dir << ": " << r.message;
    return surge::test::read_json(out / "summary.json");
}

}  // namespace

// The reservoir of water_slope (triangle 1.067 m x 0.15 m on the 8 degree bed) released 0.5 m
// upstream of the wall at l0 = 10 mm; after 6 s it rests against the wall. MPS leaves about one
// particle layer on the 0.5 m of bed (~6 % of the volume at this l0), inside the 10 % target.
TEST(PaperWaterSlope, FinalLoadIsTheStillWaterLoadOfTheReservoir) {
    const auto j = run_and_read("water_slope", "water_slope",
                                {"particles.l0=0.01", "flume.length=1.567", "time.end=6",
                                 "render.enabled=false"});
    const double theta = 8.0 * M_PI / 180.0, rho = 1000.0, g = 9.81, width = 0.1;
    // Volume per unit width of the reservoir triangle; pooled against a wall normal to the bed
    // it is again a right triangle, depth h at the wall and length h / tan(theta).
    const double area = 0.5 * 1.067 * 0.15;
    const double h = std::sqrt(2.0 * area * std::tan(theta));
    const double expected = 0.5 * rho * g * std::cos(theta) * h * h * width;
    EXPECT_NEAR(expected, 10.93, 0.01);
    const double final_load = j["load"]["final_load_N"].get<double>();
    std::printf("water_slope (coarse): final load %.2f N vs still water %.2f N (%+.1f %%)\n",
                final_load, expected, 100.0 * (final_load / expected - 1.0));
    EXPECT_NEAR(final_load, expected, 0.10 * expected);
    EXPECT_GT(j["load"]["impact_time_s"].get<double>(), 0.0);
}

// One impact time for the whole run: the surge measures (summary.json "surge") and the frames
// the sinks see (contact sheet, video labels) use the impact of the files' centred average,
// which the step loop knows only window / 2 samples after it; the frames are held that long,
// so the impact's own frame knows it and each frame carries load.csv's average at its time.
// A dam break with two bodies on a flume 0.12 m long reaches the end wall at ~0.08 s.
namespace {
struct ImpactSink : FrameSink {
    double first_impact_frame = -1, frame_impact = -1, record_impact = -2;
    std::vector<std::pair<double, double>> load_avg;  // (time, load_avg) of every frame
    std::string name() const override { return "impact"; }
    void begin(const SceneInfo&) override {}
    void consume(std::shared_ptr<const Frame> f) override {
        load_avg.emplace_back(f->time, f->load_avg);
        if (f->impact_time >= 0 && frame_impact < 0) {
            frame_impact = f->impact_time;
            first_impact_frame = f->time;
        }
        if (frame_impact >= 0) {
            EXPECT_EQ(f->impact_time, frame_impact) << "frame at " << f->time;
        }
    }
    bool finish(const RunRecord& r) override {
        record_impact = r.impact_time;
        return true;
    }
};
}  // namespace

TEST(PaperSurgeMeasures, TakenAtTheImpactTimeOfTheLoadFile) {
    const fs::path out = surge::test::test_dir();
    const Case c = load_case(std::string(SURGE_SOURCE_DIR) + "/cases/dam_break",
                             {"flume.length=0.12", "time.end=0.1", "output.interval=0.002",
                              "bodies.count=2", "bodies.region_x0=0.005", "bodies.region_x1=0.05",
                              "bodies.region_y0=0.003", "bodies.region_y1=0.03"});
    RunOptions opts;
    opts.out_dir = out.string();
    ImpactSink sink;
    ASSERT_TRUE(run_case(c, opts, {&sink}).completed);
    const auto j = surge::test::read_json(out / "summary.json");
    const double impact = j["load"]["impact_time_s"].get<double>();
    ASSERT_GT(impact, 0.0);
    EXPECT_EQ(j["surge"]["at_time_s"].get<double>(), impact);
    EXPECT_EQ(sink.frame_impact, impact);
    EXPECT_EQ(sink.record_impact, impact);
    // The frame at the impact's sample is the first to carry it (frames every 2 ms, at the
    // samples' times): none before it, none after it without it.
    EXPECT_DOUBLE_EQ(sink.first_impact_frame, impact);
    // Each frame's average is load.csv's at its time, the last frames' too (the window shrinks
    // there as the file's does).
    const auto rows = surge::test::read_csv(out / "load.csv", nullptr);
    ASSERT_EQ(sink.load_avg.size(), rows.size());
    for (std::size_t i = 0; i < rows.size(); ++i) {
        EXPECT_NEAR(sink.load_avg[i].first, rows[i][0], 1e-9);
        EXPECT_NEAR(sink.load_avg[i].second, rows[i][2],
                    1e-8 * (1 + std::abs(rows[i][2])))  // 9 digits
            << "frame at " << sink.load_avg[i].first;
    }
}

// The six debris cases on a short flume: the force meter 1.5 m below the gate instead of 5 m,
// run for 2.5 s (impact at ~1 s). Same deposits as the paper cases (80, 20, 100 bodies settled
// behind the gate, cached under the test's temporary folder), same contact models.
namespace {
struct DebrisFigures {
    double impact = 0, peak = 0, peak_after = 0, final_load = 0, rise = 0, share = 0, depth = 0;
};

DebrisFigures run_debris(const std::string& name) {
    const std::string cache = surge::test::test_dir("cache", false).string();
    const auto j = run_and_read(name, name,
                                {"flume.length=2.92", "time.end=2.5", "render.enabled=false",
                                 "stability.on_instability=reduce_dt",
                                 "deposit.cache_dir=" + cache});
    DebrisFigures f;
    const auto& l = j["load"];
    f.impact = l["impact_time_s"].get<double>();
    f.peak = l["peak_load_N"].get<double>();
    f.peak_after = l["peak_time_after_impact_s"].get<double>();
    f.final_load = l["final_load_N"].get<double>();
    f.rise = l["rise_time_s"].get<double>();
    if (j.contains("surge") && j["surge"].is_object()) {
        f.share = j["surge"].value("front_body_share", 0.0);
        f.depth = j["surge"].value("front_depth_m", 0.0);
    }
    // Runs to the wall, stays stable, every body stays rigid.
    EXPECT_EQ(j["status"], "completed") << name;
    EXPECT_GT(f.impact, 0.0) << name << ": the flow never reached the force meter";
    // No water outruns the ideal dam-break front on the incline: from the gate, where the
    // reservoir is h0 = 0.2 m deep (normal to the bed), the shallow-water (Ritter) front in the
    // frame falling along the bed with g sin th runs at 2 sqrt(g cos th h0), so it is at most
    // 2 sqrt(g cos th h0) t + g sin th t^2 / 2 down the bed: 1.5 m at t = 0.46 s.
    {
        const double th = 8.0 * M_PI / 180.0, c0 = std::sqrt(9.81 * std::cos(th) * 0.2);
        const double a = 0.5 * 9.81 * std::sin(th);
        const double t_ritter = (-2 * c0 + std::sqrt(4 * c0 * c0 + 4 * a * 1.5)) / (2 * a);
        EXPECT_GT(f.impact, t_ritter) << name << ": the impact before the ideal front's arrival";
    }
    EXPECT_TRUE(std::isfinite(f.peak) && f.peak > 0.5) << name;
    EXPECT_LT(j["stability"]["body_shape_error_max_over_l0"].get<double>(), 1e-6) << name;
    // debris_original: the bodies' impact on the wall with no floor contact throws a fluid
    // particle out at ~14 m/s at t ~ 1.06 s; the run goes on at half the time step.
    const auto retries = j["stability"]["retries"].size();
    EXPECT_LE(retries, 2u) << name;
    std::printf("%-22s impact %.2f s  peak %6.1f N at +%.2f s  final %5.1f N  rise %.2f s  "
                "front share %.2f  depth %.3f m  dt retries %zu\n",
                name.c_str(), f.impact, f.peak, f.peak_after, f.final_load, f.rise, f.share,
                f.depth, retries);
    return f;
}
}  // namespace

TEST(PaperDebris, ContactModelsAndBodyCountsOnAShortFlume) {
    std::map<std::string, DebrisFigures> r;
    for (const char* name : {"debris_original", "debris_collision", "debris_floor_friction",
                             "debris_surge", "debris_20", "debris_100"})
        r[name] = run_debris(name);
    // The paper's orderings (Sec. 4.2-4.6), printed as held / not held (see the file's head),
    // judged as surge report judges them (sim/paper_orderings.hpp).
    std::map<std::string, OrderingFigures> figures;
    for (const auto& [name, f] : r)
        figures[name] = ordering_figures(f.impact, f.peak, f.rise, f.share);
    for (const auto& v : paper_orderings(figures)) {
        EXPECT_TRUE(v.judged) << v.claim << ": " << v.ours;
        std::printf("  %-62s %s\n    %s\n", v.claim.c_str(), v.holds ? "holds" : "NOT REPRODUCED",
                    v.ours.c_str());
    }
}

// DEM restitution in isolation (cases/restitution): two bodies meeting head-on in air return
// -e times their approach velocity; oracle the input e of the spring-dashpot (paper eq. 25).
// With the adaptive sub-steps (the default) and a fixed 100 per step, as the README's row says.
TEST(PaperRestitution, HeadOnContactReturnsTheInputRestitution) {
    for (const char* mode : {"adaptive", "fixed"})
        for (const char* e : {"0.2", "0.9"}) {
            SCOPED_TRACE(std::string("dem.substep_mode = ") + mode);
            const fs::path out = surge::test::test_dir();
            const Case c = load_case(
                std::string(SURGE_SOURCE_DIR) + "/cases/restitution",
                {std::string("dem.restitution=") + e, std::string("dem.substep_mode=") + mode});
            ASSERT_EQ(c.params.str("dem.substep_mode"), mode);
            RunOptions opts;
            opts.out_dir = out.string();
            ASSERT_TRUE(run_case(c, opts, {}).completed);
            const auto rows =
                surge::test::read_csv(out / "probes.csv", nullptr);  // t_s,b0,b1 [m/s]
            ASSERT_GE(rows.size(), 2u);
            auto rel = [](const std::vector<double>& row) { return row[1] - row[2]; };
            const double measured = -rel(rows.back()) / rel(rows.front());
            EXPECT_NEAR(measured, std::stod(e), 0.01 * std::stod(e)) << "input e = " << e;
        }
}
