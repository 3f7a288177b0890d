// `surge bench STUDY.toml`: a parameter study. Every case of the study runs once per point of
// its grid (the full cartesian product of the grid's value lists, each applied like --set),
// without sinks, so the wall time is the solver's and not the renderer's. Each run is then
// measured against its case's reference (cli/bench_reference.hpp) and the study is summed up
// in results.csv, results.md and pareto.png (wall time vs |error|).
//
// The study file:
//   name = "default"                       # optional; default out dir is out/bench/<name>
//   cases = ["cases/dam_break"]            # relative to the study file, a folder above it
//   [grid]                                 #   (so the project root works), or the cwd
//   "particles.l0" = [0.0017859375, 0.00127]
//   [[group]]                              # optional: cases with a grid of their own; the
//   cases = ["cases/hydrostatic"]          #   top-level [grid] applies too, the group's keys
//   grid = { "time.end" = [1.0] }          #   override it
//   spread_over = "bodies.seed"            # optional, a grid key: results.md adds the mean,
//                                          #   spread and range of the load figures over its
//                                          #   values (an ensemble of deposits, say)
//
// Everything (study, case paths, grid keys, every case with every grid point) is checked
// before the first run, so a typo costs no simulation. A run that goes unstable is a result,
// recorded as such, not a failure of the study. With --jobs N the runs go N at a time, each as
// a child `surge run --no-render` process writing into its folder under runs/.
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <time.h>
#include <toml++/toml.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <variant>

#include "cli/bench_reference.hpp"
#include "cli/cli_util.hpp"
#include "cli/commands.hpp"
#include "cli/pareto_plot.hpp"
#include "sim/case_file.hpp"
#include "sim/paper_orderings.hpp"
#include "sim/run.hpp"
#include "sim/toml_error.hpp"

namespace fs = std::filesystem;

