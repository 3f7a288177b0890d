// surge report on a RUN_ROOT made here: two runs, one with pictures, a video and the paper's
// figures, one with only its summary, plus a broken summary that must be skipped.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "cli/base64.hpp"
#include "cli/commands.hpp"
#include "cli_test_util.hpp"

#ifdef SURGE_HAVE_RENDER
#include "render/png_writer.hpp"
#include "render/video_encoder.hpp"
#endif

namespace surge::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// The smallest valid PNG: 1x1 RGB. The report embeds bytes, it does not decode them.
const unsigned char kPng[] = {
    0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x48,
    0x44, 0x52, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x01, 0x08, 0x02, 0x00, 0x00,
    0x00, 0x90, 0x77, 0x53, 0xde, 0x00, 0x00, 0x00, 0x0c, 0x49, 0x44, 0x41, 0x54, 0x08,
    0xd7, 0x63, 0xf8, 0xcf, 0xc0, 0x00, 0x00, 0x03, 0x01, 0x01, 0x00, 0x18, 0xdd, 0x8d,
    0xb0, 0x00, 0x00, 0x00, 0x00, 0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82};

json summary(const std::string& name, double peak) {
    return {{"case", name},
            {"status", "completed"},
            {"particles", {{"fluid", 1200}, {"rigid", 100}, {"wall", 300}, {"total", 1600}}},
            {"steps", 5000},
            {"simulated_time_s", 8.0},
            {"end_time_s", 8.0},
            {"wall_time_s", 321.5},
            {"threads", 2},
            {"load",
             {{"impact_time_s", 3.25},
              {"peak_load_N", peak},
              {"peak_time_after_impact_s", 0.4},
              {"final_load_N", 11.0},
              {"rise_time_s", 0.12}}},
            {"parameters", {{"case.description", "a <test> case"}, {"particles.l0", 0.007}}}};
}

