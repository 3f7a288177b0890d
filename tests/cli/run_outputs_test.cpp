// surge run and its output folder: the outputs are written beside it and moved in when the run
// ends, so a second run into the same folder replaces the first one's outputs (none left behind)
// and keeps the files no run writes, and an interrupted run leaves the first one's outputs
// whole. Plus the command line's own checks (CLI11 options, a mistyped command).
#include <gtest/gtest.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "cli/cli_util.hpp"
#include "cli_test_util.hpp"

namespace surge::cli {
namespace {

namespace fs = std::filesystem;
using test::kDamBreak;

TEST(RunOutputs, ASecondRunReplacesTheFirstRunsOutputsAndKeepsOtherFiles) {
    const auto dir = test::fresh_dir();
    auto r = test::run_surge("run " + kDamBreak + " --out out --end-time 0.02", dir);
    ASSERT_EQ(r.code, 0) << r.output;
    ASSERT_TRUE(fs::exists(dir / "out/frames/frame_00000.png"));
    ASSERT_TRUE(fs::exists(dir / "out/dam_break.mp4"));
    test::write_text(dir / "out/notes.txt", "mine\n");
    // summary.json names every output the run wrote, the renderer's too, and each is there.
    auto listed = [&] {
        const auto summary = nlohmann::json::parse(test::slurp(dir / "out/summary.json"));
        return summary["outputs"].get<std::vector<std::string>>();
    };
    const std::vector<std::string> rendered = {"load.csv",          "probes.csv",
                                               "frames/",           "dam_break.mp4",
                                               "contact_sheet.png", "load.png",
                                               "summary.json"};
    EXPECT_EQ(listed(), rendered);
    for (const auto& o : listed()) EXPECT_TRUE(fs::exists(dir / "out" / o)) << o;
    // As a run with an impact leaves it and lists it (this short one has none): a run's
    // picture too.
    test::write_text(dir / "out/peak_sheet.png", "an earlier run's sheet");
    {
        auto summary = nlohmann::json::parse(test::slurp(dir / "out/summary.json"));
        summary["outputs"].push_back("peak_sheet.png");
        test::write_text(dir / "out/summary.json", summary.dump(2));
    }

    r = test::run_surge("run " + kDamBreak + " --out out --end-time 0.01 --no-render", dir);
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_FALSE(fs::exists(dir / "out/frames")) << "the first run's frames are left behind";
    EXPECT_FALSE(fs::exists(dir / "out/dam_break.mp4"));
    EXPECT_FALSE(fs::exists(dir / "out/contact_sheet.png"));
    EXPECT_FALSE(fs::exists(dir / "out/peak_sheet.png"));
    EXPECT_EQ(test::slurp(dir / "out/notes.txt"), "mine\n");
    const auto j = nlohmann::json::parse(test::slurp(dir / "out/summary.json"));
    EXPECT_DOUBLE_EQ(j["simulated_time_s"].get<double>(), 0.01);
    // The parameters recorded are those the run ran with: --end-time's end, no images.
    EXPECT_DOUBLE_EQ(j["parameters"]["time.end"].get<double>(), 0.01);
    // ... and the case's own end, so that a report can say the run was cut short.
    EXPECT_DOUBLE_EQ(j.value("case_end_time_s", 0.0), 0.2) << "dam_break's time.end";
    EXPECT_EQ(j["parameters"]["render.enabled"], false);
    EXPECT_EQ(listed(), (std::vector<std::string>{"load.csv", "probes.csv", "summary.json"}));
    EXPECT_FALSE(fs::exists(dir / ".out.partial"));

    // Particle files for ParaView, asked for without rendering.
    r = test::run_surge(
        "run " + kDamBreak + " --out out --end-time 0.01 --no-render --set output.vtp=true", dir);
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_EQ(listed(), (std::vector<std::string>{"load.csv", "probes.csv", "particles/",
                                                  "particles.pvd", "summary.json"}));
    EXPECT_THAT(r.output, Not(HasSubstr("holds a run of"))) << "the same case";

    // Another case into the folder: said before the run, as it replaces that case's run.
    r = test::run_surge(std::string("run '") + SURGE_SOURCE_DIR +
                            "/cases/hydrostatic' --out out --end-time 0.01 --no-render",
                        dir);
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_THAT(r.output,
                HasSubstr("out holds a run of dam_break; this run of hydrostatic replaces its "
                          "outputs when it ends"));
    EXPECT_FALSE(fs::exists(dir / "out/particles")) << "dam_break's particle files";

    // The same name from another case file (a case extending a named parent keeps the name,
    // so both go to out/<name>): said as well, in the dry run too.
    test::write_text(dir / "par/case.toml", "extends = \"" + std::string(SURGE_SOURCE_DIR) +
                                                "/cases/dam_break\"\n[case]\nname = \"par\"\n");
    test::write_text(dir / "kid/case.toml", "extends = \"../par\"\n[fluid]\nviscosity = 2e-6\n");
    r = test::run_surge("run par --end-time 0.01 --no-render", dir);
    ASSERT_EQ(r.code, 0) << r.output;
    r = test::run_surge("run par --end-time 0.01 --no-render --dry-run", dir);
    EXPECT_THAT(r.output, Not(HasSubstr("this run of par"))) << "the same case file";
    for (const char* extra : {" --dry-run", ""}) {
        r = test::run_surge(std::string("run kid --end-time 0.01 --no-render") + extra, dir);
        ASSERT_EQ(r.code, 0) << r.output;
        EXPECT_THAT(r.output, HasSubstr("out/par holds a run of par from par/case.toml; this run "
                                        "of par from kid/case.toml replaces its outputs"))
            << extra;
    }
}

TEST(RunOutputs, AnInterruptedRunLeavesThePreviousOutputsWhole) {
    const auto dir = test::fresh_dir();
    auto r = test::run_surge("run " + kDamBreak + " --out out --end-time 0.02 --no-render", dir);
    ASSERT_EQ(r.code, 0) << r.output;
    const std::string summary = test::slurp(dir / "out/summary.json");
    const std::string load = test::slurp(dir / "out/load.csv");
    // The dam break at l0 = 1 mm takes over 10 s; SIGINT, as Ctrl-C would send, once its first
    // frame is in the staging folder beside out/.
    const pid_t pid =
        test::spawn_surge({"run", std::string(SURGE_SOURCE_DIR) + "/cases/dam_break", "--out",
                           "out", "--threads", "1", "--set", "particles.l0=0.001"},
                          dir, dir / "interrupted.log");
    ASSERT_GT(pid, 0);
    int status = 0;
    // Its first frame is in the staging folder beside out/.
    auto staging_has_a_frame = [&] {
        const fs::path frames = dir / ".out.partial/frames";
        return fs::exists(frames) && !fs::is_empty(frames);
    };
    const bool writing = test::signal_when(pid, staging_has_a_frame, SIGINT, status);
    ASSERT_TRUE(writing) << "no frame in the staging folder within 60 s: "
                         << test::slurp(dir / "interrupted.log");
    ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGINT)
        << "the run ended before the interrupt: " << test::slurp(dir / "interrupted.log");
    EXPECT_EQ(test::slurp(dir / "out/summary.json"), summary);
    EXPECT_EQ(test::slurp(dir / "out/load.csv"), load);
    EXPECT_FALSE(fs::exists(dir / "out/frames")) << "the interrupted run's frames got in";
    // It stopped between two steps, said so, and took its staging folder with it.
    const std::string said = test::slurp(dir / "interrupted.log");
    EXPECT_THAT(said, HasSubstr("surge run: interrupted at t = "));
    EXPECT_THAT(said, HasSubstr("the previous outputs in out are as they were"));
    EXPECT_FALSE(fs::exists(dir / ".out.partial"));
    // Into a folder no run wrote before: nothing written, and no "previous outputs" claimed.
    const pid_t first =
        test::spawn_surge({"run", std::string(SURGE_SOURCE_DIR) + "/cases/dam_break", "--out",
                           "new", "--threads", "1", "--set", "particles.l0=0.001"},
                          dir, dir / "new.log");
    ASSERT_GT(first, 0);
    ASSERT_TRUE(test::signal_when(
        first, [&] { return fs::exists(dir / ".new.partial/frames"); }, SIGINT, status));
    const std::string said_new = test::slurp(dir / "new.log");
    EXPECT_THAT(said_new, HasSubstr("nothing written"));
    EXPECT_THAT(said_new, Not(HasSubstr("previous outputs"))) << said_new;
    EXPECT_FALSE(fs::exists(dir / "new"));
    // While the deposit settles: said as such, not as a time of the run.
    const pid_t settling = test::spawn_surge(
        {"run", std::string(SURGE_SOURCE_DIR) + "/cases/debris_surge", "--out", "debris",
         "--threads", "1", "--no-render", "--set", "deposit.cache_dir=cache"},
        dir, dir / "settling.log");
    ASSERT_GT(settling, 0);
    ASSERT_TRUE(test::signal_when(
        settling,
        [&] { return test::slurp(dir / "settling.log").find("settled now") != std::string::npos; },
        SIGINT, status))
        << test::slurp(dir / "settling.log");
    const std::string said_settling = test::slurp(dir / "settling.log");
    EXPECT_THAT(said_settling, HasSubstr("interrupted while the deposit settled (nothing cached)"));
    EXPECT_FALSE(fs::exists(dir / "cache") && !fs::is_empty(dir / "cache"));
    // A run killed outright (SIGKILL: no handler) leaves its staging folder; the next run
    // clears it.
    const pid_t killed =
        test::spawn_surge({"run", std::string(SURGE_SOURCE_DIR) + "/cases/dam_break", "--out",
                           "out", "--threads", "1", "--set", "particles.l0=0.001"},
                          dir, dir / "killed.log");
    ASSERT_GT(killed, 0);
    ASSERT_TRUE(test::signal_when(killed, staging_has_a_frame, SIGKILL, status));
    EXPECT_TRUE(fs::exists(dir / ".out.partial"));
    r = test::run_surge("run " + kDamBreak + " --out out --end-time 0.01 --no-render", dir);
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_FALSE(fs::exists(dir / ".out.partial"));
}

// A folder of the user's with an output's name (frames/ in `--out .`) that no run there wrote
// is refused before the run, not replaced at its end; what a previous run wrote is replaced as
// ever, and only that.
TEST(RunOutputs, AnEntryWithAnOutputsNameThatNoRunWroteIsRefusedNotReplaced) {
    const auto dir = test::fresh_dir();
    test::write_text(dir / "out/frames/holiday.png", "mine\n");
    test::write_text(dir / "out/notes.txt", "mine\n");
    auto r = test::run_surge("run " + kDamBreak + " --out out --end-time 0.01 --no-render", dir);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_THAT(r.output, HasSubstr("out/frames: has the name of an output, but no surge run there "
                                    "wrote it"));
    EXPECT_FALSE(fs::exists(dir / "out/summary.json"));
    EXPECT_FALSE(fs::exists(dir / ".out.partial"));
    // After a run there (the user's folder moved away and back), the run's summary does not
    // list frames/: still the user's, still refused.
    fs::rename(dir / "out/frames", dir / "frames.mine");
    r = test::run_surge("run " + kDamBreak + " --out out --end-time 0.01 --no-render", dir);
    ASSERT_EQ(r.code, 0) << r.output;
    fs::rename(dir / "frames.mine", dir / "out/frames");
    r = test::run_surge("run " + kDamBreak + " --out out --end-time 0.01 --no-render", dir);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_EQ(test::slurp(dir / "out/frames/holiday.png"), "mine\n");
    // An --out through a file: said which.
    r = test::run_surge("run " + kDamBreak + " --out out/notes.txt/run --end-time 0.01", dir);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_THAT(r.output, HasSubstr("out/notes.txt is a file, not a folder"));
    // A rendered run's own frames are replaced by the next run.
    fs::rename(dir / "out/frames", dir / "frames.mine");
    r = test::run_surge("run " + kDamBreak + " --out out --end-time 0.01", dir);
    ASSERT_EQ(r.code, 0) << r.output;
    ASSERT_TRUE(fs::is_directory(dir / "out/frames"));
    r = test::run_surge("run " + kDamBreak + " --out out --end-time 0.01 --no-render", dir);
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_FALSE(fs::exists(dir / "out/frames")) << "the previous run's frames are left behind";
    EXPECT_EQ(test::slurp(dir / "out/notes.txt"), "mine\n");
}

// The staging folder's place beside the output folder (.<out>.partial) taken by something no
// surge made: a link to a folder of the user's, or a folder without surge's lock. Emptying it as
// an interrupted run's would delete the user's files: refused (and said by --dry-run), kept.
// A file of the user's with the video's name, <case>.mp4, is refused as the fixed names are.
TEST(RunOutputs, AStagingPlaceOrAVideoNameNoSurgeMadeIsRefusedNotEmptied) {
    const auto dir = test::fresh_dir();
    test::write_text(dir / "precious/a.txt", "mine\n");
    fs::create_directory_symlink("precious", dir / ".sp.partial");
    const std::string cmd = "run " + kDamBreak + " --out sp --end-time 0.01 --no-render";
    auto r = test::run_surge(cmd, dir);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_THAT(r.output,
                HasSubstr(".sp.partial: surge stages the outputs there, but it is a link"));
    EXPECT_EQ(test::slurp(dir / "precious/a.txt"), "mine\n");
    EXPECT_EQ(std::distance(fs::directory_iterator(dir / "precious"), fs::directory_iterator()), 1);
    fs::remove(dir / ".sp.partial");
    test::write_text(dir / ".sp.partial/notes.txt", "mine\n");
    r = test::run_surge(cmd + " --dry-run", dir);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_THAT(r.output, HasSubstr("a folder without surge's lock file"));
    r = test::run_surge(cmd, dir);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_EQ(test::slurp(dir / ".sp.partial/notes.txt"), "mine\n");
    EXPECT_FALSE(fs::exists(dir / "sp/summary.json"));
    // A staging folder an interrupted run left (locked by nobody, its lock file there) is
    // emptied and used, as before.
    fs::remove_all(dir / ".sp.partial");
    test::write_text(dir / ".sp.partial/.surge-lock", "");
    test::write_text(dir / ".sp.partial/load.csv", "half\n");
    r = test::run_surge(cmd, dir);
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_FALSE(fs::exists(dir / ".sp.partial"));
    EXPECT_NE(test::slurp(dir / "sp/load.csv"), "half\n");

    // The video's name.
    test::write_text(dir / "v/dam_break.mp4", "mine\n");
    r = test::run_surge("run " + kDamBreak + " --out v --end-time 0.01", dir);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_THAT(r.output, HasSubstr("v/dam_break.mp4: has the name of an output"));
    EXPECT_EQ(test::slurp(dir / "v/dam_break.mp4"), "mine\n");
    // Without a video (--no-render) the file is not touched, so the run goes ahead.
    r = test::run_surge("run " + kDamBreak + " --out v --end-time 0.01 --no-render", dir);
    EXPECT_EQ(r.code, 0) << r.output;
    EXPECT_EQ(test::slurp(dir / "v/dam_break.mp4"), "mine\n");
}

// An earlier run's frames/ (particles/, checkpoint/) is replaced as a whole by the next run's
// outputs, also by a run that writes no frames: a file the user put in it is refused, before the
// run, not lost with the folder.
TEST(RunOutputs, AUsersFileInAnEarlierRunsFramesIsRefusedNotLost) {
    const auto dir = test::fresh_dir();
    const std::string cmd = "run " + kDamBreak + " --out f --end-time 0.01";
    auto r = test::run_surge(cmd + " --set output.vtp=true", dir);
    ASSERT_EQ(r.code, 0) << r.output;
    ASSERT_TRUE(fs::exists(dir / "f/frames/frame_00000.png"));
    ASSERT_TRUE(fs::exists(dir / "f/particles/particles_00000.vtp"));
    for (const char* folder : {"frames", "particles"}) {
        const fs::path mine = dir / "f" / folder / "notes.txt";
        test::write_text(mine, "mine\n");
        for (const char* more : {" --no-render --dry-run", " --no-render", ""}) {
            r = test::run_surge(cmd + more, dir);
            EXPECT_EQ(r.code, 2) << more << "\n" << r.output;
            EXPECT_THAT(r.output,
                        HasSubstr(std::string("f/") + folder + "/notes.txt: is in f/" + folder +
                                  ", which an earlier run wrote and this run replaces as a "
                                  "whole, but no surge run writes it"));
            EXPECT_EQ(test::slurp(mine), "mine\n");
        }
        fs::remove(mine);
    }
    // A re-render replaces frames/ too.
    test::write_text(dir / "f/frames/sub/a.png", "mine\n");
    r = test::run_surge("render f", dir);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_THAT(r.output, HasSubstr("f/frames/sub: is in f/frames"));
    EXPECT_EQ(test::slurp(dir / "f/frames/sub/a.png"), "mine\n");
    fs::remove_all(dir / "f/frames/sub");
    // With only the run's own files there, the next run replaces them.
    r = test::run_surge(cmd + " --no-render", dir);
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_FALSE(fs::exists(dir / "f/frames"));
    EXPECT_FALSE(fs::exists(dir / "f/particles"));
}

// A summary.json that surge did not write (not JSON, or JSON without a case) is the user's:
// refused and kept, not taken for a run's record and replaced.
TEST(RunOutputs, ASummaryJsonSurgeDidNotWriteIsRefusedNotReplaced) {
    for (const char* text : {"my notes, not json\n", "{\"not\": \"surge\"}\n"}) {
        const auto dir = test::fresh_dir();
        test::write_text(dir / "out/summary.json", text);
        const auto r =
            test::run_surge("run " + kDamBreak + " --out out --end-time 0.01 --no-render", dir);
        EXPECT_EQ(r.code, 2) << r.output;
        EXPECT_THAT(r.output,
                    HasSubstr("out/summary.json: has the name of an output, but surge did not "
                              "write it"));
        EXPECT_EQ(test::slurp(dir / "out/summary.json"), text);
        EXPECT_FALSE(fs::exists(dir / "out/load.csv"));
    }
}

// The run's stop handler: `timeout` sends its SIGTERM to the run and then to the run's process
// group, one stop that can arrive twice at once; it must not end the run outright, as a second
// Ctrl-C a second or more later does. raise() delivers each signal before it returns.
void sleep_1_2_s() {
    const timespec later = {.tv_sec = 1, .tv_nsec = 200'000'000};
    nanosleep(&later, nullptr);
}

// Each ends the (forked) process: 0 when the stop was taken as one, 1 when not; or by the signal.
void repeat_at_once() {
    const StopOnSignal stop(/*one_shot=*/true);
    std::raise(SIGTERM);
    std::raise(SIGTERM);
    std::exit(g_stop_signal == SIGTERM ? 0 : 1);
}
void repeat_later() {
    const StopOnSignal stop(/*one_shot=*/true);
    std::raise(SIGINT);
    sleep_1_2_s();
    std::raise(SIGINT);
    std::exit(0);
}
void repeat_later_not_one_shot() {
    const StopOnSignal stop;
    std::raise(SIGHUP);
    sleep_1_2_s();
    std::raise(SIGHUP);
    std::exit(g_stop_signal == SIGHUP ? 0 : 1);
}

TEST(StopOnSignal, ASignalRepeatedAtOnceIsOneStopALaterOneEndsTheProcess) {
    GTEST_FLAG_SET(death_test_style, "threadsafe");
    EXPECT_EXIT(repeat_at_once(), testing::ExitedWithCode(0), "");
    EXPECT_EXIT(repeat_later(), testing::KilledBySignal(SIGINT), "");
    // Without one_shot (surge bench) every signal only asks for the stop.
    EXPECT_EXIT(repeat_later_not_one_shot(), testing::ExitedWithCode(0), "");
}

// A second surge given the same --out while a run writes into it is refused (exit 2) and
// leaves the running one's staging folder alone; that run then finishes with its outputs.
TEST(RunOutputs, ASecondRunIntoTheSameFolderWhileOneRunsIsRefused) {
    const auto dir = test::fresh_dir();
    const pid_t pid =
        test::spawn_surge({"run", std::string(SURGE_SOURCE_DIR) + "/cases/dam_break", "--out",
                           "out", "--threads", "1", "--no-render", "--end-time", "0.3"},
                          dir, dir / "first.log");
    ASSERT_GT(pid, 0);
    const bool staged =
        test::wait_until([&] { return fs::exists(dir / ".out.partial/.surge-lock"); }, 60.0);
    const auto second =
        test::run_surge("run " + kDamBreak + " --out out --end-time 0.01 --no-render", dir);
    int status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    ASSERT_TRUE(staged) << test::slurp(dir / "first.log");
    EXPECT_EQ(second.code, 2) << second.output;
    EXPECT_THAT(second.output, HasSubstr("another surge is writing into this output directory"));
    ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << test::slurp(dir / "first.log");
    EXPECT_THAT(test::slurp(dir / "out/summary.json"), HasSubstr("\"end_time_s\": 0.3"));
    EXPECT_FALSE(fs::exists(dir / "out/.surge-lock"));
    EXPECT_FALSE(fs::exists(dir / ".out.partial"));
}

// Two names of one folder (a link to it) share its staging folder and its lock: while a run
// holds the folder (here this test's lock on its staging folder), a run given the link is
// refused too.
TEST(RunOutputs, ALinkToAFolderBeingWrittenIsRefusedToo) {
    const auto dir = test::fresh_dir();
    fs::create_directories(dir / "al");
    fs::create_directories(dir / ".al.partial");
    fs::create_directory_symlink("al", dir / "alnk");
    const int fd = lock_folder(dir / ".al.partial");
    ASSERT_GE(fd, 0);
    const auto r =
        test::run_surge("run " + kDamBreak + " --out alnk --end-time 0.01 --no-render", dir);
    close(fd);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_THAT(r.output, HasSubstr("another surge is writing into this output directory"));
    EXPECT_TRUE(fs::is_empty(dir / "al"));
}

// A summary.json whose "case" is not a plain name (damaged or edited) names no file outside
// the folder: the next run there does not remove "<case>.mp4" elsewhere.
TEST(RunOutputs, ACaseNameWithASlashInTheOldSummaryRemovesNothingOutside) {
    const auto dir = test::fresh_dir();
    test::write_text(dir / "keep.mp4/sub/data.txt", "precious");
    test::write_text(dir / "out/summary.json", "{\"case\": \"" + (dir / "keep").string() + "\"}");
    const auto r =
        test::run_surge("run " + kDamBreak + " --out out --end-time 0.01 --no-render", dir);
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_EQ(test::slurp(dir / "keep.mp4/sub/data.txt"), "precious");
}

// A link that points nowhere is refused before the run, not after it (it was: the simulation
// ran, then the outputs could not be moved in).
TEST(RunOutputs, ADanglingLinkAsTheOutputFolderIsBadInput) {
    const auto dir = test::fresh_dir();
    fs::create_symlink(dir / "nowhere/deeper", dir / "dangling");
    const auto r =
        test::run_surge("run " + kDamBreak + " --out dangling --end-time 0.01 --no-render", dir);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_THAT(r.output, HasSubstr("a symbolic link to"));
    EXPECT_THAT(r.output, Not(HasSubstr("done")));
    fs::create_symlink("loop", dir / "loop");
    const auto l =
        test::run_surge("run " + kDamBreak + " --out loop --end-time 0.01 --no-render", dir);
    EXPECT_EQ(l.code, 2) << l.output;
}

// A video that cannot be written (here a file-size limit, as a full disk would do) fails on its
// own: it is removed and reported (exit 4), and the frames, contact sheet and load plot are all
// written and listed.
TEST(RunOutputs, AFailedVideoIsRemovedAndTheOtherPicturesAreWritten) {
    const auto dir = test::fresh_dir();
    // 300 KiB (bash counts ulimit -f in KiB, dash in 512-byte blocks: bash is named): each
    // 1280x720 frame (~150 KiB) stays below it, the 41-frame video does not.
    const std::string cmd = "cd '" + dir.string() + "' && bash -c \"trap '' XFSZ; ulimit -f 300; '" +
                            SURGE_EXE + "' run " + kDamBreak +
                            " --out out --end-time 0.2 > run.log 2>&1\"";
    const int status = std::system(cmd.c_str());
    const std::string log = test::slurp(dir / "run.log");
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 4) << log;
    EXPECT_FALSE(fs::exists(dir / "out/dam_break.mp4")) << "a broken video was kept";
    std::size_t frames = 0;
    for (const auto& e : fs::directory_iterator(dir / "out/frames")) frames += e.is_regular_file();
    EXPECT_EQ(frames, 41u);
    EXPECT_TRUE(fs::is_regular_file(dir / "out/contact_sheet.png"));
    EXPECT_TRUE(fs::is_regular_file(dir / "out/load.png"));
    const auto j = nlohmann::json::parse(test::slurp(dir / "out/summary.json"));
    EXPECT_EQ(j["outputs"].get<std::vector<std::string>>(),
              (std::vector<std::string>{"load.csv", "probes.csv", "frames/", "contact_sheet.png",
                                        "load.png", "summary.json"}));
    ASSERT_EQ(j["output_errors"].size(), 1u) << j["output_errors"];
    const std::string err = j["output_errors"][0].get<std::string>();
    EXPECT_THAT(err, HasSubstr("dam_break.mp4"));
    EXPECT_THAT(err, HasSubstr("removed"));
    EXPECT_THAT(err, Not(HasSubstr(".partial"))) << "names the staging folder: " << err;
    EXPECT_THAT(log, HasSubstr("dam_break.mp4"));
}

