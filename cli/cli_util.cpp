#include "cli/cli_util.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <stdexcept>

namespace fs = std::filesystem;

namespace surge::cli {

namespace {
// "" or why `dir`, a link, leads to no folder (to nothing, or round in a loop).
std::string dangling_link(const fs::path& dir) {
    std::error_code ec;
    if (!fs::is_symlink(dir, ec) || fs::exists(dir, ec)) return "";
    return dir.string() + ": cannot use it as the output directory: a symbolic link to " +
           fs::read_symlink(dir, ec).string() + ", which does not exist (or loops)";
}
}  // namespace

volatile std::sig_atomic_t g_stop_signal = 0;
namespace {
constexpr int kStopSignals[] = {SIGINT, SIGTERM, SIGHUP};
}

namespace {
volatile std::sig_atomic_t g_end_on_repeat = 0;  // StopOnSignal's one_shot
timespec g_first_signal{};                       // when the first stop signal came

// Async-signal-safe: clock_gettime, sigaction and raise are.
void on_stop_signal(int sig) {
    timespec now{};
    clock_gettime(CLOCK_MONOTONIC, &now);
    if (g_stop_signal == 0) {
        g_stop_signal = sig;
        g_first_signal = now;
        return;
    }
    if (!g_end_on_repeat) return;
    // The same stop sent twice at once (`timeout` signals the process, then its group) is one.
    const double gap = static_cast<double>(now.tv_sec - g_first_signal.tv_sec) +
                       1e-9 * static_cast<double>(now.tv_nsec - g_first_signal.tv_nsec);
    if (gap < kRepeatSignalGap_s) return;
    struct sigaction dfl {};
    dfl.sa_handler = SIG_DFL;
    sigemptyset(&dfl.sa_mask);
    sigaction(sig, &dfl, nullptr);
    raise(sig);
}
}  // namespace

StopOnSignal::StopOnSignal(bool one_shot) {
    struct sigaction sa {};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = 0;  // no SA_RESTART: waitpid returns with EINTR
    g_end_on_repeat = one_shot;
    g_stop_signal = 0;
    for (int k = 0; k < 3; ++k) sigaction(kStopSignals[k], &sa, &previous_[k]);
}

StopOnSignal::~StopOnSignal() {
    for (int k = 0; k < 3; ++k) sigaction(kStopSignals[k], &previous_[k], nullptr);
}

std::string prepare_out_dir(const fs::path& dir) {
    if (std::string err = dangling_link(dir); !err.empty()) return err;
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) return dir.string() + ": cannot create the output directory: " + ec.message();
    const fs::path probe = dir / ".surge-write-test";
    {
        std::ofstream f(probe);
        if (!f) return dir.string() + ": output directory is not writable";
    }
    fs::remove(probe, ec);
    return "";
}

namespace {
// What a run writes into its folder (sim/run.cpp, render/render_sink.cpp, render/vtp_writer.cpp),
// besides the video <case name>.mp4, and render.json, which only a re-render writes
// (cli/cmd_render.cpp).
const char* const kRenderOutputs[] = {"frames", "contact_sheet.png", "peak_sheet.png", "load.png",
                                      "render.json"};
const char* const kOtherRunOutputs[] = {"summary.json", "load.csv",  "probes.csv",
                                        "checkpoint",   "particles", "particles.pvd"};

// The first thing in the output folder dir/folder (an earlier run's frames/, particles/ or
// checkpoint/, which the new outputs replace as a whole) that no run writes there: a file the
// user put in beside the frames. Empty when there is none, or when dir/folder is no folder.
fs::path foreign_in_output_folder(const fs::path& dir, const std::string& folder) {
    std::error_code ec;
    if (!fs::is_directory(fs::symlink_status(dir / folder, ec))) return {};
    for (const auto& e : fs::directory_iterator(dir / folder, ec)) {
        const bool file = fs::is_regular_file(fs::symlink_status(e.path(), ec));
        if (!file || !written_by_a_run(folder, e.path().filename().string())) return e.path();
    }
    return {};
}
}  // namespace