TEST(Report, TwoRunsSideBySideWithEmbeddedImages) {
    const auto dir = test::fresh_dir();
    const std::string png(reinterpret_cast<const char*>(kPng), sizeof kPng);
    json a = summary("case_a", 17.2);
    a["paper"] = {{"peak_load_N", 16.0}, {"final_load_N", 10.0}, {"notes", "Fig. 12"}};
    a["surge"] = {{"front_body_share", 0.42}, {"front_depth_m", 0.051}};
    a["load"]["still_water_N"] = a["load"]["still_water_with_bodies_N"] = 10.93;
    test::write_text(dir / "runs/case_a/summary.json", a.dump(2));
    test::write_text(dir / "runs/case_a/load.png", png);
    test::write_text(dir / "runs/case_a/contact_sheet.png", png);
    test::write_text(dir / "runs/case_a/peak_sheet.png", png);
    test::write_text(dir / "runs/case_a/case_a.mp4", "not really a video");
    json b = summary("case_b", 3.5);
    b["load"]["impact_time_s"] = -1.0;  // never reached the wall
    b["load"]["still_water_N"] = 10.0;  // with bodies: a range
    b["load"]["still_water_with_bodies_N"] = 12.0;
    // The machine's other load moved the team (parallel.adapt_threads): said with the count.
    b["parallel"] = {{"steps_by_team", {{"1", 3}, {"2", 4997}}}};
    test::write_text(dir / "runs/case_b/summary.json", b.dump(2));
    test::write_text(dir / "runs/case_b/load.png", "not a picture");  // damaged: left out
    json c = summary("case_c", 3.0);
    c["simulated_time_s"] = c["end_time_s"] = 0.1;
    c["case_end_time_s"] = 8.0;
    json d = summary("case_d", 3.0);  // a final load under the range
    d["load"]["still_water_N"] = 12.0;
    d["load"]["still_water_with_bodies_N"] = 14.0;
    test::write_text(dir / "runs/case_d/summary.json", d.dump(2));
    // A PNG cut short (its signature and header, no image data): left out as a damaged one.
    test::write_text(dir / "runs/case_d/contact_sheet.png", png.substr(0, 33));
    test::write_text(dir / "runs/case_c/summary.json", c.dump(2));
    test::write_text(dir / "runs/broken/summary.json", "{ not json");

    ReportArgs args;
    args.run_root = (dir / "runs").string();
    args.out = (dir / "report").string();
    ASSERT_EQ(write_report(args), kExitOk);

    const std::string html = test::slurp(dir / "report/index.html");
    EXPECT_THAT(html, HasSubstr("case_a"));
    EXPECT_THAT(html, HasSubstr("case_b"));
    EXPECT_THAT(html, Not(HasSubstr("broken")));
    EXPECT_THAT(html, HasSubstr("data:image/png;base64," + base64_encode(png)));
    EXPECT_THAT(html, HasSubstr("href=\"../runs/case_a/case_a.mp4\""));
    EXPECT_THAT(html, HasSubstr("<details>"));
    EXPECT_THAT(html, HasSubstr("a &lt;test&gt; case"));  // escaped
    EXPECT_THAT(html, HasSubstr(">17.2 <span class=\"d\">(+7.5 %)</span>"));
    EXPECT_THAT(html, HasSubstr("front body share"));
    EXPECT_THAT(html, HasSubstr("Fig. 12"));
    // Every image is inside the page.
    int images = 0;
    for (auto at = html.find("<img"); at != std::string::npos; at = html.find("<img", at + 1)) {
        ++images;
        const auto tag = html.substr(at, html.find('>', at) - at);
        EXPECT_THAT(tag, HasSubstr("src=\"data:image/png;base64,"));
    }
    EXPECT_EQ(images, 3);  // case_a's load.png, contact_sheet.png and peak_sheet.png

    const std::string md = test::slurp(dir / "report/README.md");
    EXPECT_THAT(md, HasSubstr("| [case_a](#case_a) | completed |"));
    EXPECT_THAT(md, HasSubstr("321.5 s on 2 thread(s). Particles"));  // case_a: one team
    // The largest share first, and a share near 100 % as a number (it printed "1e+02 %").
    EXPECT_THAT(md, HasSubstr("321.5 s on 2 thread(s) (the team: 2 for 100 % of the steps, 1 "
                              "for 0.1 %). Particles"));
    EXPECT_THAT(html, HasSubstr("2 thread(s) (the team: 2 for 100 % of the steps"));
    // README.md's images are copied beside it, so the report folder stands alone.
    EXPECT_THAT(md, HasSubstr("![case_a load.png](case_a/load.png)"));
    EXPECT_THAT(md, HasSubstr("![case_a contact_sheet.png](case_a/contact_sheet.png)"));
    EXPECT_EQ(test::slurp(dir / "report/case_a/load.png"), png);
    EXPECT_EQ(test::slurp(dir / "report/case_a/contact_sheet.png"), png);
    EXPECT_EQ(test::slurp(dir / "report/case_a/peak_sheet.png"), png);
    EXPECT_THAT(md, HasSubstr("![case_a peak_sheet.png](case_a/peak_sheet.png)"));
    // case_b has no pictures: the missing plot and contact sheet are said, the optional peak
    // sheet is not.
    EXPECT_THAT(md, HasSubstr("No contact_sheet.png"));
    EXPECT_THAT(md, Not(HasSubstr("No peak_sheet.png")));
    EXPECT_FALSE(fs::exists(dir / "report/case_b"));  // no images, no folder
    EXPECT_THAT(md, HasSubstr("runs/case_b/load.png: not a PNG, left out"));
    EXPECT_THAT(html, HasSubstr("runs/case_b/load.png: not a PNG, left out"));
#ifdef SURGE_HAVE_RENDER
    for (const std::string& page : {md, html})
        EXPECT_THAT(page,
                    testing::ContainsRegex("runs/case_d/contact_sheet.png: [^\n]*, left out"));
    EXPECT_FALSE(fs::exists(dir / "report/case_d/contact_sheet.png"));
#endif
    // case_b has neither load.png nor load.csv: what is missing is said.
    EXPECT_THAT(md, HasSubstr("No load.png: the run folder has no load.csv to draw it from."));
    EXPECT_THAT(md, HasSubstr("[case_a.mp4](../runs/case_a/case_a.mp4) (in the run folder"));
    // case_c: --end-time stopped it before the case's own end, and the status says so.
    const auto from_c = md.substr(md.find("| [case_c]"));
    EXPECT_EQ(from_c.rfind("| [case_c](#case_c) | completed, cut short by --end-time: 0.1 of "
                           "the case's 8 s |",
                           0),
              0u)
        << from_c.substr(0, from_c.find('\n'));
    EXPECT_THAT(html, HasSubstr("<td class=\"bad\">completed, cut short by --end-time: 0.1 of the "
                                "case's 8 s</td>"));
    // case_b: no impact and no paper figures.
    const auto from_b = md.substr(md.find("| [case_b]"));
    const auto row_b = from_b.substr(0, from_b.find('\n'));
    EXPECT_EQ(row_b.rfind("| [case_b](#case_b) | completed | — | 3.5 | — |", 0), 0u) << row_b;
    // The still-water column after the final load's: the final load against it, a range for a
    // case with bodies, missing where a run has none (case_c, a summary from before it).
    EXPECT_THAT(md, HasSubstr("| final load [N] | paper | still water [N] |"));
    EXPECT_THAT(md, HasSubstr("| 11 (+10 %) | 10 | 10.93 (final +0.6 %) |"));
    // case_b never reached the wall (impact -1): its range, but no final to compare with it.
    EXPECT_THAT(row_b, HasSubstr("| 11 | — | 10 - 12 |"));
    EXPECT_THAT(from_c.substr(0, from_c.find('\n')), HasSubstr("| 11 | — | — |"));
    EXPECT_THAT(md, HasSubstr("| 12 - 14 (final 8.3 % below) |"));
    json inside = summary("case_e", 3.0);  // a final load inside the range
    inside["load"]["still_water_N"] = 10.0;
    inside["load"]["still_water_with_bodies_N"] = 12.0;
    test::write_text(dir / "runs2/case_e/summary.json", inside.dump(2));
    ReportArgs args2;
    args2.run_root = (dir / "runs2").string();
    args2.out = (dir / "report2").string();
    ASSERT_EQ(write_report(args2), kExitOk);
    EXPECT_THAT(test::slurp(dir / "report2/README.md"), HasSubstr("| 10 - 12 (final inside) |"));
    EXPECT_THAT(md, HasSubstr("still water: the analytic load on the wall"));
    EXPECT_THAT(html, HasSubstr("<td class=\"n\">10.93 (final +0.6 %)</td>"));
}