// summary.json says which stages ran, with their time, and which the scene skipped: no bodies
// -> no rigid/DEM, nu = 0 -> no viscosity pass, no images -> no renderer, no particle files.
TEST(RunOutputs, SummaryListsTheStagesRunAndSkipped) {
    const auto dir = test::fresh_dir();
    auto stages = [&](const std::string& extra) {
        const auto r =
            test::run_surge("run " + kDamBreak + " --out out --end-time 0.01 " + extra, dir);
        EXPECT_EQ(r.code, 0) << r.output;
        return nlohmann::json::parse(test::slurp(dir / "out/summary.json"));
    };
    auto has = [](const nlohmann::json& list, const char* name) {
        return std::find(list.begin(), list.end(), name) != list.end();
    };
    auto j = stages("--no-render");
    for (const char* s : {"rigid", "dem", "render", "vtp"})
        EXPECT_TRUE(has(j["stages_skipped"], s)) << s << " " << j["stages_skipped"];
    EXPECT_FALSE(has(j["stages_skipped"], "viscosity"));
    EXPECT_TRUE(has(j["stages_run"], "ppe"));
    EXPECT_GT(j["stages_s"]["ppe"].get<double>(), 0.0);
    // The PPE's size: each row couples to its neighbours within re (3.1 l0: ~28 in the bulk);
    // the coarse system has an unknown per 3 l0 cell, and its ordering is redone only when its
    // pattern changed (the first step at least, at most every step).
    const auto& sv = j["solver"];
    const auto unknowns = sv["ppe_unknowns_last"].get<long>();
    EXPECT_GT(sv["ppe_nonzeros_last"].get<long>(), 10 * unknowns) << sv;
    EXPECT_LT(sv["ppe_nonzeros_last"].get<long>(), 40 * unknowns) << sv;
    EXPECT_GT(sv["ppe_coarse_unknowns_last"].get<long>(), unknowns / 20) << sv;
    EXPECT_LT(sv["ppe_coarse_unknowns_last"].get<long>(), unknowns / 4) << sv;
    EXPECT_GE(sv["ppe_coarse_analyses"].get<long>(), 1) << sv;
    EXPECT_LE(sv["ppe_coarse_analyses"].get<long>(), j["steps"].get<long>()) << sv;

    j = stages("--no-render --set fluid.viscosity=0");
    EXPECT_TRUE(has(j["stages_skipped"], "viscosity")) << j["stages_skipped"];

    j = stages("--set output.vtp=true");
    for (const char* s : {"render", "encode", "png", "vtp"}) {
        EXPECT_TRUE(has(j["stages_run"], s)) << s << " " << j["stages_run"];
        EXPECT_GT(j["stages_s"][s].get<double>(), 0.0) << s;
    }
    EXPECT_FALSE(has(j["stages_skipped"], "render"));
}