// Whether `name` is a file a run writes into its output folder `folder`: frames/frame_%05d.png
// (render/render_sink.cpp), particles/particles_%05d.vtp (render/vtp_writer.cpp),
// checkpoint/last.csv and last_bodies.csv (sim/run.cpp).
bool written_by_a_run(const std::string& folder, const std::string& name) {
    auto numbered = [&](const std::string& stem, const std::string& ext) {
        if (name.size() < stem.size() + 5 + ext.size() || !name.starts_with(stem) ||
            !name.ends_with(ext))
            return false;
        for (std::size_t i = stem.size(); i < name.size() - ext.size(); ++i)
            if (!std::isdigit(static_cast<unsigned char>(name[i]))) return false;
        return true;
    };
    if (folder == "frames") return numbered("frame_", ".png");
    if (folder == "particles") return numbered("particles_", ".vtp");
    if (folder == "checkpoint") return name == "last.csv" || name == "last_bodies.csv";
    return false;
}

CLI::Validator folder_path() {
    return CLI::Validator(
        [](std::string& text) -> std::string {
            return text.empty() ? "'': expected a folder path (omit --out for the default)" : "";
        },
        "DIR");
}

CLI::Validator whole_number(long lo, long hi) {
    const std::string range = std::to_string(lo) + " to " + std::to_string(hi);
    return CLI::Validator(
        [lo, hi, range](std::string& text) -> std::string {
            long v = 0;
            const auto [end, err] = std::from_chars(text.data(), text.data() + text.size(), v);
            if (err != std::errc() || end != text.data() + text.size() || v < lo || v > hi)
                return "'" + text + "': expected a whole number from " + range;
            return "";
        },
        "INT in " + range);
}

CLI::Validator fraction() {
    return CLI::Validator(
        [](std::string& text) -> std::string {
            double v = 0;
            const auto [end, err] = std::from_chars(text.data(), text.data() + text.size(), v);
            if (err != std::errc() || end != text.data() + text.size() || !(v >= 0 && v <= 1))
                return "'" + text + "': expected a fraction from 0 to 1";
            return "";
        },
        "FRACTION 0-1");
}

CLI::Validator positive_seconds() {
    return CLI::Validator(
        [](std::string& text) -> std::string {
            double v = 0;
            const auto [end, err] = std::from_chars(text.data(), text.data() + text.size(), v);
            if (err != std::errc() || end != text.data() + text.size() || !std::isfinite(v) ||
                v <= 0)
                return "'" + text + "': expected a time in seconds, a finite number > 0";
            return "";
        },
        "SECONDS > 0");
}

namespace {
// The staging folder beside `dir`, and the one inside it, used when beside is not writable.
// Named from the folder's real path (links resolved), so that two names of one folder (a
// link to it) share one staging folder, and with it one lock.
fs::path real_path(const fs::path& dir) {
    std::error_code ec;
    fs::path abs = fs::weakly_canonical(fs::absolute(dir, ec), ec);
    if (ec) abs = fs::absolute(dir, ec).lexically_normal();
    if (!abs.has_filename()) abs = abs.parent_path();  // "out/case/"
    return abs;
}
fs::path staging_beside(const fs::path& dir) {
    const fs::path abs = real_path(dir);
    return abs.parent_path() / ("." + abs.filename().string() + ".partial");
}
fs::path staging_inside(const fs::path& dir) { return real_path(dir) / ".surge-run.partial"; }
}  // namespace