// A bench's runs/ holds several runs of one case: each keeps its own row, section, anchor and
// pictures (labelled by its folder), and a run whose outputs failed says so.
TEST(Report, RunsOfOneCaseStayApartAndFailedOutputsShow) {
    const auto dir = test::fresh_dir();
    const std::string png_a(reinterpret_cast<const char*>(kPng), sizeof kPng);
    const std::string png_b = png_a + "b";  // different bytes
    test::write_text(dir / "runs/dam_break-0/summary.json", summary("dam_break", 1.0).dump(2));
    test::write_text(dir / "runs/dam_break-0/load.png", png_a);
    json b = summary("dam_break", 2.0);
    b["output_errors"] = {"render: dam_break.mp4: cannot write (File too large)"};
    b["parameters"]["render.enabled"] = true;
    test::write_text(dir / "runs/dam_break-1/summary.json", b.dump(2));
    test::write_text(dir / "runs/dam_break-1/load.png", png_b);
    test::write_text(dir / "runs/other/summary.json", summary("other", 3.0).dump(2));

    ReportArgs args;
    args.run_root = (dir / "runs").string();
    args.out = (dir / "report").string();
    ASSERT_EQ(write_report(args), kExitOk);
    EXPECT_EQ(test::slurp(dir / "report/dam_break-0/load.png"), png_a);
    EXPECT_EQ(test::slurp(dir / "report/dam_break-1/load.png"), png_b);
    const std::string html = test::slurp(dir / "report/index.html");
    for (const char* id : {"case-dam_break-0", "case-dam_break-1", "case-other"}) {
        const std::string tag = std::string("id=\"") + id + "\"";
        const auto at = html.find(tag);
        ASSERT_NE(at, std::string::npos) << id;
        EXPECT_EQ(html.find(tag, at + 1), std::string::npos) << id << " twice";
    }
    EXPECT_THAT(html, HasSubstr("Case dam_break."));
    EXPECT_THAT(html, HasSubstr("completed, outputs failed"));
    EXPECT_THAT(html, HasSubstr("Output not written: render: dam_break.mp4"));
    EXPECT_THAT(html, HasSubstr("No contact_sheet.png in the run folder (rendering was on"));
    const std::string md = test::slurp(dir / "report/README.md");
    EXPECT_THAT(md, HasSubstr("| [dam_break-1](#dam_break-1) | completed, outputs failed |"));
    EXPECT_THAT(md, HasSubstr("![dam_break-0 load.png](dam_break-0/load.png)"));
    EXPECT_THAT(md, HasSubstr("| [other](#other) | completed |"));
}

// The paper's orderings between its debris cases, judged on the runs of those cases: a section
// under the table in both pages; a run cut short by --end-time is left out and said, and an
// ordering whose runs are missing is "not judged". A report of no debris case has none.
TEST(Report, ThePapersOrderingsAreJudgedOnTheDebrisRuns) {
    const auto dir = test::fresh_dir();
    auto debris = [&](const std::string& name, double peak, double rise, double share) {
        json j = summary(name, peak);
        j["load"]["rise_time_s"] = rise;
        j["surge"] = {{"front_body_share", share}};
        test::write_text(dir / "runs" / name / "summary.json", j.dump(2));
    };
    debris("debris_surge", 30.8, 3.67, 0.0);
    debris("debris_20", 25.8, 0.42, 0.0);
    debris("debris_100", 28.3, 2.45, 0.0);
    debris("debris_original", 21.0, 0.82, 0.0);
    json cut = summary("debris_collision", 45.0);
    cut["end_time_s"] = 3.0;
    cut["case_end_time_s"] = 12.0;
    test::write_text(dir / "runs/debris_collision/summary.json", cut.dump(2));
    ReportArgs args;
    args.run_root = (dir / "runs").string();
    args.out = (dir / "report").string();
    args.previews = false;
    ASSERT_EQ(write_report(args), kExitOk);
    const std::string md = test::slurp(dir / "report/README.md");
    EXPECT_THAT(md, HasSubstr("## The paper's orderings"));
    EXPECT_THAT(
        md, HasSubstr("| 80 bodies give the largest peak load, then 20, then 100 (Sec. 4.6) | "
                      "80 bodies 30.8 N, 20 bodies 25.8 N, 100 bodies 28.3 N: 80 &gt; 100 &gt; 20"
                      " | **not reproduced** |"));
    // Without f_fric's run and with f_col's left out, the rise compares both against none.
    EXPECT_THAT(md, HasSubstr("with floor friction: both 3.67 s; without: none 0.82 s | **not "
                              "reproduced** |"));
    EXPECT_THAT(md,
                HasSubstr("the original model's peak load is about 20 N (Sec. 4.2; taken as within "
                          "30 %) | none 21 N | holds |"));
    EXPECT_THAT(md,
                HasSubstr("> debris_collision: completed, cut short by --end-time: 3 of the case's "
                          "12 s, left out"));
    const std::string html = test::slurp(dir / "report/index.html");
    EXPECT_THAT(html, HasSubstr("<h2>The paper's orderings</h2>"));
    EXPECT_THAT(html, HasSubstr("<td>none 21 N</td><td>holds</td>"));

    // No debris case, no section.
    const auto other = test::fresh_dir();
    test::write_text(other / "runs/dam_break/summary.json", summary("dam_break", 1.0).dump(2));
    args.run_root = (other / "runs").string();
    args.out = (other / "report").string();
    ASSERT_EQ(write_report(args), kExitOk);
    EXPECT_THAT(test::slurp(other / "report/README.md"), Not(HasSubstr("orderings")));
}