TEST(RunOutputs, BadInputLeavesNoFolderBehind) {
    const auto dir = test::fresh_dir();
    const auto r = test::run_surge(
        "run " + kDamBreak + " --out out --end-time 0.01 --set render.width=101", dir);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_FALSE(fs::exists(dir / "out"));
    EXPECT_FALSE(fs::exists(dir / ".out.partial"));
    // The renderer's checks name the key and where its value came from, as the table's do.
    EXPECT_THAT(r.output, HasSubstr("--set: render.width = 101: "));
    test::write_text(dir / "mine/case.toml", std::string("extends = \"") + SURGE_SOURCE_DIR +
                                                 "/cases/dam_break\"\n[render]\n"
                                                 "window_length = 0.001\n");
    const auto w = test::run_surge("run mine --out out --end-time 0.01", dir);
    EXPECT_EQ(w.code, 2) << w.output;
    EXPECT_THAT(w.output, HasSubstr("mine/case.toml:3: render.window_length = 0.001: "));
    EXPECT_FALSE(fs::exists(dir / "out"));
    // A mistyped frame interval (1e-6 s for 1e-2) would write 200,001 frames of images, or
    // with neither images nor particle files end 200,001 steps on frame times and keep a
    // checkpoint at each; a mistyped sample interval the same with rows of load.csv: refused
    // before the first step. A short run with a fine interval runs.
    const auto many = test::run_surge(
        "run " + kDamBreak + " --out out --set output.interval=1e-6", dir);
    EXPECT_EQ(many.code, 2) << many.output;
    EXPECT_THAT(many.output,
                HasSubstr("--set: output.interval = 1e-06 s: time.end (0.2 s) gives 200000 "
                          "frame times"));
    EXPECT_THAT(many.output, HasSubstr("expected at most 50000 (a larger output.interval)"));
    EXPECT_FALSE(fs::exists(dir / "out"));
    const auto bare = test::run_surge(
        "run " + kDamBreak + " --out out --no-render --set output.interval=1e-6", dir);
    EXPECT_EQ(bare.code, 2) << bare.output;
    const auto samples = test::run_surge(
        "run " + kDamBreak + " --out out --no-render --end-time 0.02 --set probes.interval=1e-9",
        dir);
    EXPECT_EQ(samples.code, 2) << samples.output;
    EXPECT_THAT(samples.output, HasSubstr("probes.interval = 1e-09 s: --end-time (0.02 s) gives "
                                          "20000000 load samples"));
    EXPECT_FALSE(fs::exists(dir / "out"));
    const auto none = test::run_surge("run " + kDamBreak +
                                          " --out out --no-render --end-time 0.001"
                                          " --set output.interval=1e-6 --set probes.interval=1e-3",
                                      dir);
    EXPECT_EQ(none.code, 0) << none.output;
    fs::remove_all(dir / "out");
    // --end-time meets the checks time.end meets: below the sample interval it is refused (it
    // ran 0 steps and said "done").
    const auto short_end =
        test::run_surge("run " + kDamBreak + " --out out --end-time 1e-300", dir);
    EXPECT_EQ(short_end.code, 2) << short_end.output;
    EXPECT_THAT(short_end.output,
                HasSubstr("probes.interval = 0.002: expected at most --end-time"));
    EXPECT_THAT(short_end.output,
                HasSubstr("(--set probes.interval=1e-300 or less, or a later end)"));
    // The adaptive step's viscous limit counts: nu = 1 m^2/s gives dt = 0.2 l0^2 / nu, about
    // 6e-7 s, so 1000 s would be over 1e9 steps.
    const auto viscous = test::run_surge("run " + kDamBreak +
                                             " --out out --no-render --set fluid.viscosity=1"
                                             " --set time.end=1000 --set output.interval=1"
                                             " --set probes.interval=1",
                                         dir);
    EXPECT_EQ(viscous.code, 2) << viscous.output;
    EXPECT_THAT(viscous.output,
                HasSubstr("fluid.viscosity = 1 m^2/s (an adaptive step of at most"));
    // An influence radius that reaches no neighbour's weight.
    const auto re = test::run_surge("run " + kDamBreak + " --out out --set mps.re_pnd=1.0", dir);
    EXPECT_EQ(re.code, 2) << re.output;
    EXPECT_THAT(re.output, HasSubstr("mps.re_pnd"));
    EXPECT_FALSE(fs::exists(dir / "out"));
    // Found while the scene is built (the water a body displaces has no room above the
    // tank's brim): the folders made for the output are gone again, and an existing folder
    // above them stays.
    test::write_text(dir / "full/case.toml",
                     "[particles]\nl0 = 0.005\n[flume]\nlength = 0.2\nheight = 0.3\n"
                     "[[fluid_block]]\nx0 = 0.0\nx1 = 0.2\ny1 = 0.3\n[[body]]\nx = 0.1\ny = 0.1\n");
    fs::create_directories(dir / "kept");
    const auto f = test::run_surge("run full --out kept/new/deep/x --no-render", dir);
    EXPECT_EQ(f.code, 2) << f.output;
    EXPECT_THAT(f.output, HasSubstr("do not fit above the water"));
    EXPECT_TRUE(fs::is_directory(dir / "kept"));
    EXPECT_FALSE(fs::exists(dir / "kept/new")) << f.output;
    // --end-time replaces time.end and meets the same limit on steps.
    const auto e = test::run_surge("run " + kDamBreak + " --out out --end-time 1e9", dir);
    EXPECT_EQ(e.code, 2) << e.output;
    EXPECT_THAT(e.output, HasSubstr("--end-time 1000000000 s needs at least"));
    EXPECT_FALSE(fs::exists(dir / "out"));
}

