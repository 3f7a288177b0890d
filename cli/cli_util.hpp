#pragma once
// Small pieces shared by the subcommands (run, render, report, bench, compare).
#include <CLI/CLI.hpp>
#include <csignal>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

namespace surge::cli {

// While one of these is alive, SIGINT, SIGTERM and SIGHUP are caught instead of ending the
// process: the signal is kept in g_stop_signal (for the caller to stop at a good point), and a
// blocking call it interrupts returns with EINTR (no SA_RESTART). With one_shot a second
// signal ends the process as it would have (a second Ctrl-C), unless it comes within
// kRepeatSignalGap_s of the first: `timeout` and some schedulers send their SIGTERM to the
// process and then to its process group, one stop that arrives twice. On destruction the
// previous handlers come back.
extern volatile std::sig_atomic_t g_stop_signal;
constexpr double kRepeatSignalGap_s = 1.0;
struct StopOnSignal {
    explicit StopOnSignal(bool one_shot = false);
    ~StopOnSignal();
    StopOnSignal(const StopOnSignal&) = delete;
    StopOnSignal& operator=(const StopOnSignal&) = delete;

private:
    struct sigaction previous_[3];
};

// Creates the directory if needed and proves it writable; "" or the reason.
std::string prepare_out_dir(const std::filesystem::path& dir);

// Option checks whose messages say what was expected and what was given (CLI11's own print the
// range in full, "0.000000 to 1.797693e+308", and call a word "not in range").
CLI::Validator whole_number(long lo, long hi);  // an integer in [lo, hi]
CLI::Validator folder_path();                   // a non-empty path (--out "" is a mistake)
// A number from 0 to 1 ("'2': expected a fraction from 0 to 1").
CLI::Validator fraction();
CLI::Validator positive_seconds();              // a finite time > 0 [s]

// A run's outputs go to a staging folder beside the output folder (`.<name>.partial`; inside
// it, `.surge-run.partial`, where the parent is not writable) and are
// moved into it when the run ends, so an interrupted run leaves the previous run's outputs
// whole, and a finished one leaves none of them behind (a --no-render run removes the old
// frames and video). Files in the output folder that no run writes are left alone.
struct StagedOutput {
    std::filesystem::path dir;      // where the outputs end up
    std::filesystem::path staging;  // where the run writes them
    // What the staged outputs supersede in `dir`: a whole run's outputs (`surge run`), or only
    // the pictures and video of one (`surge render` into the run's own folder keeps the
    // summary, the load and the particle files it renders from).
    bool pictures_only = false;
    // Outputs whose names depend on the case (its video, <case>.mp4): like the fixed names, an
    // entry of `dir` with one of them that no run there wrote is refused.
    std::vector<std::string> also_writes;
    std::vector<std::filesystem::path> created;  // folders made for the staging, deepest first
    // The staging folder's lock (an open descriptor holding flock on its .surge-lock file):
    // while it is held, a second surge given the same folder is refused instead of deleting
    // the staging folder as one left by an interrupted run. Released by commit and discard.
    int lock_fd = -1;
};
// The names of what the previous run (or re-render) in `dir` wrote there: the "outputs" its
// summary.json lists (top level: "frames" for "frames/"), the same of a re-render's
// render.json, and those two files. A summary without the list (an older surge) counts as a
// run that wrote every name a run writes. A file of either name that surge did not write
// (is_surge_record) counts for nothing. Empty: no run there.
std::set<std::string> previous_outputs(const std::filesystem::path& dir);
// Whether `path` (a summary.json or render.json) is one surge wrote: a JSON object with the
// fields surge writes into it, not a user's file of the same name.
bool is_surge_record(const std::filesystem::path& path);
// Whether `name` is a file a run writes into its output folder `folder` ("frames",
// "particles", "checkpoint"): frames/frame_NNNNN.png, particles/particles_NNNNN.vtp,
// checkpoint/last.csv and last_bodies.csv.
bool written_by_a_run(const std::string& folder, const std::string& name);
// "" unless a file (not a folder) stands where a folder above `dir` would be made
// (--out results.csv/x): then the error naming it. A dry run finds it as the run would.
std::string file_on_the_way(const std::filesystem::path& dir);
// "" unless `dir` cannot be an output folder at all: a file on the way, a file of that name,
// or a path the system refuses (a name too long, a link that loops); then the error.
std::string unusable_output_path(const std::filesystem::path& dir);

// The checks begin_staged_output makes before it creates anything (what `dir` is, an entry
// with an output's name, or one of `also_writes`, that no run there wrote, another surge
// writing into it, a staging folder's place taken by something no surge made: a link, a file,
// a folder without its lock); "" or the reason. Writes nothing: `surge run --dry-run` uses it
// as it is.
std::string check_output_dir(const std::filesystem::path& dir, bool pictures_only,
                             const std::vector<std::string>& also_writes = {});
// Whether the run could make its folders at `dir`: a folder made and removed at once in `dir`,
// or where `dir` does not exist yet, in the nearest folder above it that does (a read-only
// disk, /proc, a folder without write permission fail here as the run's staging would). ""
// or the reason. `surge run --dry-run` uses it; it leaves the disk as it found it.
std::string check_output_dir_creatable(const std::filesystem::path& dir);
// Checks `dir` (or where it would be created) and makes an empty staging folder; "" or the
// reason. Set s.pictures_only before. Refused: an entry of `dir` with an output's name that
// no run there wrote (previous_outputs), which the outputs would replace.
std::string begin_staged_output(const std::filesystem::path& dir, StagedOutput& s);
// Replaces the previous run's outputs (or pictures) in s.dir by the staged ones; "" or the
// reason. The previous outputs are moved aside first and put back if any move fails, so the
// folder holds either the previous outputs or the new ones, never a mix.
std::string commit_staged_output(const StagedOutput& s);
// Removes the staging folder (a run that did not start).
void discard_staged_output(const StagedOutput& s);
// Whether another process holds `folder`'s lock (its .surge-lock file): a staging folder a run
// is writing, or a study's folder a bench is writing.
bool folder_in_use(const std::filesystem::path& folder);
// Takes `folder`'s lock for as long as the process runs (or the descriptor is closed): the
// descriptor, -2 when another process holds it, -1 when it cannot be made.
int lock_folder(const std::filesystem::path& folder);

// What `dir` holds that one of surge's commands wrote, for another command to refuse it
// rather than mix its outputs in: "a run" (a surge summary.json), "a study's results" (a
// results.csv with surge bench's header), "a surge report" (its README.md or index.html), "a
// case" (a case.toml); "" when none of these.
std::string folder_holds(const std::filesystem::path& dir);
// Whether a surge command is writing into `dir` now: a run or a re-render staging its outputs
// (beside it or inside it), or a study holding its lock.
bool folder_being_written(const std::filesystem::path& dir);

// Removes what a run into `dir` that was stopped (killed) left staged, in either place
// begin_staged_output puts it; a link or a folder there that no surge made stays.
void remove_stale_staging(const std::filesystem::path& dir);

// Whether `p` is a regular file whose bytes begin with `mark` (reads only those bytes).
bool file_starts_with(const std::filesystem::path& p, const std::string& mark);

// Whether the file starts with the PNG signature (a damaged or stray file does not).
bool is_png_file(const std::filesystem::path& p);

// A case name read from a summary.json is used as a file name (<case>.mp4, the report's
// folder for the run): true when it is one, not empty, without '/' or '\\', not "." or "..".
// A damaged or edited summary could otherwise name a file anywhere.
bool is_plain_name(const std::string& name);

// The whole file as bytes; throws std::runtime_error naming the path.
std::string read_file(const std::filesystem::path& path);

// An exception's message for a user: the JSON library's "[json.exception.parse_error.101] "
// prefix left off (the rest says where and what: "parse error at line 2, column 1: ...").
std::string error_text(const std::exception& e);

// Shortest text that reads back as the same double ("0.0017859375", "1e-08"): the form a
// --set value is given in, so a study's grid value and the run's parameter print alike.
std::string shortest(double v);

// The case folder whose reference/ holds `dir` (at any depth: cases/x/reference/a/b), or ""
// when none does: no command writes among a case's reference data.
std::string case_of_reference(const std::filesystem::path& dir);

// "1 run", "3 runs": a count and its noun (the plural adds an s).
std::string count_of(std::size_t n, const std::string& noun);

// Text for a Markdown table cell: '|' escaped, newlines as spaces, < > & as entities (so a
// description is shown, never read as HTML).
std::string md_cell(const std::string& s);
// Text for a Markdown heading, link text or image alt: md_cell's escapes, and the characters
// Markdown reads as markup ([ ] * `) backslash-escaped.
std::string md_label(const std::string& s);
// A path for a link's destination (HTML href, Markdown (...)): every byte but letters, digits,
// - . _ ~ / percent-encoded, so spaces, '#', '?', '(' and ')' stay part of the path.
std::string url_path(const std::string& s);
// The anchor a Markdown renderer (GitHub's) gives a heading: lower case, spaces as '-', other
// punctuation dropped.
std::string md_anchor(const std::string& heading);

// `v` with `digits` significant digits, for tables.
std::string sig(double v, int digits = 4);

// A summary's still-water load (load.still_water_N `lo`, load.still_water_with_bodies_N `hi`,
// either NaN when absent) as "lo" or, for a case with bodies, "lo<sep>hi", each with `digits`
// significant digits; "" when the case has none. hi_out gets the range's top (lo without
// bodies).
std::string still_water_text(double lo, double hi, int digits, const char* sep,
                             double* hi_out = nullptr);

// `path` relative to `base` (both made absolute first); for links between output folders.
std::string relative_link(const std::filesystem::path& path, const std::filesystem::path& base);

}  // namespace surge::cli
