// surge bench: the error measures against their oracles (hydrostatics, Martin & Moyce 1952)
// on hand-made run folders, the quick study end to end, and bad studies stopped before any run.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "cli/bench_reference.hpp"
#include "cli/cli_util.hpp"
#include "cli/commands.hpp"
#include "cli/csv_table.hpp"
#include "cli/pareto_plot.hpp"
#include "cli_test_util.hpp"
#include "sim/case_file.hpp"

#ifdef SURGE_HAVE_RENDER
#include "render/png_writer.hpp"
#endif

namespace surge::cli {
namespace {

namespace fs = std::filesystem;
const fs::path kSource = SURGE_SOURCE_DIR;

const ErrorMeasure* find(const std::vector<ErrorMeasure>& m, const std::string& name) {
    for (const auto& e : m)
        if (e.name == name) return &e;
    return nullptr;
}

// probes.csv / load.csv of a hydrostatic tank: garbage in the first half (the measures must
// ignore the settling), `factor` times the exact value in the second.
void write_hydrostatic_run(const fs::path& dir, double factor) {
    const double rho = 1000.0, g = 9.81, H = 0.2, y = 0.02, width = 0.1;
    std::string probes = "t_s,bottom_Pa\n", load = "t_s,load_N,load_avg_N\n";
    for (int i = 0; i <= 20; ++i) {
        const double t = 0.1 * i;
        const bool settled = t >= 1.0;
        const double p = settled ? factor * rho * g * (H - y) : 5.0e4;
        const double l = settled ? factor * 0.5 * rho * g * H * H * width : 900.0;
        probes += std::to_string(t) + "," + std::to_string(p) + "\n";
        load += std::to_string(t) + "," + std::to_string(l) + "," + std::to_string(l) + "\n";
    }
    test::write_text(dir / "probes.csv", probes);
    test::write_text(dir / "load.csv", load);
}

TEST(BenchReference, HydrostaticPressureAndWallLoad) {
    const auto dir = test::fresh_dir();
    const sim::Case c = sim::load_case((kSource / "cases/hydrostatic").string());
    write_hydrostatic_run(dir / "exact", 1.0);
    write_hydrostatic_run(dir / "high", 1.05);
    const auto exact = reference_errors(c, (dir / "exact").string());
    const auto high = reference_errors(c, (dir / "high").string());
    for (const char* name : {"p_bottom_rel", "wall_load_rel"}) {
        ASSERT_NE(find(exact, name), nullptr) << name;
        ASSERT_NE(find(high, name), nullptr) << name;
        EXPECT_NEAR(find(exact, name)->value, 0.0, 1e-6) << name;
        EXPECT_NEAR(find(high, name)->value, 0.05, 1e-6) << name;
    }
}

TEST(BenchReference, DamBreakRmsAgainstMartinMoyce) {
    const auto dir = test::fresh_dir();
    const sim::Case c = sim::load_case((kSource / "cases/dam_break").string());
    const double a = 0.05715, g = 9.81;
    const CsvTable ref =
        read_csv((kSource / "cases/dam_break/reference/martin_moyce_1952.csv").string());
    const auto& T = *ref.column("T");
    const auto& Z = *ref.column("Z");
    // A front exactly 0.1 a ahead of every reference point -> RMS 0.1; one that stops at
    // T = 1.0 is compared only at the two points it reached.
    std::string full = "t_s,front_m\n0,0.05\n", part = full;
    for (std::size_t i = 0; i < T.size(); ++i) {
        const double t = T[i] / std::sqrt(2 * g / a);
        const std::string line = std::to_string(t) + "," + std::to_string((Z[i] + 0.1) * a) + "\n";
        full += line;
        if (T[i] < 1.0) part += line;
    }
    part += std::to_string(1.0 / std::sqrt(2 * g / a)) + ",0.07\n";
    test::write_text(dir / "full/probes.csv", full);
    test::write_text(dir / "part/probes.csv", part);
    const auto f = reference_errors(c, (dir / "full").string());
    const auto p = reference_errors(c, (dir / "part").string());
    ASSERT_EQ(f.size(), 1u);
    EXPECT_EQ(f[0].name, "front_Z_rms");
    EXPECT_NEAR(f[0].value, 0.1, 1e-4);
    ASSERT_EQ(p.size(), 1u);
    EXPECT_NEAR(p[0].value, 0.1, 1e-4);
    EXPECT_THAT(p[0].note, HasSubstr("2 of 14"));

    test::write_text(dir / "early/probes.csv", "t_s,front_m\n0,0.05\n0.01,0.051\n");
    const auto e = reference_errors(c, (dir / "early").string());
    ASSERT_EQ(e.size(), 1u);
    EXPECT_TRUE(std::isnan(e[0].value));

    // A variant of the dam break in a folder of its own name is measured as the dam break is,
    // with the dam break's reference data (it had no measure, or looked in its own folder).
    test::write_text(
        dir / "variant/case.toml",
        "extends = \"" + (kSource / "cases/dam_break").string() + "\"\n[mps]\nre_lap = 2.1\n");
    const sim::Case v = sim::load_case((dir / "variant").string());
    fs::path folder;
    EXPECT_EQ(reference_case(v, &folder), "dam_break");
    EXPECT_TRUE(fs::equivalent(folder, kSource / "cases/dam_break"));
    const auto fv = reference_errors(v, (dir / "full").string());
    ASSERT_EQ(fv.size(), 1u);
    EXPECT_NEAR(fv[0].value, 0.1, 1e-4) << fv[0].note;
    // ... also one kept in a folder of the dam break's name, which has no reference/ of its own.
    test::write_text(dir / "x/dam_break/case.toml",
                     "extends = \"" + (kSource / "cases/dam_break").string() + "\"\n");
    EXPECT_EQ(reference_case(sim::load_case((dir / "x/dam_break").string()), &folder), "dam_break");
    EXPECT_TRUE(fs::equivalent(folder, kSource / "cases/dam_break"));
}

TEST(BenchReference, WaterSlopeFinalLoadAndCasesWithoutReference) {
    const auto dir = test::fresh_dir();
    const sim::Case c = sim::load_case((kSource / "cases/water_slope").string());
    const double ref = 0.5 * 1000 * 9.81 * std::cos(8.0 * M_PI / 180) * 0.15 * 0.15 * 0.1;
    test::write_text(dir / "summary.json",
                     nlohmann::json{{"load", {{"final_load_N", 0.9 * ref}}}}.dump());
    const auto m = reference_errors(c, dir.string());
    ASSERT_EQ(m.size(), 1u);
    EXPECT_EQ(m[0].name, "final_load_rel");
    EXPECT_NEAR(m[0].value, -0.1, 1e-9);

    const sim::Case other = sim::load_case((kSource / "cases/debris_20").string());
    EXPECT_TRUE(reference_errors(other, dir.string()).empty());
}

// Restitution e = -(v0 - v1)_after / (v0 - v1)_before, and no figure at all where the run ended
// before the bodies bounced (they still approach): that is no measure of e.
TEST(BenchReference, RestitutionOnlyAfterABounce) {
    const auto dir = test::fresh_dir();
    const sim::Case c = sim::load_case((kSource / "cases/restitution").string());
    const double e_in = c.params.real("dem.restitution");
    test::write_text(dir / "probes.csv", "t_s,b0_m_s,b1_m_s\n0,1,-1\n0.1,1,-1\n0.2," +
                                             std::to_string(-e_in) + "," + std::to_string(e_in) +
                                             "\n");
    auto m = reference_errors(c, dir.string());
    ASSERT_EQ(m.size(), 1u);
    EXPECT_EQ(m[0].name, "restitution_rel");
    EXPECT_NEAR(m[0].value, 0.0, 1e-6);
    test::write_text(dir / "probes.csv", "t_s,b0_m_s,b1_m_s\n0,1,-1\n0.02,1,-1\n");
    m = reference_errors(c, dir.string());
    ASSERT_EQ(m.size(), 1u);
    EXPECT_TRUE(std::isnan(m[0].value)) << m[0].value;
    EXPECT_THAT(m[0].note, HasSubstr("still approach"));
}

std::vector<std::string> split(const std::string& line) {
    std::vector<std::string> out;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) out.push_back(cell);
    if (!line.empty() && line.back() == ',') out.emplace_back();
    return out;
}

TEST(Bench, QuickStudyWritesResultsAndPareto) {
    const auto dir = test::fresh_dir();
    BenchArgs args;
    args.study = (kSource / "cases/bench/quick.toml").string();
    args.out = (dir / "bench").string();
    ASSERT_EQ(run_bench(args), kExitOk);

    std::ifstream in(dir / "bench/results.csv");
    std::string line;
    ASSERT_TRUE(std::getline(in, line));
    const auto header = split(line);
    for (const char* col :
         {"run", "case", "particles.l0", "time.end", "particles", "steps", "wall_time_s",
          "particle_steps_per_second", "ppe_iterations_mean", "error_name", "error", "status"})
        EXPECT_NE(std::find(header.begin(), header.end(), col), header.end()) << col;
    auto col = [&](const char* name) {
        return std::find(header.begin(), header.end(), name) - header.begin();
    };
    std::vector<std::vector<std::string>> rows;
    while (std::getline(in, line)) rows.push_back(split(line));
    ASSERT_EQ(rows.size(), 2u);
    const char* l0[] = {"0.003571875", "0.00238125"};
    for (std::size_t i = 0; i < rows.size(); ++i) {
        const auto& r = rows[i];
        ASSERT_EQ(r.size(), header.size()) << line;
        EXPECT_EQ(r[col("case")], "dam_break");
        EXPECT_EQ(r[col("particles.l0")], l0[i]);
        EXPECT_EQ(r[col("time.end")], "0.05");
        EXPECT_EQ(r[col("status")], "completed");
        EXPECT_EQ(r[col("error_name")], "front_Z_rms");
        // Martin & Moyce's first two points (Z = 1.11 and 1.23 at T = 0.41 and 0.84), within the
        // issue's 0.15: a front that never left the column (Z = 1 - l0 / 2a, 0.97-0.98) would
        // score 0.21-0.22 there. Measured 0.092 (a/16) and 0.108 (a/24).
        const double err = std::stod(r[col("error")]);
        EXPECT_GT(err, 0.0);
        EXPECT_LT(err, 0.15);
        EXPECT_GT(std::stod(r[col("steps")]), 0);
        EXPECT_TRUE(fs::is_regular_file(dir / "bench/runs" / r[col("run")] / "summary.json"));
    }
    // a / 24 has (16/24)^-2 = 2.25 times the fluid particles of a / 16: 512 -> 1152.
    EXPECT_EQ(rows[0][col("particles")], "512");
    EXPECT_EQ(rows[1][col("particles")], "1152");
    // The results' front column says what mark_pareto_front makes of their own times and
    // errors: the faster run is on it, the slower one only when it is also more accurate.
    const double t0 = std::stod(rows[0][col("wall_time_s")]),
                 t1 = std::stod(rows[1][col("wall_time_s")]);
    const double e0 = std::stod(rows[0][col("error")]), e1 = std::stod(rows[1][col("error")]);
    const std::size_t fast = t0 != t1 ? (t0 < t1 ? 0 : 1) : (e0 <= e1 ? 0 : 1), slow = 1 - fast;
    EXPECT_EQ(rows[fast][col("pareto_front")], "yes");
    const double e_fast = fast == 0 ? e0 : e1, e_slow = fast == 0 ? e1 : e0;
    EXPECT_EQ(rows[slow][col("pareto_front")], e_slow < e_fast ? "yes" : "");  // "": off it
    EXPECT_THAT(test::slurp(dir / "bench/results.md"), HasSubstr("| dam_break-1 | dam_break |"));
#ifdef SURGE_HAVE_RENDER
    const render::Image png = render::read_png((dir / "bench/pareto.png").string());
    EXPECT_EQ(png.width, 1200);
    EXPECT_EQ(png.height, 700);
#endif
}

int bench_study(const fs::path& dir, const std::string& toml) {
    test::write_text(dir / "study.toml", toml);
    BenchArgs args;
    args.study = (dir / "study.toml").string();
    args.out = (dir / "out").string();
    return run_bench(args);
}

// One study at a time in a folder: while another holds it (here this test's own lock, as a
// running bench would), a study is refused before it clears or runs anything.
TEST(Bench, AFolderAnotherStudyIsWritingIsRefused) {
    const auto dir = test::fresh_dir();
    test::write_text(dir / "out/results.csv", "run,case\nother-0,dam_break\n");
    const int fd = lock_folder(dir / "out");
    ASSERT_GE(fd, 0);
    testing::internal::CaptureStderr();
    const int rc =
        bench_study(dir, "name = \"g\"\ncases = [\"" + (kSource / "cases/dam_break").string() +
                             "\"]\n[grid]\n\"time.end\" = [0.01]\n");
    const std::string err = testing::internal::GetCapturedStderr();
    close(fd);
    EXPECT_EQ(rc, kExitBadInput);
    EXPECT_THAT(err, HasSubstr("another surge bench is writing into this folder"));
    EXPECT_EQ(test::slurp(dir / "out/results.csv"), "run,case\nother-0,dam_break\n");
    // --dry-run says so too, as the study would.
    test::write_text(dir / "g.toml", "name = \"g\"\ncases = [\"" +
                                         (kSource / "cases/dam_break").string() +
                                         "\"]\n[grid]\n\"time.end\" = [0.01]\n");
    const int again = lock_folder(dir / "out");
    ASSERT_GE(again, 0);
    const auto r = test::run_surge("bench g.toml --out out --dry-run", dir);
    close(again);
    EXPECT_EQ(r.code, kExitBadInput) << r.output;
    EXPECT_THAT(r.output, HasSubstr("another surge bench is writing into this folder"));
    EXPECT_EQ(test::run_surge("bench g.toml --out out --dry-run", dir).code, 0);
}

// Files with a result's name that no study wrote (a results.csv, results.md or pareto.png of
// the user's, a folder of a planned run's name that is not a run) and a run's folder are
// refused before the first run, each left as it was: the study would replace them, or could
// not move its own runs in beside them.
TEST(Bench, ForeignResultsAndARunFolderAreRefusedBeforeAnyRun) {
    const std::string study = "name = \"g\"\ncases = [\"" + (kSource / "cases/dam_break").string() +
                              "\"]\n[grid]\n\"time.end\" = [0.005]\n";
    const std::vector<std::pair<std::string, std::string>> cases = {
        {"out/results.csv", "a,b\n"},
        {"out/results.md", "mine\n"},
        {"out/pareto.png", "precious"},
        {"out/runs/dam_break-0/notes.txt", "mine\n"},
        {"out/summary.json", "{\"case\": \"hydrostatic\"}"}};
    for (const auto& [file, text] : cases) {
        const auto dir = test::fresh_dir();
        test::write_text(dir / file, text);
        testing::internal::CaptureStderr();
        const int rc = bench_study(dir, study);
        const std::string err = testing::internal::GetCapturedStderr();
        EXPECT_EQ(rc, kExitBadInput) << file << ": " << err;
        EXPECT_EQ(test::slurp(dir / file), text) << file;
        EXPECT_FALSE(fs::exists(dir / "out/.study.partial")) << file;
        EXPECT_THAT(err, Not(HasSubstr("runs in"))) << file << ": " << err;
    }
}

TEST(Bench, BadStudiesStopBeforeAnyRun) {
    const auto dir = test::fresh_dir();
    const std::string dam = "cases = [\"" + (kSource / "cases/dam_break").string() + "\"]\n";
    EXPECT_EQ(bench_study(dir, dam + "[grid]\n\"particles.lo\" = [0.005]\n"), kExitBadInput);
    EXPECT_EQ(bench_study(dir, dam + "[grid]\n\"particles.l0\" = [-0.005]\n"), kExitBadInput);
    EXPECT_EQ(bench_study(dir, dam + "[grid]\n\"particles.l0\" = [\n"), kExitBadInput);
    EXPECT_EQ(bench_study(dir, dam + "grids = 1\n"), kExitBadInput);
    EXPECT_EQ(bench_study(dir, "description = 5\n" + dam), kExitBadInput);
    EXPECT_EQ(bench_study(dir, "cases = [\"no/such/case\"]\n"), kExitBadInput);
    EXPECT_EQ(bench_study(dir, "name = \"empty\"\n"), kExitBadInput);
    // A grid over a picture's setting (the runs render nothing), and two case files of one
    // name (a variant in a folder of the same name: the rows and spread tables would merge
    // them), are refused, said through the executable.
    test::write_text(dir / "render.toml", dam + "[grid]\n\"render.width\" = [640, 320]\n");
    auto rr = test::run_surge("bench render.toml --out out --dry-run", dir);
    EXPECT_EQ(rr.code, kExitBadInput) << rr.output;
    EXPECT_THAT(rr.output, HasSubstr("render.toml:3: grid: 'render.width': a study's runs render "
                                     "no pictures (--no-render)"));
    test::write_text(
        dir / "x/dam_break/case.toml",
        "extends = \"" + (kSource / "cases/dam_break").string() + "\"\n[mps]\nre_lap = 2.1\n");
    test::write_text(dir / "same.toml", "cases = [\"" + (kSource / "cases/dam_break").string() +
                                            "\", \"x/dam_break\"]\n");
    rr = test::run_surge("bench same.toml --out out --dry-run", dir);
    EXPECT_EQ(rr.code, kExitBadInput) << rr.output;
    EXPECT_THAT(rr.output, HasSubstr("x/dam_break/case.toml are both named 'dam_break'"));
    EXPECT_THAT(rr.output, HasSubstr("(set case.name in one)"));
    // A grid over the bodies' settings for a case without bodies: taken, and said.
    test::write_text(dir / "seeds.toml", dam + "[grid]\n\"bodies.seed\" = [1, 2]\n");
    rr = test::run_surge("bench seeds.toml --out out --dry-run", dir);
    EXPECT_EQ(rr.code, 0) << rr.output;
    EXPECT_THAT(rr.output, HasSubstr("grid: bodies.seed changes nothing in dam_break, which has "
                                     "no bodies"));
    BenchArgs missing;
    missing.study = (dir / "missing.toml").string();
    missing.out = (dir / "out").string();
    EXPECT_EQ(run_bench(missing), kExitBadInput);
    // The same through the executable: exit code 2 and a message naming the key.
    const auto r = test::run_surge("bench study.toml --out out", dir);
    EXPECT_EQ(r.code, kExitBadInput);
    EXPECT_THAT(r.output, HasSubstr("no cases"));
    // The name names the output folder: a number or a path is refused, and so is a folder
    // given for the study file.
    test::write_text(dir / "named.toml", "name = 5\n" + dam);
    auto n = test::run_surge("bench named.toml --out out", dir);
    EXPECT_EQ(n.code, kExitBadInput);
    EXPECT_THAT(n.output, HasSubstr("name: expected a plain name"));
    test::write_text(dir / "named.toml", "name = \"../../escape\"\n" + dam);
    EXPECT_EQ(test::run_surge("bench named.toml --out out", dir).code, kExitBadInput);
    n = test::run_surge("bench . --out out", dir);
    EXPECT_EQ(n.code, kExitBadInput);
    EXPECT_THAT(n.output, HasSubstr("a folder: expected a study file"));
    // Blanks, a control character and a name too long for a folder (dry run and run alike).
    for (const auto& [name, said] :
         {std::pair{std::string("\" \""), "name: expected a name for the output folder, not"},
          std::pair{std::string("\"x\\u0000y\""), "name: holds a control character"},
          std::pair{"\"" + std::string(300, 'n') + "\"",
                    "name: 300 bytes long; expected at most"}}) {
        test::write_text(dir / "named.toml", "name = " + name + "\n" + dam);
        for (const char* dry : {"", " --dry-run"}) {
            n = test::run_surge(std::string("bench named.toml") + dry, dir);
            EXPECT_EQ(n.code, kExitBadInput) << name;
            EXPECT_THAT(n.output, HasSubstr(said));
        }
    }
    // A line too long for the TOML reader (a key nested 40,000 deep crashed it).
    test::write_text(dir / "named.toml", dam + "a" + std::string(30000, 'b') + " = 1\n");
    n = test::run_surge("bench named.toml --dry-run", dir);
    EXPECT_EQ(n.code, kExitBadInput);
    EXPECT_THAT(n.output, HasSubstr("named.toml:2: a line of 30005 bytes"));
    // A study file that is not a file: said so, not "no such study file" (and never read,
    // which a pipe would make wait forever).
    n = test::run_surge("bench /dev/null --out out", dir);
    EXPECT_EQ(n.code, kExitBadInput);
    EXPECT_THAT(n.output, HasSubstr("/dev/null: not a regular file"));
    EXPECT_FALSE(fs::exists(dir / "out"));
    EXPECT_FALSE(fs::exists(dir / "out/bench"));
    // Grid values of another type than the parameter's, as a case file would refuse them
    // (their --set text alone would pass: "1" for true, "0.1" for a number).
    EXPECT_EQ(bench_study(dir, dam + "[grid]\n\"dem.body_body\" = [1.0]\n"), kExitBadInput);
    EXPECT_EQ(bench_study(dir, dam + "[grid]\n\"time.end\" = [\"0.1\"]\n"), kExitBadInput);
    EXPECT_EQ(bench_study(dir, dam + "[grid]\n\"bodies.seed\" = [\"7\"]\n"), kExitBadInput);
    EXPECT_EQ(bench_study(dir, dam + "[grid]\n\"bodies.seed\" = [1.5]\n"), kExitBadInput);
    // An empty grid table, and a grid of a million runs (checked before any case is loaded).
    EXPECT_EQ(bench_study(dir, dam + "[grid]\n"), kExitBadInput);
    {  // a dotted key left unquoted is a TOML table: the message says to quote it
        test::write_text(dir / "study.toml", dam + "[grid]\nparticles.l0 = [0.005]\n");
        const auto unquoted = test::run_surge("bench study.toml --out out", dir);
        EXPECT_EQ(unquoted.code, kExitBadInput);
        EXPECT_THAT(unquoted.output, HasSubstr("write a parameter's dotted key in quotes, e.g. "
                                               "\"particles.l0\""));
    }
    std::string huge = dam + "[grid]\n";
    for (const char* key : {"time.end", "time.courant", "ppe.tolerance", "time.dt_max",
                            "fluid.viscosity", "particles.l0"}) {
        huge += std::string("\"") + key + "\" = [";
        for (int k = 1; k <= 10; ++k) huge += (k > 1 ? ", " : "") + std::to_string(k) + "e-3";
        huge += "]\n";
    }
    EXPECT_EQ(bench_study(dir, huge), kExitBadInput);
    EXPECT_FALSE(fs::exists(dir / "out"));
    {
        test::write_text(dir / "study.toml", dam + "[grid]\n\"dem.body_body\" = [1]\n");
        const auto typed = test::run_surge("bench study.toml --out out", dir);
        EXPECT_EQ(typed.code, kExitBadInput);
        EXPECT_THAT(typed.output,
                    HasSubstr("study.toml:3: grid: dem.body_body: expected true or false"));
    }
    {  // a value or a case listed twice: the same run twice, counted as two
        test::write_text(dir / "study.toml", dam + "[grid]\n\"time.end\" = [0.1, 0.2, 0.1]\n");
        const auto twice = test::run_surge("bench study.toml --dry-run", dir);
        EXPECT_EQ(twice.code, kExitBadInput);
        EXPECT_THAT(twice.output, HasSubstr("grid: 'time.end' lists 0.1 twice"));
        const std::string c = (kSource / "cases/dam_break").string();
        test::write_text(dir / "study.toml", "cases = [\"" + c + "\", \"" + c +
                                                 "/case.toml\"]\n[grid]\n"
                                                 "\"time.end\" = [0.1]\n");
        const auto cases = test::run_surge("bench study.toml --dry-run", dir);
        EXPECT_EQ(cases.code, kExitBadInput);
        EXPECT_THAT(cases.output, HasSubstr("listed twice: expected each case once"));
        test::write_text(dir / "study.toml", "cases = [\"\"]\n");
        const auto empty = test::run_surge("bench study.toml --dry-run", dir);
        EXPECT_EQ(empty.code, kExitBadInput);
        EXPECT_THAT(empty.output, HasSubstr("study.toml:1: cases: an empty path: expected a case "
                                            "folder"));
    }
    {  // a case file given for the study
        const auto cf = test::run_surge(
            "bench '" + (kSource / "cases/debris_20/case.toml").string() + "' --dry-run", dir);
        EXPECT_EQ(cf.code, kExitBadInput);
        EXPECT_THAT(cf.output, HasSubstr("this looks like a case file: `surge run` runs a case"));
    }
    {  // a grid value the case refuses: the study's line of the key, not "--set"
        test::write_text(dir / "study.toml", dam + "[grid]\n\"time.end\" = [0.1, -1]\n");
        const auto bad = test::run_surge("bench study.toml --out out", dir);
        EXPECT_EQ(bad.code, kExitBadInput);
        EXPECT_THAT(bad.output, HasSubstr("study.toml:3: grid: "));
        EXPECT_THAT(bad.output,
                    HasSubstr("cases/dam_break: time.end = -1: expected a value > 0 [s]"));
        EXPECT_THAT(bad.output, Not(HasSubstr("--set")));
    }
    {  // 1e-400 reads as 0 in TOML: a tolerance of 0 is not what the study meant
        test::write_text(dir / "study.toml",
                         dam + "[grid]\n\"fluid.viscosity\" = [1e-6, 1e-400]\n");
        const auto tiny = test::run_surge("bench study.toml --out out", dir);
        EXPECT_EQ(tiny.code, kExitBadInput);
        EXPECT_THAT(tiny.output,
                    HasSubstr("study.toml:3: grid: fluid.viscosity: expected numbers a double "
                              "can hold"));
        EXPECT_THAT(tiny.output, HasSubstr("1e-400 rounds to 0"));
    }
    EXPECT_FALSE(fs::exists(dir / "out"));
}

TEST(Bench, GroupsGiveCasesTheirOwnGrid) {
    const auto dir = test::fresh_dir();
    const std::string shared = "name = \"g\"\n[grid]\n\"time.end\" = [0.01]\n";
    const std::string dam = "[[group]]\ncases = [\"" + (kSource / "cases/dam_break").string() +
                            "\"]\ngrid = { \"particles.l0\" = [0.005715] }\n";
    const std::string hydro =
        "[[group]]\ncases = [\"" + (kSource / "cases/hydrostatic").string() + "\"]\n";
    // A bad key in the second group is found before the first group runs.
    EXPECT_EQ(bench_study(dir, shared + dam + hydro + "grid = { \"ppe.tolerances\" = [1e-6] }\n"),
              kExitBadInput);
    EXPECT_FALSE(fs::exists(dir / "out"));

    ASSERT_EQ(bench_study(dir, shared + dam + hydro + "grid = { \"particles.l0\" = [0.01] }\n"),
              kExitOk);
    std::ifstream in(dir / "out/results.csv");
    std::string line;
    std::vector<std::string> lines;
    while (std::getline(in, line)) lines.push_back(line);
    // The header, one dam-break row, two hydrostatic rows (pressure and wall load).
    ASSERT_EQ(lines.size(), 4u);
    EXPECT_EQ(lines[0].rfind("run,case,time.end,particles.l0,", 0), 0u) << lines[0];
    EXPECT_EQ(lines[1].rfind("dam_break-0,dam_break,0.01,0.005715,", 0), 0u) << lines[1];
    EXPECT_EQ(lines[2].rfind("hydrostatic-0,hydrostatic,0.01,0.01,", 0), 0u) << lines[2];
    EXPECT_THAT(lines[2], HasSubstr("p_bottom_rel"));
    EXPECT_THAT(lines[3], HasSubstr("wall_load_rel"));
    // A group given twice plans two runs of the same case and parameters: said.
    test::write_text(dir / "twice.toml", shared + dam + dam);
    const auto r = test::run_surge("bench twice.toml --dry-run", dir);
    EXPECT_EQ(r.code, 0) << r.output;
    EXPECT_THAT(r.output,
                HasSubstr("runs dam_break-0 and dam_break-1 have the same case and parameters"));
    test::write_text(dir / "once.toml", shared + dam + hydro);
    EXPECT_THAT(test::run_surge("bench once.toml --dry-run", dir).output,
                Not(HasSubstr("the same case")));
}


namespace {
// The index of a header's column (the header's size when it has none).
std::size_t column(const std::vector<std::string>& header, const char* name) {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
}

std::vector<std::vector<std::string>> read_rows(const fs::path& csv) {
    std::ifstream in(csv);
    std::vector<std::vector<std::string>> rows;
    for (std::string line; std::getline(in, line);) rows.push_back(split(line));
    return rows;
}
}  // namespace

// A study spread over bodies.seed whose cases carry the paper's debris names judges the paper's
// orderings seed by seed: here three still tanks of different depths, named so that their
// end-wall loads order 80 > 20 > 100 on both seeds; the orderings whose cases are not in the
// study are "—".
TEST(Bench, SpreadOverSeedsJudgesThePapersOrderingsSeedBySeed) {
    const auto dir = test::fresh_dir();
    auto tank = [&](const std::string& name, double depth) {
        test::write_text(dir / name / "case.toml",
                         "[particles]\nl0 = 0.01\n[flume]\nlength = 0.2\nheight = 0.3\n"
                         "[time]\nend = 0.1\n[load]\nwall = \"end\"\nwidth = 0.1\n"
                         "[[fluid_block]]\nshape = \"rect\"\nx0 = 0.0\nx1 = 0.2\ny0 = 0.0\n"
                         "y1 = " + std::to_string(depth) + "\n");
    };
    tank("debris_surge", 0.2);
    tank("debris_20", 0.16);
    tank("debris_100", 0.12);
    // Another grid key with one value keeps each seed's runs one set-up of each case.
    const std::string study = "name = \"orders\"\ncases = [\"debris_surge\", \"debris_20\", "
                              "\"debris_100\"]\nspread_over = \"bodies.seed\"\n[grid]\n"
                              "\"bodies.seed\" = [1, 2]\n\"dem.substep_mode\" = [\"fixed\"]\n";
    test::write_text(dir / "study.toml", study);
    const auto r = test::run_surge("bench study.toml --out out", dir);
    ASSERT_EQ(r.code, kExitOk) << r.output;
    const std::string md = test::slurp(dir / "out/results.md");
    EXPECT_THAT(md, HasSubstr("## The paper's orderings, bodies.seed by bodies.seed"));
    EXPECT_THAT(md, HasSubstr("| the paper | 1 | 2 | held |"));
    EXPECT_THAT(md,
                HasSubstr("| 80 bodies give the largest peak load, then 20, then 100 (Sec. 4.6) | "
                          "holds | holds | 2 of 2 |"));
    EXPECT_THAT(md, HasSubstr("(Sec. 4.2; taken as within 30 %) | — | — | 0 of 0 |"));
    // With two values of another key, a table for each: a seed's runs in one table are one
    // set-up of each case, never a mix of the two.
    test::write_text(dir / "study.toml",
                     study.substr(0, study.find("\"dem.substep_mode\"")) +
                         "\"dem.substep_mode\" = [\"fixed\", \"adaptive\"]\n");
    const auto mixed = test::run_surge("bench study.toml --out mixed", dir);
    ASSERT_EQ(mixed.code, kExitOk) << mixed.output;
    const std::string two = test::slurp(dir / "mixed/results.md");
    for (const char* mode : {"fixed", "adaptive"}) {
        const std::string head = std::string(
                                     "## The paper's orderings, bodies.seed by "
                                     "bodies.seed, dem.substep_mode = ") +
                                 mode + "\n";
        const auto at = two.find(head);
        ASSERT_NE(at, std::string::npos) << two;
        EXPECT_EQ(two.find(head, at + 1), std::string::npos) << mode << " twice";
        const std::string table = two.substr(at, two.find("\n## ", at + 1) - at);
        EXPECT_THAT(table, HasSubstr("at a time, with dem.substep_mode = " + std::string(mode) +
                                     ", as sim/paper_orderings.hpp judges them:"));
        EXPECT_THAT(table, HasSubstr("| the paper | 1 | 2 | held |"));
        // 16 cm of water gives more load than 12 cm in either set-up: 20 > 100 on each seed.
        EXPECT_THAT(table, HasSubstr("then 20, then 100 (Sec. 4.6) | holds | holds | 2 of 2 |"));
    }
    EXPECT_THAT(two, Not(HasSubstr("## The paper's orderings, bodies.seed by bodies.seed\n")));
}

// --jobs 2 runs each point as a child `surge run`; the results must be those of the same study
// run one after the other in this process (same binary, fixed thread count: deterministic), and
// spread_over sums the load figures up over the values of its key.
TEST(Bench, JobsGiveTheSameResultsAndSpreadSumsUpTheLoad) {
    const auto dir = test::fresh_dir();
    const std::string study =
        "name = \"spread\"\ncases = [\"" + (kSource / "cases/hydrostatic").string() +
        "\"]\nspread_over = \"time.end\"\n[grid]\n\"particles.l0\" = [0.01]\n"
        "\"time.end\" = [0.1, 0.15, 0.2]\n";
    test::write_text(dir / "study.toml", study);
    BenchArgs serial;
    serial.study = (dir / "study.toml").string();
    serial.out = (dir / "serial").string();
    ASSERT_EQ(run_bench(serial), kExitOk);
    const auto r = test::run_surge("bench study.toml --out parallel --jobs 2", dir);
    ASSERT_EQ(r.code, kExitOk) << r.output;
    EXPECT_THAT(r.output, HasSubstr("started"));
    EXPECT_TRUE(fs::is_regular_file(dir / "parallel/runs/hydrostatic-0/run.log"));

    const auto a = read_rows(dir / "serial/results.csv");
    const auto b = read_rows(dir / "parallel/results.csv");
    ASSERT_EQ(a.size(), 7u);  // header + 3 runs x 2 measures (bottom pressure, wall load)
    ASSERT_EQ(b.size(), a.size());
    const auto& h = a[0];
    auto col = [&](const char* name) {
        return static_cast<std::size_t>(std::find(h.begin(), h.end(), name) - h.begin());
    };
    for (const char* c : {"peak_N", "final_N", "impact_s", "rise_s"})
        ASSERT_LT(col(c), h.size()) << c;
    double sum_final = 0;
    for (std::size_t i = 1; i < a.size(); ++i) {
        EXPECT_EQ(b[i][col("status")], "completed");
        for (const char* c : {"run", "time.end", "steps", "peak_N", "final_N", "error"})
            EXPECT_EQ(a[i][col(c)], b[i][col(c)]) << c << " of row " << i;
        if (i % 2 == 1) sum_final += std::stod(a[i][col("final_N")]);
    }
    // The still-water load 0.5 rho g H^2 x 0.1 m = 19.62 N, reached once the start transient
    // is over: a coarse run's final load is within 10 % of it.
    EXPECT_NEAR(sum_final / 3, 19.62, 2.0);

    const std::string md = test::slurp(dir / "parallel/results.md");
    EXPECT_THAT(md, HasSubstr("## Spread over time.end"));
    const auto row = md.find("| hydrostatic, particles.l0 = 0.01 | 3 |");
    ASSERT_NE(row, std::string::npos) << md;
    // final_N is the 4th load column: its mean matches the CSV's.
    std::string cells = md.substr(row, md.find('\n', row) - row);
    std::vector<std::string> parts;
    for (std::size_t p = 0, q; (q = cells.find('|', p + 1)) != std::string::npos; p = q)
        parts.push_back(cells.substr(p + 1, q - p - 1));
    ASSERT_GE(parts.size(), 6u);
    EXPECT_NEAR(std::stod(parts[5]), sum_final / 3, 0.01 * sum_final / 3) << cells;

    // spread_over must name a grid key.
    const std::string bad = "name = \"b\"\ncases = [\"" + (kSource / "cases/hydrostatic").string() +
                            "\"]\nspread_over = \"bodies.seed\"\n[grid]\n\"time.end\" = [0.1]\n";
    EXPECT_EQ(bench_study(dir, bad), kExitBadInput);
}

// Runs whose flow never reached the wall (impact -1) count in the spread's final load only, not
// as an impact at -1 s: the dam break's front is far from the end wall at 0.02 s.
TEST(Bench, SpreadLeavesOutTheImpactOfRunsThatNeverReachedTheWall) {
    const auto dir = test::fresh_dir();
    ASSERT_EQ(bench_study(dir, "name = \"s\"\ncases = [\"" +
                                   (kSource / "cases/dam_break").string() +
                                   "\"]\nspread_over = \"time.end\"\n[grid]\n"
                                   "\"time.end\" = [0.01, 0.02]\n\"output.interval\" = [0.005]\n"),
              kExitOk);
    std::string md;
    for (const auto& e : fs::recursive_directory_iterator(dir))
        if (e.path().filename() == "results.md") md = test::slurp(e.path());
    const auto row = md.find("| dam_break, output.interval = 0.005 | 2 |");
    ASSERT_NE(row, std::string::npos) << md;
    const std::string cells = md.substr(row, md.find('\n', row) - row);
    // impact, peak, peak after impact: empty; final: 0 for both runs.
    EXPECT_THAT(cells, HasSubstr("| 2 | | | | 0 +- 0 (0 - 0) |"));
    EXPECT_THAT(cells, Not(HasSubstr("-1")));
}

// A study of cases without references (the debris cases) draws no blank Pareto plot.
// A second study into the same folder replaces the first one's results whole (rows, plot, run
// folders), keeps other files, and a study whose errors are all missing draws no plot. The
// grid's keys keep the file's order: the first varies slowest.
TEST(Bench, ARerunReplacesThePreviousStudyAndKeepsTheGridOrder) {
    const auto dir = test::fresh_dir();
    test::write_text(dir / "out/runs/old-0/load.csv", "t_s,load_N,load_avg_N\n");
    test::write_text(dir / "out/runs/old-0/run.log", "surge run: ...\n");
    test::write_text(dir / "out/runs/mine/data.txt", "not a run\n");  // a user's, kept
    test::write_text(dir / "out/pareto.png", "a stale plot");
    test::write_text(dir / "out/results.csv", "run,case\nold-0,dam_break\n");
    test::write_text(dir / "out/notes.txt", "mine\n");
    test::write_text(dir / "out/.study.partial/runs/killed-0/run.log", "a killed study's\n");
    test::write_text(dir / "out/interrupted-study/results.csv", "run\nstopped-0\n");
    // 10 ms of the dam break ends before Martin & Moyce's first point: no finite error.
    ASSERT_EQ(bench_study(dir, "name = \"g\"\ndescription = \"Two short runs.\"\ncases = [\"" +
                                   (kSource / "cases/dam_break").string() +
                                   "\"]\n[grid]\n\"time.end\" = [0.01, 0.005]\n"
                                   "\"particles.l0\" = [0.0036]\n"),
              kExitOk);
    EXPECT_FALSE(fs::exists(dir / "out/runs/old-0"));
    EXPECT_FALSE(fs::exists(dir / "out/.study.partial")) << "a killed study's staging folder";
    EXPECT_FALSE(fs::exists(dir / "out/interrupted-study")) << "superseded by this study";
    EXPECT_FALSE(fs::exists(dir / "out/pareto.png")) << "stale or blank plot";
    EXPECT_EQ(test::slurp(dir / "out/notes.txt"), "mine\n");
    EXPECT_EQ(test::slurp(dir / "out/runs/mine/data.txt"), "not a run\n");
    std::ifstream in(dir / "out/results.csv");
    std::string line;
    ASSERT_TRUE(std::getline(in, line));
    const auto header = split(line);
    const auto at = [&](const char* name) {
        return std::find(header.begin(), header.end(), name) - header.begin();
    };
    EXPECT_LT(at("time.end"), at("particles.l0")) << line;
    std::vector<std::vector<std::string>> rows;
    while (std::getline(in, line)) rows.push_back(split(line));
    ASSERT_EQ(rows.size(), 2u);
    EXPECT_EQ(rows[0][at("time.end")], "0.01");
    EXPECT_EQ(rows[1][at("time.end")], "0.005");
    EXPECT_EQ(rows[0][at("error")], "");
    EXPECT_EQ(rows[0][at("impact_s")], "") << "the flow never reached the wall: no -1";
    EXPECT_THAT(test::slurp(dir / "out/results.md"), HasSubstr("no Pareto plot"));
    EXPECT_THAT(test::slurp(dir / "out/results.md"), HasSubstr("# Study g\n\nTwo short runs.\n"));
}

// The front is the runs no other run of the same measure beats in both wall time and error:
// a slower, less accurate run is off it, and a measure is never compared with another.
TEST(Bench, ParetoFrontLeavesOutRunsBeatenInBothTimeAndError) {
    std::vector<ParetoPoint> pts = {
        {"front_rms", 1.0, 0.30, false},          {"front_rms", 2.0, 0.20, false},
        {"front_rms", 3.0, 0.25, false},           // slower and worse than the 2 s run
        {"front_rms", 2.0, 0.22, false},           // as fast as the 2 s run, less accurate
        {"load_error", 4.0, 0.10, false},          // slowest of all, alone in its measure
        {"load_error", 5.0, std::nan(""), false},  // no error: never on a front
    };
    mark_pareto_front(pts);
    const bool want[] = {true, true, false, false, true, false};
    for (std::size_t i = 0; i < pts.size(); ++i) EXPECT_EQ(pts[i].on_front, want[i]) << i;
}

// The plot's key names each front point by its run, time and error, and by the settings that
// tell it from the other runs of its chart: a setting every run shares is left out, a run
// names only the settings it has (a run without one has its case's value, which differs), and
// two settings with the same last part keep their whole names.
TEST(Bench, ParetoKeyNamesEachFrontRunBySettingsThatDiffer) {
    std::vector<ParetoPoint> pts = {
        {"front_rms",
         2.0,
         0.20,
         false,
         "dam_break-1",
         {{"particles.l0", "0.002"}, {"time.end", "1"}, {"dem.mu", "0.5"}, {"floor.mu", "3"}}},
        {"front_rms",
         1.0,
         0.30,
         false,
         "dam_break-0",
         {{"particles.l0", "0.004"}, {"time.end", "1"}, {"dem.mu", "0.5"}, {"floor.mu", "1"}}},
        {"front_rms",
         3.0,
         0.25,
         false,
         "dam_break-2",  // off the front: no line
         {{"particles.l0", "0.004"}, {"time.end", "1"}, {"dem.mu", "1"}, {"floor.mu", "1"}}},
        // Another group's run, with the case's time.end, l0 and mu: its line names only its
        // own key, and time.end, which it does not share, now tells the others from it.
        {"front_rms", 2.5, 0.15, false, "dam_break-3", {{"time.courant", "0.1"}}},
        {"load_rel", 4.0, 0.10, false, "water_slope-0", {{"particles.l0", "0.01"}}},
        {"load_rel", 5.0, std::nan(""), false, "water_slope-1", {{"particles.l0", "0.007"}}},
    };
    mark_pareto_front(pts);
    const auto keys = pareto_keys(pts);
    ASSERT_EQ(keys.size(), 2u);
    const std::vector<std::string> rms = {
        "1  dam_break-0: 1 s, |error| 0.3; dem.mu = 0.5, floor.mu = 1, l0 = 0.004, end = 1",
        "2  dam_break-1: 2 s, |error| 0.2; dem.mu = 0.5, floor.mu = 3, l0 = 0.002, end = 1",
        "3  dam_break-3: 2.5 s, |error| 0.15; courant = 0.1"};
    EXPECT_EQ(keys.at("front_rms"), rms);
    // One plotted run: nothing differs, so the line is its name, time and error.
    EXPECT_EQ(keys.at("load_rel"), std::vector<std::string>{"1  water_slope-0: 4 s, |error| 0.1"});
#ifdef SURGE_HAVE_RENDER
    // Drawn under a 600-pixel panel, a key line too long is broken after its settings'
    // separators and goes on indented, every setting whole; a short one stays one line.
    std::string line = "1  dam_break-0: 1 s, |error| 0.3";
    const char* sep = "; ";
    for (int i = 0; i < 12; ++i) {
        line += sep + std::string("setting_") + std::to_string(i) + " = 0.00" + std::to_string(i);
        sep = ", ";
    }
    const auto wrapped = wrap_key_lines({line, rms[2]}, 600);
    ASSERT_GE(wrapped.size(), 3u);
    EXPECT_EQ(wrapped.back(), rms[2]);
    std::string joined;
    for (std::size_t i = 0; i + 1 < wrapped.size(); ++i) {
        EXPECT_THAT(wrapped[i], Not(HasSubstr("...")));
        if (i > 0) {
            EXPECT_EQ(wrapped[i].rfind("      ", 0), 0u) << wrapped[i];
            joined += " " + wrapped[i].substr(6);
        } else {
            joined = wrapped[i];
        }
    }
    EXPECT_EQ(joined, line);
    // A single setting wider than the chart is shortened.
    const auto one = wrap_key_lines({"1  x: 1 s, |error| 1; v = " + std::string(300, 'v')}, 600);
    ASSERT_EQ(one.size(), 2u);
    EXPECT_THAT(one[1], HasSubstr("..."));
#endif
}

// An error is compared only with errors taken over the same simulated time: a dam break cut
// short is measured on fewer of Martin & Moyce's points and must not pass for a faster, more
// accurate run of the same case.
TEST(Bench, RunsOfDifferentLengthsAreNotOnOneFront) {
    const auto dir = test::fresh_dir();
    ASSERT_EQ(
        bench_study(dir, "name = \"t\"\ncases = [\"" + (kSource / "cases/dam_break").string() +
                             "\"]\n[grid]\n\"particles.l0\" = [0.003571875]\n"
                             "\"time.end\" = [0.03, 0.2]\n"),
        kExitOk);
    const auto rows = read_rows(dir / "out/results.csv");
    ASSERT_EQ(rows.size(), 3u);
    const auto col = [&](const char* name) { return column(rows[0], name); };
    ASSERT_LT(col("pareto_front"), rows[0].size());
    for (std::size_t i = 1; i < rows.size(); ++i) {
        EXPECT_EQ(rows[i][col("status")], "completed");
        EXPECT_EQ(rows[i][col("pareto_front")], "yes") << "row " << i;  // alone in its series
    }
    EXPECT_THAT(rows[1][col("note")], HasSubstr("1 of 14 reference points"));
    EXPECT_THAT(rows[2][col("note")], HasSubstr("of 14 reference points"));
}

// A child run's note is its diagnostic, as an in-process run's is, not the last line of its
// log (where the checkpoint went).
TEST(Bench, AnUnstableChildRunNotesItsDiagnostic) {
    const auto dir = test::fresh_dir();
    test::write_text(dir / "study.toml",
                     "name = \"u\"\ncases = [\"" + (kSource / "cases/dam_break").string() +
                         "\"]\n[grid]\n\"stability.max_step_displacement\" = [1e-4, 1.0]\n"
                         "\"particles.l0\" = [0.003571875]\n\"time.end\" = [0.02]\n");
    const auto r = test::run_surge("bench study.toml --out out --jobs 2", dir);
    ASSERT_EQ(r.code, kExitOk) << r.output;
    const auto rows = read_rows(dir / "out/results.csv");
    ASSERT_EQ(rows.size(), 3u);
    const auto col = [&](const char* name) { return column(rows[0], name); };
    EXPECT_EQ(rows[1][col("status")], "unstable");
    EXPECT_EQ(rows[2][col("status")], "completed");
    const std::string csv = test::slurp(dir / "out/results.csv");  // the note is quoted
    EXPECT_THAT(csv, HasSubstr("unstable,,\"unstable at step 1, t = "));
    EXPECT_THAT(csv, HasSubstr(" l0 in one step, from ("));
    EXPECT_THAT(csv, HasSubstr("more than stability.max_step_displacement = 0.0001 l0"));
    EXPECT_THAT(csv, Not(HasSubstr("last output frame")));
}

// A run that survived an instability by going back with a smaller time step did not run at
// the grid's dt throughout, and its wall time holds the steps it threw away: the note says so.
TEST(Bench, ARunRescuedByReduceDtSaysSo) {
    const auto dir = test::fresh_dir();
    ASSERT_EQ(bench_study(dir, "name = \"r\"\ncases = [\"" +
                                   (kSource / "cases/dam_break").string() +
                                   "\"]\n[grid]\n\"time.dt_mode\" = [\"fixed\"]\n"
                                   "\"time.dt\" = [2e-3]\n"
                                   "\"stability.on_instability\" = [\"reduce_dt\"]\n"
                                   "\"time.end\" = [0.06]\n"),
              kExitOk);
    const std::string csv = test::slurp(dir / "out/results.csv");
    EXPECT_THAT(csv, HasSubstr("after 1 retry from t = "));
    EXPECT_THAT(csv, HasSubstr("time step x 0.5"));
}

// Processes whose command line holds `text` (from /proc: no tool needed).
int processes_with(const std::string& text) {
    int n = 0;
    for (const auto& e : fs::directory_iterator("/proc")) {
        const std::string pid = e.path().filename().string();
        if (pid.find_first_not_of("0123456789") != std::string::npos) continue;
        std::string cmd = test::slurp(e.path() / "cmdline");
        std::replace(cmd.begin(), cmd.end(), '\0', ' ');
        n += cmd.find(text) != std::string::npos;
    }
    return n;
}

// `kill` aimed at the study alone (not its process group, as Ctrl-C is) stops its child runs
// too, and the study ends by that signal.
TEST(Bench, ASignalToTheStudyStopsItsChildRuns) {
    const auto dir = test::fresh_dir();
    // The dam break at l0 = 1 mm takes over 10 s: the study is stopped once both runs are going.
    test::write_text(dir / "study.toml", "name = \"sig\"\ncases = [\"" +
                                             (kSource / "cases/dam_break").string() +
                                             "\"]\n[grid]\n\"particles.l0\" = [0.001, 0.00101]\n");
    const std::string out = (dir / "out_sig").string();
    const pid_t pid = test::spawn_surge({"bench", "study.toml", "--out", out, "--jobs", "2"}, dir,
                                        dir / "bench.log");
    ASSERT_GT(pid, 0);
    int status = 0;
    const bool both = test::signal_when(
        pid, [&] { return processes_with(out + "/") >= 2; }, SIGTERM, status);
    ASSERT_TRUE(both) << "the two child runs did not start within 60 s: "
                      << test::slurp(dir / "bench.log");
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGTERM)
        << "the study did not end by the signal: " << test::slurp(dir / "bench.log");
    EXPECT_EQ(processes_with(out + "/"), 0) << "child runs outlived the study";
    EXPECT_FALSE(fs::exists(out + "/.study.partial")) << "the staging folder was left";
    // Nothing of the stopped runs is left but their run.log: no staging folders.
    for (const auto& e : fs::recursive_directory_iterator(out + "/runs"))
        if (e.is_regular_file() ? e.path().filename() != "run.log"
                                : e.path().filename().string().starts_with("."))
            ADD_FAILURE() << "left behind: " << e.path();
    EXPECT_THAT(test::slurp(dir / "bench.log"), HasSubstr("stopped 2 run(s) in progress"));
}