// The line of a dry run's report that starts with `head` (after its indent), without it.
std::string dry_line(const std::string& report, const std::string& head) {
    const auto at = report.find("\n  " + head);
    if (at == std::string::npos) return "";
    const auto from = at + 3 + head.size();
    return report.substr(from, report.find('\n', from) - from);
}

// 12727 -> "12,727", as the report writes counts.
std::string grouped(long n) {
    std::string d = std::to_string(n), s;
    for (std::size_t i = 0; i < d.size(); ++i) {
        if (i > 0 && (d.size() - i) % 3 == 0) s += ',';
        s += d[i];
    }
    return s;
}

// The outputs never go among a case's files: --out the case folder, the folder of a case it
// extends, or their reference/ data is refused before anything is written, in a dry run too.
// A folder of its own inside the case folder is the user's choice (`surge run .` from inside
// the case writes out/<case> there).
TEST(RunOutputs, AnOutputFolderAmongACasesFilesIsRefused) {
    const auto dir = test::fresh_dir();
    test::write_text(dir / "mine/case.toml",
                     std::string("extends = \"") + SURGE_SOURCE_DIR + "/cases/dam_break\"\n");
    test::write_text(dir / "mine/README.md", "my notes\n");
    for (const std::string out : {"mine", "mine/./", "mine/a/.."}) {
        for (const char* extra : {"", " --dry-run"}) {
            const auto r =
                test::run_surge("run mine --out " + out + " --end-time 0.01" + extra, dir);
            EXPECT_EQ(r.code, 2) << out << extra << "\n" << r.output;
            EXPECT_THAT(r.output, HasSubstr("--out " + out +
                                            ": is the case folder mine (of "
                                            "mine/case.toml): the run's outputs would sit among "
                                            "the case's files; expected a folder of its own"));
        }
    }
    for (const std::string out : {"mine/reference", "mine/reference/run"}) {
        const auto r = test::run_surge("run mine --out " + out + " --end-time 0.01", dir);
        EXPECT_EQ(r.code, 2) << out << "\n" << r.output;
        EXPECT_THAT(r.output, HasSubstr("--out " + out +
                                        ": is in the reference data of the case folder mine"));
    }
    const auto parent = test::run_surge(
        "run mine --dry-run --out '" + std::string(SURGE_SOURCE_DIR) + "/cases/dam_break'", dir);
    EXPECT_EQ(parent.code, 2) << parent.output;
    EXPECT_THAT(parent.output, HasSubstr("cases/dam_break/case.toml): the run's outputs"));
    EXPECT_FALSE(fs::exists(dir / "mine/summary.json"));
    EXPECT_FALSE(fs::exists(dir / "mine/reference"));
    EXPECT_EQ(test::slurp(dir / "mine/README.md"), "my notes\n");
    // Another case's folder, or its reference data, is refused as well (only the run's own
    // case was), by the run and by a re-render.
    test::write_text(dir / "other/case.toml", "extends = \"../mine\"\n");
    test::write_text(dir / "other/reference/data.csv", "x\n1\n");
    for (const std::string out : {"other", "other/reference/deeper"}) {
        const auto r = test::run_surge("run " + kDamBreak + " --dry-run --out " + out, dir);
        EXPECT_EQ(r.code, 2) << out << "\n" << r.output;
        EXPECT_THAT(r.output, HasSubstr(out == "other" ? "other: holds a case (its case.toml)"
                                                       : "other/reference/deeper is in the "
                                                         "reference data of the case folder"));
    }
    EXPECT_FALSE(fs::exists(dir / "other/summary.json"));
    // From inside the case folder, the default out/<case> is a folder of its own there.
    const auto inside = test::run_surge("run . --dry-run", dir / "mine");
    EXPECT_EQ(inside.code, 0) << inside.output;
    EXPECT_THAT(inside.output, HasSubstr("outputs into out/mine/:"));
}