namespace {
constexpr const char* kLockName = ".surge-lock";
constexpr const char* kPreviousName = ".surge-previous";

// Why `staging` (a staging folder's place) is not one a surge made, or "" when it is, or when
// nothing is there. A surge makes it a real folder and locks it (its .surge-lock) before it
// writes anything into it, so a link, a file, or a folder holding entries but no lock is the
// user's, which emptying it as an interrupted run's would destroy.
std::string foreign_staging(const fs::path& staging) {
    std::error_code ec;
    const fs::file_status st = fs::symlink_status(staging, ec);
    if (!fs::exists(st)) return "";
    const std::string what = staging.string() + ": surge stages the outputs there, but it is ";
    const std::string fix = "; move it, or give another --out";
    if (fs::is_symlink(st)) return what + "a link, not a folder surge made" + fix;
    if (!fs::is_directory(st)) return what + "not a folder" + fix;
    if (fs::is_regular_file(fs::symlink_status(staging / kLockName, ec))) return "";
    if (fs::is_empty(staging, ec) && !ec) return "";
    return what + "a folder without surge's lock file (" + std::string(kLockName) +
           "), so no surge run made it" + fix;
}
}  // namespace

std::string folder_holds(const fs::path& dir) {
    std::error_code ec;
    // Whether the page's first 4 kB hold `mark` (a report's <title> is in its head).
    auto in_head = [&](const fs::path& p, const std::string& mark) {
        if (!fs::is_regular_file(p, ec)) return false;
        std::ifstream in(p, std::ios::binary);
        std::string head(4096, '\0');
        in.read(head.data(), static_cast<std::streamsize>(head.size()));
        head.resize(static_cast<std::size_t>(in.gcount()));
        return head.find(mark) != std::string::npos;
    };
    if (is_surge_record(dir / "summary.json")) return "a run";
    if (file_starts_with(dir / "results.csv", "run,case")) return "a study's results";
    if (file_starts_with(dir / "README.md", "# surge report") ||
        in_head(dir / "index.html", "<title>surge report</title>"))
        return "a surge report";
    if (fs::is_regular_file(dir / "case.toml", ec)) return "a case";
    return "";
}

bool folder_being_written(const fs::path& dir) {
    return folder_in_use(dir) || folder_in_use(staging_beside(dir)) ||
           folder_in_use(staging_inside(dir));
}

void remove_stale_staging(const fs::path& dir) {
    std::error_code ec;
    for (const fs::path& staging : {staging_beside(dir), staging_inside(dir)})
        if (foreign_staging(staging).empty()) fs::remove_all(staging, ec);
}

bool folder_in_use(const fs::path& folder) {
    const int fd = ::open((folder / kLockName).c_str(), O_RDWR | O_CLOEXEC);
    if (fd < 0) return false;  // no folder, or one without a lock: not in use
    const bool busy = ::flock(fd, LOCK_EX | LOCK_NB) != 0;
    ::close(fd);  // and with it the lock, if this process got it
    return busy;
}

int lock_folder(const fs::path& folder) {
    const int fd = ::open((folder / kLockName).c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) return -1;
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
        ::close(fd);
        return -2;
    }
    return fd;
}

namespace {
std::string busy_message(const fs::path& dir) {
    return dir.string() +
           ": another surge is writing into this output directory now (its "
           "staging folder is in use); wait for it to end, or give another --out";
}

void release_lock(const StagedOutput& s) {
    if (s.lock_fd >= 0) ::close(s.lock_fd);
}

// Whether a file renamed from the staging folder lands in `dir`: not when `dir` is a mount
// point or a link to another file system (EXDEV), which would otherwise show only at the end.
bool rename_reaches(const fs::path& staging, const fs::path& dir) {
    std::error_code ec;
    if (!fs::exists(dir, ec)) return true;  // created beside the staging folder, on its disk
    const fs::path from = staging / ".surge-move-test", to = dir / ".surge-move-test";
    if (!std::ofstream(from)) return false;
    fs::rename(from, to, ec);
    const bool ok = !ec;
    fs::remove(from, ec);
    fs::remove(to, ec);
    return ok;
}

// Makes `staging` (and the folders above it), takes its lock into `fd` and then empties it of
// what an interrupted run left. Locking before emptying: two runs starting at once cannot both
// take it. Returns 0, -2 when another process holds it, -1 when it cannot be made or locked.
int take_staging(const fs::path& staging, int& fd) {
    std::error_code ec;
    fs::create_directories(staging, ec);
    fd = ec ? -1 : lock_folder(staging);
    if (fd < 0) return fd;
    for (const auto& e : fs::directory_iterator(staging, ec))
        if (e.path().filename() != kLockName) fs::remove_all(e.path(), ec);
    return 0;
}
}  // namespace