// Names with spaces and markup characters (a run folder, a case) stay plain text and working
// links in both files; a run made with --no-render says so instead of blaming an output.
TEST(Report, OddNamesGiveWorkingLinksAndNoRenderSaysSo) {
    const auto dir = test::fresh_dir();
    json a = summary("a<b&c y#z", 1.0);
    a["parameters"]["case.description"] = "<img src=x onerror=alert(1)> [x](evil)";
    a["stages_skipped"] = {"render", "vtp"};
    a["parameters"]["render.enabled"] = true;  // as the case has it; --no-render skipped it
    test::write_text(dir / "runs/sp ecial/summary.json", a.dump(2));
    test::write_text(dir / "runs/sp ecial/a<b&c y#z.mp4", "not really a video");
    ReportArgs args;
    args.run_root = (dir / "runs").string();
    args.out = (dir / "report").string();
    ASSERT_EQ(write_report(args), kExitOk);
    const std::string html = test::slurp(dir / "report/index.html");
    EXPECT_THAT(html, HasSubstr("href=\"../runs/sp%20ecial/a%3Cb%26c%20y%23z.mp4\""));
    EXPECT_THAT(html, HasSubstr("id=\"case-a%3Cb%26c%20y%23z\""));
    EXPECT_THAT(html, HasSubstr("href=\"#case-a%3Cb%26c%20y%23z\""));
    EXPECT_THAT(html, HasSubstr("made without rendering"));
    EXPECT_THAT(html, Not(HasSubstr("rendering was on")));
    const std::string md = test::slurp(dir / "report/README.md");
    EXPECT_THAT(md, HasSubstr("| [a&lt;b&amp;c y#z](#abc-yz) |"));
    EXPECT_THAT(md, HasSubstr("\n## a&lt;b&amp;c y#z\n"));
    EXPECT_THAT(md, HasSubstr("(../runs/sp%20ecial/a%3Cb%26c%20y%23z.mp4)"));
    EXPECT_THAT(md, HasSubstr("&lt;img src=x onerror=alert(1)&gt; \\[x\\](evil)"));
    EXPECT_THAT(md, Not(HasSubstr("<img")));
    EXPECT_THAT(md, HasSubstr("made without rendering"));
}

#ifdef SURGE_HAVE_RENDER
// A run with a video and PNG frames gets a half-size preview beside its pictures, which both
// pages show, so the report folder keeps a video when moved or committed; the full-size video
// stays linked in its run folder. --no-previews removes the earlier preview and links only
// the run's video; a damaged frame leaves no preview, says so and fails the exit code only.
TEST(Report, PreviewVideoFromTheRunsFrames) {
    const auto dir = test::fresh_dir();
    test::write_text(dir / "runs/case_a/summary.json", summary("case_a", 17.2).dump(2));
    test::write_text(dir / "runs/case_a/case_a.mp4", "the run's own video");
    for (int i = 0; i < 4; ++i) {
        render::Image img(64, 38);  // half: 32 x 19, cut to 32 x 18
        for (auto& b : img.rgb) b = static_cast<std::uint8_t>(40 * i);
        char name[32];
        std::snprintf(name, sizeof name, "frame_%05d.png", i);
        fs::create_directories(dir / "runs/case_a/frames");
        render::write_png((dir / "runs/case_a/frames" / name).string(), img);
    }
    // A picture of the user's beside the frames is none of the run's: not in the preview.
    test::write_text(dir / "runs/case_a/frames/frame_notes.png", "not the run's");
    ReportArgs args;
    args.run_root = (dir / "runs").string();
    args.out = (dir / "report").string();
    ASSERT_EQ(write_report(args), kExitOk);
    const fs::path preview = dir / "report/case_a/case_a_preview.mp4";
    ASSERT_TRUE(fs::is_regular_file(preview));
    const render::VideoInfo info = render::probe_video(preview.string());
    EXPECT_EQ(info.frames, 4);
    EXPECT_EQ(info.width, 32);
    EXPECT_EQ(info.height, 18);
    EXPECT_NEAR(info.fps, 30.0, 1e-6);  // the summary has no render.fps: the default
    const std::string html = test::slurp(dir / "report/index.html");
    EXPECT_THAT(html, HasSubstr("src=\"case_a/case_a_preview.mp4\""));
    EXPECT_THAT(html, HasSubstr("href=\"../runs/case_a/case_a.mp4\""));
    const std::string md = test::slurp(dir / "report/README.md");
    EXPECT_THAT(md, HasSubstr("[case_a_preview.mp4](case_a/case_a_preview.mp4)"));
    // A small preview's size in kB, not "0 MB".
    const std::string size = std::to_string(static_cast<long>(
                                 std::max<double>(1.0, std::round(fs::file_size(preview) / 1e3)))) +
                             " kB";
    ASSERT_LT(fs::file_size(preview), 100000u);
    EXPECT_THAT(md, HasSubstr("in the report, " + size)) << size << "\n" << md;
    EXPECT_THAT(md, Not(HasSubstr(" 0 MB")));
    EXPECT_THAT(md, HasSubstr("[case_a.mp4](../runs/case_a/case_a.mp4)"));

    args.previews = false;
    ASSERT_EQ(write_report(args), kExitOk);
    EXPECT_FALSE(fs::exists(preview));
    EXPECT_THAT(test::slurp(dir / "report/index.html"), Not(HasSubstr("preview")));

    args.previews = true;
    test::write_text(dir / "runs/case_a/frames/frame_00002.png", "not a png");
    const auto r = test::run_surge("report runs --out report", dir);
    EXPECT_EQ(r.code, kExitOutputFailed) << r.output;
    EXPECT_THAT(r.output, HasSubstr("case_a: no preview video"));
    EXPECT_THAT(r.output, HasSubstr("frame_00002.png"));
    EXPECT_FALSE(fs::exists(preview));
    EXPECT_FALSE(fs::exists(dir / "report/case_a/.case_a_preview.mp4.partial"));
    EXPECT_THAT(test::slurp(dir / "report/index.html"),
                HasSubstr("href=\"../runs/case_a/case_a.mp4\""));
}
#endif

