// `surge report [RUN_ROOT]`: one page comparing every finished run with the paper. It reads only
// the output contract (RUN_ROOT/<case>/summary.json, load.png, contact_sheet.png, peak_sheet.png
// when the run made one, <case>.mp4), so it works on runs made by any surge version that keeps
// the contract, and writes
//   DIR/index.html  self-contained: images embedded as base64 data: URIs, so the file can be
//                   mailed or archived alone; videos are linked (too large to embed)
//   DIR/README.md   the same content for a repository browser; its images are copied beside it
//                   (DIR/<case>/load.png, contact_sheet.png, peak_sheet.png) so the folder
//                   can be committed or moved whole
//   DIR/loads.png   every run's averaged load on one plot, from its impact
//   DIR/<case>/<case>_preview.mp4  a half-size preview of the run's video, encoded from its
//                   PNG frames (unless --no-previews), so the folder keeps a video a reader can
//                   play once it is moved or committed; both pages show it and link the run's
//                   full-size video, which stays in its run folder (tens of MB)
// <case> is the run's folder name where two runs are of one case (report_file_names).
// The paper's figures come from each summary's optional "paper" object; absent ones show "—".
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "cli/base64.hpp"
#include "cli/cli_util.hpp"
#include "cli/commands.hpp"
#include "cli/csv_table.hpp"
#include "cli/run_folder.hpp"
#include "cli/sinks.hpp"
#include "sim/paper_orderings.hpp"
#include "sim/run.hpp"

#ifdef SURGE_HAVE_RENDER
#include "render/load_plot.hpp"
#include "render/png_writer.hpp"
#include "render/video_encoder.hpp"
#endif

namespace fs = std::filesystem;
// ordered_json: the summary's own key order (particles fluid, rigid, wall, ...) is kept.
using json = nlohmann::ordered_json;

namespace surge::cli {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr const char* kMissing = "—";
constexpr const char* kOverlay = "loads.png";  // every run's averaged load after its impact
// Of each run, if present. peak_sheet.png is optional: a run with no impact has none, and
// runs made before it existed neither, so its absence is not reported.
constexpr const char* kImages[] = {"load.png", "contact_sheet.png", "peak_sheet.png"};
bool optional_image(const char* img) { return std::string(img) == "peak_sheet.png"; }

struct Metric {
    const char* key;
    const char* label;
    const char* section;  // summary.json object holding our value
    bool is_time;         // < 0 means "did not happen" (no impact, no peak)
};

// The load figures of the output contract, then the surge-front figures where a case has them.
constexpr Metric kMetrics[] = {
    {"impact_time_s", "impact time [s]", "load", true},
    {"peak_load_N", "peak load [N]", "load", false},
    {"peak_time_after_impact_s", "peak time after impact [s]", "load", true},
    {"final_load_N", "final load [N]", "load", false},
    {"rise_time_s", "rise time [s]", "load", true},
    {"front_body_share", "front body share", "surge", false},
    {"front_depth_m", "front depth [m]", "surge", false},
    {"bodies_on_bed_share", "bodies on the bed", "surge", false},
};
// The paper reports these for its load figures; their columns are always shown.
bool paper_always(const Metric& m) {
    const std::string k = m.key;
    return k == "peak_load_N" || k == "peak_time_after_impact_s" || k == "final_load_N";
}

struct CaseRun {
    std::string name;   // the case's
    std::string label;  // unique in the report: the case name, or the folder's when two runs
                        // share a case (a bench's runs/): the row, the anchor, the image folder
    fs::path dir;
    json summary;
    bool preview = false;  // the report has its preview video (preview_path)
    bool drawn_load = false;  // the report drew its load.png (DIR/<label>/load.png): it had none
    std::string load_plot_error;  // why the report could not draw it (a damaged load.csv)
};

// Where the report finds a run's `img`: in the run's folder, or the load plot the report drew
// for a run made without rendering.
fs::path image_file(const CaseRun& r, const char* img, const fs::path& out) {
    if (r.drawn_load && std::string(img) == "load.png") return out / r.label / img;
    return r.dir / img;
}

// j[key] when it is a number, else NaN (a summary edited or damaged by hand: shown as missing).
double num(const json& j, const char* key) {
    return j.is_object() && j.contains(key) && j[key].is_number() ? j[key].get<double>() : kNaN;
}

double number(const json& j, const char* section, const char* key) {
    return j.is_object() && j.contains(section) ? num(j[section], key) : kNaN;
}

std::string image_caption(const CaseRun& r, const char* img) {
    const std::string name = img;
    if (r.drawn_load && name == "load.png")
        return "load.png, drawn by surge report from load.csv (the run was made without "
               "rendering)";
    // What a sheet shows, so a calm pool around a late largest load reads as what it is.
    const json& s = r.summary;
    const double peak = s.contains("load") ? num(s["load"], "peak_load_N") : kNaN;
    const double after = s.contains("load") ? num(s["load"], "peak_time_after_impact_s") : kNaN;
    if (name == "peak_sheet.png" && std::isfinite(peak) && std::isfinite(after) && after >= 0) {
        char buf[160];
        std::snprintf(buf, sizeof buf,
                      "peak_sheet.png: the frames around the run's largest averaged load, %.1f N "
                      "%.2f s after impact",
                      peak, after);
        return buf;
    }
    if (name == "contact_sheet.png" && s.contains("parameters") && s["parameters"].is_object() &&
        s["parameters"].contains("render.contact_sheet_times") &&
        s["parameters"]["render.contact_sheet_times"].is_string()) {
        // As the sheet chose (render/contact_sheet.hpp): the frames at those times from the
        // impact when the run has them all, else frames spread evenly over the run.
        const std::string times = s["parameters"]["render.contact_sheet_times"].get<std::string>();
        const double impact = s.contains("load") ? num(s["load"], "impact_time_s") : kNaN;
        const double end = num(s, "simulated_time_s");
        double lo = kNaN, hi = kNaN;
        std::stringstream list(times);
        for (std::string item; std::getline(list, item, ',');) {
            try {
                const double v = std::stod(item);
                lo = std::isnan(lo) ? v : std::min(lo, v);
                hi = std::isnan(hi) ? v : std::max(hi, v);
            } catch (const std::exception&) {
            }
        }
        if (impact >= 0 && std::isfinite(end) && impact + lo >= 0 && impact + hi <= end + 1e-9)
            return "contact_sheet.png: the frames at " + times +
                   " s from the impact (render.contact_sheet_times)";
        return "contact_sheet.png: frames spread evenly over the run (it " +
               std::string(impact >= 0 ? "ends before" : "has no impact for") + " " + times +
               " s from the impact, render.contact_sheet_times)";
    }
    return img;
}

std::string show(double v, const Metric& m) {
    if (!std::isfinite(v) || (m.is_time && v < 0)) return kMissing;
    return sig(v, 4);
}

std::string plain(double v) { return std::isfinite(v) ? sig(v, 4) : kMissing; }

// "(+12 %)" of ours against the paper, or "" when either is missing.
std::string deviation(double ours, double paper, const Metric& m) {
    if (show(ours, m) == kMissing || show(paper, m) == kMissing || paper == 0) return "";
    const double d = 100.0 * (ours - paper) / std::abs(paper);
    char buf[32];
    std::snprintf(buf, sizeof buf, std::abs(d) < 10 ? "(%+.1f %%)" : "(%+.0f %%)", d);
    return buf;
}

std::string html(const std::string& s) {
    std::string out;
    for (char c : s) {
        switch (c) {
            case '&':
                out += "&amp;";
                break;
            case '<':
                out += "&lt;";
                break;
            case '>':
                out += "&gt;";
                break;
            case '"':
                out += "&quot;";
                break;
            default:
                out += c;
        }
    }
    return out;
}

// A count (steps, threads) as written, or "—" when it is not a whole number (a damaged
// summary: nothing of it goes into the page as markup).
std::string count_text(const json& j, const char* key) {
    if (!j.is_object() || !j.contains(key)) return kMissing;
    const json& v = j[key];
    return v.is_number_integer() ? std::to_string(v.get<long long>()) : std::string(kMissing);
}

// "2 thread(s)", and where parallel.adapt_threads moved the team, the share of the steps each
// team took, the largest first ("2 thread(s) (the team: 2 for 97 % of the steps, 1 for 3 %)"):
// the count asked for is not always the one that ran.
std::string threads_text(const json& s) {
    std::string t = count_text(s, "threads") + " thread(s)";
    const json p = s.is_object() ? s.value("parallel", json::object()) : json::object();
    const json by = p.is_object() ? p.value("steps_by_team", json::object()) : json::object();
    if (!by.is_object() || by.size() < 2) return t;
    std::vector<std::pair<double, std::string>> teams;  // steps, team
    double total = 0;
    for (const auto& [team, n] : by.items())
        if (n.is_number() && n.get<double>() > 0) {
            teams.emplace_back(n.get<double>(), team);
            total += n.get<double>();
        }
    if (teams.size() < 2) return t;
    std::stable_sort(teams.begin(), teams.end(),
                     [](const auto& a, const auto& b) { return a.first > b.first; });
    std::string parts;
    for (const auto& [n, team] : teams) {
        const double pct = 100.0 * n / total;
        std::ostringstream share;
        share << std::fixed << std::setprecision(pct < 10 ? 1 : 0) << pct;
        parts += (parts.empty() ? "" : ", ") + team + " for " + share.str() +
                 (parts.empty() ? " % of the steps" : " %");
    }
    return t + " (the team: " + parts + ")";
}

std::string scalar_text(const json& v) {
    if (v.is_string()) return v.get<std::string>();
    if (v.is_null()) return kMissing;
    return v.dump();
}

std::string str(const json& j, const char* key, const std::string& fallback = "") {
    return j.is_object() && j.contains(key) && j[key].is_string() ? j[key].get<std::string>()
                                                                  : fallback;
}

std::string description(const CaseRun& r) {
    const json& p = r.summary.value("parameters", json::object());
    return p.is_object() ? str(p, "case.description") : "";
}

std::string particles_text(const json& s) {
    const json p = s.value("particles", json::object());
    if (!p.is_object()) return kMissing;
    std::ostringstream os;
    os << scalar_text(p.value("fluid", json())) << " + " << scalar_text(p.value("rigid", json()));
    return os.str();
}

std::string particles_detail(const json& s) {
    const json p = s.value("particles", json::object());
    if (!p.is_object()) return kMissing;
    std::string out;
    for (auto it = p.begin(); it != p.end(); ++it)
        out += (out.empty() ? "" : ", ") + it.key() + " " + scalar_text(it.value());
    return out;
}

fs::path find_video(const CaseRun& r) {
    const fs::path named = r.dir / (r.name + ".mp4");
    if (fs::is_regular_file(named)) return named;
    std::vector<fs::path> found;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(r.dir, ec))
        if (e.is_regular_file() && e.path().extension() == ".mp4") found.push_back(e.path());
    std::sort(found.begin(), found.end());
    return found.empty() ? fs::path() : found.front();
}