std::set<std::string> previous_outputs(const fs::path& dir) {
    std::set<std::string> names;
    std::error_code ec;
    auto every_run_output = [&] {
        for (const char* n : kRenderOutputs) names.insert(n);
        for (const char* n : kOtherRunOutputs) names.insert(n);
    };
    for (const char* record : {"summary.json", "render.json"}) {
        const bool summary = std::string(record) == "summary.json";
        if (!is_surge_record(dir / record)) continue;  // a file of the user's of that name
        names.insert(record);
        try {
            std::ifstream in(dir / record);
            const auto j = nlohmann::json::parse(in);
            if (j.contains("outputs") && j["outputs"].is_array()) {
                for (const auto& o : j["outputs"]) {
                    if (!o.is_string()) continue;
                    const std::string entry = o.get<std::string>();
                    const std::string top = entry.substr(0, entry.find('/'));  // "frames/"
                    if (is_plain_name(top)) names.insert(top);
                }
            } else if (summary) {  // written by an older surge, which kept no list
                every_run_output();
                if (j.contains("case") && j["case"].is_string() &&
                    is_plain_name(j["case"].get<std::string>()))
                    names.insert(j["case"].get<std::string>() + ".mp4");
            }
        } catch (const std::exception&) {
            // Parsed by is_surge_record just before: only a file replaced since fails here,
            // and then it lists nothing.
        }
    }
    return names;
}

bool is_surge_record(const fs::path& path) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) return false;
    const bool summary = path.filename() == "summary.json";
    try {
        std::ifstream in(path);
        const auto j = nlohmann::json::parse(in);
        // sim/run.cpp writes "case" into every summary.json (and has since the first
        // version), cmd_render.cpp "surge_version" into render.json.
        if (!j.is_object()) return false;
        if (summary) return j.contains("case") && j["case"].is_string();
        return j.contains("surge_version");
    } catch (const std::exception&) {
        return false;
    }
}

std::string file_on_the_way(const fs::path& dir) {
    std::error_code ec;
    for (fs::path up = dir.parent_path(); !up.empty() && up != up.parent_path();
         up = up.parent_path())
        if (fs::exists(up, ec)) {
            if (!fs::is_directory(up, ec))
                return dir.string() + ": cannot use it as the output directory: " + up.string() +
                       " is a file, not a folder";
            break;
        }
    return "";
}

std::string unusable_output_path(const fs::path& dir) {
    if (std::string err = file_on_the_way(dir); !err.empty()) return err;
    std::error_code ec;
    if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
        return dir.string() + ": cannot use it as the output directory: not a directory";
    if (ec) return dir.string() + ": cannot use it as the output directory: " + ec.message();
    return "";
}

std::string check_output_dir_creatable(const fs::path& dir) {
    std::error_code ec;
    fs::path at = real_path(dir);
    while (!fs::exists(at, ec) && at.has_parent_path() && at != at.parent_path())
        at = at.parent_path();
    if (!fs::is_directory(at, ec))
        return dir.string() + ": cannot create the output directory: " + at.string() +
               " is not a directory";
    std::string probe = (at / ".surge-dry-run-XXXXXX").string();
    if (::mkdtemp(probe.data()) == nullptr) {
        const std::string why = std::strerror(errno);
        if (at == real_path(dir))
            return dir.string() + ": output directory is not writable: " + why;
        return dir.string() + ": cannot create the output directory in " + at.string() + ": " + why;
    }
    fs::remove(probe, ec);
    return "";
}