#ifdef SURGE_HAVE_RENDER
// A report made again over an earlier one keeps no picture of what the runs no longer have: a
// run made again without rendering loses its copied contact sheet, and a run folder that now
// holds another case's run loses the earlier case's preview.
TEST(Report, PicturesTheRunsNoLongerHaveGo) {
    const auto dir = test::fresh_dir();
    auto frames = [&](const fs::path& run) {
        fs::create_directories(run / "frames");
        for (int i = 0; i < 2; ++i) {
            render::Image img(32, 18);
            char name[32];
            std::snprintf(name, sizeof name, "frame_%05d.png", i);
            render::write_png((run / "frames" / name).string(), img);
        }
    };
    for (const char* r : {"r1", "r2"}) {
        test::write_text(dir / "runs" / r / "summary.json", summary("case_a", 17.2).dump(2));
        test::write_text(dir / "runs" / r / "case_a.mp4", "the run's own video");
        frames(dir / "runs" / r);
        render::write_png((dir / "runs" / r / "contact_sheet.png").string(), render::Image(8, 8));
    }
    test::write_text(dir / "runs/solo/summary.json", summary("case_c", 9.0).dump(2));
    render::write_png((dir / "runs/solo/contact_sheet.png").string(), render::Image(8, 8));
    ReportArgs args;
    args.run_root = (dir / "runs").string();
    args.out = (dir / "report").string();
    ASSERT_EQ(write_report(args), kExitOk);
    ASSERT_TRUE(fs::is_regular_file(dir / "report/r1/contact_sheet.png"));
    ASSERT_TRUE(fs::is_regular_file(dir / "report/r1/case_a_preview.mp4"));
    ASSERT_TRUE(fs::is_regular_file(dir / "report/case_c/contact_sheet.png"));
    fs::remove(dir / "runs/solo/contact_sheet.png");
    // r2 made again without rendering: no contact sheet, no video, no frames.
    fs::remove(dir / "runs/r2/contact_sheet.png");
    fs::remove(dir / "runs/r2/case_a.mp4");
    fs::remove_all(dir / "runs/r2/frames");
    // r1 now holds a run of case_b, as does r3: case_b's two runs are r1 and r3.
    for (const char* r : {"r1", "r3"}) {
        fs::remove(dir / "runs" / r / "case_a.mp4");
        test::write_text(dir / "runs" / r / "summary.json", summary("case_b", 12.0).dump(2));
        test::write_text(dir / "runs" / r / "case_b.mp4", "the run's own video");
        frames(dir / "runs" / r);
    }
    ASSERT_EQ(write_report(args), kExitOk);
    EXPECT_FALSE(fs::exists(dir / "report/case_a/contact_sheet.png"));
    EXPECT_FALSE(fs::exists(dir / "report/case_c/contact_sheet.png"))
        << "a copy of the contact sheet the run no longer has";
    EXPECT_FALSE(fs::exists(dir / "report/r2")) << "an earlier report's folder of r2";
    EXPECT_TRUE(fs::is_regular_file(dir / "report/r1/case_b_preview.mp4"));
    EXPECT_FALSE(fs::exists(dir / "report/r1/case_a_preview.mp4"))
        << "the earlier case's preview in the folder of a run of another case";
    EXPECT_TRUE(fs::is_regular_file(dir / "report/r1/contact_sheet.png"));
}
#endif