// Writes `to` through a file beside it (`.<name>.partial`), renamed over it when whole, so a
// failure halfway leaves no half picture under the report's name.
template <class Write>
void write_whole(const fs::path& to, Write&& write) {
    const fs::path tmp = to.parent_path() / ("." + to.filename().string() + ".partial");
    try {
        write(tmp.string());
    } catch (...) {
        std::error_code ec;
        fs::remove(tmp, ec);
        throw;
    }
    fs::rename(tmp, to);
}

// The report's preview of a run's video, beside its images.
fs::path preview_path(const fs::path& out, const CaseRun& r) {
    return out / r.label / (r.name + "_preview.mp4");
}

// The files the report writes into `out` besides its two pages: loads.png, and each run's
// pictures and preview in its <label>/.
std::vector<fs::path> report_file_names(const fs::path& out, const std::vector<CaseRun>& runs) {
    std::vector<fs::path> names{out / kOverlay};
    for (const auto& r : runs) {
        for (const char* img : kImages) names.push_back(out / r.label / img);
        names.push_back(preview_path(out, r));
    }
    return names;
}

// An earlier report's folder of a run this report does not have: removed, so the folder holds
// this report's runs only; but only when it holds nothing a report does not write (its images
// and a preview video) and the earlier report's pages link it, so a folder of the user's stays.
// Called only where an earlier report's page is in `out`.
void remove_stale_run_folders(const fs::path& out, const std::vector<CaseRun>& runs) {
    std::error_code ec;
    // The earlier report's pages, which link its runs' folders ("(label/..." in README.md,
    // "\"label/..." in index.html): a folder they do not link is not that report's.
    std::string pages;
    for (const char* page : {"README.md", "index.html"})
        if (fs::is_regular_file(out / page, ec)) pages += read_file(out / page);
    std::vector<fs::path> stale;
    for (const auto& e : fs::directory_iterator(out, ec)) {
        if (!e.is_directory(ec) || e.is_symlink(ec)) continue;
        const std::string label = e.path().filename().string();
        if (std::any_of(runs.begin(), runs.end(),
                        [&](const CaseRun& r) { return r.label == label; }))
            continue;
        const std::string link = url_path(label) + "/";
        if (pages.find("(" + link) == std::string::npos &&
            pages.find("\"" + link) == std::string::npos)
            continue;
        bool ours = true, any = false;
        for (const auto& f : fs::directory_iterator(e.path(), ec)) {
            const std::string n = f.path().filename().string();
            const bool image =
                std::find_if(std::begin(kImages), std::end(kImages),
                             [&](const char* i) { return n == i; }) != std::end(kImages);
            ours = ours && f.is_regular_file(ec) && !f.is_symlink(ec) &&
                   (image || n.ends_with("_preview.mp4"));
            any = true;
        }
        if (ours && any && !ec) stale.push_back(e.path());
    }
    for (const auto& p : stale) {
        fs::remove_all(p, ec);
        std::cerr << "surge report: removed " << p.string()
                  << ": an earlier report's pictures, in a folder this report no longer uses\n";
    }
}