// A study stopped by Ctrl-C (one run at a time, in the study's own process) leaves an earlier
// study's results in the folder whole, and what it measured before it stopped beside them; the
// run it stopped leaves nothing.
TEST(Bench, AStoppedRerunLeavesTheEarlierStudyWhole) {
    const auto dir = test::fresh_dir();
    const fs::path out = dir / "out";
    test::write_text(out / "results.csv", "run,case\nold-0,dam_break\n");
    test::write_text(out / "results.md", "# Study old\n");
    test::write_text(out / "runs/old-0/summary.json", "{}\n");
    // One stopped study is kept beside the results, the latest: an older one is replaced, said.
    test::write_text(out / "interrupted-study/results.csv", "run,case\nolder-0,dam_break\n");
    // A short run, then the dam break at l0 = 1 mm (over 10 s), stopped once the first is in.
    test::write_text(dir / "study.toml", "name = \"stop\"\ncases = [\"" +
                                             (kSource / "cases/dam_break").string() +
                                             "\"]\n[grid]\n\"particles.l0\" = [0.0036, 0.001]\n"
                                             "\"time.end\" = [0.01]\n");
    const pid_t pid =
        test::spawn_surge({"bench", "study.toml", "--out", out.string()}, dir, dir / "bench.log");
    ASSERT_GT(pid, 0);
    int status = 0;
    const bool first = test::signal_when(
        pid, [&] { return fs::exists(out / ".study.partial/results.csv"); }, SIGINT, status);
    const std::string log = test::slurp(dir / "bench.log");
    ASSERT_TRUE(first) << "the first run did not finish within 60 s: " << log;
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGINT) << log;
    EXPECT_EQ(test::slurp(out / "results.csv"), "run,case\nold-0,dam_break\n");
    EXPECT_EQ(test::slurp(out / "results.md"), "# Study old\n");
    EXPECT_EQ(test::slurp(out / "runs/old-0/summary.json"), "{}\n");
    EXPECT_FALSE(fs::exists(out / ".study.partial"));
    const auto rows = read_rows(out / "interrupted-study/results.csv");
    ASSERT_EQ(rows.size(), 2u) << "a header and the first run's row";
    EXPECT_EQ(rows[1][column(rows[0], "status")], "completed");
    std::vector<std::string> kept;
    for (const auto& e : fs::directory_iterator(out / "interrupted-study/runs"))
        kept.push_back(e.path().filename().string());
    ASSERT_EQ(kept.size(), 1u) << "the stopped run left its folder";
    EXPECT_TRUE(fs::exists(out / "interrupted-study/runs" / kept[0] / "summary.json"));
    EXPECT_THAT(log, HasSubstr("1 of 2 runs measured before the study stopped"));
    EXPECT_THAT(log, HasSubstr("are left as they were"));
    EXPECT_THAT(log, HasSubstr("interrupted-study, an earlier stopped study's results, by this "
                               "one's"));
}