// A field of the wrong type in a summary shows as missing instead of stopping the report, and
// a report whose --out would write over another run's folder is refused before it writes.
TEST(Report, AWronglyTypedFieldShowsAsMissingAndARunFolderIsNotOverwritten) {
    const auto dir = test::fresh_dir();
    json a = summary("case_a", 17.2);
    a["end_time_s"] = "x";
    a["wall_time_s"] = nullptr;
    test::write_text(dir / "runs/fine/summary.json", a.dump(2));
    ReportArgs args;
    args.run_root = (dir / "runs").string();
    args.out = (dir / "report").string();
    ASSERT_EQ(write_report(args), kExitOk);
    const std::string md = test::slurp(dir / "report/README.md");
    // The table's wall-time cell and the run's own line show the two fields as missing, not as
    // "x" or null; the fields beside them are still read.
    const auto row_at = md.find("| [case_a](#case_a) |");
    ASSERT_NE(row_at, std::string::npos) << md;
    const std::string row = md.substr(row_at, md.find('\n', row_at) - row_at);
    EXPECT_TRUE(row.ends_with("| — |")) << row;  // wall time [s], the last column
    EXPECT_THAT(row, HasSubstr("| 17.2 |"));
    EXPECT_THAT(md, HasSubstr("simulated 8 s of — s"));
    EXPECT_THAT(md, HasSubstr("wall time — s"));
    EXPECT_THAT(md, Not(HasSubstr("\"x\"")));
    EXPECT_THAT(md, Not(HasSubstr("null")));
    // runs/case_a holds another run; the report's folder for "case_a" (runs/fine's label)
    // would be runs/case_a itself.
    test::write_text(dir / "runs/case_a/summary.json", summary("case_b", 3.0).dump(2));
    test::write_text(dir / "runs/case_a/load.png", "case_b's plot");
    test::write_text(dir / "runs/fine/load.png", "fine's plot");
    args.out = (dir / "runs").string();
    EXPECT_EQ(write_report(args), kExitBadInput);
    EXPECT_EQ(test::slurp(dir / "runs/case_a/load.png"), "case_b's plot");
    EXPECT_FALSE(fs::exists(dir / "runs/index.html"));
    // A run's own folder, or one inside it: the report would go among the run's outputs.
    fs::remove_all(dir / "runs/case_a");
    for (const char* inside : {"runs/fine", "runs/fine/report"}) {
        args.out = (dir / inside).string();
        EXPECT_EQ(write_report(args), kExitBadInput) << inside;
    }
    EXPECT_FALSE(fs::exists(dir / "runs/fine/index.html"));
    EXPECT_FALSE(fs::exists(dir / "runs/fine/report"));
    fs::rename(dir / "runs/fine", dir / "runs/case_a");  // the folder now has the run's label
    args.out = (dir / "runs").string();
    const auto own = test::run_surge("report runs --out runs", dir);
    EXPECT_EQ(own.code, kExitBadInput) << own.output;
    EXPECT_THAT(own.output, HasSubstr("runs/case_a is the run's own folder"));
    EXPECT_FALSE(fs::exists(dir / "runs/index.html"));
}

// Entries of the run root that are no run folders are passed over: a file, a dangling link, and
// a link that loops, which is said (it had ended the whole report with exit 2).
TEST(Report, EntriesOfTheRunRootThatAreNoRunsArePassedOver) {
    const auto dir = test::fresh_dir();
    test::write_text(dir / "runs/fine/summary.json", summary("case_a", 17.2).dump(2));
    test::write_text(dir / "runs/notes.txt", "mine");
    fs::create_symlink("nowhere", dir / "runs/dangling");
    fs::create_symlink("loop_b", dir / "runs/loop_a");
    fs::create_symlink("loop_a", dir / "runs/loop_b");
    const auto r = test::run_surge("report runs --out report --no-previews", dir);
    ASSERT_EQ(r.code, kExitOk) << r.output;
    EXPECT_THAT(r.output, HasSubstr("surge report: passing over runs/loop_a: Too many levels of "
                                    "symbolic links (not a run folder)"));
    EXPECT_THAT(r.output, Not(HasSubstr("dangling")));
    EXPECT_THAT(test::slurp(dir / "report/README.md"), HasSubstr("| [case_a](#case_a) |"));
}