#ifdef SURGE_HAVE_RENDER
// The run's frames/frame_NNNNN.png, in order (for the preview video).
std::vector<fs::path> frame_files(const CaseRun& r) {
    std::vector<fs::path> frames;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(r.dir / "frames", ec)) {
        // The run's own frames only, as a new run there would judge them (not a
        // frame_extra.png of the user's beside them).
        if (e.is_regular_file(ec) && written_by_a_run("frames", e.path().filename().string()))
            frames.push_back(e.path());
    }
    std::sort(frames.begin(), frames.end());
    return frames;
}
#endif

// Encodes the preview from the run's PNG frames at the run's frame rate (written beside it and
// renamed, so a failure leaves no half file). Returns false, writing nothing, for a run without
// PNG frames or in a build without render/; throws std::runtime_error when a frame cannot be
// read or the video cannot be written.
bool write_preview(const CaseRun& r, const fs::path& to) {
#ifdef SURGE_HAVE_RENDER
    const std::vector<fs::path> frames = frame_files(r);
    if (frames.empty()) return false;
    const double run_fps = num(r.summary.value("parameters", json::object()), "render.fps");
    const double fps = run_fps > 0 ? run_fps : 30.0;
    fs::create_directories(to.parent_path());
    write_whole(to, [&](const std::string& tmp) {
        std::unique_ptr<render::VideoEncoder> video;
        for (const auto& f : frames) {
            const render::Image frame = render::read_png(f.string());
            // Half size, constant quality 30 at veryfast: 0.6-3.6 MB for the paper runs, the
            // discs still sharp (docs/rendering.md).
            if (!video)
                video = std::make_unique<render::VideoEncoder>(
                    tmp, frame.width, frame.height,
                    render::VideoOptions{fps, 30, "veryfast", 0, 2});
            try {
                video->add_frame(frame);
            } catch (const std::runtime_error& e) {  // a frame of another size
                throw std::runtime_error(f.string() + ": " + e.what());
            }
        }
        video->close();
    });
    return true;
#else
    (void)r;
    (void)to;
    return false;
#endif
}

// The run folders under root (or root itself), read; `skipped` counts the unreadable ones.
std::vector<CaseRun> find_runs(const fs::path& root, int& skipped) {
    std::vector<fs::path> dirs;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(root, ec)) {
        // An entry that cannot be looked at (a link that loops) is no run of the report's:
        // said and passed over, as a file or a dangling link there is passed over.
        std::error_code bad;
        const bool run = e.is_directory(bad) && fs::is_regular_file(e.path() / "summary.json", bad);
        if (bad && bad != std::errc::no_such_file_or_directory)  // not a dangling link
            std::cerr << "surge report: passing over " << e.path().string() << ": " << bad.message()
                      << " (not a run folder)\n";
        else if (run)
            dirs.push_back(e.path());
    }
    std::sort(dirs.begin(), dirs.end());
    // RUN_ROOT may also be a single run's folder.
    if (fs::is_regular_file(root / "summary.json")) dirs.insert(dirs.begin(), root);
    std::vector<CaseRun> runs;
    for (const auto& d : dirs) {
        try {
            CaseRun r;
            r.dir = d;
            r.summary = json::parse(read_file(d / "summary.json"));
            if (!r.summary.is_object()) throw std::runtime_error("not a JSON object");
            if (!r.summary.contains("case") || !r.summary["case"].is_string() ||
                !r.summary.contains("load") || !r.summary["load"].is_object())
                throw std::runtime_error("not a surge run's summary (expected a \"case\" name "
                                         "and a \"load\" object)");
            r.name = r.summary["case"].get<std::string>();
            // It names the run's video and the report's folder for the run.
            if (!is_plain_name(r.name))
                throw std::runtime_error("\"case\" = " + r.summary["case"].dump() +
                                         ": expected a plain case name (no '/', not '..')");
            runs.push_back(std::move(r));
        } catch (const std::exception& e) {
            ++skipped;
            std::cerr << "surge report: skipping " << (d / "summary.json").string() << ": "
                      << error_text(e) << "\n";
        }
    }
    std::map<std::string, int> per_case;
    for (const auto& r : runs) ++per_case[r.name];
    std::set<std::string> used;
    for (auto& r : runs) {
        std::string base = r.name;
        if (per_case[r.name] > 1) {
            base = fs::absolute(r.dir).lexically_normal().filename().string();
            if (base.empty() || base == "." || base == "..") base = r.name;
        }
        r.label = base;
        for (int k = 2; !used.insert(r.label).second; ++k) r.label = base + "-" + std::to_string(k);
    }
    return runs;
}

// "completed", or "completed, outputs failed" when some output could not be written; a run
// that --end-time ended before the case's own time.end says so ("completed, cut short by
// --end-time: 0.1 of the case's 9 s"): its figures are not the case's.
std::string status_text(const json& s) {
    std::string st = str(s, "status", kMissing);
    if (s.contains("output_errors") && s["output_errors"].is_array() &&
        !s["output_errors"].empty())
        st += ", outputs failed";
    const double end = num(s, "end_time_s"), case_end = num(s, "case_end_time_s");
    if (std::isfinite(end) && std::isfinite(case_end) && end < case_end)
        st +=
            ", cut short by --end-time: " + plain(end) + " of the case's " + plain(case_end) + " s";
    return st;
}

// The line under a run's heading: its case, when the heading is the folder's name.
std::string case_line(const CaseRun& r) {
    return r.label == r.name ? std::string() : "Case " + r.name + ".";
}

// "Pictures re-rendered by surge render (camera ..., ...)." when the folder has a render.json,
// whose look is not the one summary.json's parameters give; else "".
std::string rerender_line(const CaseRun& r) {
    try {
        const fs::path p = r.dir / "render.json";
        if (!fs::is_regular_file(p)) return {};
        const json j = json::parse(read_file(p));
        std::ostringstream os;
        os << "Pictures re-rendered by surge render: camera " << scalar_text(j.value("camera", json()))
           << ", colour by " << scalar_text(j.value("color_by", json())) << ", "
           << scalar_text(j.value("width", json())) << "x" << scalar_text(j.value("height", json()))
           << ", " << scalar_text(j.value("frames", json())) << " frames.";
        return os.str();
    } catch (const std::exception& e) {
        return std::string("render.json: ") + error_text(e);
    }
}

// Why the picture `p` cannot go into the report ("" when it can): not a PNG, or (with the
// renderer built) a PNG whose data does not decode, truncated or damaged, as `surge compare`
// says of it.
std::string png_damage(const fs::path& p) {
    if (!is_png_file(p)) return p.string() + ": not a PNG";
#ifdef SURGE_HAVE_RENDER
    try {
        (void)render::read_png(p.string());
    } catch (const std::exception& e) {
        return e.what();
    }
#endif
    return "";
}