std::string check_output_dir(const fs::path& dir, bool pictures_only,
                             const std::vector<std::string>& also_writes) {
    if (std::string err = dangling_link(dir); !err.empty()) return err;
    if (std::string err = unusable_output_path(dir); !err.empty()) return err;
    std::error_code ec;
    // Another command's folder: the outputs would mix with its files (a study's runs/ and
    // tables, a report's pages, a case's files or its reference data), which it then refuses
    // as a run's folder.
    if (const std::string c = case_of_reference(dir); !c.empty())
        return dir.string() + " is in the reference data of the case folder " + c +
               ", and the outputs would mix with its files: give a folder of its own";
    if (fs::is_directory(dir, ec)) {
        const std::string holds = folder_holds(dir);
        if (holds == "a study's results" || holds == "a surge report" || holds == "a case")
            return dir.string() + ": holds " + holds +
                   (holds == "a case" ? " (its case.toml)" : "") +
                   ", and the outputs would mix with its files: give a folder of its own";
        if (folder_in_use(dir))
            return dir.string() +
                   ": a surge bench is writing its study into this folder now; give another "
                   "--out";
    }
    // What has the name of an output but no run or re-render there wrote (a folder of the
    // user's called frames/ or checkpoint/ in `--out .`) would be replaced at the end: refused
    // now, before the run, rather than lost then.
    if (fs::is_directory(dir, ec)) {
        const std::set<std::string> previous = previous_outputs(dir);
        std::vector<std::string> names(std::begin(kRenderOutputs), std::end(kRenderOutputs));
        if (!pictures_only)
            names.insert(names.end(), std::begin(kOtherRunOutputs), std::end(kOtherRunOutputs));
        names.insert(names.end(), also_writes.begin(), also_writes.end());
        for (const auto& n : names)
            if (fs::exists(fs::symlink_status(dir / n, ec)) && !previous.count(n)) {
                if (n == "summary.json" || n == "render.json")
                    return (dir / n).string() +
                           ": has the name of an output, but surge did not write it (not a "
                           "surge " +
                           n +
                           ": not JSON, or without the fields surge writes), "
                           "and the outputs would replace it: move it, or give another --out";
                return (dir / n).string() +
                       ": has the name of an output, but no surge run there wrote it (no "
                       "summary.json or render.json in " +
                       dir.string() +
                       " lists it), and the outputs would replace it: move it, or give "
                       "another --out";
            }
        // An earlier run's output folder goes as a whole when the new outputs replace it (even
        // when this run writes no frames: --no-render), so what the user put in it would go too.
        for (const auto& n : names)
            if (previous.count(n))
                if (const fs::path f = foreign_in_output_folder(dir, n); !f.empty())
                    return f.string() + ": is in " + (dir / n).string() +
                           ", which an earlier run wrote and this run replaces as a whole, but "
                           "no surge run writes it: move it out, or give another --out";
    }
    // A run staging in either place (beside the folder or inside it) holds it; a place taken
    // by something no surge made is refused.
    for (const fs::path& staging : {staging_beside(dir), staging_inside(dir)}) {
        if (folder_in_use(staging)) return busy_message(dir);
        if (std::string err = foreign_staging(staging); !err.empty()) return err;
    }
    return "";
}