// Pages of the user's with the report's names (a case folder's README.md) are refused, not
// replaced; an earlier report's folder of a run this report does not have is removed, a
// folder of the user's is kept.
TEST(Report, ForeignPagesAreRefusedAndStaleRunFoldersGo) {
    const auto dir = test::fresh_dir();
    test::write_text(dir / "runs/case_a/summary.json", summary("case_a", 17.2).dump(2));
    ReportArgs args;
    args.run_root = (dir / "runs").string();
    args.out = (dir / "report").string();
    for (const char* page : {"README.md", "index.html"}) {
        fs::remove_all(dir / "report");
        test::write_text(dir / "report" / page, "# my case\n");
        testing::internal::CaptureStderr();
        EXPECT_EQ(write_report(args), kExitBadInput) << page;
        const std::string err = testing::internal::GetCapturedStderr();
        EXPECT_THAT(err, HasSubstr(std::string(page) + ": not written by surge report"));
        EXPECT_EQ(test::slurp(dir / "report" / page), "# my case\n");
    }
    // Without an earlier report there, a file with the name of one the report writes is the
    // user's: refused, kept.
    fs::remove_all(dir / "report");
    for (const char* file : {"loads.png", "case_a/load.png", "case_a/case_a_preview.mp4"}) {
        fs::remove_all(dir / "report");
        test::write_text(dir / "report" / file, "the user's");
        testing::internal::CaptureStderr();
        EXPECT_EQ(write_report(args), kExitBadInput) << file;
        const std::string err = testing::internal::GetCapturedStderr();
        EXPECT_THAT(err, HasSubstr(std::string(file) + ": has the name of a report's file, but no "
                                                       "earlier surge report is in"));
        EXPECT_EQ(test::slurp(dir / "report" / file), "the user's");
        EXPECT_FALSE(fs::exists(dir / "report/README.md"));
    }
    fs::remove_all(dir / "report");
    // A folder of pictures with a report's names is the user's too, without an earlier report.
    const std::string png(reinterpret_cast<const char*>(kPng), sizeof kPng);
    test::write_text(dir / "report/case_old/load.png", png);
    ASSERT_EQ(write_report(args), kExitOk);
    EXPECT_EQ(test::slurp(dir / "report/case_old/load.png"), png);
    ASSERT_EQ(write_report(args), kExitOk) << "its own pages are replaced";
    EXPECT_EQ(test::slurp(dir / "report/case_old/load.png"), png) << "the pages never linked it";
    // An earlier report's folder of a run this report does not have goes; one the pages never
    // linked, or one holding a file a report does not write, stays.
    test::write_text(dir / "runs/case_gone/summary.json", summary("case_gone", 12.0).dump(2));
    test::write_text(dir / "runs/case_gone/load.png", png);
    ASSERT_EQ(write_report(args), kExitOk);
    ASSERT_TRUE(fs::exists(dir / "report/case_gone/load.png"));
    fs::remove_all(dir / "runs/case_gone");
    test::write_text(dir / "report/mine/notes.txt", "the user's");
    testing::internal::CaptureStderr();
    ASSERT_EQ(write_report(args), kExitOk);
    const std::string err = testing::internal::GetCapturedStderr();
    EXPECT_FALSE(fs::exists(dir / "report/case_gone")) << err;
    EXPECT_EQ(test::slurp(dir / "report/mine/notes.txt"), "the user's");
    EXPECT_EQ(test::slurp(dir / "report/case_old/load.png"), png);
}

#ifdef SURGE_HAVE_RENDER
// Two runs with an impact and a load.csv: loads.png holds both averaged loads from their
// impacts, and both pages show it; with one such run it is not written, and an old one goes.
TEST(Report, LoadsOfTheRunsOnOnePlot) {
    const auto dir = test::fresh_dir();
    for (const char* name : {"case_a", "case_b"}) {
        test::write_text(dir / "runs" / name / "summary.json", summary(name, 5.0).dump(2));
        std::string csv = "t_s,load_N,load_avg_N\n";
        for (int i = 0; i <= 400; ++i) {
            const double t = 0.02 * i, l = t > 3.25 ? (name[5] == 'a' ? 5.0 : 3.0) : 0.0;
            csv += std::to_string(t) + "," + std::to_string(l) + "," + std::to_string(l) + "\n";
        }
        test::write_text(dir / "runs" / name / "load.csv", csv);
    }
    ReportArgs args;
    args.run_root = (dir / "runs").string();
    args.out = (dir / "report").string();
    args.previews = false;
    ASSERT_EQ(write_report(args), kExitOk);
    const render::Image plot = render::read_png((dir / "report/loads.png").string());
    EXPECT_EQ(plot.width, 1200);
    EXPECT_EQ(plot.height, 700);
    // The two curves in their own colours (the first two of the palette) somewhere on it.
    auto has = [&](int r, int g, int b) {
        for (int y = 0; y < plot.height; ++y)
            for (int x = 0; x < plot.width; ++x) {
                const std::uint8_t* p = plot.pixel(x, y);
                if (std::abs(p[0] - r) < 8 && std::abs(p[1] - g) < 8 && std::abs(p[2] - b) < 8)
                    return true;
            }
        return false;
    };
    EXPECT_TRUE(has(0, 114, 178));
    EXPECT_TRUE(has(213, 94, 0));
    const std::string md = test::slurp(dir / "report/README.md");
    EXPECT_THAT(md, HasSubstr("![every run's load](loads.png)"));
    const std::string html = test::slurp(dir / "report/index.html");
    EXPECT_THAT(html, HasSubstr("<h2>Loads after impact</h2>"));
    // One run with an impact: no overlay, and the old one removed.
    fs::remove(dir / "runs/case_b/load.csv");
    ASSERT_EQ(write_report(args), kExitOk);
    EXPECT_FALSE(fs::exists(dir / "report/loads.png"));
    EXPECT_THAT(test::slurp(dir / "report/README.md"), Not(HasSubstr("loads.png")));
}