// A place where no folder can be made (/proc refuses mkdir, even to root) is refused by the
// dry run as by the run, with the same exit code, and the dry run leaves no probe behind.
TEST(RunDryRun, RefusesAnOutputFolderThatCannotBeMade) {
    const auto dir = test::fresh_dir();
    for (const char* extra : {" --dry-run", ""}) {
        const auto r = test::run_surge(
            "run " + kDamBreak + " --no-render --end-time 0.01 --out /proc/surge-test" + extra,
            dir);
        EXPECT_EQ(r.code, 2) << extra << "\n" << r.output;
        EXPECT_THAT(r.output, HasSubstr("/proc/surge-test")) << extra;
    }
    // A study's dry run likewise.
    test::write_text(dir / "g.toml", "name = \"g\"\ncases = [\"" + std::string(SURGE_SOURCE_DIR) +
                                         "/cases/dam_break\"]\n[grid]\n\"time.end\" = [0.01]\n");
    const auto study = test::run_surge("bench g.toml --dry-run --out /proc/surge-study", dir);
    EXPECT_EQ(study.code, 2) << study.output;
    EXPECT_THAT(study.output, HasSubstr("/proc/surge-study: cannot create the output directory"));
    const auto ok = test::run_surge("run " + kDamBreak + " --dry-run --out made/later", dir);
    EXPECT_EQ(ok.code, 0) << ok.output;
    EXPECT_FALSE(fs::exists(dir / "made"));
    for (const auto& e : fs::directory_iterator(dir))
        EXPECT_EQ(e.path().filename().string().find(".surge-dry-run"), std::string::npos)
            << e.path();
}