std::string begin_staged_output(const fs::path& dir, StagedOutput& s) {
    if (std::string err = check_output_dir(dir, s.pictures_only, s.also_writes); !err.empty())
        return err;
    std::error_code ec;
    s.dir = dir;
    if (fs::exists(dir, ec)) {  // the outputs are moved into it at the end
        const fs::path probe = dir / ".surge-write-test";
        if (!std::ofstream(probe)) return dir.string() + ": output directory is not writable";
        fs::remove(probe, ec);
    }
    s.staging = staging_beside(dir);
    // The folders above the staging folder that it creates: a run given up on (bad input
    // found while building the scene) leaves the disk as it found it.
    for (fs::path up = s.staging.parent_path(); !up.empty() && !fs::exists(up, ec);
         up = up.parent_path()) {
        s.created.push_back(up);
        if (up == up.parent_path()) break;
    }
    const int taken = take_staging(s.staging, s.lock_fd);
    if (taken == -2) return busy_message(dir);
    if (taken == 0 && rename_reaches(s.staging, dir)) return "";
    // Beside it is not writable (`--out .` in a read-only parent), or on another disk than
    // the folder (a mount point): stage inside it.
    release_lock(s);
    s.lock_fd = -1;
    fs::remove_all(s.staging, ec);
    s.staging = staging_inside(dir);
    switch (take_staging(s.staging, s.lock_fd)) {
        case 0:
            return "";
        case -2:
            return busy_message(dir);
        default: {
            // Why, when the path runs through a file (--out notes.txt/run).
            if (std::string err = file_on_the_way(dir); !err.empty()) return err;
            // Why, when a folder cannot be made there (no permission, a read-only disk).
            if (std::string err = check_output_dir_creatable(dir); !err.empty()) return err;
            return s.staging.string() + ": cannot create or lock the staging folder (is " +
                   dir.string() + " on a writable disk?)";
        }
    }
}

std::string commit_staged_output(const StagedOutput& s) {
    std::error_code ec;
    fs::create_directories(s.dir, ec);
    if (ec) return s.dir.string() + ": cannot create the output directory: " + ec.message();
    std::vector<fs::path> staged;
    for (const auto& e : fs::directory_iterator(s.staging, ec))
        if (e.path().filename() != kLockName) staged.push_back(e.path());
    if (ec) return s.staging.string() + ": cannot list the staged outputs: " + ec.message();
    // What the new outputs supersede: what the previous run (or re-render) wrote there, as its
    // summary.json (render.json) lists it, and whatever has a staged output's name. A
    // re-render supersedes the pictures and video only.
    std::set<fs::path> old;
    const std::set<std::string> render_names(std::begin(kRenderOutputs), std::end(kRenderOutputs));
    for (const std::string& n : previous_outputs(s.dir))
        if (!s.pictures_only || render_names.count(n) || n.ends_with(".mp4")) old.insert(s.dir / n);
    for (const auto& p : staged) old.insert(s.dir / p.filename());
    // Move the previous outputs aside (into the staging folder, on the same disk), then the new
    // ones in; if a move fails, undo the moves made, so the folder is as it was.
    const fs::path aside = s.staging / kPreviousName;
    fs::create_directories(aside, ec);
    if (ec) return aside.string() + ": cannot create: " + ec.message();
    std::vector<std::pair<fs::path, fs::path>> done;  // (from, to), in order
    auto undo = [&]() {
        std::error_code e2;
        for (auto it = done.rbegin(); it != done.rend(); ++it)
            fs::rename(it->second, it->first, e2);
    };
    for (const auto& p : old) {
        if (!fs::exists(fs::symlink_status(p, ec))) continue;
        const fs::path to = aside / p.filename();
        fs::rename(p, to, ec);
        if (ec) {
            const std::string why = ec.message();
            undo();
            return p.string() + ": cannot move the previous output aside (" + why +
                   "); the folder keeps the previous outputs, the new ones are in " +
                   s.staging.string();
        }
        done.emplace_back(p, to);
    }
    for (const auto& p : staged) {
        const fs::path target = s.dir / p.filename();
        fs::rename(p, target, ec);
        if (ec) {
            const std::string why = ec.message();
            undo();
            return target.string() + ": cannot move the output there from " + p.string() + " (" +
                   why + "); the folder keeps the previous outputs, the new ones are in " +
                   s.staging.string();
        }
        done.emplace_back(p, target);
    }
    fs::remove_all(s.staging, ec);
    release_lock(s);
    return "";
}

void discard_staged_output(const StagedOutput& s) {
    std::error_code ec;
    fs::remove_all(s.staging, ec);
    release_lock(s);
    for (const fs::path& d : s.created) fs::remove(d, ec);  // deepest first; only if empty
}

