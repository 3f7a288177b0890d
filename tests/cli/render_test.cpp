// surge render on a tiny run made here through the executable: 0.02 s of the dam break with
// particle files and no images, then re-rendered with the run's look and with other options.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli_test_util.hpp"

#ifdef SURGE_HAVE_RENDER
#include "render/png_writer.hpp"
#endif

namespace surge::cli {
namespace {

namespace fs = std::filesystem;

[[maybe_unused]] std::size_t count(const fs::path& dir, const std::string& ext) {
    std::size_t n = 0;
    if (!fs::is_directory(dir)) return 0;
    for (const auto& e : fs::directory_iterator(dir)) n += e.path().extension() == ext;
    return n;
}

// A finished run of a case (with its options) into dir/run, with particle files and its own
// 320x180 images.
[[maybe_unused]] fs::path run_with_images(const fs::path& dir,
                                          const std::string& case_and_options) {
    const auto r =
        test::run_surge(std::string("run '") + SURGE_SOURCE_DIR + "/cases/" + case_and_options +
                            " --set output.vtp=true --set render.width=320 "
                            "--set render.height=180 --out run",
                        dir);
    EXPECT_EQ(r.code, 0) << r.output;
    return dir / "run";
}

// A finished run with particles.pvd + particles/*.vtp, with or without its own images.
[[maybe_unused]] fs::path make_run(const fs::path& dir, bool images = false) {
    const auto r =
        test::run_surge(std::string("run '") + SURGE_SOURCE_DIR +
                            "/cases/dam_break' --end-time 0.02 " + (images ? "" : "--no-render ") +
                            "--set output.vtp=true --set render.width=320 "
                            "--set render.height=180 --out run",
                        dir);
    EXPECT_EQ(r.code, 0) << r.output;
    EXPECT_TRUE(fs::is_regular_file(dir / "run/particles.pvd")) << r.output;
    EXPECT_EQ(fs::exists(dir / "run/frames"), images);
    return dir / "run";
}

#ifdef SURGE_HAVE_RENDER

// The oracle for "the same look" is the run's own rendering: re-rendered from the particle
// files, every picture must come out byte for byte as `surge run` drew it live.
TEST(Render, ReproducesTheRunsOwnImages) {
    const auto dir = test::fresh_dir();
    const fs::path run = make_run(dir, true);
    const std::size_t vtp = count(run / "particles", ".vtp");
    ASSERT_GE(vtp, 2u);
    ASSERT_EQ(count(run / "frames", ".png"), vtp);
    fs::rename(run / "frames", dir / "live_frames");
    fs::rename(run / "load.png", dir / "live_load.png");
    fs::rename(run / "contact_sheet.png", dir / "live_contact_sheet.png");
    fs::remove(run / "dam_break.mp4");

    const auto r = test::run_surge("render run", dir);
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_EQ(count(run / "frames", ".png"), vtp);
    EXPECT_TRUE(fs::is_regular_file(run / "dam_break.mp4"));
    for (const auto& e : fs::directory_iterator(dir / "live_frames"))
        EXPECT_TRUE(test::slurp(e.path()) == test::slurp(run / "frames" / e.path().filename()))
            << e.path().filename();
    EXPECT_TRUE(test::slurp(dir / "live_load.png") == test::slurp(run / "load.png"));
    EXPECT_TRUE(test::slurp(dir / "live_contact_sheet.png") ==
                test::slurp(run / "contact_sheet.png"));
    // The run's own size, from its saved parameters.
    const render::Image frame = render::read_png((run / "frames/frame_00000.png").string());
    EXPECT_EQ(frame.width, 320);
    EXPECT_EQ(frame.height, 180);
}

// A gate's particles are in the particle files until it opens and left out after (as in the
// run's own frames): every file is taken, and the frames come out as the run drew them. A file
// with neither count is still refused.
TEST(Render, ReproducesAGatedRunsOwnImages) {
    const auto dir = test::fresh_dir();
    const fs::path run = run_with_images(
        dir, "dam_break' --end-time 0.02 --set flume.gate_x=0.08 --set flume.gate_open_time=0.01");
    const auto summary = nlohmann::json::parse(test::slurp(run / "summary.json"));
    const long total = summary["particles"]["total"].get<long>();
    const long gate = summary["particles"]["gate"].get<long>();
    ASSERT_GT(gate, 0);
    const std::string first = test::slurp(run / "particles/particles_00000.vtp");
    const std::string last = test::slurp(run / "particles/particles_00004.vtp");
    EXPECT_THAT(first, HasSubstr("NumberOfPoints=\"" + std::to_string(total) + "\""));
    EXPECT_THAT(last, HasSubstr("NumberOfPoints=\"" + std::to_string(total - gate) + "\""));
    fs::rename(run / "frames", dir / "live_frames");
    auto r = test::run_surge("render run", dir);
    ASSERT_EQ(r.code, 0) << r.output;
    // One frame per particle file (0.02 s at the case's interval: 5), each compared below.
    ASSERT_GE(count(dir / "live_frames", ".png"), 5u);
    ASSERT_EQ(count(dir / "live_frames", ".png"), count(run / "particles", ".vtp"));
    ASSERT_EQ(count(run / "frames", ".png"), count(dir / "live_frames", ".png"));
    for (const auto& e : fs::directory_iterator(dir / "live_frames"))
        EXPECT_TRUE(test::slurp(e.path()) == test::slurp(run / "frames" / e.path().filename()))
            << e.path().filename();
    std::string damaged = last;
    damaged.replace(damaged.find("NumberOfPoints=\""), 16 + std::to_string(total - gate).size() + 1,
                    "NumberOfPoints=\"" + std::to_string(total - gate - 1) + "\"");
    test::write_text(run / "particles/particles_00004.vtp", damaged);
    r = test::run_surge("render run --out again", dir);
    EXPECT_EQ(r.code, kExitBadInput) << r.output;
    EXPECT_THAT(r.output, HasSubstr("particles_00004.vtp: " + std::to_string(total - gate - 1) +
                                    " particles, but the run has " + std::to_string(total) + " (" +
                                    std::to_string(total - gate) + " once its gate opened)"));
}

// The sheet around the peak follows the largest load as the run goes, the re-render knows the
// peak from the start: the same frames and labels either way. The still-water tank has an
// impact at once and its peak within 0.1 s.
TEST(Render, ReproducesTheRunsOwnPeakSheet) {
    const auto dir = test::fresh_dir();
    const fs::path run =
        run_with_images(dir, "hydrostatic' --end-time 0.1 --set output.interval=0.005");
    ASSERT_TRUE(fs::is_regular_file(run / "peak_sheet.png"));
    fs::rename(run / "peak_sheet.png", dir / "live_peak_sheet.png");
    const auto r = test::run_surge("render run", dir);
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_TRUE(test::slurp(dir / "live_peak_sheet.png") == test::slurp(run / "peak_sheet.png"));
}

TEST(Render, OptionsOverrideTheRunsLook) {
    const auto dir = test::fresh_dir();
    const fs::path run = make_run(dir);
    const auto r = test::run_surge(
        "render run --camera overview --color-by velocity --width 160 --height 90 --out again",
        dir);
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_EQ(count(dir / "again/frames", ".png"), count(run / "particles", ".vtp"));
    const render::Image frame = render::read_png((dir / "again/frames/frame_00001.png").string());
    EXPECT_EQ(frame.width, 160);
    EXPECT_EQ(frame.height, 90);
    EXPECT_FALSE(fs::exists(run / "frames"));  // --out: the run's folder is left alone
    // The camera and the colouring were those asked for: recorded, and drawn (the same frame
    // with the run's own look, at the same size, comes out different).
    const std::string info = test::slurp(dir / "again/render.json");
    EXPECT_THAT(info, HasSubstr("\"camera\": \"overview\""));
    EXPECT_THAT(info, HasSubstr("\"color_by\": \"velocity\""));
    // A colour scale of the user's: recorded, and drawn (the same frame with another scale
    // comes out different).
    const auto scaled = test::run_surge(
        "render run --camera overview --color-by velocity --color-min 0 --color-max 0.05 "
        "--width 160 --height 90 --out scaled",
        dir);
    ASSERT_EQ(scaled.code, 0) << scaled.output;
    const std::string scaled_info = test::slurp(dir / "scaled/render.json");
    EXPECT_THAT(scaled_info, HasSubstr("\"color_max\": 0.05"));
    // The scale drawn: the given one; and the automatic one of the first re-render, 0 to a
    // round value above the free-fall speed over the scene's height (never the 0 0 of the
    // parameters).
    const auto scale = nlohmann::json::parse(scaled_info)["color_scale"];
    EXPECT_EQ(scale, nlohmann::json::array({0.0, 0.05})) << scaled_info;
    const auto automatic = nlohmann::json::parse(info)["color_scale"];
    ASSERT_TRUE(automatic.is_array()) << info;
    EXPECT_EQ(automatic[0].get<double>(), 0.0);
    EXPECT_GT(automatic[1].get<double>(), 0.1);
    const render::Image scaled_frame =
        render::read_png((dir / "scaled/frames/frame_00001.png").string());
    EXPECT_NE(scaled_frame.rgb, frame.rgb);
    const auto plain = test::run_surge("render run --width 160 --height 90 --out plain", dir);
    ASSERT_EQ(plain.code, 0) << plain.output;
    const render::Image own = render::read_png((dir / "plain/frames/frame_00001.png").string());
    ASSERT_EQ(own.width, 160);
    EXPECT_NE(own.rgb, frame.rgb);
}

#endif

TEST(Render, BadInputExitsTwoBeforeWriting) {
    const auto dir = test::fresh_dir();
    auto r = test::run_surge("render no_such_run", dir);
    EXPECT_EQ(r.code, kExitBadInput) << r.output;

    // A run folder without particle files says how to get them.
    test::write_text(dir / "plain/summary.json", "{}");
    r = test::run_surge("render plain", dir);
    EXPECT_EQ(r.code, kExitBadInput) << r.output;
    EXPECT_THAT(r.output, HasSubstr("--set output.vtp=true"));

    r = test::run_surge("render plain --camera fisheye --out out1", dir);
    EXPECT_EQ(r.code, kExitBadInput) << r.output;
    EXPECT_THAT(r.output, HasSubstr("fisheye"));
    EXPECT_FALSE(fs::exists(dir / "out1"));

#ifdef SURGE_HAVE_RENDER
    const fs::path run = make_run(dir);
    // An odd width is refused by the renderer's own check (H.264 needs even sizes).
    r = test::run_surge("render run --width 161 --out out2", dir);
    EXPECT_EQ(r.code, kExitBadInput) << r.output;
    EXPECT_THAT(r.output, HasSubstr("even"));
    EXPECT_FALSE(fs::exists(dir / "out2"));
    // A colour scale with its bottom above its top, or out of the table's range.
    r = test::run_surge("render run --color-by pressure --color-min 5 --out out3", dir);
    EXPECT_EQ(r.code, kExitBadInput) << r.output;
    EXPECT_THAT(r.output, HasSubstr("render.color_max = 0"));
    EXPECT_THAT(r.output, HasSubstr("render.color_min = 5 (--color-min)"));
    EXPECT_THAT(r.output, HasSubstr("color_max > color_min"));
    r = test::run_surge("render run --color-max 1e12 --out out3", dir);
    EXPECT_EQ(r.code, kExitBadInput) << r.output;
    EXPECT_THAT(r.output, HasSubstr("--color-max: render.color_max = 1e+12"));
    EXPECT_FALSE(fs::exists(dir / "out3"));
    // A collection cut short, a time that is not a number, a summary that is not JSON: each
    // named, before anything is written.
    const std::string pvd = test::slurp(run / "particles.pvd");
    test::write_text(run / "particles.pvd", pvd.substr(0, pvd.size() / 2));
    r = test::run_surge("render run --out out4", dir);
    EXPECT_EQ(r.code, kExitBadInput) << r.output;
    EXPECT_THAT(r.output, HasSubstr("particles.pvd: truncated"));
    std::string bad_time = pvd;
    const auto at = bad_time.find("timestep=\"");
    ASSERT_NE(at, std::string::npos) << pvd;
    bad_time.insert(at + 10, "abc");
    test::write_text(run / "particles.pvd", bad_time);
    r = test::run_surge("render run --out out4", dir);
    EXPECT_EQ(r.code, kExitBadInput) << r.output;
    EXPECT_THAT(r.output, HasSubstr("particles.pvd: DataSet file="));
    EXPECT_THAT(r.output, HasSubstr("expected a finite number of seconds"));
    // A frame listed before its time (an edited collection) was drawn in sorted order, and a
    // file listed twice twice: refused, naming the entry.
    std::string back = pvd;
    const auto second = back.find("timestep=\"", back.find("timestep=\"") + 1);
    ASSERT_NE(second, std::string::npos) << pvd;
    back.replace(second + 10, back.find('"', second + 10) - (second + 10), "-1");
    test::write_text(run / "particles.pvd", back);
    r = test::run_surge("render run --out out4", dir);
    EXPECT_EQ(r.code, kExitBadInput) << r.output;
    EXPECT_THAT(r.output, HasSubstr("timestep=\"-1\" is earlier than the entry before it"));
    std::string twice = pvd;
    const auto line = twice.find("<DataSet");
    const auto line_end = twice.find('\n', line);
    std::string entry = twice.substr(line, line_end - line + 1);
    const auto t = entry.find("timestep=\"");
    entry.replace(t + 10, entry.find('"', t + 10) - (t + 10), "1e6");
    twice.insert(twice.find("</Collection>"), entry);
    test::write_text(run / "particles.pvd", twice);
    r = test::run_surge("render run --out out4", dir);
    EXPECT_EQ(r.code, kExitBadInput) << r.output;
    EXPECT_THAT(r.output, HasSubstr("listed twice: expected each frame's file once"));
    test::write_text(run / "particles.pvd", pvd);
    const std::string summary = test::slurp(run / "summary.json");
    test::write_text(run / "summary.json", "{\"case\":");
    r = test::run_surge("render run --out out4", dir);
    EXPECT_EQ(r.code, kExitBadInput) << r.output;
    EXPECT_THAT(r.output, HasSubstr("summary.json: not valid JSON (parse error at line 1"));
    EXPECT_THAT(r.output, Not(HasSubstr("[json.exception")));
    // A load field of the wrong type is named with its key (it was the JSON library's "type
    // must be number, but is string").
    auto typed = nlohmann::json::parse(summary);
    typed["load"]["impact_time_s"] = "soon";
    test::write_text(run / "summary.json", typed.dump());
    r = test::run_surge("render run --out out4", dir);
    EXPECT_EQ(r.code, kExitBadInput) << r.output;
    EXPECT_THAT(r.output, HasSubstr("summary.json: load.impact_time_s: expected a number of "
                                    "seconds, found \"soon\""));
    EXPECT_THAT(r.output, Not(HasSubstr("[json.exception")));
    test::write_text(run / "summary.json", summary);
    EXPECT_FALSE(fs::exists(dir / "out4"));
    // XML that is not well formed: one message, not VTK's log of its parser and pipeline.
    const fs::path vtp = run / "particles/particles_00002.vtp";
    const std::string good = test::slurp(vtp);
    std::string garbled = good;
    const auto tag = garbled.find("<PolyData>");
    ASSERT_NE(tag, std::string::npos);
    garbled.replace(tag, 10, "<PolyData <");
    test::write_text(vtp, garbled);
    r = test::run_surge("render run --out out5", dir);
    EXPECT_EQ(r.code, kExitBadInput) << r.output;
    EXPECT_THAT(r.output, HasSubstr("particles_00002.vtp: unreadable"));
    EXPECT_THAT(r.output, Not(HasSubstr("vtkXMLParser")));
    EXPECT_THAT(r.output, Not(HasSubstr("\x1b[")));
    EXPECT_THAT(r.output, Not(HasSubstr("left as they were"))) << "no earlier pictures";
    EXPECT_FALSE(fs::exists(dir / "out5"));
    // A particle count in the header that is not the run's: fewer (VTK reads them) or one it
    // cannot allocate. Each named with its file.
    const std::string count =
        "NumberOfPoints=\"" +
        std::to_string(nlohmann::json::parse(summary)["particles"]["total"].get<long>()) + "\"";
    ASSERT_THAT(good, HasSubstr(count));
    for (const auto& [points, said] :
         {std::pair{"10", "particles_00002.vtp: 10 particles, but the run has"},
          std::pair{"999999999999", "particles_00002.vtp: unreadable (truncated or damaged?)"}}) {
        std::string bad = good;
        bad.replace(bad.find(count), count.size(),
                    std::string("NumberOfPoints=\"") + points + "\"");
        test::write_text(vtp, bad);
        r = test::run_surge("render run --out out5", dir);
        EXPECT_EQ(r.code, kExitBadInput) << r.output;
        EXPECT_THAT(r.output, HasSubstr(said));
        EXPECT_FALSE(fs::exists(dir / "out5"));
    }
    test::write_text(vtp, good);
    // A folder inside the run's own (its frames/, or a new one there): refused.
    for (const char* inside : {"run/frames", "run/pictures"}) {
        r = test::run_surge(std::string("render run --out ") + inside, dir);
        EXPECT_EQ(r.code, kExitBadInput) << r.output;
        EXPECT_THAT(r.output,
                    HasSubstr(std::string("--out ") + inside + " is inside the run folder run"));
    }
    EXPECT_FALSE(fs::exists(dir / "run/pictures"));
    EXPECT_FALSE(fs::exists(dir / "run/frames/frames"));
    // Another run's folder as --out: refused, that run's files as they were.
    test::write_text(dir / "other/summary.json", "{\"case\": \"hydrostatic\"}");
    test::write_text(dir / "other/load.png", "the other run's plot");
    r = test::run_surge("render run --out other", dir);
    EXPECT_EQ(r.code, kExitBadInput) << r.output;
    EXPECT_THAT(r.output, HasSubstr("other holds another run (its summary.json)"));
    EXPECT_EQ(test::slurp(dir / "other/load.png"), "the other run's plot");
    EXPECT_FALSE(fs::exists(dir / "other/frames"));
    // The staging folder's place (.<out>.partial) a link to a folder of the user's, and a file
    // of the user's with the video's name there: refused, kept.
    test::write_text(dir / "precious/a.txt", "mine");
    fs::create_directory_symlink("precious", dir / ".out6.partial");
    r = test::run_surge("render run --out out6", dir);
    EXPECT_EQ(r.code, kExitBadInput) << r.output;
    EXPECT_THAT(r.output,
                HasSubstr(".out6.partial: surge stages the outputs there, but it is a link"));
    EXPECT_EQ(std::distance(fs::directory_iterator(dir / "precious"), fs::directory_iterator()), 1);
    test::write_text(dir / "out7/dam_break.mp4", "mine");
    r = test::run_surge("render run --out out7", dir);
    EXPECT_EQ(r.code, kExitBadInput) << r.output;
    EXPECT_THAT(r.output, HasSubstr("out7/dam_break.mp4: has the name of an output"));
    EXPECT_EQ(test::slurp(dir / "out7/dam_break.mp4"), "mine");
    // A path the file system refuses (a name over 255 bytes): the command and the path named.
    r = test::run_surge("render run --out " + std::string(300, 'q'), dir);
    EXPECT_EQ(r.code, kExitBadInput) << r.output;
    EXPECT_THAT(r.output,
                HasSubstr("surge render: " + std::string(300, 'q') + ": cannot use this path"));
    // A particle file listed in particles.pvd but gone.
    fs::remove(run / "particles/particles_00001.vtp");
    r = test::run_surge("render run --out out3", dir);
    EXPECT_EQ(r.code, kExitBadInput) << r.output;
    EXPECT_THAT(r.output, HasSubstr("particles_00001.vtp"));
    EXPECT_FALSE(fs::exists(dir / "out3"));
#endif
}

#ifdef SURGE_HAVE_RENDER
// A particle file cut short is found only when its turn comes, after the first frames are drawn:
// re-rendering into the run's own folder then leaves its pictures and video as they were.
TEST(Render, ADamagedParticleFileLeavesThePreviousPicturesWhole) {
    const auto dir = test::fresh_dir();
    const fs::path run = make_run(dir, true);
    const std::string video = test::slurp(run / "dam_break.mp4");
    const std::string sheet = test::slurp(run / "contact_sheet.png");
    const std::size_t frames = count(run / "frames", ".png");
    ASSERT_GE(frames, 4u);
    const fs::path cut = run / "particles/particles_00003.vtp";
    const std::string whole = test::slurp(cut);
    test::write_text(cut, whole.substr(0, whole.size() / 2));

    const auto r = test::run_surge("render run --camera highspeed", dir);
    EXPECT_EQ(r.code, kExitBadInput) << r.output;
    EXPECT_THAT(r.output, HasSubstr("particles_00003.vtp: unreadable"));
    EXPECT_THAT(r.output, Not(HasSubstr("\x1b["))) << "VTK's coloured log got through";
    EXPECT_EQ(test::slurp(run / "dam_break.mp4"), video);
    EXPECT_EQ(test::slurp(run / "contact_sheet.png"), sheet);
    EXPECT_EQ(count(run / "frames", ".png"), frames);
    EXPECT_FALSE(fs::exists(dir / ".run.partial"));

    // Whole again, the re-render replaces the pictures (another camera: another video).
    test::write_text(cut, whole);
    const auto ok = test::run_surge("render run --camera highspeed", dir);
    ASSERT_EQ(ok.code, kExitOk) << ok.output;
    EXPECT_NE(test::slurp(run / "dam_break.mp4"), video);
    EXPECT_EQ(count(run / "frames", ".png"), frames);
    EXPECT_TRUE(fs::is_regular_file(run / "summary.json"));
    EXPECT_TRUE(fs::is_regular_file(run / "particles.pvd"));
    EXPECT_FALSE(fs::exists(dir / ".run.partial"));
    // How the pictures were made, beside the run's own summary.json (which keeps its look).
    const std::string info = test::slurp(run / "render.json");
    EXPECT_THAT(info, HasSubstr("\"camera\": \"highspeed\""));
    EXPECT_THAT(info, HasSubstr("\"dam_break.mp4\""));
    // A new run into the folder takes the re-render's record away with its pictures.
    const auto again = test::run_surge(std::string("run '") + SURGE_SOURCE_DIR +
                                           "/cases/dam_break' --end-time 0.01 --no-render --out run",
                                       dir);
    ASSERT_EQ(again.code, kExitOk) << again.output;
    EXPECT_FALSE(fs::exists(run / "render.json"));
}
#endif

#ifdef SURGE_HAVE_RENDER
// Odd frame sides are refused only where a video is made (H.264 needs even ones): a run with
// render.video = false writes its PNG frames at the size asked.
TEST(RunRender, OddFrameSizesWithoutAVideo) {
    const auto dir = test::fresh_dir();
    const std::string sizes =
        " --end-time 0.01 --set render.width=161 --set render.height=91 --set "
        "render.camera=overview";
    auto r = test::run_surge("run " + test::kDamBreak + " --out with_video" + sizes, dir);
    EXPECT_EQ(r.code, kExitBadInput) << r.output;
    EXPECT_THAT(r.output, HasSubstr("render.width = 161"));
    EXPECT_THAT(r.output, HasSubstr("even for the video"));
    EXPECT_THAT(r.output, HasSubstr("render.video = false"));
    EXPECT_FALSE(fs::exists(dir / "with_video"));
    r = test::run_surge(
        "run " + test::kDamBreak + " --out frames_only" + sizes + " --set render.video=false", dir);
    ASSERT_EQ(r.code, 0) << r.output;
    const render::Image frame =
        render::read_png((dir / "frames_only/frames/frame_00000.png").string());
    EXPECT_EQ(frame.width, 161);
    EXPECT_EQ(frame.height, 91);
    EXPECT_FALSE(fs::exists(dir / "frames_only/dam_break.mp4"));
    EXPECT_TRUE(fs::exists(dir / "frames_only/contact_sheet.png"));
}
#endif

}  // namespace
}  // namespace surge::cli