// Each command refuses a folder another command wrote or is writing, rather than mixing its
// outputs in (after which the other command refuses the folder): run and render a study's or a
// report's folder, bench a report's, a case's or its reference data, report a run's or a
// study's; and each refuses a folder another is writing into now (the other's lock held).
TEST(RunOutputs, EachCommandRefusesAnotherCommandsFolder) {
    const auto dir = test::fresh_dir();
    test::write_text(dir / "study/results.csv", "run,case\nother-0,dam_break\n");
    test::write_text(dir / "pages/README.md", "# surge report\n\nearlier\n");
    test::write_text(dir / "g.toml", "name = \"g\"\ncases = [\"" + std::string(SURGE_SOURCE_DIR) +
                                         "/cases/dam_break\"]\n[grid]\n\"time.end\" = [0.01]\n");
    const std::string run = "run " + kDamBreak + " --no-render --end-time 0.01 --out ";
    for (const char* extra : {"", " --dry-run"}) {
        auto r = test::run_surge(run + "study" + extra, dir);
        EXPECT_EQ(r.code, 2) << r.output;
        EXPECT_THAT(r.output, HasSubstr("study: holds a study's results, and the outputs would "
                                        "mix with its files"));
        r = test::run_surge(run + "pages" + extra, dir);
        EXPECT_EQ(r.code, 2) << r.output;
        EXPECT_THAT(r.output, HasSubstr("pages: holds a surge report"));
        r = test::run_surge("bench g.toml --out pages" + std::string(extra), dir);
        EXPECT_EQ(r.code, 2) << r.output;
        EXPECT_THAT(r.output,
                    HasSubstr("pages holds a surge report: the study's results would mix"));
    }
    EXPECT_FALSE(fs::exists(dir / "study/summary.json"));
    EXPECT_FALSE(fs::exists(dir / "pages/results.csv"));
    // bench: a case's folder and its reference data.
    test::write_text(dir / "mine/case.toml",
                     "extends = \"" + std::string(SURGE_SOURCE_DIR) + "/cases/dam_break\"\n");
    auto r = test::run_surge("bench g.toml --out mine", dir);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_THAT(r.output, HasSubstr("mine holds a case: the study's results would mix"));
    r = test::run_surge("bench g.toml --out mine/reference/x", dir);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_THAT(r.output, HasSubstr("is in the reference data of the case folder"));
    EXPECT_FALSE(fs::exists(dir / "mine/reference"));
    // report: a run's folder and a study's.
    ASSERT_EQ(test::run_surge(run + "runs/dam_break", dir).code, 0);
    ASSERT_EQ(test::run_surge(run + "single", dir).code, 0);
    r = test::run_surge("report runs --out single --no-previews", dir);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_THAT(r.output, HasSubstr("single: holds a run, and the report's pages would mix"));
    EXPECT_FALSE(fs::exists(dir / "single/README.md"));
    r = test::run_surge("report runs --out study --no-previews", dir);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_THAT(r.output, HasSubstr("study: holds a study's results"));
    EXPECT_FALSE(fs::exists(dir / "study/README.md"));
    // Being written now: a study's lock on its folder; a run's on its staging folder.
    fs::create_directories(dir / "busy");
    int fd = lock_folder(dir / "busy");
    ASSERT_GE(fd, 0);
    r = test::run_surge(run + "busy", dir);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_THAT(r.output, HasSubstr("busy: a surge bench is writing its study into this folder"));
    ::close(fd);
    fs::create_directories(dir / ".busy.partial");  // where a run into busy/ stages
    fd = lock_folder(dir / ".busy.partial");
    ASSERT_GE(fd, 0);
    r = test::run_surge("bench g.toml --out busy", dir);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_THAT(r.output, HasSubstr("a surge run or render is writing into this folder now"));
    r = test::run_surge("report runs --out busy --no-previews", dir);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_THAT(r.output, HasSubstr("another surge is writing into this folder now"));
    ::close(fd);
    for (const auto& e : fs::directory_iterator(dir / "busy"))  // only the study's lock file
        EXPECT_EQ(e.path().filename(), ".surge-lock");
}