bool file_starts_with(const fs::path& p, const std::string& mark) {
    std::error_code ec;
    if (!fs::is_regular_file(p, ec)) return false;
    std::ifstream in(p, std::ios::binary);
    std::string head(mark.size(), '\0');
    return in.read(head.data(), static_cast<std::streamsize>(head.size())) && head == mark;
}

bool is_png_file(const fs::path& p) {
    return file_starts_with(p, std::string("\x89PNG\r\n\x1a\n", 8));
}

bool is_plain_name(const std::string& name) {
    return !name.empty() && name != "." && name != ".." &&
           name.find_first_of(std::string("/\\\0", 3)) == std::string::npos;
}

std::string error_text(const std::exception& e) {
    std::string m = e.what();
    if (m.starts_with("[json.exception.")) {
        const auto close = m.find("] ");
        if (close != std::string::npos) m.erase(0, close + 2);
    }
    return m;
}

std::string read_file(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error(path.string() + ": cannot open");
    std::ostringstream s;
    s << in.rdbuf();
    if (!in && !in.eof()) throw std::runtime_error(path.string() + ": read failed");
    return s.str();
}

std::string case_of_reference(const fs::path& dir) {
    std::error_code ec;
    for (fs::path up = fs::absolute(dir, ec).lexically_normal(); up.has_relative_path();
         up = up.parent_path())
        if (up.filename() == "reference" && fs::is_regular_file(up.parent_path() / "case.toml", ec))
            return up.parent_path().string();
    return "";
}

std::string count_of(std::size_t n, const std::string& noun) {
    return std::to_string(n) + " " + noun + (n == 1 ? "" : "s");
}

std::string shortest(double v) {
    char buf[64];
    const auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, v);
    return ec == std::errc() ? std::string(buf, ptr) : std::string("nan");
}

std::string md_cell(const std::string& s) {
    std::string out;
    for (char c : s) {
        switch (c) {
            case '|':
                out += "\\|";
                break;
            case '\n':
                out += ' ';
                break;
            case '<':
                out += "&lt;";
                break;  // raw HTML would be rendered
            case '>':
                out += "&gt;";
                break;
            case '&':
                out += "&amp;";
                break;
            default:
                out += c;
        }
    }
    return out;
}

std::string md_label(const std::string& s) {
    std::string out;
    for (char c : md_cell(s)) {
        if (c == '[' || c == ']' || c == '*' || c == '`') out += '\\';
        out += c;
    }
    return out;
}

std::string url_path(const std::string& s) {
    static const char* hex = "0123456789ABCDEF";
    std::string out;
    for (unsigned char c : s) {
        if (std::isalnum(c) || c == '-' || c == '.' || c == '_' || c == '~' || c == '/') {
            out += static_cast<char>(c);
        } else {
            out += '%';
            out += hex[c >> 4];
            out += hex[c & 15];
        }
    }
    return out;
}

std::string md_anchor(const std::string& heading) {
    std::string out;
    for (unsigned char c : heading) {
        if (c == ' ')
            out += '-';
        else if (std::isalnum(c) || c == '-' || c == '_' || c >= 0x80)
            out += static_cast<char>(std::tolower(c));
    }
    return out;
}

std::string sig(double v, int digits) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    return buf;
}

std::string still_water_text(double lo, double hi, int digits, const char* sep, double* hi_out) {
    if (!std::isfinite(lo) || lo <= 0) return "";
    if (!std::isfinite(hi) || hi < lo * (1 + 1e-9)) hi = lo;
    if (hi_out) *hi_out = hi;
    return hi > lo ? sig(lo, digits) + sep + sig(hi, digits) : sig(lo, digits);
}

std::string relative_link(const fs::path& path, const fs::path& base) {
    std::error_code ec;
    const fs::path p = fs::weakly_canonical(fs::absolute(path), ec);
    const fs::path b = fs::weakly_canonical(fs::absolute(base), ec);
    fs::path rel = p.lexically_relative(b);
    if (rel.empty()) rel = p;
    return rel.generic_string();
}

}  // namespace surge::cli