namespace surge::cli {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kCsvDigits = 9;             // significant digits of results.csv's figures
constexpr std::size_t kMaxRuns = 100000;  // a study larger is a mistake (days of runs)

class StudyError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// An ordered grid: (parameter key, its values as --set text).
using Grid = std::vector<std::pair<std::string, std::vector<std::string>>>;

struct Group {
    std::vector<fs::path> cases;
    Grid grid;
};

struct Study {
    std::string name;
    std::string description;  // under results.md's title
    fs::path file;
    std::vector<Group> groups;
    std::vector<std::string> grid_keys;  // every grid key of the study, in first-seen order
    std::string spread_over;             // a grid key, or ""
    std::map<std::string, std::string> grid_where;  // grid key -> "FILE:LINE" of its values
};

struct PlannedRun {
    std::string name;  // <case>-<k>, its folder under runs/
    fs::path case_path;
    sim::Case c;
    std::vector<std::string> sets;
    std::map<std::string, std::string> grid_values;
};

struct Row {
    const PlannedRun* run = nullptr;
    std::string status;  // completed, unstable, error
    std::string note;
    double particles = kNaN, steps = kNaN, simulated_s = kNaN, wall_s = kNaN;
    double particle_steps_per_s = kNaN, ppe_iterations_mean = kNaN;
    double active = kNaN;                  // particles in the grid at the last step
    double step_wall_s = kNaN;             // wall time less a deposit settled for the run
    std::map<std::string, double> stage_ms;  // solver stage -> ms per step
    std::map<std::string, double> load;      // load figures (kLoadColumns) where the case has them
    std::string error_name;
    double error = kNaN;
    bool pareto = false;
};

// A completed run's finite error against a reference: a point of pareto.png and its front.
bool has_error(const Row& r) {
    return r.status == "completed" && !r.error_name.empty() && std::isfinite(r.error);
}

std::string where(const Study& s, const toml::node& n) {
    std::ostringstream os;
    os << s.file.string();
    if (n.source().begin.line) os << ":" << n.source().begin.line;
    return os.str();
}

// A grid value as --set text: reals in their shortest exact form, so "1e-08" reads back as
// the same double the study file holds. The value must have the parameter's TOML type, as in
// a case file (an integer is taken for a real): the text alone would let "1" pass for true
// or "0.1" (a string) for a number.
std::string value_text(const Study& s, const toml::node& n, const sim::ParamSpec& spec) {
    auto fail = [&](const std::string& what) {
        return StudyError(where(s, n) + ": grid: " + spec.key + ": expected " + what);
    };
    switch (spec.type) {
        case sim::ParamType::Real:
            if (auto v = n.value_exact<double>()) {
                if (const std::string lit = *v == 0.0 ? sim::literal_underflows(n) : "";
                    !lit.empty())
                    throw fail(
                        "numbers a double can hold (about 2.2e-308 to 1.8e308 in "
                        "magnitude, or 0); " +
                        lit + " rounds to 0");
                return shortest(*v);
            }
            if (auto v = n.value_exact<std::int64_t>()) return std::to_string(*v);
            throw fail("numbers" + (spec.unit.empty() ? std::string() : " [" + spec.unit + "]"));
        case sim::ParamType::Int:
            if (auto v = n.value_exact<std::int64_t>()) return std::to_string(*v);
            throw fail("integers");
        case sim::ParamType::Bool:
            if (auto v = n.value_exact<bool>()) return *v ? "true" : "false";
            throw fail("true or false");
        case sim::ParamType::String:
            if (auto v = n.value_exact<std::string>()) return *v;
            throw fail("strings");
    }
    throw fail("values of the parameter's type");
}

fs::path resolve_case(const Study& s, const toml::node& n) {
    const auto text = n.value_exact<std::string>();
    if (!text) throw StudyError(where(s, n) + ": cases: expected path strings");
    if (text->empty())
        throw StudyError(where(s, n) + ": cases: an empty path: expected a case folder or its "
                                       "case.toml (e.g. \"cases/dam_break\")");
    const fs::path p(*text);
    if (p.is_absolute()) {
        if (fs::exists(p)) return p;
    } else {
        // The study's folder and every folder above it, so both "../dam_break" and
        // "cases/dam_break" (from the project root) work for a study in cases/bench/; then
        // the working directory.
        fs::path d = fs::absolute(s.file).parent_path();
        for (;;) {
            if (fs::exists(d / p)) return fs::proximate((d / p).lexically_normal());
            if (d == d.parent_path()) break;
            d = d.parent_path();
        }
        if (fs::exists(p)) return p;
    }
    throw StudyError(where(s, n) + ": case '" + *text +
                     "' not found (looked next to the study file, in every folder above it "
                     "and in the working directory)");
}

Grid parse_grid(Study& s, const toml::node& node) {
    const toml::table* t = node.as_table();
    if (!t) throw StudyError(where(s, node) + ": grid: expected a table of key = [values]");
    if (t->empty())
        throw StudyError(where(s, node) +
                         ": grid: no keys (expected key = [values]; leave the "
                         "grid out to run the cases as they are)");
    // In the file's order (toml++ keeps a table sorted by key): the first key varies slowest.
    std::vector<std::pair<std::string, const toml::node*>> entries;
    for (auto&& [k, v] : *t) entries.emplace_back(std::string(k.str()), &v);
    std::stable_sort(entries.begin(), entries.end(), [](const auto& a, const auto& b) {
        const auto &pa = a.second->source().begin, &pb = b.second->source().begin;
        return pa.line != pb.line ? pa.line < pb.line : pa.column < pb.column;
    });
    Grid grid;
    for (const auto& [key, entry] : entries) {
        const toml::node& v = *entry;
        const sim::ParamSpec* spec = sim::find_scalar_param(key);
        if (!spec && v.is_table()) {  // particles.l0 = [...] unquoted: TOML's nested tables
            const toml::table& inner = *v.as_table();
            const std::string name =
                inner.empty() ? "name" : std::string(inner.begin()->first.str());
            throw StudyError(where(s, v) + ": grid: '" + key +
                             "' is a table: write a parameter's dotted key in quotes, e.g. \"" +
                             key + "." + name + "\" = [values]");
        }
        if (!spec) throw StudyError(where(s, v) + ": grid: " + sim::unknown_parameter(key));
        // A study's runs render nothing (surge run --no-render): a grid over a picture's
        // setting would make runs that differ in nothing.
        if (key.rfind("render.", 0) == 0)
            throw StudyError(where(s, v) + ": grid: '" + key +
                             "': a study's runs render no pictures (--no-render), so its values "
                             "would give the same runs; expected a key of the simulation");
        std::vector<std::string> values;
        if (const toml::array* a = v.as_array()) {
            for (const auto& el : *a) values.push_back(value_text(s, el, *spec));
        } else {
            values.push_back(value_text(s, v, *spec));  // a single value is a grid of one
        }
        if (values.empty()) throw StudyError(where(s, v) + ": grid: '" + key + "' has no values");
        for (std::size_t i = 0; i < values.size(); ++i)
            for (std::size_t j = 0; j < i; ++j)
                if (values[i] == values[j])  // the same run twice, taken for two
                    throw StudyError(where(s, v) + ": grid: '" + key + "' lists " + values[i] +
                                     " twice: expected each value once");
        grid.emplace_back(key, std::move(values));
        s.grid_where[key] = where(s, v);
        if (std::find(s.grid_keys.begin(), s.grid_keys.end(), key) == s.grid_keys.end())
            s.grid_keys.push_back(key);
    }
    return grid;
}

// The group's own keys replace the shared grid's.
Grid merge(const Grid& base, const Grid& own) {
    Grid out;
    for (const auto& e : base) {
        bool overridden = false;
        for (const auto& o : own) overridden = overridden || o.first == e.first;
        if (!overridden) out.push_back(e);
    }
    out.insert(out.end(), own.begin(), own.end());
    return out;
}

std::vector<fs::path> parse_cases(const Study& s, const toml::node& node) {
    const toml::array* a = node.as_array();
    if (!a || a->empty())
        throw StudyError(where(s, node) + ": cases: expected a non-empty list of case paths");
    std::vector<fs::path> out;
    for (const auto& el : *a) {
        const fs::path p = resolve_case(s, el);
        std::error_code ec;
        auto file = [&](const fs::path& c) {
            return fs::is_directory(c, ec) ? c / "case.toml" : c;
        };
        for (const auto& q : out)
            if (fs::equivalent(file(p), file(q), ec))
                throw StudyError(where(s, el) + ": cases: " + p.string() +
                                 " listed twice: expected each case once");
        out.push_back(p);
    }
    return out;
}

Study parse_study(const std::string& path) {
    Study s;
    s.file = path;
    std::error_code ec;
    if (fs::is_directory(s.file, ec))
        throw StudyError(path + ": a folder: expected a study file (e.g. cases/bench/quick.toml)");
    if (!fs::is_regular_file(s.file, ec)) {
        if (ec && ec != std::errc::no_such_file_or_directory)
            throw StudyError(path + ": cannot read the study file: " + ec.message());
        throw StudyError(path + (fs::exists(fs::symlink_status(s.file, ec))
                                     ? ": not a regular file (a device, a pipe?): expected a "
                                       "study file (TOML)"
                                     : ": no such study file"));
    }
    if (std::string err = sim::overlong_toml_line(path); !err.empty()) throw StudyError(err);
    toml::table tbl;
    try {
        tbl = toml::parse_file(path);
    } catch (const toml::parse_error& e) {
        throw StudyError(sim::toml_syntax_error(path, e));
    }
    for (auto&& [k, v] : tbl) {
        const std::string key(k.str());
        if (key != "name" && key != "description" && key != "cases" && key != "grid" &&
            key != "group" && key != "spread_over")
            throw StudyError(
                where(s, v) + ": unknown key '" + key +
                "' (expected name, description, cases, grid, [[group]], spread_over)" +
                // A case file given for the study: its keys are a case's.
                (tbl.contains("extends") || tbl.contains("particles") || tbl.contains("flume") ||
                         tbl.contains("fluid_block") || tbl.contains("case")
                     ? "; this looks like a case file: `surge run` runs a case, `surge bench` "
                       "takes a study (cases/bench/*.toml) that lists cases"
                     : ""));
    }
    s.name = s.file.stem().string();
    if (const toml::node* n = tbl.get("name")) {
        const auto name = n->value<std::string>();
        // It names the output folder out/bench/<name>.
        if (!name || name->empty() || name->find('/') != std::string::npos || *name == "." ||
            *name == "..")
            throw StudyError(where(s, *n) + ": name: expected a plain name for the output "
                                            "folder (a string, no '/')");
        if (name->find_first_not_of(" \t") == std::string::npos)
            throw StudyError(where(s, *n) +
                             ": name: expected a name for the output folder, "
                             "not blanks");
        if (sim::has_control_char(*name))
            throw StudyError(where(s, *n) +
                             ": name: holds a control character (a NUL, a tab, a newline, ...); "
                             "expected a plain name for the output folder");
        // It names out/bench/<name>/ and its staging folder beside it, as case.name does.
        if (name->size() > sim::kMaxNameBytes)
            throw StudyError(where(s, *n) + ": name: " + std::to_string(name->size()) +
                             " bytes long; expected at most " + std::to_string(sim::kMaxNameBytes) +
                             " (it names the output folder)");
        s.name = *name;
    }
    if (const toml::node* n = tbl.get("description")) {
        const auto d = n->value_exact<std::string>();
        if (!d) throw StudyError(where(s, *n) + ": description: expected a string");
        s.description = *d;
    }
    Grid shared;
    if (const toml::node* g = tbl.get("grid")) shared = parse_grid(s, *g);
    if (const toml::node* c = tbl.get("cases")) s.groups.push_back({parse_cases(s, *c), shared});
    if (const toml::node* groups = tbl.get("group")) {
        const toml::array* a = groups->as_array();
        if (!a || !a->is_array_of_tables())
            throw StudyError(where(s, *groups) + ": group: expected [[group]] tables");
        for (const auto& el : *a) {
            const toml::table& gt = *el.as_table();
            for (auto&& [k, v] : gt) {
                const std::string key(k.str());
                if (key != "cases" && key != "grid")
                    throw StudyError(where(s, v) + ": [[group]]: unknown key '" + key +
                                     "' (expected cases, grid)");
            }
            const toml::node* c = gt.get("cases");
            if (!c) throw StudyError(where(s, el) + ": [[group]]: needs cases = [...]");
            Grid own;
            if (const toml::node* g = gt.get("grid")) own = parse_grid(s, *g);
            s.groups.push_back({parse_cases(s, *c), merge(shared, own)});
        }
    }
    if (s.groups.empty())
        throw StudyError(path + ": the study has no cases (cases = [...] or [[group]])");
    if (const toml::node* so = tbl.get("spread_over")) {
        const auto key = so->value_exact<std::string>();
        if (!key || std::find(s.grid_keys.begin(), s.grid_keys.end(), *key) == s.grid_keys.end())
            throw StudyError(where(s, *so) + ": spread_over: expected one of the study's grid "
                             "keys (a parameter the grid varies)");
        s.spread_over = *key;
    }
    return s;
}

// Every case at every grid point, loaded and validated now so a bad value stops the study
// before its first run. The first grid key varies slowest.
std::vector<PlannedRun> plan(const Study& s) {
    std::vector<PlannedRun> runs;
    std::map<std::string, int> per_case;
    for (const Group& g : s.groups) {
        std::size_t points = 1;
        for (const auto& e : g.grid) {
            points *= e.second.size();
            if (points * g.cases.size() + runs.size() > kMaxRuns)
                throw StudyError(s.file.string() + ": the grid makes more than " +
                                 std::to_string(kMaxRuns) +
                                 " runs (the product of its value lists' lengths, per case)");
        }
        for (const fs::path& case_path : g.cases) {
            for (std::size_t p = 0; p < points; ++p) {
                PlannedRun r;
                r.case_path = case_path;
                std::size_t rest = p;
                for (std::size_t k = g.grid.size(); k-- > 0;) {
                    const auto& [key, values] = g.grid[k];
                    const std::string& v = values[rest % values.size()];
                    rest /= values.size();
                    r.grid_values[key] = v;
                }
                for (const auto& e : g.grid)
                    r.sets.push_back(e.first + "=" + r.grid_values[e.first]);
                try {
                    r.c = sim::load_case(case_path.string(), r.sets);
                } catch (const sim::CaseError& e) {
                    // The grid's values reach the case as --set overrides: a message about one
                    // names the study's line of that key, not "--set".
                    std::string what = e.what();
                    std::string at = s.file.string() + ": " + case_path.string();
                    if (what.rfind("--set: ", 0) == 0) {
                        what = what.substr(7);
                        for (const auto& [key, values] : g.grid)
                            if (what.rfind(key + " ", 0) == 0 || what.rfind(key + ":", 0) == 0) {
                                const auto w = s.grid_where.find(key);
                                at = (w != s.grid_where.end() ? w->second : s.file.string()) +
                                     ": grid: " + case_path.string();
                            }
                    }
                    throw StudyError(at + ": " + what);
                }
                r.name = r.c.name + "-" + std::to_string(per_case[r.c.name]++);
                runs.push_back(std::move(r));
            }
        }
    }
    // The runs, the rows and the spread tables go by the case's name: two case files of one
    // name (a variant in another folder that kept the name) would be merged into one case.
    std::map<std::string, fs::path> file_of;  // case name -> its case file
    for (const PlannedRun& r : runs) {
        const fs::path f = fs::path(r.c.file);
        const auto [at, fresh] = file_of.emplace(r.c.name, f);
        std::error_code ec;
        if (!fresh && !fs::equivalent(at->second, f, ec))
            throw StudyError(
                s.file.string() + ": cases: " + at->second.string() + " and " + f.string() +
                " are both named '" + r.c.name +
                "' (case.name, or the folder's name): expected a name for each case "
                "(set case.name in one), as the runs, rows and spread tables go by it");
    }
    // A grid over the bodies' settings (bodies.*, dem.*, floor.*) for a case with
    // no bodies makes runs that differ in nothing (bodies.seed over the still tank: 2,000 equal
    // runs): said once per case and key, as the same grid may serve cases with bodies too.
    std::set<std::string> told;
    for (const PlannedRun& r : runs) {
        if (!r.c.bodies.empty() || r.c.params.integer("bodies.count") > 0) continue;
        for (const auto& [key, value] : r.grid_values)
            for (const char* prefix : {"bodies.", "dem.", "floor."})  // (deposit.settle: the gate)
                if (key.rfind(prefix, 0) == 0 && key != "bodies.count" &&
                    told.insert(r.c.name + "\n" + key).second)
                    std::cerr << "surge bench: " << s.file.string() << ": grid: " << key
                              << " changes nothing in " << r.c.name
                              << ", which has no bodies: its runs differ only in their wall time\n";
    }
    // Two runs of one case with every parameter the same (a [[group]] given twice) give the
    // same results but for their wall time: said, as that is seldom what was meant.
    std::map<std::string, std::string> seen;  // the case and its parameters -> the run
    for (const PlannedRun& r : runs) {
        std::error_code ec;
        std::string key = fs::weakly_canonical(fs::absolute(r.case_path, ec), ec).string();
        for (const auto& [k, v] : r.c.params.values()) key += "\n" + k + "=" + sim::format_value(v);
        const auto [at, fresh] = seen.emplace(key, r.name);
        if (!fresh)
            std::cerr << "surge bench: " << s.file.string() << ": runs " << at->second << " and "
                      << r.name
                      << " have the same case and parameters (a [[group]] given twice?): the "
                         "same results but for the wall time\n";
    }
    return runs;
}

std::string param_text(const sim::Case& c, const std::string& key) {
    const auto& values = c.params.values();
    const auto it = values.find(key);
    if (it == values.end()) return "";
    return std::visit(
        [](const auto& x) -> std::string {
            using T = std::decay_t<decltype(x)>;
            if constexpr (std::is_same_v<T, double>)
                return shortest(x);
            else if constexpr (std::is_same_v<T, bool>)
                return x ? "true" : "false";
            else if constexpr (std::is_same_v<T, std::string>)
                return x;
            else
                return std::to_string(x);
        },
        it->second);
}

// The value a run used: what the grid set, else the case's own (so a column shared by two
// groups is filled for both).
std::string grid_cell(const PlannedRun& r, const std::string& key) {
    const auto it = r.grid_values.find(key);
    return it != r.grid_values.end() ? it->second : param_text(r.c, key);
}

std::string num(double v, int digits = 6) { return std::isfinite(v) ? sig(v, digits) : ""; }

std::string csv_cell(const std::string& s) {
    if (s.find_first_of(",\"\n") == std::string::npos) return s;
    std::string q = "\"";
    for (char ch : s) q += ch == '"' ? std::string("\"\"") : std::string(1, ch == '\n' ? ' ' : ch);
    return q + "\"";
}

// Solver stages whose time per step goes into the table (summary.json "stages_s"): where the
// time goes, and what a skipped stage saved.
const char* const kStageColumns[] = {"neighbours", "explicit", "pnd", "ppe", "gradient", "dem"};

// Load figures from summary.json ("load" and, for cases with bodies, "surge"): the paper's
// comparison, so a study over deposits or contact parameters can be read without the runs.
struct LoadColumn {
    const char* column;
    const char* section;
    const char* key;
};
const LoadColumn kLoadColumns[] = {{"impact_s", "load", "impact_time_s"},
                                   {"peak_N", "load", "peak_load_N"},
                                   {"peak_after_impact_s", "load", "peak_time_after_impact_s"},
                                   {"final_N", "load", "final_load_N"},
                                   {"rise_s", "load", "rise_time_s"},
                                   {"front_body_share", "surge", "front_body_share"},
                                   {"front_depth_m", "surge", "front_depth_m"},
                                   {"bodies_on_bed_share", "surge", "bodies_on_bed_share"}};

std::vector<std::string> header(const Study& s) {
    std::vector<std::string> h = {"run", "case"};
    h.insert(h.end(), s.grid_keys.begin(), s.grid_keys.end());
    for (const char* c : {"particles", "active_particles", "steps", "simulated_time_s",
                          "wall_time_s", "ms_per_step", "particle_steps_per_second",
                          "ppe_iterations_mean"})
        h.emplace_back(c);
    for (const char* st : kStageColumns) h.push_back(std::string("ms_") + st);
    for (const auto& lc : kLoadColumns) h.emplace_back(lc.column);
    for (const char* c : {"error_name", "error", "status", "pareto_front", "note"}) h.emplace_back(c);
    return h;
}

std::vector<std::string> cells(const Study& s, const Row& r, int digits) {
    std::vector<std::string> v = {r.run->name, r.run->c.name};
    for (const auto& k : s.grid_keys) v.push_back(grid_cell(*r.run, k));
    v.push_back(num(r.particles, 12));
    v.push_back(num(r.active, 12));
    v.push_back(num(r.steps, 12));
    v.push_back(num(r.simulated_s, digits));
    v.push_back(num(r.wall_s, digits));
    v.push_back(num(r.steps > 0 ? 1000.0 * r.step_wall_s / r.steps : kNaN, digits));
    v.push_back(num(r.particle_steps_per_s, digits));
    v.push_back(num(r.ppe_iterations_mean, digits));
    for (const char* st : kStageColumns) {
        const auto it = r.stage_ms.find(st);
        v.push_back(num(it == r.stage_ms.end() ? kNaN : it->second, digits));
    }
    for (const auto& lc : kLoadColumns) {
        const auto it = r.load.find(lc.column);
        double x = it == r.load.end() ? kNaN : it->second;
        // summary.json's -1: the flow never reached the wall, so there is no such time.
        if (x < 0 && std::string(lc.column) != "peak_N" && std::string(lc.column) != "final_N")
            x = kNaN;
        v.push_back(num(x, digits));
    }
    v.push_back(r.error_name);
    v.push_back(num(r.error, digits));
    v.push_back(r.status);
    v.push_back(r.pareto ? "yes" : "");
    v.push_back(r.note);
    return v;
}

// The series of each row with an error ("" for the others): runs are compared (the front,
// the plot's lines) only with runs of the same case and measure over the same simulated time,
// as an error taken over a shorter run covers fewer reference points (the dam break's front)
// or another window (the hydrostatic mean over the run's second half).
std::vector<std::string> error_series(const std::vector<Row>& rows) {
    auto base = [](const Row& r) { return r.run->c.name + ": " + r.error_name; };
    std::map<std::string, std::set<std::string>> spans;
    for (const Row& r : rows)
        if (has_error(r)) spans[base(r)].insert(sig(r.simulated_s, kCsvDigits));
    std::vector<std::string> out(rows.size());
    for (std::size_t i = 0; i < rows.size(); ++i) {
        const Row& r = rows[i];
        if (!has_error(r)) continue;
        out[i] = base(r);
        if (spans[out[i]].size() > 1) out[i] += " (" + sig(r.simulated_s, 4) + " s run)";
    }
    return out;
}

// A figure as results.csv writes it, so that the front agrees with the file's numbers.
double as_written(double v) { return std::stod(sig(v, kCsvDigits)); }

void mark_front(std::vector<Row>& rows) {
    std::vector<ParetoPoint> pts;
    std::vector<std::size_t> index;
    const std::vector<std::string> series = error_series(rows);
    for (std::size_t i = 0; i < rows.size(); ++i) {
        const Row& r = rows[i];
        if (!has_error(r)) continue;
        pts.push_back({series[i], as_written(r.wall_s), as_written(std::abs(r.error)), false});
        index.push_back(i);
    }
    mark_pareto_front(pts);
    for (std::size_t k = 0; k < pts.size(); ++k) rows[index[k]].pareto = pts[k].on_front;
}

// ", k = v" for each of `keys`, with the run's value of each: a point of those grid keys.
std::string grid_point(const PlannedRun& run, const std::vector<std::string>& keys) {
    std::string label;
    for (const auto& k : keys) label += ", " + k + " = " + grid_cell(run, k);
    return label;
}

// Mean, standard deviation and range of each load figure over the values of `spread_over`,
// for each case and each point of the other grid keys; completed runs only.
void write_spread(const Study& s, const std::vector<Row>& rows, std::ostringstream& md) {
    std::vector<std::string> others;
    for (const auto& k : s.grid_keys)
        if (k != s.spread_over) others.push_back(k);
    std::vector<std::pair<std::string, std::vector<const Row*>>> groups;  // in first-seen order
    for (std::size_t i = 0; i < rows.size(); ++i) {
        const Row& r = rows[i];
        if (i > 0 && rows[i - 1].run == r.run) continue;  // one row per run, not per measure
        if (r.status != "completed" || r.load.empty()) continue;
        const std::string label = r.run->c.name + grid_point(*r.run, others);
        auto it = std::find_if(groups.begin(), groups.end(),
                               [&](const auto& g) { return g.first == label; });
        if (it == groups.end()) it = groups.insert(groups.end(), {label, {}});
        it->second.push_back(&r);
    }
    md << "\n## Spread over " << s.spread_over << "\n\n"
       << "Each cell: mean +- standard deviation (min - max) over the completed runs (a run "
          "whose flow never reached the wall counts in final_N only).\n\n"
       << "| case | runs |";
    for (const auto& lc : kLoadColumns) md << " " << lc.column << " |";
    md << "\n|---|---|";
    for (std::size_t k = 0; k < std::size(kLoadColumns); ++k) md << "---|";
    md << "\n";
    for (const auto& [label, members] : groups) {
        md << "| " << md_cell(label) << " | " << members.size() << " |";
        for (const auto& lc : kLoadColumns) {
            std::vector<double> v;
            for (const Row* r : members) {
                const auto it = r->load.find(lc.column);
                // A run whose flow never reached the wall has impact -1 and no peak or rise.
                const auto imp = r->load.find("impact_s");
                const bool reached = imp == r->load.end() || imp->second >= 0;
                if (!reached && std::string(lc.column) != "final_N") continue;
                if (it != r->load.end() && std::isfinite(it->second)) v.push_back(it->second);
            }
            if (v.empty()) {
                md << " |";
                continue;
            }
            double mean = 0;
            for (double x : v) mean += x;
            mean /= static_cast<double>(v.size());
            double var = 0;
            for (double x : v) var += (x - mean) * (x - mean);
            double sd = v.size() > 1 ? std::sqrt(var / static_cast<double>(v.size() - 1)) : 0;
            if (sd <= 1e-12 * std::abs(mean)) sd = 0;  // equal values: no rounding residue
            const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
            md << " " << sig(mean, 3) << " +- " << sig(sd, 2) << " (" << sig(*lo, 3) << " - "
               << sig(*hi, 3) << ") |";
        }
        md << "\n";
    }
}

// One table of the paper's orderings, judged on each value of `spread_over` among the runs of
// one point of the other varying grid keys (`point`, "" when there are none); nothing when
// those runs hold no paper debris case.
void write_orderings_table(const Study& s, const std::vector<const Row*>& runs,
                           const std::string& point, std::ostringstream& md) {
    std::vector<std::string> values;  // in first-seen order
    std::map<std::string, std::map<std::string, sim::OrderingFigures>> by_value;
    bool any = false;
    for (const Row* r : runs) {
        const std::string v = grid_cell(*r->run, s.spread_over);
        if (std::find(values.begin(), values.end(), v) == values.end()) values.push_back(v);
        if (r->status != "completed" || r->load.empty()) continue;
        auto at = [&](const char* column) {
            const auto it = r->load.find(column);
            return it == r->load.end() ? kNaN : it->second;
        };
        by_value[v][r->run->c.name] = sim::ordering_figures(at("impact_s"), at("peak_N"),
                                                            at("rise_s"), at("front_body_share"));
        any = any || sim::is_paper_debris_case(r->run->c.name);
    }
    if (!any) return;
    std::vector<std::vector<sim::OrderingVerdict>> verdicts;
    for (const auto& v : values) verdicts.push_back(sim::paper_orderings(by_value[v]));
    md << "\n## The paper's orderings, " << s.spread_over << " by " << s.spread_over << point
       << "\n\n"
       << "Each of the paper's orderings between its debris cases judged on the completed runs "
          "of one value of "
       << s.spread_over << " at a time"
       << (point.empty() ? std::string() : ", with" + point.substr(1) + ",")
       << " as sim/paper_orderings.hpp judges them: holds, no (not reproduced), "
       << "or — (a run it needs is missing or did not complete).\n\n| the paper |";
    for (const auto& v : values) md << " " << md_cell(v) << " |";
    md << " held |\n|---|";
    for (std::size_t k = 0; k < values.size(); ++k) md << "---|";
    md << "---|\n";
    const std::size_t n = verdicts.empty() ? 0 : verdicts[0].size();
    for (std::size_t o = 0; o < n; ++o) {
        md << "| " << md_cell(verdicts[0][o].claim) << " |";
        int held = 0, judged = 0;
        for (const auto& vs : verdicts) {
            const auto& v = vs[o];
            judged += v.judged;
            held += v.judged && v.holds;
            md << " " << (!v.judged ? "—" : v.holds ? "holds" : "no") << " |";
        }
        md << " " << held << " of " << judged << " |\n";
    }
}

// For a study spread over a key (a deposit's seed, say) whose runs include the paper's debris
// cases: the paper's orderings between those cases (sim/paper_orderings.hpp), judged on each
// value's runs on their own (one deposit at a time), and how many values they hold for. A
// grid key besides it with several values (floor.mu = 1 and 3, say) gives one table per
// point of those keys, so that each value's runs in a table are one set-up of each case.
void write_orderings(const Study& s, const std::vector<Row>& rows, std::ostringstream& md) {
    if (s.spread_over.empty()) return;
    std::vector<std::string> varying;  // the other grid keys with more than one value
    for (const auto& k : s.grid_keys) {
        if (k == s.spread_over) continue;
        std::set<std::string> seen;
        for (const Row& r : rows) seen.insert(grid_cell(*r.run, k));
        if (seen.size() > 1) varying.push_back(k);
    }
    // Each point's runs, one row per run (not per measure), points in first-seen order.
    std::vector<std::pair<std::string, std::vector<const Row*>>> points;
    for (std::size_t i = 0; i < rows.size(); ++i) {
        const Row& r = rows[i];
        if (i > 0 && rows[i - 1].run == r.run) continue;
        const std::string p = grid_point(*r.run, varying);
        auto it =
            std::find_if(points.begin(), points.end(), [&](const auto& g) { return g.first == p; });
        if (it == points.end()) it = points.insert(points.end(), {p, {}});
        it->second.push_back(&r);
    }
    for (const auto& [point, runs] : points) write_orderings_table(s, runs, point, md);
}

void write_results(const Study& s, const fs::path& out, const std::vector<Row>& rows, int threads,
                   int jobs, std::size_t planned) {
    const auto h = header(s);
    std::ostringstream csv;
    for (std::size_t k = 0; k < h.size(); ++k) csv << (k ? "," : "") << csv_cell(h[k]);
    csv << "\n";
    for (const Row& r : rows) {
        const auto v = cells(s, r, kCsvDigits);
        for (std::size_t k = 0; k < v.size(); ++k) csv << (k ? "," : "") << csv_cell(v[k]);
        csv << "\n";
    }
    sim::write_file_atomic((out / "results.csv").string(), csv.str());

    std::ostringstream md;
    std::size_t done = 0;
    for (std::size_t i = 0; i < rows.size(); ++i)
        if (i == 0 || rows[i].run != rows[i - 1].run) ++done;
    md << "# Study " << s.name << "\n\n";
    if (!s.description.empty()) md << s.description << "\n\n";
    md
       << done << " of " << planned << " runs from `" << s.file.string() << "`, " << threads
       << " thread(s) each"
       << (jobs > 1 ? ", " + std::to_string(jobs) + " runs at a time" : std::string())
       << ", no rendering. One row per run and error measure; errors are against "
       << "each case's reference (relative errors signed, (ours - reference) / reference; "
       << "front_Z_rms: RMS of Z against Martin & Moyce 1952). `pareto_front`: no run of the "
       << "same case and measure is both faster and more accurate. `particles`: fluid + rigid; "
       << "`active_particles`: those in the neighbour grid at the last step, wall particles "
       << "included; impact and rise times are blank for a run whose flow never reached the "
       << "wall.\n\n";
    const bool any_error = std::any_of(rows.begin(), rows.end(),
                                       [](const Row& r) { return has_error(r); });
    if (any_error)
        md << "![wall time vs |error|](pareto.png)\n\n";
    else
        md << "No completed run of this study has a reference to measure an error against, so "
              "there is no Pareto plot.\n\n";
    for (std::size_t k = 0; k < h.size(); ++k) md << "| " << md_cell(h[k]) << " ";
    md << "|\n";
    for (std::size_t k = 0; k < h.size(); ++k) md << "|---";
    md << "|\n";
    for (const Row& r : rows) {
        for (const auto& c : cells(s, r, 4)) md << "| " << md_cell(c) << " ";
        md << "|\n";
    }
    if (!s.spread_over.empty()) {
        write_spread(s, rows, md);
        write_orderings(s, rows, md);
    }
    sim::write_file_atomic((out / "results.md").string(), md.str());
}

struct Outcome {
    std::string status;  // completed, unstable, error
    std::string note;
};

// SIGINT, SIGTERM or SIGHUP (Ctrl-C, a `kill`, a scheduler's time limit) stops the study between
// two steps of its run (StopOnSignal, cli/cli_util.hpp); with --jobs, sent to the study alone,
// it stops its child runs before it ends, instead of leaving them running on their own. What
// the study measured before is kept (bench(), the catch).

// The run's folder, empty: a failed run must not report an older one's summary, nor leave its
// files among its own; "" or what went wrong.
std::string prepare_run_dir(const fs::path& dir) {
    std::error_code ec;
    fs::remove_all(dir, ec);
    fs::create_directories(dir, ec);
    if (ec) return dir.string() + ": " + ec.message();
    return "";
}

// pareto.png of the rows so far, or none when no run has a finite error (no blank or stale
// image); "" or what went wrong.
std::string write_pareto(const Study& study, const fs::path& out, const std::vector<Row>& rows) {
    std::vector<ParetoPoint> pts;
    const std::vector<std::string> series = error_series(rows);
    std::set<const PlannedRun*> with_error, without;  // runs
    for (std::size_t i = 0; i < rows.size(); ++i)
        if (has_error(rows[i])) {
            pts.push_back({series[i], rows[i].wall_s, std::abs(rows[i].error), rows[i].pareto,
                           rows[i].run->name, rows[i].run->grid_values});
            with_error.insert(rows[i].run);
        } else {
            without.insert(rows[i].run);
        }
    int left_out = 0;
    for (const auto& r : without) left_out += with_error.count(r) == 0;
    try {
        if (pts.empty()) {
            std::error_code ec;
            fs::remove(out / "pareto.png", ec);
        } else {
            write_pareto_plot((out / "pareto.png").string(), pts, "study " + study.name, left_out);
        }
    } catch (const std::exception& e) {
        return std::string("pareto.png: ") + e.what();
    }
    return "";
}

Outcome run_in_process(const PlannedRun& p, const fs::path& dir, int threads) {
    if (std::string err = prepare_run_dir(dir); !err.empty()) return {"error", err};
    sim::RunOptions opts;
    opts.out_dir = dir.string();
    opts.threads = threads;
    opts.stop = &g_stop_signal;  // a signal to the study stops the run between two steps
    try {
        const sim::RunResult r = sim::run_case(p.c, opts, {});
        Outcome o{r.completed ? "completed" : "unstable", ""};
        if (!r.completed || !r.outputs_ok) o.note = r.message;
        return o;
    } catch (const std::exception& e) {
        return {"error", e.what()};
    }
}

// `surge run CASE --out DIR --no-render --threads T --set ...` as a child process, its stdout
// and stderr in DIR/run.log. Returns the child's pid, or -1 with `err` set.
pid_t spawn_run(const std::string& exe, const PlannedRun& p, const fs::path& dir, int threads,
                std::string& err) {
    err = prepare_run_dir(dir);
    if (!err.empty()) return -1;
    std::vector<std::string> args = {exe,          "run",          p.case_path.string(),
                                     "--out",      dir.string(),   "--no-render",
                                     "--threads",  std::to_string(threads)};
    for (const auto& set : p.sets) {
        args.emplace_back("--set");
        args.push_back(set);
    }
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    const std::string log = (dir / "run.log").string();
    posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    pid_t pid = -1;
    const int rc = posix_spawn(&pid, exe.c_str(), &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) {
        err = exe + ": cannot start: " + std::strerror(rc);
        return -1;
    }
    return pid;
}

// A finished child: its exit status as the run's outcome (kExitOk, kExitUnstable, ...), the
// last line of its log as the note when it did not complete.
Outcome child_outcome(int wstatus, const fs::path& dir) {
    Outcome o;
    const int code = WIFEXITED(wstatus) ? WEXITSTATUS(wstatus) : -1;
    o.status = code == kExitOk || code == kExitOutputFailed ? "completed"
               : code == kExitUnstable                     ? "unstable"
                                                           : "error";
    if (code != kExitOk) {
        // The run's diagnostic (an instability, a bad input, a failed output), as a run in
        // this process notes it: the first line of `surge run`'s own (not the solver's retry
        // notes, nor the note that retries happened); the lines after it say where the
        // outputs and the checkpoint went.
        constexpr std::string_view kPrefix = "surge run: ";
        std::string first, last;
        try {
            std::istringstream in(read_file(dir / "run.log"));
            for (std::string line; std::getline(in, line);) {
                if (!line.empty()) last = line;
                if (first.empty() && line.rfind(kPrefix, 0) == 0 &&
                    line.rfind("surge run: went unstable", 0) != 0)
                    first = line.substr(kPrefix.size());
            }
        } catch (const std::exception&) {
        }
        if (first.empty()) first = last;
        o.note =
            WIFEXITED(wstatus) ? first : "killed by signal " + std::to_string(WTERMSIG(wstatus));
    }
    return o;
}

// The rows of one finished run: its summary.json against the case's references.
std::vector<Row> measure(const PlannedRun& p, const fs::path& dir, const Outcome& o) {
    Row base;
    base.run = &p;
    base.status = o.status;
    base.note = o.note;
    try {
        const auto j = nlohmann::json::parse(read_file(dir / "summary.json"));
        const auto& parts = j.at("particles");
        base.particles = parts.value("fluid", 0.0) + parts.value("rigid", 0.0);
        base.steps = j.value("steps", kNaN);
        base.simulated_s = j.value("simulated_time_s", kNaN);
        base.wall_s = j.value("wall_time_s", kNaN);
        // A deposit settled for this run is not part of its steps: ms_per_step leaves it out.
        double settle_s = 0;
        if (j.contains("deposit")) settle_s = j["deposit"].value("settle_wall_time_s", 0.0);
        base.step_wall_s = base.wall_s - settle_s;
        base.particle_steps_per_s = j.value("particle_steps_per_second", kNaN);
        if (j.contains("solver")) {
            base.ppe_iterations_mean = j["solver"].value("ppe_iterations_mean", kNaN);
            base.active = j["solver"].value("active_particles_last", kNaN);
        }
        if (j.contains("stages_s") && base.steps > 0)
            for (const auto& [stage, sec] : j["stages_s"].items())
                if (sec.is_number()) base.stage_ms[stage] = 1000.0 * sec.get<double>() / base.steps;
        for (const auto& lc : kLoadColumns)
            if (j.contains(lc.section) && j[lc.section].contains(lc.key) &&
                j[lc.section][lc.key].is_number())
                base.load[lc.column] = j[lc.section][lc.key].get<double>();
        // A run rescued by stability.on_instability = reduce_dt did not run at the grid's time
        // step throughout, and its wall time holds the steps it threw away: say so.
        if (j.contains("stability") && j["stability"].is_object()) {
            const auto& st = j["stability"];
            const auto retries = st.value("retries", nlohmann::json::array());
            if (retries.is_array() && !retries.empty()) {
                std::ostringstream n;
                n << "after " << retries.size() << " retr" << (retries.size() == 1 ? "y" : "ies")
                  << " from t = " << sig(retries.front().value("restart_time_s", kNaN), 4)
                  << " s with the time step x " << sig(st.value("dt_scale", kNaN), 4)
                  << " (wall time includes the discarded steps)";
                base.note = base.note.empty() ? n.str() : n.str() + "; " + base.note;
            }
        }
    } catch (const std::exception& e) {
        if (base.note.empty()) base.note = std::string("summary.json: ") + error_text(e);
    }

    std::vector<Row> rows;
    for (const ErrorMeasure& m : reference_errors(p.c, dir.string())) {
        Row row = base;
        row.error_name = m.name;
        // An unstable run stopped early: its partial record is no measure of accuracy.
        row.error = base.status == "completed" ? m.value : kNaN;
        if (!m.note.empty()) row.note = row.note.empty() ? m.note : row.note + "; " + m.note;
        rows.push_back(row);
    }
    if (rows.empty()) rows.push_back(base);  // no reference for this case: error left empty
    return rows;
}

// Where a study is measured, inside its output folder, and where a study that was stopped puts
// what it measured when the folder holds an earlier study's results.
constexpr const char* kStudyStaging = ".study.partial";
constexpr const char* kInterruptedStudy = "interrupted-study";

// A folder of runs/ that a study put there: a run's folder (its run.log or summary.json) or a
// run's staging folder (`.<run>.partial`).
bool is_study_run(const fs::path& p) {
    std::error_code ec;
    const std::string name = p.filename().string();
    if (name.size() > 9 && name.front() == '.' && name.ends_with(".partial")) return true;
    return fs::exists(p / "run.log", ec) || fs::exists(p / "summary.json", ec);
}

// Whether `out` holds a study's results: its tables, its plot or one of its run folders.
bool has_study_results(const fs::path& out) {
    std::error_code ec;
    for (const char* n : {"results.csv", "results.md", "pareto.png"})
        if (fs::exists(out / n, ec)) return true;
    for (const auto& e : fs::directory_iterator(out / "runs", ec))
        if (is_study_run(e.path())) return true;
    return false;
}

// Removes a study's results from `out`, whole, so that no stale row, plot or run folder mixes
// with the next study's. In runs/, only what a study puts there; anything else of the user's
// stays, and so does the staging folder of a run another process is writing.
void clear_study_results(const fs::path& out) {
    std::error_code ec;
    for (const char* n : {"results.csv", "results.md", "pareto.png"}) fs::remove(out / n, ec);
    std::vector<fs::path> kept;
    for (const auto& e : fs::directory_iterator(out / "runs", ec)) {
        const fs::path p = e.path();
        const bool staging = p.filename().string().front() == '.';
        if (is_study_run(p) && !(staging && folder_in_use(p)))
            fs::remove_all(p, ec);
        else
            kept.push_back(p);
    }
    for (const auto& p : kept)
        std::cerr << "surge bench: keeping " << p.string() << " (not a run of a study)\n";
}

// Why `out` cannot take this study's results ("" when it can): a run's folder, or a file with
// the name of a result (results.csv, results.md, pareto.png, runs/<run>) that no study wrote,
// which the results would replace. Checked before the first run, so nothing of the user's is
// lost and no study ends with its results stranded in the staging folder.
std::string foreign_results(const fs::path& out, const std::vector<PlannedRun>& runs) {
    std::error_code ec;
    const std::string holds = folder_holds(out);
    if (holds == "a run")
        return out.string() +
               " holds a run (its summary.json): the study's results would mix "
               "with that run's outputs; give a folder of its own";
    if (holds == "a surge report" || holds == "a case")
        return out.string() + " holds " + holds +
               ": the study's results would mix with its files; give a folder of its own";
    // A case's reference data, too (cases/<name>/reference/...).
    if (const std::string c = case_of_reference(out); !c.empty())
        return out.string() + " is in the reference data of the case folder " + c +
               ": give a folder of its own";
    if (folder_being_written(out) && !folder_in_use(out))  // a study's own lock is said later
        return out.string() +
               ": a surge run or render is writing into this folder now; wait for it to end, or "
               "give another --out";
    const bool csv_ours = file_starts_with(out / "results.csv", "run,case");
    auto foreign = [&](const fs::path& p, const std::string& what) {
        return p.string() + ": " + what +
               ", and the study's results would replace it: move it, or give another --out";
    };
    if (fs::exists(fs::symlink_status(out / "results.csv", ec)) && !csv_ours)
        return foreign(out / "results.csv",
                       "not a study's results table (surge bench writes "
                       "it with the header run,case,...)");
    if (fs::exists(fs::symlink_status(out / "results.md", ec)) &&
        !file_starts_with(out / "results.md", "# Study "))
        return foreign(out / "results.md",
                       "not a study's results (surge bench writes it "
                       "beginning with \"# Study \")");
    if (fs::exists(fs::symlink_status(out / "pareto.png", ec)) && !csv_ours)
        return foreign(out / "pareto.png", "no study's results.csv is beside it");
    for (const auto& r : runs) {
        const fs::path p = out / "runs" / r.name;
        if (fs::exists(fs::symlink_status(p, ec)) && !(fs::is_directory(p, ec) && is_study_run(p)))
            return foreign(p, "not a run of a study (no run.log or summary.json in it)");
    }
    return "";
}

// How many runs the rows are of (a run has one row per error measure).
std::size_t rows_runs(const std::vector<Row>& rows) {
    std::size_t n = 0;
    for (std::size_t i = 0; i < rows.size(); ++i) n += i == 0 || rows[i].run != rows[i - 1].run;
    return n;
}

int bench(const BenchArgs& a) {
    Study study;
    std::vector<PlannedRun> runs;
    try {
        study = parse_study(a.study);
        runs = plan(study);
    } catch (const std::exception& e) {
        std::cerr << "surge bench: " << e.what() << "\n";
        return kExitBadInput;
    }
    const fs::path out = a.out.empty() ? fs::path("out") / "bench" / study.name : fs::path(a.out);
    if (a.dry_run) {
        // Every run's case loaded and checked (keys, values, geometry, size) above; nothing is
        // written. The folder is checked as far as that allows: a file there is refused, as
        // the study itself would refuse it.
        if (const std::string err = unusable_output_path(out); !err.empty()) {
            std::cerr << "surge bench: " << err << "\n";
            return kExitBadInput;
        }
        if (const std::string err = foreign_results(out, runs); !err.empty()) {
            std::cerr << "surge bench: " << err << "\n";
            return kExitBadInput;
        }
        if (folder_in_use(out)) {  // as the study itself would refuse it
            std::cerr << "surge bench: " << out.string()
                      << ": another surge bench is writing into this folder now; wait for it "
                         "to end, or give another --out\n";
            return kExitBadInput;
        }
        if (const std::string err = check_output_dir_creatable(out); !err.empty()) {
            std::cerr << "surge bench: " << err << "\n";
            return kExitBadInput;
        }
        std::cout << "study " << study.name << " (" << a.study
                  << "): " << count_of(runs.size(), "run") << " -> " << out.string() << "\n";
        for (std::size_t i = 0; i < runs.size(); ++i) {
            std::cout << "  [" << i + 1 << "] " << runs[i].name << ": "
                      << runs[i].case_path.string();
            for (const auto& set : runs[i].sets) std::cout << " --set " << set;
            std::cout << "\n";
        }
        return kExitOk;
    }
    // The study is measured in a staging folder inside `out` and moved into place when it ends,
    // so an earlier study's results there (a rerun, or another study of the same name) stay
    // whole until the new ones are complete (see conclude below). Nothing is written into a
    // folder that cannot be written.
    if (const std::string err = foreign_results(out, runs); !err.empty()) {
        std::cerr << "surge bench: " << err << "\n";
        return kExitBadInput;
    }
    if (const std::string err = prepare_out_dir(out); !err.empty()) {
        std::cerr << "surge bench: " << err << "\n";
        return kExitBadInput;
    }
    // One study at a time in a folder: a second would clear the first's runs under it.
    struct Lock {  // released when the study returns
        int fd;
        ~Lock() {
            if (fd >= 0) ::close(fd);
        }
    } const lock{lock_folder(out)};
    if (lock.fd < 0) {
        std::cerr << "surge bench: " << out.string()
                  << (lock.fd == -2 ? ": another surge bench is writing into this folder now; "
                                      "wait for it to end, or give another --out"
                                    : ": cannot lock the folder (not writable?)")
                  << "\n";
        return kExitBadInput;
    }
    const fs::path stage = out / kStudyStaging;
    {
        std::error_code ec;
        if (fs::exists(stage, ec)) {  // the folder is locked: no study is writing into it now
            std::cerr << "surge bench: removing " << stage.string()
                      << ", an unfinished study whose process ended without finishing it\n";
            fs::remove_all(stage, ec);
        }
    }
    if (const std::string err = prepare_out_dir(stage / "runs"); !err.empty()) {
        std::cerr << "surge bench: " << err << "\n";
        return kExitBadInput;
    }
    std::cerr << "surge bench: study " << study.name << ": " << count_of(runs.size(), "run")
              << " -> " << out.string() << "\n";

    const auto start = std::chrono::steady_clock::now();
    // Rows of each finished run, by plan index; gathered in plan order for the results.
    std::vector<std::vector<Row>> done(runs.size());
    int unstable = 0;
    auto describe = [&](std::size_t i) {
        std::string sets;
        for (const auto& s : runs[i].sets) sets += (sets.empty() ? "" : " ") + s;
        std::ostringstream os;
        os << "[" << i + 1 << "/" << runs.size() << "] " << runs[i].name;
        if (!sets.empty()) os << " (" << sets << ")";  // a case run as it is: no "()"
        return os.str();
    };
    auto finish = [&](std::size_t i, std::vector<Row> r) {
        if (r.front().status != "completed") ++unstable;
        if (a.jobs > 1) std::cerr << "surge bench: " << describe(i) << ":";
        std::cerr << " " << r.front().status << ", " << sig(r.front().wall_s, 3) << " s";
        for (const Row& row : r)
            if (!row.error_name.empty())
                std::cerr << ", " << row.error_name << " = " << sig(row.error);
        std::cerr << "\n";
        done[i] = std::move(r);
        std::vector<Row> rows;
        for (const auto& d : done) rows.insert(rows.end(), d.begin(), d.end());
        mark_front(rows);
        // After every run, so a study whose process is killed keeps what it has measured in
        // the staging folder (a failed plot is reported at the end).
        write_results(study, stage, rows, a.threads, a.jobs, runs.size());
        write_pareto(study, stage, rows);
        return rows;
    };
    // The staged study into `dest`: its run folders into dest/runs, results.csv, results.md
    // and pareto.png written there (the notes naming the run folders where they now are), the
    // staging folder removed. "" or what went wrong; the staging folder then stays.
    std::vector<Row> rows;
    auto conclude = [&](const fs::path& dest) -> std::string {
        std::error_code ec;
        fs::create_directories(dest / "runs", ec);
        for (const auto& e : fs::directory_iterator(stage / "runs", ec)) {
            const fs::path p = e.path();
            if (p.filename().string().starts_with(".")) continue;  // a killed run's staging
            fs::rename(p, dest / "runs" / p.filename(), ec);
            if (ec)
                return "cannot move " + p.string() + " to " + (dest / "runs").string() + ": " +
                       ec.message() + "; the study stays in " + stage.string();
        }
        if (!rows.empty()) {
            for (Row& r : rows)
                for (std::size_t at; (at = r.note.find(stage.string())) != std::string::npos;)
                    r.note.replace(at, stage.string().size(), dest.string());
            try {
                write_results(study, dest, rows, a.threads, a.jobs, runs.size());
            } catch (const std::exception& e) {
                return std::string(e.what()) + "; the study stays in " + stage.string();
            }
        }
        const std::string err = rows.empty() ? "" : write_pareto(study, dest, rows);
        fs::remove_all(stage, ec);
        return err;
    };
    std::map<pid_t, std::size_t> running;  // --jobs: child runs in flight, pid -> run
    try {
        const StopOnSignal stop_on_signal;
        auto check_stop = [] {
            if (g_stop_signal != 0)
                throw std::runtime_error(std::string("stopped by signal ") +
                                         std::to_string(g_stop_signal) + " (" +
                                         strsignal(g_stop_signal) + ")");
        };
        if (a.jobs <= 1) {
            for (std::size_t i = 0; i < runs.size(); ++i) {
                std::cerr << "surge bench: " << describe(i) << " ..." << std::flush;
                const fs::path dir = stage / "runs" / runs[i].name;
                Outcome o = run_in_process(runs[i], dir, a.threads);
                if (g_stop_signal != 0) {  // the run was stopped: no row for it
                    std::cerr << " stopped\n";
                    std::error_code ec;
                    fs::remove_all(dir, ec);
                    check_stop();
                }
                rows = finish(i, measure(runs[i], dir, o));
            }
        } else {
            std::size_t next = 0;
            while (next < runs.size() || !running.empty()) {
                check_stop();
                while (next < runs.size() && static_cast<int>(running.size()) < a.jobs) {
                    const fs::path dir = stage / "runs" / runs[next].name;
                    std::string err;
                    const pid_t pid = spawn_run(a.exe, runs[next], dir, a.threads, err);
                    if (pid < 0) {
                        rows = finish(next, measure(runs[next], dir, {"error", err}));
                    } else {
                        std::cerr << "surge bench: " << describe(next) << " started\n";
                        running[pid] = next;
                    }
                    ++next;
                }
                if (running.empty()) continue;
                // Not a blocking waitpid: a signal that came after the check above, while a
                // child was being started, would leave it blocked until a run ends (minutes).
                // A short sleep, cut short by a signal, bounds that to 50 ms.
                int wstatus = 0;
                const pid_t pid = ::waitpid(-1, &wstatus, WNOHANG);
                if (pid == 0) {
                    const timespec pause = {.tv_sec = 0, .tv_nsec = 50'000'000};
                    nanosleep(&pause, nullptr);
                    continue;
                }
                if (pid < 0) {
                    if (errno == EINTR) continue;
                    throw std::runtime_error(std::string("waitpid: ") + std::strerror(errno));
                }
                const auto it = running.find(pid);
                if (it == running.end()) continue;
                const std::size_t i = it->second;
                running.erase(it);
                const fs::path dir = stage / "runs" / runs[i].name;
                rows = finish(i, measure(runs[i], dir, child_outcome(wstatus, dir)));
            }
        }
    } catch (const std::exception& e) {
        std::cerr << "surge bench: " << e.what() << "\n";
        // No child outlives the study: stop the runs still in flight and reap them.
        for (const auto& [pid, i] : running) ::kill(pid, SIGTERM);
        for (const auto& [pid, i] : running) {
            int wstatus = 0;
            while (::waitpid(pid, &wstatus, 0) < 0 && errno == EINTR) {
            }
            // A stopped `surge run` leaves its staging folder (runs/.<run>.partial); its run
            // folder keeps only run.log, what it printed before it was stopped.
            remove_stale_staging(stage / "runs" / runs[i].name);
        }
        if (!running.empty())
            std::cerr << "surge bench: stopped " << running.size() << " run(s) in progress\n";
        // An earlier study's results stay whole; what this one measured goes beside them, or
        // where the results belong when there were none.
        const bool earlier = has_study_results(out);
        const fs::path dest = earlier ? out / kInterruptedStudy : out;
        if (earlier) {  // one stopped study is kept beside the results: the latest
            std::error_code ec;
            if (fs::exists(dest, ec))
                std::cerr << "surge bench: replacing " << dest.string()
                          << ", an earlier stopped study's results, by this one's\n";
            fs::remove_all(dest, ec);
        }
        if (const std::string err = conclude(dest); !err.empty())
            std::cerr << "surge bench: " << err << "\n";
        else
            std::cerr << "surge bench: " << rows_runs(rows) << " of " << runs.size()
                      << " runs measured before the study stopped: " << dest.string()
                      << (earlier ? "; the earlier study's results in " + out.string() +
                                        " are left as they were"
                                  : std::string())
                      << "\n";
        if (const int sig = g_stop_signal; sig != 0) {
            // Ends as the signal would have ended it, so the caller sees the signal.
            g_stop_signal = 0;
            std::signal(sig, SIG_DFL);
            std::raise(sig);
        }
        return kExitOutputFailed;
    }

    if (has_study_results(out)) {
        std::cerr << "surge bench: replacing the previous study's results in " << out.string()
                  << "\n";
        clear_study_results(out);
    }
    if (std::error_code ec; fs::exists(out / kInterruptedStudy, ec)) {
        std::cerr << "surge bench: removing " << (out / kInterruptedStudy).string()
                  << ", a stopped study's results, superseded by this one's\n";
        fs::remove_all(out / kInterruptedStudy, ec);
    }
    int rc = kExitOk;
    if (const std::string err = conclude(out); !err.empty()) {
        std::cerr << "surge bench: " << err << "\n";
        rc = kExitOutputFailed;
    }
    const double total =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::cerr << "surge bench: " << runs.size() << " runs in " << sig(total, 3) << " s";
    if (unstable) std::cerr << " (" << unstable << " unstable or failed, recorded)";
    if (rc == kExitOk)
        std::cerr << "; results in " << (out / "results.csv").string() << "\n";
    else
        std::cerr << "; the results could not all be put in place (above)\n";
    return rc;
}

}  // namespace