TEST(RunDryRun, SaysWhatTheRunWouldDoAndWritesNothing) {
    const auto dir = test::fresh_dir();
    const std::string args =
        "run " + kDamBreak + " --out out --end-time 0.02 --set output.vtp=true";
    const auto dry = test::run_surge(args + " --dry-run", dir);
    ASSERT_EQ(dry.code, 0) << dry.output;
    std::vector<std::string> left;
    for (const auto& e : fs::directory_iterator(dir))
        if (e.path().filename() != "surge-output.log") left.push_back(e.path().filename());
    EXPECT_TRUE(left.empty()) << "the dry run wrote " << left.front();
    EXPECT_THAT(dry.output, HasSubstr("nothing is simulated or written"));

    // The outputs it names are those the run then writes (summary.json's list), the one
    // that depends on the run's load (a peak sheet needs an impact) said to depend on it.
    const std::string listed = dry_line(dry.output, "outputs into out/: ");
    ASSERT_FALSE(listed.empty()) << dry.output;
    std::set<std::string> sure, maybe;
    int frames = -1;
    std::stringstream ss(listed.substr(0, listed.find(';')));
    for (std::string item; std::getline(ss, item, ',');) {
        item.erase(0, item.find_first_not_of(' '));
        const std::string name = item.substr(0, item.find(' '));
        if (item.find("when") != std::string::npos)
            maybe.insert(name);
        else
            sure.insert(name);
        if (name == "frames/") frames = std::stoi(item.substr(item.find('(') + 1));
    }
    const auto ran = test::run_surge(args, dir);
    ASSERT_EQ(ran.code, 0) << ran.output;
    const auto j = nlohmann::json::parse(test::slurp(dir / "out/summary.json"));
    std::set<std::string> written;
    for (const auto& o : j["outputs"]) written.insert(o.get<std::string>());
    for (const auto& n : sure) EXPECT_TRUE(written.count(n)) << n << " named, not written";
    for (const auto& n : written)
        EXPECT_TRUE(sure.count(n) || maybe.count(n)) << n << " written, not named: " << listed;
    EXPECT_FALSE(maybe.count("peak_sheet.png") && written.count("peak_sheet.png"))
        << "this short run has no impact";
    // Its counts are the run's: particles by kind, frames, rows of load.csv, and the steps
    // at least as many as it says.
    const auto& n = j["particles"];
    EXPECT_EQ(dry_line(dry.output, "particles: "),
              grouped(n["fluid"]) + " fluid, no bodies, " + grouped(n["wall"]) + " wall, " +
                  grouped(n["dummy"]) + " dummy (" + grouped(n["total"]) + " in all)")
        << dry.output;
    long pngs = 0;
    for (const auto& e : fs::directory_iterator(dir / "out/frames")) pngs += e.is_regular_file();
    EXPECT_EQ(frames, pngs);
    const std::string load = test::slurp(dir / "out/load.csv");
    const long rows = std::count(load.begin(), load.end(), '\n') - 1;
    EXPECT_THAT(dry_line(dry.output, "frames: "),
                HasSubstr("load samples (rows of load.csv): " + grouped(rows) + " "))
        << dry.output;
    // The still water the final load settles to: summary.json's.
    EXPECT_EQ(dry_line(dry.output, "load: "),
              "on the end wall; still water " +
                  still_water_text(j["load"]["still_water_N"].get<double>(), std::nan(""), 3, "-") +
                  " N (once the water rests against it)")
        << dry.output;
    const std::string time = dry_line(dry.output, "time: ");
    const auto least = std::stol(time.substr(time.find("at least ") + 9));
    EXPECT_GE(j["steps"].get<long>(), least) << time;
    EXPECT_THAT(time, HasSubstr("to 0.02 s (--end-time; the case's own end is 0.2 s)"));
    // The parameters the case and the command line set, each with where it was set.
    EXPECT_THAT(dry.output, HasSubstr("    output.vtp = true   (--set)"));
    EXPECT_THAT(dry.output,
                HasSubstr("    particles.l0 = 0.0017859375   (" + std::string(SURGE_SOURCE_DIR) +
                          "/cases/dam_break/case.toml:7)"));
    EXPECT_THAT(dry.output, Not(HasSubstr("fluid.density"))) << "a default is not listed";
    // The blocks, each kind with the file it came from: a case's own replace those of the
    // case it extends, and `kind = []` leaves none.
    EXPECT_THAT(dry.output,
                HasSubstr("    [[fluid_block]]: 1 from " + std::string(SURGE_SOURCE_DIR) +
                          "/cases/dam_break/case.toml\n"));
    EXPECT_THAT(dry.output, HasSubstr("    [[body]]: none\n"));
    test::write_text(dir / "probed/case.toml",
                     std::string("extends = \"") + SURGE_SOURCE_DIR +
                         "/cases/dam_break\"\n[[probe]]\nkind = \"pressure\"\nname = \"p\"\n"
                         "x = 0.01\ny = 0.01\n");
    test::write_text(dir / "bare/case.toml", "extends = \"../probed\"\nprobe = []\n");
    const auto probed = test::run_surge("run probed --dry-run --out p", dir);
    ASSERT_EQ(probed.code, 0) << probed.output;
    EXPECT_THAT(probed.output, HasSubstr("    [[probe]]: 1 from probed/case.toml\n"));
    const auto bare = test::run_surge("run bare --dry-run --out p", dir);
    ASSERT_EQ(bare.code, 0) << bare.output;
    EXPECT_THAT(bare.output, HasSubstr("    [[probe]]: none\n"));
    EXPECT_THAT(bare.output, Not(HasSubstr("probes.csv")));

    // A second dry run sees the run there, and changes nothing in it.
    const std::string before = test::slurp(dir / "out/summary.json");
    const auto again = test::run_surge(args + " --dry-run --no-render", dir);
    ASSERT_EQ(again.code, 0) << again.output;
    EXPECT_THAT(again.output, HasSubstr("out holds the outputs of an earlier run of dam_break"));
    EXPECT_THAT(again.output, HasSubstr("(no pictures)"));
    EXPECT_EQ(test::slurp(dir / "out/summary.json"), before);
    EXPECT_TRUE(fs::exists(dir / "out/frames"));
    EXPECT_FALSE(fs::exists(dir / ".out.partial"));
}

TEST(RunDryRun, RefusesWhatTheRunWouldRefuseAndSaysWhetherTheDepositIsCached) {
    const auto dir = test::fresh_dir();
    // The renderer's options, the output folder's entries and the case's own checks.
    auto r = test::run_surge("run " + kDamBreak + " --out out --dry-run --set render.width=3", dir);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_THAT(r.output, HasSubstr("--set: render.width = 3: "));
    r = test::run_surge("run " + kDamBreak + " --out out --dry-run --set time.courant=7", dir);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_THAT(r.output, HasSubstr("time.courant"));
    // A file where a folder above the output would be made.
    test::write_text(dir / "afile", "mine");
    r = test::run_surge("run " + kDamBreak + " --out afile/sub --dry-run", dir);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_THAT(r.output, HasSubstr("afile/sub: cannot use it as the output directory: afile is "
                                    "a file, not a folder"));
    fs::create_directories(dir / "mine/frames");
    r = test::run_surge("run " + kDamBreak + " --out mine --dry-run", dir);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_THAT(r.output, HasSubstr("has the name of an output, but no surge run there wrote it"));
    EXPECT_FALSE(fs::exists(dir / "out"));
    EXPECT_FALSE(fs::exists(dir / ".mine.partial"));
    // A case with a settled deposit: where its cache file is, and whether it is there (the
    // folder is not made). A file there that fails the cache's checks is named as such, and
    // settled anew; --fresh settles anew.
    const std::string bodies = std::string("run '") + SURGE_SOURCE_DIR +
                               "/cases/debris_surge' --out out --dry-run --no-render --set "
                               "deposit.cache_dir=cache";
    r = test::run_surge(bodies, dir);
    ASSERT_EQ(r.code, 0) << r.output;
    const std::string deposit = dry_line(r.output, "deposit: ");
    EXPECT_THAT(deposit,
                HasSubstr("settled first, up to deposit.max_time = 4 s simulated (no cached "
                          "deposit of this set-up: cache/deposit-"))
        << r.output;
    EXPECT_FALSE(fs::exists(dir / "cache"));
    const std::string file = deposit.substr(
        deposit.find("cache/deposit-"), std::string("cache/deposit-0123456789abcdef.bin").size());
    test::write_text(dir / file, "not a deposit");
    r = test::run_surge(bodies, dir);
    EXPECT_THAT(dry_line(r.output, "deposit: "),
                HasSubstr("settled first, up to deposit.max_time = 4 s simulated (the cached " +
                          file + " fails its size, checksum or key check"))
        << r.output;
    r = test::run_surge(bodies + " --fresh", dir);
    EXPECT_THAT(dry_line(r.output, "deposit: "), HasSubstr("(--fresh)")) << r.output;
    EXPECT_THAT(r.output, HasSubstr("particles: 2,901 fluid, 400 in 80 bodies, "));
}

