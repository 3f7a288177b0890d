#pragma once
// One file per subcommand; each registers itself on the CLI11 app and returns the exit code
// through the shared `exit_code`.
#include <CLI/CLI.hpp>
#include <optional>
#include <string>

namespace surge::cli {

// Exit codes of the `surge` executable.
inline constexpr int kExitOk = 0;
inline constexpr int kExitDiffer = 1;      // surge compare: the images differ
inline constexpr int kExitBadInput = 2;    // case file, --set value, output directory
inline constexpr int kExitUnstable = 3;    // the run went unstable and stopped
inline constexpr int kExitOutputFailed = 4;  // a requested output (video, images) failed

void add_run_command(CLI::App& app, int& exit_code);
void add_params_command(CLI::App& app, int& exit_code);
void add_render_command(CLI::App& app, int& exit_code);
void add_report_command(CLI::App& app, int& exit_code);
void add_bench_command(CLI::App& app, int& exit_code);
void add_compare_command(CLI::App& app, int& exit_code);

// The work of render, report, bench and compare behind their CLI11 options, callable from tests.
// Each returns an exit code above and reports problems on stderr; bad input is found before
// anything is written.

// `surge render RUN_DIR`: re-renders a finished run from its particle files.
struct RenderArgs {
    std::string run_dir;
    std::string out;       // "": RUN_DIR
    std::string camera;    // "": the run's render.camera
    std::string color_by;  // "": the run's render.color_by
    int width = 0;         // 0: the run's render.width
    int height = 0;
    std::optional<double> color_min, color_max;  // unset: the run's render.color_min/max
};
int render_run(const RenderArgs& args);

// `surge report [RUN_ROOT]`: index.html and README.md comparing every run with the paper.
struct ReportArgs {
    std::string run_root = "out";
    std::string out = "report";
    bool previews = true;  // write DIR/<case>/<case>_preview.mp4 from the run's PNG frames
};
int write_report(const ReportArgs& args);

// `surge bench STUDY.toml`: a parameter study, its error measures and the Pareto plot.
struct BenchArgs {
    std::string study;
    std::string out;  // "": out/bench/<study name>
    int threads = 1;
    int jobs = 1;      // > 1: that many runs at once, each a child `surge run` process
    std::string exe;   // the surge binary the children run (the CLI sets /proc/self/exe)
    bool dry_run = false;  // check the study and every run's case, list the runs, run nothing
};
int run_bench(const BenchArgs& args);

// `surge compare ACTUAL REFERENCE`: an image smoke test, within a tolerance.
struct CompareArgs {
    std::string actual, reference;
    int per_pixel = -1;        // < 0: render::ImageTolerance's default
    double max_fraction = -1;  // < 0: render::ImageTolerance's default
    std::string diff;  // "": no difference picture
};
int compare_images_command(const CompareArgs& args);

}  // namespace surge::cli