// Why a run folder has no `img`: rendering was off, or it was on and the picture failed; for
// load.png, which the report draws from load.csv when the run has none, no load.csv.
std::string missing_image(const CaseRun& r, const char* img) {
    if (std::string(img) == "load.png" && !fs::is_regular_file(r.dir / "load.csv"))
        return "No load.png: the run folder has no load.csv to draw it from.";
    if (std::string(img) == "load.png" && !r.load_plot_error.empty())
        return "No load.png: not drawn from the run's load.csv: " + r.load_plot_error + ".";
    const json params = r.summary.value("parameters", json::object());
    const bool rendered = !params.is_object() || !params.contains("render.enabled") ||
                          params["render.enabled"] != false;
    bool skipped = false;  // --no-render leaves render.enabled as the case has it
    for (const auto& st : r.summary.value("stages_skipped", json::array()))
        skipped = skipped || st == "render";
    if (!rendered || skipped)
        return std::string("No ") + img + " (the run was made without rendering).";
    return std::string("No ") + img + " in the run folder (rendering was on: see the output errors).";
}

// Which metric columns the table has: the paper's load figures always, the rest where at least
// one run (or paper object) has a value; the still-water column where a run has that reference.
struct Columns {
    std::vector<const Metric*> metrics;
    std::vector<bool> paper;
    bool still = false;  // after the final load
};
constexpr const char* kStillLabel = "still water [N]";
bool is_final(const Metric& m) { return std::string(m.key) == "final_load_N"; }

// What the still-water column holds, under the table.
constexpr const char* kStillNote =
    "still water: the analytic load on the wall once the case's water has come to rest "
    "against it, rho g cos(theta) h^2 / 2 x width with the pool's depth h at the wall from the "
    "water's volume (rho g sin(theta) A x width when the pool is a triangle); for a case with "
    "bodies, from the water alone (the bodies held upstream by the bed) to the water and the "
    "bodies' whole weight along the bed on the wall (summary.json load.still_water_N, "
    "still_water_with_bodies_N). The final load is the mean over the run's last 10 %: it "
    "compares with the still water once the load has settled.";

// The analytic still-water load a run's final load is compared with (summary.json
// load.still_water_N, and with the bodies' weight load.still_water_with_bodies_N): "10.93
// (final -1.5 %)", or "19.39 - 22.43 (final inside)" for a case with bodies; "—" without one.
std::string still_text(const json& s) {
    const double lo = number(s, "load", "still_water_N");
    double hi = lo;
    const std::string t =
        still_water_text(lo, number(s, "load", "still_water_with_bodies_N"), 4, " - ", &hi);
    if (t.empty()) return kMissing;
    const double fin = number(s, "load", "final_load_N");
    // A run whose flow never reached the wall (impact -1, final 0) has no final to compare.
    const double impact = number(s, "load", "impact_time_s");
    if (!std::isfinite(fin) || impact < 0) return t;
    auto pct = [](const char* f, double d) {
        char buf[32];
        std::snprintf(buf, sizeof buf, f, d);
        return std::string(buf);
    };
    if (hi == lo) return t + " (final " + pct("%+.1f %%", 100.0 * (fin - lo) / lo) + ")";
    if (fin < lo) return t + " (final " + pct("%.1f %%", 100.0 * (lo - fin) / lo) + " below)";
    if (fin > hi) return t + " (final " + pct("%.1f %%", 100.0 * (fin - hi) / hi) + " above)";
    return t + " (final inside)";
}

Columns columns(const std::vector<CaseRun>& runs) {
    Columns c;
    for (const Metric& m : kMetrics) {
        bool ours = std::string(m.section) == "load", paper = paper_always(m);
        for (const auto& r : runs) {
            ours = ours || std::isfinite(number(r.summary, m.section, m.key));
            paper = paper || std::isfinite(number(r.summary, "paper", m.key));
        }
        if (!ours && !paper) continue;
        c.metrics.push_back(&m);
        c.paper.push_back(paper);
    }
    for (const auto& r : runs) c.still = c.still || still_text(r.summary) != kMissing;
    return c;
}

// "the 11-sample moving average" when every run used one window (load.average_window), else
// "each run's moving average".
std::string average_phrase(const std::vector<CaseRun>& runs) {
    double w = -1;
    for (const auto& r : runs) {
        const double v = number(r.summary, "load", "average_window");
        if (!std::isfinite(v) || (w >= 0 && v != w)) return "each run's moving average";
        w = v;
    }
    return w < 0 ? "the moving average" : "the " + sig(w) + "-sample moving average";
}

// The paper's orderings between its debris cases (sim/paper_orderings.hpp), judged on the runs
// of those cases in the report: each case's one completed run, whole (a run cut short by
// --end-time, or a case with several runs, is left out and said). Empty verdicts when the
// report has no run of a paper debris case.
struct Orderings {
    std::vector<sim::OrderingVerdict> verdicts;
    std::vector<std::string> notes;  // runs left out, and why
    std::string runs;                // the runs compared (their rows in the table)
};

Orderings orderings(const std::vector<CaseRun>& runs) {
    Orderings o;
    std::map<std::string, int> count;
    for (const auto& r : runs)
        if (sim::is_paper_debris_case(r.name)) ++count[r.name];
    if (count.empty()) return o;
    std::map<std::string, sim::OrderingFigures> figures;
    for (const auto& r : runs) {
        if (!sim::is_paper_debris_case(r.name)) continue;
        if (count[r.name] > 1) {
            o.notes.push_back(r.label + ": one of " + std::to_string(count[r.name]) + " runs of " +
                              r.name + ", left out (which one would be the case's?)");
            continue;
        }
        // A failed output (a video) leaves the load figures whole; a run cut short does not.
        const std::string status = status_text(r.summary);
        if (str(r.summary, "status") != "completed" ||
            status.find("cut short") != std::string::npos) {
            o.notes.push_back(r.label + ": " + status + ", left out");
            continue;
        }
        figures[r.name] = sim::ordering_figures(number(r.summary, "load", "impact_time_s"),
                                                number(r.summary, "load", "peak_load_N"),
                                                number(r.summary, "load", "rise_time_s"),
                                                number(r.summary, "surge", "front_body_share"));
        o.runs += (o.runs.empty() ? "" : ", ") + r.label;
    }
    o.verdicts = sim::paper_orderings(figures);
    return o;
}

std::string verdict_text(const sim::OrderingVerdict& v) {
    return !v.judged ? "not judged" : v.holds ? "holds" : "not reproduced";
}

constexpr const char* kOrderingsNote =
    "Each verdict compares the runs above as they are: one run of each case, on one deposit; "
    "a rounding change or another deposit moves a debris run's peak by as much as the "
    "differences between the cases (cases/debris_surge/README.md, five deposits).";