// --dry-run loads every committed study and every run's case with its overrides (keys, values,
// geometry, size), lists the runs and writes nothing: a study broken by a renamed key is caught
// here, not twenty minutes into the study.
TEST(Bench, DryRunChecksEveryCommittedStudyAndWritesNothing) {
    const auto dir = test::fresh_dir();
    int studies = 0;
    for (const auto& e : fs::directory_iterator(kSource / "cases/bench")) {
        if (e.path().extension() != ".toml") continue;
        ++studies;
        const auto r = test::run_surge("bench '" + e.path().string() + "' --dry-run", dir);
        EXPECT_EQ(r.code, 0) << e.path() << "\n" << r.output;
        EXPECT_THAT(r.output, ::testing::ContainsRegex(" runs? -> "));
        EXPECT_THAT(r.output, HasSubstr("  [1] "));
    }
    EXPECT_GE(studies, 5);
    EXPECT_FALSE(fs::exists(dir / "out")) << "a dry run wrote its output folder";
    // A folder the study could not make or use is refused as the study refuses it: a file on
    // the way, a name longer than a file name may be.
    test::write_text(dir / "afile", "mine");
    const std::string quick = "bench '" + (kSource / "cases/bench/quick.toml").string() + "'";
    for (const std::string& out : {std::string("afile/sub"), std::string(300, 'L')}) {
        const auto d = test::run_surge(quick + " --dry-run --out " + out, dir);
        EXPECT_EQ(d.code, 2) << d.output;
        EXPECT_THAT(d.output, HasSubstr(": cannot "));
        EXPECT_THAT(d.output, HasSubstr(" the output directory: "));
    }
    // A bad value in the grid is refused as in a real study, naming the key.
    test::write_text(dir / "bad.toml", "name = \"bad\"\ncases = [\"" +
                                           (kSource / "cases/dam_break").string() +
                                           "\"]\n[grid]\n\"time.courant\" = [0.2, -1]\n");
    const auto r = test::run_surge("bench bad.toml --dry-run", dir);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_THAT(r.output, HasSubstr("time.courant"));
}

TEST(Bench, NoReferenceNoParetoPlot) {
    const auto dir = test::fresh_dir();
    ASSERT_EQ(bench_study(dir, "name = \"n\"\ncases = [\"" +
                                   (kSource / "cases/debris_20").string() +
                                   "\"]\n[grid]\n\"time.end\" = [0.002]\n\"output.interval\" = [0.001]\n"
                                   "\"deposit.settle\" = [false]\n"),
              kExitOk);
    EXPECT_FALSE(fs::exists(dir / "out/pareto.png"));
    const std::string md = test::slurp(dir / "out/results.md");
    EXPECT_THAT(md, HasSubstr("no Pareto plot"));
    EXPECT_THAT(md, Not(HasSubstr("pareto.png")));
}

}  // namespace
}  // namespace surge::cli