// A run made with --no-render has no load.png: the report draws it from the run's load.csv and
// parameters, the same picture the run's renderer draws (here against a rendered run of the
// same case), says so under it, and removes it once the run has no load.csv to draw from.
TEST(Report, DrawsTheLoadPlotOfARunMadeWithoutRendering) {
    const auto dir = test::fresh_dir();
    // The still-water tank: a load on its wall from the start, and a paper peak to mark.
    const std::string tank = std::string("'") + SURGE_SOURCE_DIR + "/cases/hydrostatic'";
    const std::string sets =
        " --end-time 0.05 --set render.frames_png=false "
        "--set render.video=false --set render.reference_peak_N=25";
    auto r = test::run_surge("run " + tank + " --out shown/hydrostatic" + sets, dir);
    ASSERT_EQ(r.code, 0) << r.output;
    r = test::run_surge("run " + tank + " --out runs/hydrostatic --no-render" + sets, dir);
    ASSERT_EQ(r.code, 0) << r.output;
    ASSERT_FALSE(fs::exists(dir / "runs/hydrostatic/load.png"));
    r = test::run_surge("report runs --out report --no-previews", dir);
    ASSERT_EQ(r.code, 0) << r.output;
    const render::Image drawn = render::read_png((dir / "report/hydrostatic/load.png").string());
    const render::Image rendered = render::read_png((dir / "shown/hydrostatic/load.png").string());
    ASSERT_EQ(drawn.width, rendered.width);
    ASSERT_EQ(drawn.height, rendered.height);
    EXPECT_TRUE(drawn.rgb == rendered.rgb) << "not the plot the run's renderer draws";
    EXPECT_FALSE(fs::exists(dir / "runs/hydrostatic/load.png")) << "written into the run's folder";
    const std::string caption = "drawn by surge report from load.csv";
    EXPECT_THAT(test::slurp(dir / "report/index.html"), HasSubstr(caption));
    const std::string md = test::slurp(dir / "report/README.md");
    EXPECT_THAT(md, HasSubstr("![hydrostatic load.png](hydrostatic/load.png)"));
    EXPECT_THAT(md, HasSubstr(caption));
    // A damaged load.csv (a value that is not a number): no plot of garbage, said.
    const std::string csv = test::slurp(dir / "runs/hydrostatic/load.csv");
    std::string damaged = csv;
    damaged.replace(damaged.rfind('\n', damaged.size() - 2) + 1, std::string::npos,
                    "0.05,nan,nan\n");
    test::write_text(dir / "runs/hydrostatic/load.csv", damaged);
    r = test::run_surge("report runs --out report --no-previews", dir);
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_THAT(r.output,
                HasSubstr("no load plot drawn from load.csv: load.csv: a value that is not a "
                          "finite number"));
    EXPECT_FALSE(fs::exists(dir / "report/hydrostatic/load.png"));
    // The pages say why, not that the run was made without rendering.
    for (const char* page : {"report/README.md", "report/index.html"}) {
        const std::string text = test::slurp(dir / page);
        EXPECT_THAT(text, HasSubstr("No load.png: not drawn from the run's load.csv: load.csv: a "
                                    "value that is not a finite number"))
            << page;
        EXPECT_THAT(text, Not(HasSubstr("No load.png (the run was made without rendering)")))
            << page;
    }
    // Nothing to draw from: no stale plot of an earlier report.
    fs::remove(dir / "runs/hydrostatic/load.csv");
    r = test::run_surge("report runs --out report --no-previews", dir);
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_FALSE(fs::exists(dir / "report/hydrostatic/load.png"));
    EXPECT_THAT(test::slurp(dir / "report/README.md"),
                HasSubstr("No load.png: the run folder has no load.csv to draw it from."));
}
#endif

TEST(Report, NoRunsIsBadInput) {
    const auto dir = test::fresh_dir();
    fs::create_directories(dir / "empty/not_a_run");
    ReportArgs args;
    args.run_root = (dir / "empty").string();
    args.out = (dir / "report").string();
    EXPECT_EQ(write_report(args), kExitBadInput);
    args.run_root = (dir / "missing").string();
    EXPECT_EQ(write_report(args), kExitBadInput);
    EXPECT_FALSE(fs::exists(dir / "report"));
    const auto r = test::run_surge("report empty --out report", dir);
    EXPECT_EQ(r.code, kExitBadInput);
    EXPECT_THAT(r.output, HasSubstr("summary.json"));
    EXPECT_FALSE(fs::exists(dir / "report"));
    // Summaries that are not a run's ({"case": 5}, or not JSON) are skipped with the reason, and
    // when none is left the error says so.
    test::write_text(dir / "odd/a/summary.json", "{\"case\": 5}\n");
    test::write_text(dir / "odd/b/summary.json", "{ not json\n");
    const auto odd = test::run_surge("report odd --out report", dir);
    EXPECT_EQ(odd.code, kExitBadInput);
    EXPECT_THAT(odd.output, HasSubstr("not a surge run's summary"));
    EXPECT_THAT(odd.output, HasSubstr("odd/b/summary.json: parse error at line 1"));
    EXPECT_THAT(odd.output, Not(HasSubstr("[json.exception"))) << "the library's own tag";
    EXPECT_THAT(odd.output, HasSubstr("none of its 2 summary.json files is readable"));
    EXPECT_FALSE(fs::exists(dir / "report"));
}

}  // namespace
}  // namespace surge::cli