int run_bench(const BenchArgs& args) { return bench(args); }

void add_bench_command(CLI::App& app, int& exit_code) {
    auto args = std::make_shared<BenchArgs>();
    auto* cmd = app.add_subcommand(
        "bench", "Run a parameter study (cases x grid), measure errors against the references");
    cmd->add_option("study", args->study, "Study file (TOML: name, cases, [grid])")->required();
    cmd->add_option("--out", args->out, "Output directory (default out/bench/<study name>)")
        ->check(folder_path());
    cmd->add_option("--threads", args->threads, "OpenMP threads per run (default 1)")
        ->check(whole_number(1, 256));
    cmd->add_option("--jobs", args->jobs,
                    "Runs at once, each a child `surge run` process (default 1: one after the "
                    "other, in this process; wall times are only comparable within one setting)")
        ->check(whole_number(1, 64));
    cmd->add_flag("--dry-run", args->dry_run,
                  "Check the study and every run's case, list the runs, run and write nothing");
    cmd->callback([args, &exit_code] {
        std::error_code ec;
        args->exe = fs::read_symlink("/proc/self/exe", ec).string();
        if (ec && args->jobs > 1) {
            std::cerr << "surge bench: --jobs: cannot find the surge binary (/proc/self/exe: "
                      << ec.message() << ")\n";
            exit_code = kExitBadInput;
            return;
        }
        exit_code = run_bench(*args);
    });
}

}  // namespace surge::cli