const char* kStyle = R"(body{font-family:sans-serif;margin:2em auto;max-width:1400px;color:#222}
table{border-collapse:collapse;margin:1em 0}th,td{border:1px solid #bbb;padding:3px 8px}
th{background:#eef}td.n{text-align:right;font-variant-numeric:tabular-nums}
td.paper{background:#f7f3e8}span.d{color:#666;font-size:85%}
img{max-width:100%;border:1px solid #ccc}figure{margin:1em 0}
section{border-top:2px solid #ccd;margin-top:2em}details{margin:1em 0}.bad{color:#b00}
)";

std::string html_report(const std::vector<CaseRun>& runs, const Columns& cols, const fs::path& root,
                        const fs::path& out, bool overlay) {
    std::ostringstream h;
    h << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
      << "<title>surge report</title>\n<style>\n"
      << kStyle << "</style>\n</head>\n<body>\n"
      << "<h1>surge report</h1>\n<p>" << runs.size() << " run(s) from <code>" << html(root.string())
      << "</code>, written by surge " << SURGE_VERSION
      << ". Our figures (from " << average_phrase(runs) << " of the wall load) next to the "
      << "paper's (Beppu et al. 2011), where the case states them.</p>\n";

    // The comparison table: one row per case, paper columns shaded.
    h << "<table>\n<tr><th rowspan=\"2\">case</th><th rowspan=\"2\">status</th>";
    for (std::size_t k = 0; k < cols.metrics.size(); ++k) {
        h << "<th" << (cols.paper[k] ? " colspan=\"2\"" : " rowspan=\"2\"") << ">"
          << html(cols.metrics[k]->label) << "</th>";
        if (cols.still && is_final(*cols.metrics[k]))
            h << "<th rowspan=\"2\">" << html(kStillLabel) << "</th>";
    }
    h << "<th rowspan=\"2\">particles<br>fluid + rigid</th><th rowspan=\"2\">wall time [s]</th>"
      << "</tr>\n<tr>";
    for (std::size_t k = 0; k < cols.metrics.size(); ++k)
        if (cols.paper[k]) h << "<th>ours</th><th>paper</th>";
    h << "</tr>\n";
    for (const auto& r : runs) {
        const std::string status = status_text(r.summary);
        h << "<tr><td><a href=\"#case-" << html(url_path(r.label)) << "\">" << html(r.label)
          << "</a></td>"
          << "<td" << (status == "completed" ? "" : " class=\"bad\"") << ">" << html(status)
          << "</td>";
        for (std::size_t k = 0; k < cols.metrics.size(); ++k) {
            const Metric& m = *cols.metrics[k];
            const double ours = number(r.summary, m.section, m.key);
            h << "<td class=\"n\">" << show(ours, m);
            if (cols.paper[k]) {
                const double paper = number(r.summary, "paper", m.key);
                const std::string d = deviation(ours, paper, m);
                if (!d.empty()) h << " <span class=\"d\">" << d << "</span>";
                h << "</td><td class=\"n paper\">" << show(paper, m);
            }
            h << "</td>";
            if (cols.still && is_final(m))
                h << "<td class=\"n\">" << html(still_text(r.summary)) << "</td>";
        }
        h << "<td class=\"n\">" << html(particles_text(r.summary)) << "</td><td class=\"n\">"
          << plain(num(r.summary, "wall_time_s")) << "</td></tr>\n";
    }
    h << "</table>\n";
    if (cols.still) h << "<p>" << html(kStillNote) << "</p>\n";
    if (const Orderings o = orderings(runs); !o.verdicts.empty()) {
        h << "<h2>The paper's orderings</h2>\n<p>Between the debris cases, judged on their runs in "
          << "the table: " << html(o.runs.empty() ? std::string("no run") : o.runs) << ".</p>\n"
          << "<table>\n<tr><th>the paper</th><th>ours</th><th>verdict</th></tr>\n";
        for (const auto& v : o.verdicts)
            h << "<tr><td>" << html(v.claim) << "</td><td>" << html(v.ours) << "</td><td"
              << (v.judged && v.holds ? "" : " class=\"bad\"") << ">" << verdict_text(v)
              << "</td></tr>\n";
        h << "</table>\n";
        for (const auto& n : o.notes) h << "<p class=\"bad\">" << html(n) << "</p>\n";
        h << "<p>" << html(kOrderingsNote) << "</p>\n";
    }
    if (const fs::path p = out / kOverlay; overlay && fs::is_regular_file(p))
        h << "<h2>Loads after impact</h2>\n<figure><img alt=\"every run's load\" "
          << "src=\"data:image/png;base64," << base64_encode(read_file(p)) << "\"><figcaption>"
          << kOverlay << ": " << average_phrase(runs)
          << " of each run's wall load, from its impact</figcaption></figure>\n";

    for (const auto& r : runs) {
        const json& s = r.summary;
        h << "<section id=\"case-" << html(url_path(r.label)) << "\">\n<h2>" << html(r.label)
          << "</h2>\n";
        if (const std::string c = case_line(r); !c.empty()) h << "<p>" << html(c) << "</p>\n";
        if (const std::string d = description(r); !d.empty()) h << "<p>" << html(d) << "</p>\n";
        h << "<p>Status <b>" << html(status_text(s)) << "</b>; simulated "
          << plain(num(s, "simulated_time_s")) << " s of " << plain(num(s, "end_time_s"))
          << " s in " << count_text(s, "steps") << " steps; wall time "
          << plain(num(s, "wall_time_s")) << " s on " << html(threads_text(s))
          << ". Particles: " << html(particles_detail(s)) << ". Folder <code>"
          << html(relative_link(r.dir, out)) << "</code>.</p>\n";
        if (s.contains("stability") && s["stability"].is_object()) {
            const json ev = s["stability"].value("events", json::array());
            for (const auto& e : ev) h << "<p class=\"bad\">" << html(scalar_text(e)) << "</p>\n";
        }
        for (const auto& e : s.value("output_errors", json::array()))
            h << "<p class=\"bad\">Output not written: " << html(scalar_text(e)) << "</p>\n";
        if (s.contains("paper") && s["paper"].is_object() && s["paper"].contains("notes"))
            h << "<p>Paper: " << html(scalar_text(s["paper"]["notes"])) << "</p>\n";
        if (const std::string rr = rerender_line(r); !rr.empty()) h << "<p>" << html(rr) << "</p>\n";
        for (const char* img : kImages) {
            const fs::path p = image_file(r, img, out);
            if (!fs::is_regular_file(p)) {
                if (!optional_image(img)) h << "<p>" << html(missing_image(r, img)) << "</p>\n";
                continue;
            }
            if (const std::string bad = png_damage(p); !bad.empty()) {
                h << "<p class=\"bad\">" << html(bad) << ", left out</p>\n";
                continue;
            }
            try {
                h << "<figure><img alt=\"" << html(r.label) << " " << img
                  << "\" src=\"data:image/png;base64," << base64_encode(read_file(p))
                  << "\"><figcaption>" << html(image_caption(r, img)) << "</figcaption></figure>\n";
            } catch (const std::exception& e) {
                h << "<p class=\"bad\">" << html(e.what()) << "</p>\n";
            }
        }
        if (const fs::path v = find_video(r); !v.empty()) {
            const std::string link = html(url_path(relative_link(v, out)));
            if (r.preview) {
                const std::string pv = html(url_path(relative_link(preview_path(out, r), out)));
                h << "<p>Video (half-size preview, in the report's folder): <a href=\"" << pv
                  << "\">" << html(preview_path(out, r).filename().string())
                  << "</a>; full size in the run folder: <a href=\"" << link << "\">"
                  << html(v.filename().string()) << "</a></p>\n<video controls "
                  << "preload=\"metadata\" width=\"960\" src=\"" << pv << "\"></video>\n";
            } else {
                h << "<p>Video: <a href=\"" << link << "\">" << html(v.filename().string())
                  << "</a></p>\n<video controls preload=\"metadata\" width=\"960\" src=\"" << link
                  << "\"></video>\n";
            }
        }
        const json params = s.value("parameters", json::object());
        if (params.is_object() && !params.empty()) {
            h << "<details><summary>Parameters (" << params.size()
              << ")</summary>\n<table>\n<tr><th>parameter</th><th>value</th></tr>\n";
            for (auto it = params.begin(); it != params.end(); ++it)
                h << "<tr><td><code>" << html(it.key()) << "</code></td><td>"
                  << html(scalar_text(it.value())) << "</td></tr>\n";
            h << "</table>\n</details>\n";
        }
        h << "</section>\n";
    }
    h << "</body>\n</html>\n";
    return h.str();
}

std::string markdown_report(const std::vector<CaseRun>& runs, const Columns& cols,
                            const fs::path& root, const fs::path& out, bool overlay) {
    std::ostringstream m;
    m << "# surge report\n\n"
      << runs.size() << " run(s) from `" << root.string() << "`, written by surge " << SURGE_VERSION
      << " (`surge report`). Our figures (" << average_phrase(runs) << " of the "
      << "wall load) next to the paper's (Beppu et al. 2011) where the case states them; "
      << "`index.html` has the same content with the images embedded.\n\n";
    m << "| case | status |";
    for (std::size_t k = 0; k < cols.metrics.size(); ++k) {
        m << " " << md_cell(cols.metrics[k]->label) << " |";
        if (cols.paper[k]) m << " paper |";
        if (cols.still && is_final(*cols.metrics[k])) m << " " << kStillLabel << " |";
    }
    m << " particles (fluid + rigid) | wall time [s] |\n|---|---|";
    for (std::size_t k = 0; k < cols.metrics.size(); ++k) {
        m << (cols.paper[k] ? "--:|--:|" : "--:|");
        if (cols.still && is_final(*cols.metrics[k])) m << "--:|";
    }
    m << "--:|--:|\n";
    for (const auto& r : runs) {
        m << "| [" << md_label(r.label) << "](#" << md_anchor(r.label) << ") | "
          << md_cell(status_text(r.summary)) << " |";
        for (std::size_t k = 0; k < cols.metrics.size(); ++k) {
            const Metric& mt = *cols.metrics[k];
            const double ours = number(r.summary, mt.section, mt.key);
            m << " " << show(ours, mt);
            if (cols.paper[k]) {
                const double paper = number(r.summary, "paper", mt.key);
                if (const std::string d = deviation(ours, paper, mt); !d.empty()) m << " " << d;
                m << " | " << show(paper, mt);
            }
            m << " |";
            if (cols.still && is_final(mt)) m << " " << md_cell(still_text(r.summary)) << " |";
        }
        m << " " << md_cell(particles_text(r.summary)) << " | "
          << plain(num(r.summary, "wall_time_s")) << " |\n";
    }
    if (cols.still) m << "\n" << md_cell(kStillNote) << "\n";
    if (const Orderings o = orderings(runs); !o.verdicts.empty()) {
        m << "\n## The paper's orderings\n\nBetween the debris cases, judged on their runs in the "
          << "table: " << md_cell(o.runs.empty() ? std::string("no run") : o.runs) << ".\n\n"
          << "| the paper | ours | verdict |\n|---|---|---|\n";
        for (const auto& v : o.verdicts)
            m << "| " << md_cell(v.claim) << " | " << md_cell(v.ours) << " | "
              << (v.judged && v.holds ? "holds" : "**" + verdict_text(v) + "**") << " |\n";
        for (const auto& n : o.notes) m << "\n> " << md_cell(n) << "\n";
        m << "\n" << md_cell(kOrderingsNote) << "\n";
    }
    if (overlay)
        m << "\n## Loads after impact\n\n![every run's load](" << kOverlay << ")\n\n"
          << kOverlay << ": " << average_phrase(runs) << " of each run's wall load, from its impact.\n";
    for (const auto& r : runs) {
        const json& s = r.summary;
        m << "\n## " << md_label(r.label) << "\n\n";
        if (const std::string c = case_line(r); !c.empty()) m << md_cell(c) << "\n\n";
        if (const std::string d = description(r); !d.empty()) m << md_label(d) << "\n\n";
        m << "Status **" << md_cell(status_text(s)) << "**; simulated "
          << plain(num(s, "simulated_time_s")) << " s of " << plain(num(s, "end_time_s"))
          << " s in " << count_text(s, "steps") << " steps; wall time "
          << plain(num(s, "wall_time_s")) << " s on " << md_cell(threads_text(s))
          << ". Particles: " << md_cell(particles_detail(s)) << ". Folder `"
          << relative_link(r.dir, out) << "`.\n\n";
        if (s.contains("stability") && s["stability"].is_object())
            for (const auto& e : s["stability"].value("events", json::array()))
                m << "> " << md_cell(scalar_text(e)) << "\n\n";
        for (const auto& e : s.value("output_errors", json::array()))
            m << "> Output not written: " << md_cell(scalar_text(e)) << "\n\n";
        if (s.contains("paper") && s["paper"].is_object() && s["paper"].contains("notes"))
            m << "Paper: " << md_cell(scalar_text(s["paper"]["notes"])) << "\n\n";
        if (const std::string rr = rerender_line(r); !rr.empty()) m << md_cell(rr) << "\n\n";
        for (const char* img : kImages) {
            const fs::path f = image_file(r, img, out);
            const bool there = fs::is_regular_file(f);
            if (const std::string bad = there ? png_damage(f) : ""; !bad.empty())
                m << "> " << md_cell(bad) << ", left out\n\n";
            else if (there) {  // copied by write_report
                m << "![" << md_label(r.label) << " " << img << "](" << url_path(r.label) << "/"
                  << img << ")\n\n";
                if (image_caption(r, img) != img) m << md_cell(image_caption(r, img)) << ".\n\n";
            } else if (!optional_image(img))
                m << md_cell(missing_image(r, img)) << "\n\n";
        }
        if (const fs::path v = find_video(r); !v.empty()) {
            auto megabytes = [](const fs::path& p) {  // kB below 0.1 MB, never "0 MB"
                std::error_code ec;
                const auto bytes = fs::file_size(p, ec);
                if (ec) return std::string();
                if (bytes < 100000)
                    return ", " + plain(std::max(1.0, std::round(bytes / 1e3))) + " kB";
                return ", " + plain(std::round(bytes / 1e5) / 10.0) + " MB";
            };
            if (r.preview) {
                const fs::path pv = preview_path(out, r);
                m << "Video: [" << md_label(pv.filename().string()) << "]("
                  << url_path(relative_link(pv, out)) << ") (half size, in the report"
                  << megabytes(pv) << "); full size: [" << md_label(v.filename().string()) << "]("
                  << url_path(relative_link(v, out)) << ") (in the run folder" << megabytes(v)
                  << ", not copied into the report)\n\n";
            } else {
                m << "Video: [" << md_label(v.filename().string()) << "]("
                  << url_path(relative_link(v, out)) << ") (in the run folder" << megabytes(v)
                  << "; not copied into the report)\n\n";
            }
        }
        const json params = s.value("parameters", json::object());
        if (params.is_object() && !params.empty()) {
            // GitHub renders Markdown inside <details> only with blank lines around it.
            m << "<details><summary>Parameters (" << params.size() << ")</summary>\n\n"
              << "| parameter | value |\n|---|---|\n";
            for (auto it = params.begin(); it != params.end(); ++it)
                m << "| `" << it.key() << "` | " << md_cell(scalar_text(it.value())) << " |\n";
            m << "\n</details>\n";
        }
    }
    return m.str();
}

}  // namespace

// loads.png: the averaged load of every run that had an impact, from its load.csv, against
// the time after that impact; written when there are two or more (one is its own load.png).
// An old loads.png is removed first, so the pages never show another report's runs. A
// load.csv that cannot be read leaves its run out, said.
bool write_overlay(const std::vector<CaseRun>& runs, const fs::path& to) {
    std::error_code ec;
    fs::remove(to, ec);
#ifdef SURGE_HAVE_RENDER
    std::vector<render::LoadCurve> curves;
    for (const auto& r : runs) {
        const double impact = number(r.summary, "load", "impact_time_s");
        if (!(impact >= 0) || !fs::is_regular_file(r.dir / "load.csv")) continue;
        try {
            const CsvTable t = read_csv((r.dir / "load.csv").string());
            const auto* ts = t.column("t_s");
            const auto* avg = t.column("load_avg_N");
            if (!ts || !avg) throw std::runtime_error("no t_s or load_avg_N column");
            for (const auto* col : {ts, avg})
                for (double v : *col)
                    if (!std::isfinite(v))
                        throw std::runtime_error("a value that is not a finite number");
            render::LoadCurve c{r.label, {}, *avg};
            for (double v : *ts) c.t.push_back(v - impact);
            curves.push_back(std::move(c));
        } catch (const std::exception& e) {
            std::cerr << "surge report: " << r.label << ": left out of " << to.filename().string()
                      << ": " << e.what() << "\n";
        }
    }
    if (curves.size() < 2) return false;
    write_whole(to, [&](const std::string& path) {
        render::write_load_overlay(path, curves, "wall load after impact");
    });
    return true;
#else
    (void)runs;
    return false;
#endif
}

// load.png of a run made without rendering, drawn from its load.csv into `to`; false (said)
// when it cannot be.
bool draw_load_plot(CaseRun& r, const fs::path& to) {
#ifdef SURGE_HAVE_RENDER
    try {
        sim::Params P;
        int unknown = 0;
        const json params = r.summary.value("parameters", json::object());
        if (params.is_object())
            load_parameters(params, P, (r.dir / "summary.json").string(), unknown);
        const sim::RunRecord rec = load_record(r.dir, r.summary, "surge report");
        if (rec.t.empty()) throw std::runtime_error("load.csv has no samples");
        for (const auto* col : {&rec.t, &rec.load, &rec.load_avg})
            for (std::size_t k = 0; k < col->size(); ++k)
                if (!std::isfinite((*col)[k]))
                    throw std::runtime_error(
                        "load.csv: a value that is not a finite number in "
                        "data row " +
                        std::to_string(k + 1));
        fs::create_directories(to.parent_path());
        write_whole(to, [&](const std::string& path) {
            render::write_load_plot(path, rec, load_plot_options(P, r.name));
        });
        return true;
    } catch (const std::exception& e) {
        std::cerr << "surge report: " << r.label
                  << ": no load plot drawn from load.csv: " << error_text(e) << "\n";
        r.load_plot_error = error_text(e);
        return false;
    }
#else
    (void)r;
    (void)to;
    return false;
#endif
}

int write_report(const ReportArgs& a) {
    const fs::path root(a.run_root);
    if (!fs::is_directory(root)) {
        std::cerr << "surge report: " << root.string()
                  << (fs::exists(root) ? ": not a directory" : ": no such directory")
                  << " (give the folder that holds the runs, default out/)\n";
        return kExitBadInput;
    }
    int skipped = 0;
    std::vector<CaseRun> runs = find_runs(root, skipped);
    if (runs.empty()) {
        if (skipped > 0)
            std::cerr << "surge report: " << root.string() << ": none of its " << skipped
                      << " summary.json files is readable (see above)\n";
        else
            std::cerr << "surge report: " << root.string()
                      << ": no <case>/summary.json found (run `surge run CASE` first)\n";
        return kExitBadInput;
    }
    const fs::path out(a.out);
    // Inside a run's folder (or a run's folder itself), the report's pages, pictures and
    // folders would go among that run's outputs, where the next run there removes them.
    {
        std::error_code ec;
        const fs::path out_abs = fs::weakly_canonical(fs::absolute(out, ec), ec);
        for (const auto& r : runs) {
            const fs::path run_abs = fs::weakly_canonical(fs::absolute(r.dir, ec), ec);
            const auto [end, _] =
                std::mismatch(run_abs.begin(), run_abs.end(), out_abs.begin(), out_abs.end());
            if (end == run_abs.end()) {
                std::cerr << "surge report: --out " << out.string() << " is inside the run folder "
                          << r.dir.string()
                          << ": the report would go among that run's outputs; give a folder "
                             "of its own (default report/)\n";
                return kExitBadInput;
            }
        }
    }
    // A run's, a study's or a case's folder as --out: the pages would mix with its files; and
    // a run, a re-render or a study writing into it now.
    if (const std::string holds = folder_holds(out);
        holds == "a run" || holds == "a study's results" || holds == "a case") {
        std::cerr << "surge report: " << out.string() << ": holds " << holds
                  << ", and the report's pages would mix with its files: give a folder of its "
                     "own (default report/)\n";
        return kExitBadInput;
    }
    if (folder_being_written(out)) {
        std::cerr << "surge report: " << out.string()
                  << ": another surge is writing into this folder now; wait for it to end, or "
                     "give another --out\n";
        return kExitBadInput;
    }
    // A run's folder under --out (`surge report out --out out`) would get the pictures of the
    // run of the same label written into it: another run's over its own, or the run's own
    // beside them (and the load plot drawn for a run made without rendering among its outputs).
    for (const auto& r : runs) {
        std::error_code ec;
        const fs::path target = out / r.label;
        if (!fs::is_regular_file(target / "summary.json", ec)) continue;
        std::cerr << "surge report: " << out.string() << ": " << target.string()
                  << (fs::equivalent(target, r.dir, ec)
                          ? " is the run's own folder; the report would write its pictures "
                            "among the run's outputs: give a folder of its own (default "
                            "report/)\n"
                          : " holds another run (its summary.json); the report would write " +
                                r.dir.string() +
                                "'s pictures over that run's: give another "
                                "--out\n");
        return kExitBadInput;
    }
    // The report's two pages replace what has their names there: refused when that is not an
    // earlier report's (a case folder's README.md, a page of the user's).
    bool earlier_report = false;  // --out holds a report's page: its other files are a report's
    for (const auto& [page, mark] : {std::pair{"README.md", "# surge report"},
                                     std::pair{"index.html", "<title>surge report</title>"}}) {
        std::error_code ec;
        const fs::path p = out / page;
        if (!fs::exists(fs::symlink_status(p, ec))) continue;
        std::string head;
        if (fs::is_regular_file(p, ec)) head = read_file(p).substr(0, 4096);
        if (head.find(mark) == std::string::npos) {
            std::cerr << "surge report: " << p.string()
                      << ": not written by surge report, and the report would replace it: "
                         "move it, or give another --out\n";
            return kExitBadInput;
        }
        earlier_report = true;
    }
    // Without an earlier report there, what has the name of one of the report's files (loads.png,
    // a run's pictures or preview in <label>/) is the user's, which the report would replace:
    // refused, before anything is written. An earlier report's own are replaced.
    if (!earlier_report)
        for (const fs::path& p : report_file_names(out, runs)) {
            std::error_code ec;
            if (!fs::exists(fs::symlink_status(p, ec))) continue;
            std::cerr << "surge report: " << p.string()
                      << ": has the name of a report's file, but no earlier surge report is in "
                      << out.string()
                      << " (no README.md or index.html it wrote), and the report would "
                         "replace it: move it, or give another --out\n";
            return kExitBadInput;
        }
    if (const std::string err = prepare_out_dir(out); !err.empty()) {
        std::cerr << "surge report: " << err << "\n";
        return kExitBadInput;
    }
    if (earlier_report) remove_stale_run_folders(out, runs);
    const Columns cols = columns(runs);
    bool preview_failed = false;
    try {
        // A run made without rendering has no load.png: the report draws it from load.csv, as
        // the run's renderer would have (the same options, from the parameters summary.json
        // recorded), beside README.md. One drawn by an earlier report is replaced or removed.
        for (auto& r : runs) {
            const fs::path to = out / r.label / "load.png";
            if (fs::is_regular_file(r.dir / "load.png")) continue;  // the run's own, copied below
            std::error_code ec;
            fs::remove(to, ec);
            if (!fs::is_regular_file(r.dir / "load.csv")) continue;
            r.drawn_load = draw_load_plot(r, to);
        }
        // README.md's images, beside it (index.html embeds its own).
        for (const auto& r : runs)
            for (const char* img : kImages)
                if (const std::string bad =
                        fs::is_regular_file(r.dir / img) ? png_damage(r.dir / img) : "";
                    !bad.empty()) {
                    std::cerr << "surge report: " << bad << ", left out\n";
                    std::error_code ec;
                    fs::remove(out / r.label / img, ec);  // an earlier report's copy
                } else if (fs::is_regular_file(r.dir / img)) {
                    fs::create_directories(out / r.label);
                    const fs::path to = out / r.label / img;
                    sim::write_file_atomic(to.string(), read_file(r.dir / img));
                } else if (!(r.drawn_load && std::string(img) == "load.png")) {
                    // The run has none now (made again without rendering): an earlier
                    // report's copy would be a picture of another run.
                    std::error_code ec;
                    fs::remove(out / r.label / img, ec);
                }
        // The previews: a run with a video and PNG frames gets one; one already there from an
        // earlier report of the same run is replaced, and with --no-previews removed, so the
        // pages never link a preview of another run.
        // A preview that fails (a damaged frame) is said, the run's own video linked instead,
        // and the report finished; the exit code then says an output failed.
        for (auto& r : runs) {
            const fs::path pv = preview_path(out, r);
            std::error_code ec;
            fs::remove(pv, ec);
            // An earlier report's preview of another case in this run's folder (the run folder
            // now holds a run of another case): the report writes previews only, so it goes.
            if (earlier_report && fs::is_directory(out / r.label, ec))
                for (const auto& e : fs::directory_iterator(out / r.label, ec))
                    if (e.path().filename().string().ends_with("_preview.mp4") &&
                        e.is_regular_file(ec) && !e.is_symlink(ec))
                        fs::remove(e.path(), ec);
            if (!a.previews || find_video(r).empty()) continue;
            try {
                r.preview = write_preview(r, pv);
            } catch (const std::exception& e) {
                std::cerr << "surge report: " << r.label << ": no preview video: " << e.what()
                          << "\n";
                preview_failed = true;
            }
        }
        const bool overlay = write_overlay(runs, out / kOverlay);
        sim::write_file_atomic((out / "index.html").string(),
                               html_report(runs, cols, root, out, overlay));
        sim::write_file_atomic((out / "README.md").string(),
                               markdown_report(runs, cols, root, out, overlay));
    } catch (const std::exception& e) {
        std::cerr << "surge report: " << e.what() << "\n";
        return kExitOutputFailed;
    }
    std::cerr << "surge report: " << runs.size() << " run(s) -> " << (out / "index.html").string()
              << ", " << (out / "README.md").string() << "\n";
    return preview_failed ? kExitOutputFailed : kExitOk;
}

void add_report_command(CLI::App& app, int& exit_code) {
    auto args = std::make_shared<ReportArgs>();
    auto* cmd = app.add_subcommand(
        "report", "Write index.html and README.md comparing every run with the paper");
    cmd->add_option("run_root", args->run_root, "Folder holding <case>/summary.json (default out)");
    cmd->add_option("--out", args->out, "Output directory (default report)")->check(folder_path());
    cmd->add_flag_callback(
        "--no-previews", [args] { args->previews = false; },
        "Do not write the half-size preview videos (DIR/<case>/<case>_preview.mp4); "
        "link the runs' own videos only");
    cmd->callback([args, &exit_code] { exit_code = write_report(*args); });
}

}  // namespace surge::cli