TEST(RunCommandLine, OptionsAndCommandsSayWhatWasExpected) {
    const auto dir = test::fresh_dir();
    struct Bad {
        std::string args, says;
    };
    for (const Bad& b : std::vector<Bad>{
             {"run " + kDamBreak + " --end-time nan", "'nan': expected a time in seconds"},
             {"run " + kDamBreak + " --end-time -1", "'-1': expected a time in seconds"},
             {"run " + kDamBreak + " --threads abc", "'abc': expected a whole number from 1"},
             {"runn " + kDamBreak, "unknown command 'runn': expected one of run, params"},
             {"run " + kDamBreak + " --out ''", "'': expected a folder path"},
             {"report --out ''", "'': expected a folder path"},
             {"run " + kDamBreak + " --endtime 0.01", "--endtime: did you mean --end-time?"},
             {"compare a.png b.png --perpixel 3", "--perpixel: did you mean --per-pixel?"},
             {"compare a.png b.png --max-fraction 2", "'2': expected a fraction from 0 to 1"},
             // The size checks name where the value came from.
             {"run " + kDamBreak + " --dry-run --set particles.l0=1e-5",
              "--set: particles.l0 = 1e-05: a flume"},
             {"run " + kDamBreak + " --dry-run --end-time 1e30",
              "case.toml:18: time.dt_max = 0.0005: --end-time 1e+30 s needs at least"},
             {"run " + kDamBreak + " --dry-run --set time.end=1e6",
              "time.end = 1000000 s (--set) needs at least"},
             // CLI11's own refusals, said as the commands' errors are.
             {"run " + kDamBreak + " --threads",
              "surge run: --threads: a value is missing after it; expected a whole number (see "
              "surge run --help)"},
             {"run " + kDamBreak + " --dry-run --out a --out b",
              "surge run: --out: given 2 times; expected it once"},
             {"run " + kDamBreak + " --set",
              "surge run: --set: a value is missing after it; "
              "expected key=value"},
             {"run --dry-run", "surge run: no case given: expected it on the command line"},
             // Two options that say opposite things: neither wins quietly.
             {"run " + kDamBreak + " --dry-run --end-time 0.1 --set time.end=0.15",
              "surge run: --end-time 0.1 and --set time.end=0.15 both set the run's end: "
              "expected one of them"},
             {"run " + kDamBreak + " --dry-run --no-render --set render.enabled=true",
              "surge run: --no-render and --set render.enabled=true: expected one of them"},
             {"",
              "surge: expected a command: one of run, params, render, report, bench, "
              "compare (see surge --help)"},
         }) {
        const auto r = test::run_surge(b.args, dir);
        EXPECT_EQ(r.code, 2) << b.args << "\n" << r.output;
        EXPECT_THAT(r.output, HasSubstr(b.says)) << b.args << "\n" << r.output;
    }
    EXPECT_FALSE(fs::exists(dir / "out"));
    // A fixed step longer than the load's sampling interval is said (the steps are shortened).
    const auto long_dt = test::run_surge("run " + kDamBreak +
                                             " --dry-run --set time.dt_mode=fixed "
                                             "--set time.dt=0.004",
                                         dir);
    EXPECT_EQ(long_dt.code, 0) << long_dt.output;
    EXPECT_THAT(long_dt.output,
                HasSubstr("time.dt = 0.004 s is longer than probes.interval = 0.002 s"));
    // --set takes one key=value each, so the case may come after it.
    const auto set_first =
        test::run_surge("run --set particles.l0=0.01 " + kDamBreak + " --dry-run", dir);
    EXPECT_EQ(set_first.code, 0) << set_first.output;
    EXPECT_THAT(set_first.output, HasSubstr("particles.l0 = 0.01   (--set)"));
    // "key = value" in one quoted --set is key=value; the same end given both ways agrees.
    const auto spaced =
        test::run_surge("run " + kDamBreak +
                            " --dry-run --set ' particles.l0 = 0.01 ' --end-time 0.1 "
                            "--set time.end=0.1",
                        dir);
    EXPECT_EQ(spaced.code, 0) << spaced.output;
    EXPECT_THAT(spaced.output, HasSubstr("particles.l0 = 0.01   (--set)"));
    // A folder name longer than a file name may be (255 bytes) is bad input, named.
    const std::string long_name(300, 'a');
    const auto too_long = test::run_surge("run " + kDamBreak + " --out " + long_name, dir);
    EXPECT_EQ(too_long.code, 2) << too_long.output;
    EXPECT_THAT(too_long.output, HasSubstr("cannot use it as the output directory"));
}

// A finished run ends with its load figures on one line, the paper's beside them, as
// summary.json has them: the dam break's water reaching the end wall of a tank 0.12 m long.
TEST(RunCommandLine, AFinishedRunSaysItsLoadFigures) {
    const auto dir = test::fresh_dir();
    const auto r = test::run_surge("run " + kDamBreak +
                                       " --out out --no-render --end-time 0.1"
                                       " --set flume.length=0.12"
                                       " --set render.reference_peak_N=5"
                                       " --set render.reference_final_N=2",
                                   dir);
    ASSERT_EQ(r.code, 0) << r.output;
    const auto j = nlohmann::json::parse(test::slurp(dir / "out/summary.json"))["load"];
    char want[200];
    std::snprintf(want, sizeof want, "load on the end wall: impact at %.3f s, peak %.1f N",
                  j["impact_time_s"].get<double>(), j["peak_load_N"].get<double>());
    EXPECT_GT(j["impact_time_s"].get<double>(), 0.0);
    EXPECT_THAT(r.output, HasSubstr(want)) << want << "\n" << r.output;
    EXPECT_THAT(r.output, HasSubstr("(paper: peak 5 N, final 2 N)"));
    // The final load beside its analytic still water: the column's 2a x a pooled over the
    // tank's floor (dam_break's 2,048 particles of a/32 fill the 2a x a column exactly).
    // The floor runs to the end wall's face, round(0.12 m / l0) l0.
    const double a = 0.05715, l0 = a / 32, h = 2.0 * a * a / (std::round(0.12 / l0) * l0);
    std::snprintf(want, sizeof want, " N (still water %.3g N), rise ",
                  0.5 * 1000.0 * 9.81 * h * h * 0.1);
    EXPECT_THAT(r.output, HasSubstr(want)) << want << "\n" << r.output;
    // No impact: said so, with the threshold.
    const auto none =
        test::run_surge("run " + kDamBreak + " --out none --no-render --end-time 0.05", dir);
    ASSERT_EQ(none.code, 0) << none.output;
    EXPECT_THAT(none.output, HasSubstr("no impact (the averaged load stayed under 0.5 N)"));
    // Still water against the wall from the first step: no impact to time, no peak "at the
    // run's end" of a load that is flat.
    const auto still = test::run_surge(std::string("run '") + SURGE_SOURCE_DIR +
                                           "/cases/hydrostatic' --out still --no-render "
                                           "--end-time 0.1",
                                       dir);
    ASSERT_EQ(still.code, 0) << still.output;
    EXPECT_THAT(still.output,
                HasSubstr("load on the end wall: loaded from the start (water against it)"));
    EXPECT_THAT(still.output, HasSubstr(" N (still water 19.6 N)"));
    EXPECT_THAT(still.output, Not(HasSubstr("run's end")));
}

// --version names the project's version; `surge params` prints docs/parameters.md as committed.
TEST(RunCommandLine, VersionAndParams) {
    const auto dir = test::fresh_dir();
    const auto v = test::run_surge("--version", dir);
    EXPECT_EQ(v.code, 0);
    EXPECT_EQ(v.output, std::string("surge ") + SURGE_VERSION + "\n");
    const auto p = test::run_surge("params", dir);
    EXPECT_EQ(p.code, 0);
    EXPECT_TRUE(p.output == test::slurp(fs::path(SURGE_SOURCE_DIR) / "docs/parameters.md"))
        << "surge params differs from docs/parameters.md: run `surge params > docs/parameters.md`";
    // Standard output that cannot take the text is a failed output (4), not a success.
    for (const char* args : {"params", "--help", "--version"}) {
        const std::string cmd =
            std::string("'") + SURGE_EXE + "' " + args + " > /dev/full 2> /dev/null";
        const int status = std::system(cmd.c_str());
        EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 4) << args;
    }
}

}  // namespace
}  // namespace surge::cli
