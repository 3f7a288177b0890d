#include "sim/case_file.hpp"

#include <toml++/toml.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <set>
#include <sstream>

#include "sim/body_shapes.hpp"
#include "sim/dem_substep.hpp"
#include "sim/rigid_body.hpp"
#include "sim/toml_error.hpp"

namespace fs = std::filesystem;

namespace surge::sim {
namespace {

constexpr int kMaxExtendsDepth = 8;

std::string sci(double v) {
    std::ostringstream os;
    os.precision(2);
    os << v;
    return os.str();
}

std::string node_where(const std::string& file, const toml::node& n) {
    const auto& src = n.source();
    std::ostringstream os;
    os << file;
    if (src.begin.line) os << ":" << src.begin.line;
    return os.str();
}

// What a TOML value is, for an error: `the string "fifty"`, `the number 1.5`, `a table`.
std::string found_text(const toml::node& n) {
    std::ostringstream os;
    if (auto v = n.as_string()) {
        std::string t = v->get();
        if (t.size() > 40) t = t.substr(0, 40) + "...";
        os << "the string \"" << t << "\"";
    } else if (auto i = n.as_integer()) {
        os << "the integer " << i->get();
    } else if (auto d = n.as_floating_point()) {
        os << "the number " << format_value(d->get());
    } else if (auto b = n.as_boolean()) {
        os << (b->get() ? "true" : "false");
    } else if (n.is_array()) {
        os << "an array";
    } else if (n.is_table()) {
        os << "a table";
    } else {
        os << "a date or time";
    }
    return os.str();
}

// TOML node -> ParamValue of the spec's type (integers are accepted for reals).
ParamValue to_value(const ParamSpec& spec, const toml::node& n, const std::string& where) {
    auto fail = [&](const std::string& what) {
        return CaseError(where + ": " + spec.key + ": expected " + what + ", found " +
                         found_text(n));
    };
    switch (spec.type) {
        case ParamType::Real:
            if (auto v = n.value_exact<double>()) {
                if (const std::string lit = *v == 0.0 ? literal_underflows(n) : ""; !lit.empty())
                    throw CaseError(where + ": " + spec.key + " = " + lit +
                                    ": expected a number a double can hold (about 2.2e-308 to "
                                    "1.8e308 in magnitude, or 0) [" +
                                    spec.unit + "]; this one rounds to 0");
                return *v;
            }
            if (auto v = n.value_exact<int64_t>()) return static_cast<double>(*v);
            throw fail("a number [" + spec.unit + "]");
        case ParamType::Int:
            if (auto v = n.value_exact<int64_t>()) return *v;
            throw fail("an integer");
        case ParamType::Bool:
            if (auto v = n.value_exact<bool>()) return *v;
            throw fail("true or false");
        case ParamType::String:
            if (auto v = n.value_exact<std::string>()) return *v;
            throw fail("a string");
    }
    throw fail("?");
}

struct RawBlock {
    std::map<std::string, ParamValue> values;
    std::string where;
};

struct RawCase {
    std::vector<std::pair<std::string, std::pair<ParamValue, std::string>>> scalars;
    std::map<std::string, std::vector<RawBlock>> blocks;  // "fluid_block" -> blocks
};

const std::set<std::string> kBlockNames = {"fluid_block", "probe", "body"};

fs::path resolve_case_file(const fs::path& p) {
    std::error_code ec;  // an unreadable folder is reported by read_file, not thrown here
    if (fs::is_directory(p, ec)) return p / "case.toml";
    return p;
}

void read_file(const fs::path& file, RawCase& out, std::vector<std::string>& files, int depth) {
    const std::string fname = file.string();
    if (depth > kMaxExtendsDepth) {  // named from the case asked for, along its chain
        std::string chain;
        for (const auto& f : files) chain += f + " -> ";
        throw CaseError(files.front() + ": extends: more than " + std::to_string(kMaxExtendsDepth) +
                        " levels of extends (" + chain + fname + "); expected at most that many");
    }
    std::error_code ec;
    const fs::file_status st = fs::status(file, ec);
    if (ec && ec != std::errc::no_such_file_or_directory)
        throw CaseError(fname + ": cannot read the case file: " + ec.message());
    if (!fs::exists(st)) throw CaseError(fname + ": cannot read the case file: no such file");
    if (!fs::is_regular_file(st))
        throw CaseError(fname + ": cannot read the case file: not a regular file (expected a "
                                "case folder or its case.toml)");
    std::ifstream probe(file);
    if (!probe) throw CaseError(fname + ": cannot read the case file (permission?)");
    if (std::string err = overlong_toml_line(fname); !err.empty()) throw CaseError(err);
    toml::table tbl;
    try {
        tbl = toml::parse_file(fname);
    } catch (const toml::parse_error& e) {
        throw CaseError(toml_syntax_error(fname, e));
    }
    files.push_back(fname);
    // Parent first, so this file's values override.
    if (auto ext = tbl["extends"]) {
        auto s = ext.value<std::string>();
        if (!s) throw CaseError(node_where(fname, *ext.node()) + ": extends: expected a path string");
        if (s->find('\0') != std::string::npos)
            throw CaseError(node_where(fname, *ext.node()) +
                            ": extends: the path holds a NUL character (\\u0000); expected the "
                            "path of a case folder");
        if (s->empty())
            throw CaseError(node_where(fname, *ext.node()) +
                            ": extends = \"\": expected the path of a case folder (it named "
                            "this file itself)");
        fs::path parent = fs::path(*s);
        if (parent.is_relative()) parent = file.parent_path() / parent;
        const fs::path parent_file = resolve_case_file(parent);
        std::error_code ec_parent;
        if (!fs::exists(parent_file, ec_parent))  // say who named it
            throw CaseError(node_where(fname, *ext.node()) + ": extends = \"" + *s +
                            "\": " + parent_file.string() +
                            ": no such case file (expected a case folder "
                            "or its case.toml, relative to this file)");
        // A file that is no case file (a README.md named by mistake) is said at the line that
        // names it, not as a TOML syntax error inside it.
        if (parent_file.extension() != ".toml")
            throw CaseError(node_where(fname, *ext.node()) + ": extends = \"" + *s +
                            "\": " + parent_file.string() +
                            " is not a case file: expected a case folder or its case.toml");
        // A file already in the chain: name the cycle rather than run into the depth bound.
        for (std::size_t k = 0; k < files.size(); ++k)
            if (fs::equivalent(files[k], parent_file, ec_parent)) {
                std::string chain;
                for (std::size_t m = k; m < files.size(); ++m) chain += files[m] + " -> ";
                throw CaseError(node_where(fname, *ext.node()) + ": extends = \"" + *s +
                                "\": a cycle: " + chain + parent_file.string() +
                                " (expected a chain of cases that ends)");
            }
        read_file(parent_file, out, files, depth + 1);
    }
    for (auto&& [k, node] : tbl) {
        const std::string key(k.str());
        if (key == "extends") continue;
        const std::string where = node_where(fname, node);
        if (kBlockNames.count(key)) {
            auto* arr = node.as_array();
            // `probe = []`: none of them, also where the case it extends has some.
            if (!arr || (!arr->empty() && !arr->is_array_of_tables()))
                throw CaseError(where + ": " + key + ": expected an array of tables [[" + key +
                                "]] (or " + key + " = [] for none)");
            std::vector<RawBlock> blocks;  // a derived case's blocks replace the parent's
            int idx = 0;
            for (auto& el : *arr) {
                ++idx;
                RawBlock b;
                b.where = node_where(fname, el) + ": [[" + key + "]] #" + std::to_string(idx);
                for (auto&& [bk, bn] : *el.as_table()) {
                    const std::string full = key + "[]." + std::string(bk.str());
                    // A key's own line, and its block: "case.toml:8: [[fluid_block]] #1".
                    const std::string kwhere =
                        node_where(fname, bn) + ": [[" + key + "]] #" + std::to_string(idx);
                    const ParamSpec* spec = find_param(full);
                    if (!spec) throw CaseError(kwhere + ": " + unknown_parameter(full));
                    ParamValue v = to_value(*spec, bn, kwhere);
                    std::string err = check_value(*spec, v);
                    if (!err.empty())
                        throw CaseError(kwhere + ": " + std::string(bk.str()) + " = " +
                                        format_value(v) + ": " + err);
                    b.values[spec->key] = v;
                }
                blocks.push_back(std::move(b));
            }
            out.blocks[key] = std::move(blocks);
            continue;
        }
        auto* section = node.as_table();
        if (!section) {
            throw CaseError(where + ": unknown top-level key '" + key +
                            "' (parameters belong in [section] tables; see `surge params`)");
        }
        for (auto&& [sk, sn] : *section) {
            const std::string full = key + "." + std::string(sk.str());
            const ParamSpec* spec = find_scalar_param(full);
            const std::string swhere = node_where(fname, sn);
            if (!spec) throw CaseError(swhere + ": " + unknown_parameter(full));
            out.scalars.push_back({full, {to_value(*spec, sn, swhere), swhere}});
        }
    }
}

double block_real(const RawBlock& b, const std::string& key, bool required) {
    auto it = b.values.find(key);
    if (it != b.values.end()) return std::get<double>(it->second);
    const ParamSpec* spec = find_param(key);
    if (required || spec->default_value.empty())
        throw CaseError(b.where + ": missing key '" + key.substr(key.find('.') + 1) + "' (" +
                        spec->description + ")");
    return std::stod(spec->default_value);
}
// A block key that its shape or kind does not use ('y1' in a triangle, 'radius' in a front
// probe) would be ignored without a word: refused, with the keys that do apply.
void check_block_keys(const RawBlock& b, const std::string& block, const std::string& what,
                      const std::string& variant, const std::vector<std::string>& keys) {
    for (const auto& [full, v] : b.values) {
        const std::string key = full.substr(full.find('.') + 1);
        if (std::find(keys.begin(), keys.end(), key) != keys.end()) continue;
        std::string list;
        for (const auto& k : keys) list += (list.empty() ? "" : ", ") + k;
        throw CaseError(b.where + ": " + key + " = " + format_value(v) + ": does not apply to a " +
                        what + " = \"" + variant + "\" " + block + " (its keys: " + list + ")");
    }
}

std::string block_str(const RawBlock& b, const std::string& key) {
    auto it = b.values.find(key);
    if (it != b.values.end()) return std::get<std::string>(it->second);
    const ParamSpec* spec = find_param(key);
    if (spec->default_value.empty())
        throw CaseError(b.where + ": missing key '" + key.substr(key.find('.') + 1) + "' (" +
                        spec->description + ")");
    return spec->default_value;
}

// dem.damping_mass as DemContactParams::damping_mass: 0 for "body", the mass of one body
// particle (bodies.density l0^2 physics.thickness, as the scene gives it) for "particle".
double dem_damping_mass(const Params& P) {
    if (P.str("dem.damping_mass") != "particle") return 0.0;
    const double l0 = P.real("particles.l0");
    return P.real("bodies.density") * l0 * l0 * P.real("physics.thickness");
}
}  // namespace

std::string key_where(const Case& c, const std::string& key) {
    const std::string src = c.params.source_of(key);
    return src.empty() ? c.file + " (" + key + " at its default)" : src;
}

DemContactParams contact_params(const Params& P) {
    DemContactParams d;
    d.k_n = P.real("dem.k_n");
    d.k_s = P.real("dem.k_s");
    d.mu = P.real("dem.mu");
    d.restitution = P.real("dem.restitution");
    d.tangential_damping_ratio = P.real("dem.tangential_damping");
    d.damping_mass = dem_damping_mass(P);
    return d;
}
FloorParams floor_params(const Params& P) {
    FloorParams f;
    f.k = P.real("floor.k");
    f.mu = P.real("floor.mu");
    f.restitution = P.real("floor.restitution");
    f.tangential_damping_ratio = P.real("floor.tangential_damping");
    f.damping_mass = dem_damping_mass(P);
    if (P.flag("floor.end_walls")) {
        // Wall faces: x = 0 looks downstream (+x), the end wall's face upstream (-x).
        if (P.flag("flume.upstream_wall")) f.end_walls.push_back({0.0, +1, "upstream"});
        if (P.flag("flume.end_wall")) f.end_walls.push_back({end_wall_face(P), -1, "end"});
    }
    return f;
}

namespace {

// The deposit's cache folder, where a settled deposit is written after 15-40 s of settling: a
// path that cannot hold it is bad input now, not a note after the work.
void validate_cache_dir(const Case& c) {
    const Params& P = c.params;
    const bool bodies = !c.bodies.empty() || P.integer("bodies.count") > 0;
    if (!P.flag("deposit.settle") || !bodies) return;
    const std::string text = P.str("deposit.cache_dir");
    const std::string head =
        key_where(c, "deposit.cache_dir") + ": deposit.cache_dir = '" + text + "': ";
    if (text.empty()) throw CaseError(head + "expected a folder path");
    std::error_code ec;
    fs::path up = fs::path(text);
    if (fs::is_symlink(up, ec) && !fs::exists(up, ec))
        throw CaseError(head + "a symbolic link to nothing: expected a folder");
    // The folder, or the nearest folder above it that exists (the cache creates the rest).
    while (!fs::exists(up, ec) && up.has_relative_path() && up != up.parent_path()) {
        up = up.parent_path();
        if (up.empty()) up = ".";
    }
    if (!fs::is_directory(up, ec))
        throw CaseError(head + up.string() + " is not a folder: expected a folder for the " +
                        "settled deposit (or a path where one can be created)");
    if (::access(up.c_str(), W_OK | X_OK) != 0)
        throw CaseError(head + up.string() + " is not writable: expected a folder the settled " +
                        "deposit can be written into");
}

void validate_bodies(const Case& c) {
    const Params& P = c.params;
    const int n = static_cast<int>(P.integer("bodies.count"));
    if (n == 0 && c.bodies.empty()) return;
    const std::string err = check_dem_params(contact_params(P), floor_params(P));
    if (!err.empty()) throw CaseError(c.file + ": " + err);
    const std::vector<Vec> shape = case_body_shape(c);
    const double l0 = P.real("particles.l0");
    const double L = P.real("flume.length"), H = P.real("flume.height");
    double reach = 0;
    for (const auto& o : shape) reach = std::max(reach, o.norm());
    // Explicit bodies: inside the flume, no two particles of different bodies closer than l0,
    // and upstream of a gate (its downstream side holds nothing out).
    const bool has_gate = case_has_gate(P);
    const double gate = P.real("flume.gate_x");
    std::vector<std::vector<Vec>> placed;
    for (const auto& b : c.bodies) {
        std::vector<Vec> pts;
        for (const auto& o : shape) {
            const Vec x = Vec(b.x, b.y) + rotate(o, b.angle);
            if (x.x() < 0.5 * l0 - 1e-9 || x.x() > L - 0.5 * l0 + 1e-9 || x.y() < 0.5 * l0 - 1e-9 ||
                x.y() > H)
                throw CaseError(b.where + ": x, y: the body reaches outside the flume (its "
                                "particles need their centres at least l0/2 from the walls)");
            if (has_gate && x.x() > gate - 0.5 * l0 + 1e-9)
                throw CaseError(b.where + ": x = " + format_value(b.x) +
                                ": the body reaches into or past the gate at flume.gate_x = " +
                                format_value(gate) +
                                " m: expected it upstream of the gate, its particles' centres at "
                                "least l0/2 from the gate's face");
            pts.push_back(x);
        }
        for (std::size_t k = 0; k < placed.size(); ++k)
            for (const auto& a : placed[k])
                for (const auto& q : pts)
                    if ((a - q).norm() < l0 * (1 - 1e-9))
                        throw CaseError(b.where + ": overlaps [[body]] #" + std::to_string(k + 1) +
                                        ": expected particle centres at least l0 apart");
        placed.push_back(pts);
    }
    if (n > 0) {
        const double x0 = P.real("bodies.region_x0"), x1 = P.real("bodies.region_x1");
        const double y0 = P.real("bodies.region_y0"), y1 = P.real("bodies.region_y1");
        if (!(x1 - x0 > 2 * reach + l0) || !(y1 - y0 > 2 * reach + l0))
            throw CaseError(key_where(c, "bodies.count") + ": bodies.count = " + std::to_string(n) +
                            " needs a generation box: bodies.region_x0..x1, region_y0..y1 = [" +
                            format_value(x0) + ", " + format_value(x1) + "] x [" +
                            format_value(y0) + ", " + format_value(y1) +
                            "] m: expected a box wider and taller than one body (" +
                            format_value(2 * reach + l0) + " m)");
        // The first edge outside the flume [0, length] x [0, height], named where it was set.
        const struct {
            const char* key;
            double v;
            bool out;
            const char* expected;
        } edges[] = {{"bodies.region_x0", x0, x0 < 0, "at or downstream of the upstream end, 0"},
                     {"bodies.region_x1", x1, x1 > (has_gate ? gate : L),
                      has_gate ? "at or upstream of the gate, flume.gate_x"
                               : "at or upstream of the end wall, flume.length"},
                     {"bodies.region_y0", y0, y0 < 0, "at or above the bed, 0"},
                     {"bodies.region_y1", y1, y1 > H, "at or below the walls' top, flume.height"}};
        for (const auto& e : edges)
            if (e.out)
                throw CaseError(key_where(c, e.key) + ": " + e.key + " = " + format_value(e.v) +
                                " m: expected the generation box inside the flume, " + e.expected +
                                " (the flume is [0, " + format_value(L) + "] x [0, " +
                                format_value(H) + "] m)");
        // A body needs about its bounding square; random placement jams far below that.
        const double body_area = std::pow(2 * reach + l0, 2);
        const double cap = 0.5 * (x1 - x0) * (y1 - y0) / body_area;
        if (n > cap)
            throw CaseError(key_where(c, "bodies.count") + ": bodies.count = " + std::to_string(n) +
                            ": the region bodies.region_* holds about " +
                            std::to_string(static_cast<int>(cap)) +
                            " bodies placed at random; expected a larger region or fewer bodies");
    }
}

}  // namespace

Case load_case(const std::string& path, const std::vector<std::string>& overrides,
               double end_time) {
    Case c;
    const fs::path file = resolve_case_file(fs::path(path));
    c.file = file.string();
    c.dir = file.parent_path().string();
    RawCase raw;
    read_file(file, raw, c.files, 0);
    for (const auto& [key, vw] : raw.scalars) c.params.set(key, vw.first, vw.second);
    std::map<std::string, std::string> given;  // key -> its --set, for a key given twice
    for (const auto& o : overrides) {
        const auto eq = o.find('=');
        if (eq == std::string::npos || eq == 0)
            throw CaseError("--set '" + o + "': expected key=value");
        // "key = value" (a shell quote keeps the spaces) means key=value.
        const auto trim = [](std::string t) {
            const auto a = t.find_first_not_of(" \t"), b = t.find_last_not_of(" \t");
            return a == std::string::npos ? std::string() : t.substr(a, b - a + 1);
        };
        const std::string key = trim(o.substr(0, eq)), value = trim(o.substr(eq + 1));
        if (key.empty()) throw CaseError("--set '" + o + "': expected key=value");
        if (const auto [it, fresh] = given.emplace(key, o); !fresh)
            throw CaseError("--set " + key + ": given twice ('" + it->second + "' and '" + o +
                            "'): expected each key once");
        const ParamSpec* spec = find_scalar_param(key);
        if (!spec && find_param(key))
            throw CaseError("--set: " + key + ": a key of the case file's [[" +
                            key.substr(0, key.find('[')) +
                            "]] blocks, which --set cannot change (expected a [section] key; "
                            "edit the block, or a case that extends this one)");
        if (!spec) throw CaseError("--set: " + unknown_parameter(key));
        c.params.set(key, parse_value(*spec, value, "--set"), "--set");
    }
    c.name = c.params.str("case.name");
    if (c.name.empty()) {  // the folder's own name, also for ".", "x/." or a bare case.toml
        std::error_code ec;
        fs::path folder = fs::absolute(file, ec).lexically_normal().parent_path();
        if (ec) folder = file.parent_path();
        c.name = folder.filename().string();
    }
    if (c.name.empty() || c.name == "." || c.name == "..") c.name = "case";

    for (const auto& b : raw.blocks["fluid_block"]) {
        FluidBlock f;
        f.where = b.where;
        f.shape = block_str(b, "fluid_block[].shape");
        f.x0 = block_real(b, "fluid_block[].x0", true);
        f.x1 = block_real(b, "fluid_block[].x1", true);
        f.y0 = block_real(b, "fluid_block[].y0", false);
        if (f.shape == "rect")
            check_block_keys(b, "block", "shape", f.shape, {"shape", "x0", "x1", "y0", "y1"});
        else
            check_block_keys(b, "block", "shape", f.shape,
                             {"shape", "x0", "x1", "y0", "depth_upstream", "depth_downstream"});
        if (f.shape == "rect") {
            f.y1 = block_real(b, "fluid_block[].y1", true);
        } else {
            f.depth_upstream = block_real(b, "fluid_block[].depth_upstream", false);
            f.depth_downstream = block_real(b, "fluid_block[].depth_downstream", true);
        }
        c.fluid.push_back(f);
    }
    for (const auto& b : raw.blocks["probe"]) {
        ProbeSpec p;
        p.where = b.where;
        p.kind = block_str(b, "probe[].kind");
        p.name = block_str(b, "probe[].name");
        check_block_keys(b, "probe", "kind", p.kind,
                         p.kind == "pressure"
                             ? std::vector<std::string>{"kind", "name", "x", "y", "radius"}
                         : p.kind == "front" ? std::vector<std::string>{"kind", "name", "origin"}
                                             : std::vector<std::string>{"kind", "name", "body"});
        // Only a pressure probe has (and needs) a position.
        p.x = p.kind == "pressure" ? block_real(b, "probe[].x", true) : 0.0;
        p.y = p.kind == "pressure" ? block_real(b, "probe[].y", true) : 0.0;
        p.radius = block_real(b, "probe[].radius", false);
        p.origin = block_real(b, "probe[].origin", false);
        const double body = block_real(b, "probe[].body", false);
        if (body != std::floor(body))
            throw CaseError(b.where + ": probe body = " + std::to_string(body) +
                            ": expected a whole body number");
        p.body = static_cast<int>(body);
        // Reports and the bench find a front by its column's name (front_m).
        if (p.kind == "front" && p.name.find("front") == std::string::npos)
            throw CaseError(b.where + ": probe name = \"" + p.name +
                            "\": a front probe's name must contain 'front' (e.g. \"front\" or "
                            "\"front_lower\"): its probes.csv column is found by that word");
        c.probes.push_back(p);
    }
    for (const auto& b : raw.blocks["body"]) {
        BodySpec s;
        s.where = b.where;
        s.x = block_real(b, "body[].x", true);
        s.y = block_real(b, "body[].y", true);
        s.angle = block_real(b, "body[].angle_deg", false) * M_PI / 180.0;
        s.vx = block_real(b, "body[].vx", false);
        s.vy = block_real(b, "body[].vy", false);
        c.bodies.push_back(s);
    }
    validate_case(c, end_time);
    return c;
}

namespace {
std::vector<double> sheet_times(const Case& c, const std::string& key, bool allow_empty) {
    std::vector<double> t;
    std::stringstream ss(c.params.str(key));
    std::string item;
    while (std::getline(ss, item, ',')) {
        std::stringstream is(item);
        double v;
        if (!(is >> v) || !(is >> std::ws).eof() || !std::isfinite(v))
            throw CaseError(key_where(c, key) + ": " + key + ": '" + item +
                            "': expected comma-separated times in seconds");
        t.push_back(v);
    }
    if (t.empty() && !allow_empty)
        throw CaseError(key_where(c, key) + ": " + key + ": expected at least one time");
    for (std::size_t k = 1; k < t.size(); ++k)
        if (t[k] <= t[k - 1])
            throw CaseError(key_where(c, key) + ": " + key + " = '" + c.params.str(key) +
                            "': expected ascending times");
    return t;
}
}  // namespace

std::vector<double> contact_sheet_times(const Case& c) {
    return sheet_times(c, "render.contact_sheet_times", false);
}

std::vector<double> peak_sheet_times(const Case& c) {
    return sheet_times(c, "render.peak_sheet_times", true);
}

std::vector<Vec> case_body_shape(const Case& c) {
    const Params& P = c.params;
    const double l0 = P.real("particles.l0");
    const std::string shape = P.str("bodies.shape");
    std::vector<Vec> off;
    // A key the shape does not read would be ignored without a word (offsets written for a
    // 'plus' body): refused, naming the shape that reads it.
    const bool has_offsets = P.str("bodies.offsets").find_first_not_of(" \t;") != std::string::npos;
    if (shape != "custom" && has_offsets)
        throw CaseError(key_where(c, "bodies.offsets") +
                        ": bodies.offsets is set, but bodies.shape = '" + shape +
                        "' does not use it; expected bodies.shape = 'custom' (its particles "
                        "are the offsets), or no bodies.offsets");
    if (shape != "disc" && P.real("bodies.radius") != 0)
        throw CaseError(key_where(c, "bodies.radius") + ": bodies.radius = " +
                        format_value(P.real("bodies.radius")) + ", but bodies.shape = '" + shape +
                        "' does not use it; expected bodies.shape = 'disc', or bodies.radius = 0");
    if (shape == "custom") {
        std::stringstream ss(P.str("bodies.offsets"));
        std::string item;
        while (std::getline(ss, item, ';')) {
            if (item.find_first_not_of(" \t") == std::string::npos) continue;
            double x, y;
            char comma;
            std::stringstream is(item);
            if (!(is >> x >> comma >> y) || comma != ',' || !(is >> std::ws).eof())
                throw CaseError(key_where(c, "bodies.offsets") + ": bodies.offsets: '" + item +
                                "': expected 'x,y' pairs in units of l0 separated by ';'");
            off.push_back(Vec(x * l0, y * l0));
        }
        Vec mean = Vec::Zero();
        for (const auto& o : off) mean += o;
        if (!off.empty()) mean /= static_cast<double>(off.size());
        for (auto& o : off) o -= mean;
    } else {
        if (shape == "disc" && P.real("bodies.radius") < 0.5 * l0)
            throw CaseError(key_where(c, "bodies.radius") +
                            ": bodies.radius: expected at least l0 / 2 for 'disc' bodies");
        // Before the disc is built (its particles, and check_shape's pairs of them): a body
        // wider than the flume is a mistyped radius, found at once.
        const double room = 0.5 * std::min(P.real("flume.length"), P.real("flume.height"));
        if (shape == "disc" && P.real("bodies.radius") > room)
            throw CaseError(key_where(c, "bodies.radius") +
                            ": bodies.radius = " + format_value(P.real("bodies.radius")) +
                            ": expected a disc that fits in the flume (at most " +
                            format_value(room) + " m, half its smaller side)");
        constexpr double kMaxBodyParticles = 1e4;
        const double r = P.real("bodies.radius") / l0;
        const double disc_particles = std::numbers::pi * r * r;
        if (shape == "disc" && disc_particles > kMaxBodyParticles)
            throw CaseError(key_where(c, "bodies.radius") + ": bodies.radius = " +
                            format_value(P.real("bodies.radius")) + ": a disc of about " +
                            sci(disc_particles) + " particles of l0 = " + format_value(l0) +
                            "; expected at most " + sci(kMaxBodyParticles) + " per body");
        off = make_shape(shape, l0, P.real("bodies.radius"));
    }
    const std::string err = check_shape(off, l0);
    if (!err.empty())
        throw CaseError(key_where(c, shape == "custom" ? "bodies.offsets" : "bodies.shape") + ": " +
                        (shape == "custom" ? "bodies.offsets" : "bodies.shape") + ": " + err);
    return off;
}

double end_wall_face(const Params& P) {
    const double l0 = P.real("particles.l0");
    return static_cast<double>(std::lround(P.real("flume.length") / l0)) * l0;
}

bool case_has_gate(const Params& P) {
    return P.real("flume.gate_x") > 0.0 &&
           (P.real("flume.gate_open_time") > 0.0 || P.flag("deposit.settle"));
}

double largest_step(const Params& P, std::string* key) {
    const bool fixed = P.str("time.dt_mode") == "fixed";
    const std::string dt_key = fixed ? "time.dt" : "time.dt_max";
    // The fixed or largest dt, the viscous limit of the adaptive step (diffusion number
    // l0^2 / nu), and the sample and frame intervals every step ends on.
    double step = P.real(dt_key);
    std::string k = dt_key;
    const double l0 = P.real("particles.l0"), nu = P.real("fluid.viscosity");
    if (!fixed && nu > 0 && P.real("time.diffusion_number") * l0 * l0 / nu < step) {
        step = P.real("time.diffusion_number") * l0 * l0 / nu;
        k = "fluid.viscosity";
    }
    for (const char* interval : {"probes.interval", "output.interval"})
        if (P.real(interval) < step) {
            step = P.real(interval);
            k = interval;
        }
    if (key) *key = k;
    return step;
}

// Refuses a run too large to build or to finish (a mistyped l0 or interval), before any work.
void check_run_size(const Case& c, double end_time) {
    const Params& P = c.params;
    const double L = P.real("flume.length"), H = P.real("flume.height");
    const double l0 = P.real("particles.l0");
    const double layers =
        static_cast<double>(P.integer("flume.wall_layers") + P.integer("flume.dummy_layers"));
    const double lattice = (L / l0) * (H / l0);
    double fluid = 0;  // area of the fluid blocks / l0^2
    for (const auto& b : c.fluid)
        fluid += (b.x1 - b.x0) *
                 (b.shape == "rect" ? b.y1 - b.y0 : 0.5 * (b.depth_upstream + b.depth_downstream)) /
                 (l0 * l0);
    const double walls = layers * (L / l0 + 2 * layers) + 3 * layers * H / l0;
    const double n = fluid + walls;
    if (lattice > kMaxLatticePoints || n > kMaxParticles)
        throw CaseError(key_where(c, "particles.l0") + ": particles.l0 = " + format_value(l0) +
                        ": a flume " + format_value(L) + " m x " + format_value(H) +
                        " m gives about " + sci(n) + " particles on " + sci(lattice) +
                        " lattice points; expected at most " + sci(kMaxParticles) +
                        " particles and " + sci(kMaxLatticePoints) +
                        " lattice points (a larger l0 or a smaller flume)");
    std::string key;
    const double step = largest_step(P, &key);
    const double nu = P.real("fluid.viscosity");
    const bool override_end = end_time > 0;
    const double t_end = override_end ? end_time : P.real("time.end");
    // A deposit settled before the run adds its settling time (at most deposit.max_time).
    const bool bodies = !c.bodies.empty() || P.integer("bodies.count") > 0;
    const double settle = P.flag("deposit.settle") && bodies ? P.real("deposit.max_time") : 0.0;
    const double steps = (t_end + settle) / step;
    if (steps > kMaxSteps) {
        const std::string value = key == "fluid.viscosity"
                                      ? format_value(nu) + " m^2/s (an adaptive step of at most " +
                                            format_value(step) + " s)"
                                      : format_value(step);
        // Named where the key whose step is the shortest was set, and where the end came from
        // (--end-time, or time.end's file and line or --set).
        const std::string end = override_end ? "--end-time " + format_value(t_end) + " s"
                                             : "time.end = " + format_value(t_end) + " s (" +
                                                   key_where(c, "time.end") + ")";
        throw CaseError(key_where(c, key) + ": " + key + " = " + value + ": " + end +
                        (settle > 0 ? " plus deposit.max_time = " + format_value(settle) + " s"
                                    : std::string()) +
                        " needs at least " + (std::isfinite(steps) ? sci(steps) : "1e+308") +
                        " steps (every step ends on a sample and a frame time); expected at "
                        "most " +
                        sci(kMaxSteps));
    }
}

namespace {
// Whether two blocks share area (touching along an edge is not sharing). Over the common x
// range, the height both cover, min(top) - max(bottom), is concave (the tops are linear in x),
// so its largest value is at an end of the range or where the two tops cross.
bool blocks_overlap(const FluidBlock& a, const FluidBlock& b) {
    const double x0 = std::max(a.x0, b.x0), x1 = std::min(a.x1, b.x1);
    if (!(x1 > x0)) return false;
    auto top = [](const FluidBlock& f, double x) {
        if (f.shape == "rect") return f.y1;
        return f.y0 + f.depth_upstream +
               (x - f.x0) / (f.x1 - f.x0) * (f.depth_downstream - f.depth_upstream);
    };
    auto both = [&](double x) { return std::min(top(a, x), top(b, x)) - std::max(a.y0, b.y0); };
    double best = std::max(both(x0), both(x1));
    const double d0 = top(a, x0) - top(b, x0), d1 = top(a, x1) - top(b, x1);
    if (d0 * d1 < 0) best = std::max(best, both(x0 + (x1 - x0) * d0 / (d0 - d1)));
    const double scale = std::max({std::abs(a.x1), std::abs(b.x1), 1e-3});
    return best > 1e-9 * scale && (x1 - x0) > 1e-9 * scale;
}

// Whether some lattice point ((i + 1/2) l0, (j + 1/2) l0), where the scene puts fluid
// particles (sim/scene.cpp), with x in [x0, x1) and y below H satisfies f(x, y).
template <class F>
bool any_lattice_point(double x0, double x1, double H, double l0, F&& f) {
    for (auto i = static_cast<long>(std::floor(x0 / l0)); (i + 0.5) * l0 < x1; ++i)
        for (long j = 0; (j + 0.5) * l0 < H; ++j)
            if (f((i + 0.5) * l0, (j + 0.5) * l0)) return true;
    return false;
}
}  // namespace

void validate_case(const Case& c, double end_time) {
    const long n_bodies = static_cast<long>(c.bodies.size()) + c.params.integer("bodies.count");
    for (const auto& p : c.probes)
        if (p.kind == "body_vx" && p.body >= n_bodies)
            throw CaseError(p.where + ": probe '" + p.name + "': body = " + std::to_string(p.body) +
                            ": the case has " + std::to_string(n_bodies) +
                            " bodies (numbered from 0)");
    const Params& P = c.params;
    const std::string& f = c.file;
    const double L = P.real("flume.length"), H = P.real("flume.height");
    const double l0 = P.real("particles.l0");
    if (l0 > 0.1 * std::min(L, H))
        throw CaseError(key_where(c, "particles.l0") + ": particles.l0 = " + format_value(l0) +
                        ": expected at most a tenth of the flume's length and height");
    if (P.real("mps.re_grad") > P.real("mps.re_lap") + 1e-12 &&
        P.real("mps.re_grad") > P.real("mps.re_pnd") + 1e-12)
        throw CaseError(key_where(c, "mps.re_grad") +
                        ": mps.re_grad = " + format_value(P.real("mps.re_grad")) +
                        ": expected at most the larger of mps.re_pnd and mps.re_lap");
    {
        // A fluid particle half a spacing from a wall's face needs particles behind it out to
        // its largest kernel radius, or its number density (and the PPE row) is cut short and
        // the wall pressures are garbage (1 wall layer, no dummies: the tank's load 8.6 N
        // against 19.6 N, 2026-12-24).
        const double re = std::max(P.real("mps.re_pnd"), P.real("mps.re_lap"));
        const long need = static_cast<long>(std::ceil(re - 0.5 - 1e-9));
        const long have = P.integer("flume.wall_layers") + P.integer("flume.dummy_layers");
        if (have < need)
            throw CaseError(key_where(c, P.source_of("flume.dummy_layers").empty()
                                             ? "flume.wall_layers"
                                             : "flume.dummy_layers") +
                            ": flume.wall_layers + flume.dummy_layers = " + std::to_string(have) +
                            ": expected at least " + std::to_string(need) +
                            " layers behind the walls' faces, so that the particles next to a "
                            "wall see every particle within max(mps.re_pnd, mps.re_lap) = " +
                            format_value(re) +
                            " l0 (6, the default, also gives the walls' own "
                            "particles a full number density)");
    }
    if (P.integer("load.average_window") % 2 == 0)
        throw CaseError(key_where(c, "load.average_window") + ": load.average_window = " +
                        std::to_string(P.integer("load.average_window")) +
                        ": expected an odd number of samples");
    const double gate = P.real("flume.gate_x");
    const bool has_gate = case_has_gate(P);
    if (P.real("flume.gate_open_time") > 0 && gate <= 0)
        throw CaseError(key_where(c, "flume.gate_open_time") +
                        ": flume.gate_open_time = " + format_value(P.real("flume.gate_open_time")) +
                        " with flume.gate_x = " + format_value(gate) +
                        ": expected a gate position inside the flume (0, flume.length) when "
                        "flume.gate_open_time > 0");
    if (has_gate && gate >= L)
        throw CaseError(key_where(c, "flume.gate_x") + ": flume.gate_x = " + format_value(gate) +
                        ": expected a position inside the flume (0, " + format_value(L) + ")");
    if (has_gate) {
        // Its layers (wall, then dummy) must fit before the flume's end, as the end wall's do
        // outside it; a gate cut short there would be one or two particles thick.
        const long layers = P.integer("flume.wall_layers") + P.integer("flume.dummy_layers");
        const long g = std::lround(gate / l0), nx = std::lround(L / l0);
        if (g + layers > nx)
            throw CaseError(key_where(c, "flume.gate_x") +
                            ": flume.gate_x = " + format_value(gate) + ": the gate's " +
                            std::to_string(layers) + " layers (flume.wall_layers + dummy_layers, " +
                            format_value(layers * l0) +
                            " m) do not fit before the flume's end at " + format_value(L) +
                            " m: expected flume.gate_x <= " + format_value((nx - layers) * l0));
    }
    const std::string& load_wall = P.str("load.wall");
    if ((load_wall == "gate" && !has_gate) ||
        (load_wall == "end" && !P.flag("flume.end_wall")) ||
        (load_wall == "upstream" && !P.flag("flume.upstream_wall")))
        throw CaseError(key_where(c, "load.wall") + ": load.wall = '" + load_wall +
                        "': the case builds no such wall (" +
                        (load_wall == "gate" ? "flume.gate_x" : "flume." + load_wall + "_wall") +
                        "); expected a wall the scene has");
    const std::string& name = P.str("case.name");
    if (name.find('/') != std::string::npos || name == "." || name == "..")
        throw CaseError(key_where(c, "case.name") + ": case.name = '" + name +
                        "': expected a plain name (it names the output folder): no '/', not '.' or '..'");
    // It names out/<name>/, the staging folder out/.<name>.partial and <name>.mp4 (kMaxNameBytes).
    // Unset (""), the case's folder gives the name, c.name.
    const std::string what =
        name.empty() ? "the case folder's name (case.name unset)" : "case.name";
    if (!name.empty() && name.find_first_not_of(" \t") == std::string::npos)
        throw CaseError(key_where(c, "case.name") +
                        ": case.name: expected a name (it names the output folder), not blanks");
    if (has_control_char(c.name))
        throw CaseError(key_where(c, "case.name") + ": " + what +
                        " holds a control character (a tab, a newline, ...); expected a plain "
                        "name (it names the output folder)");
    if (c.name.size() > kMaxNameBytes)
        throw CaseError(key_where(c, "case.name") + ": " + what + " is " +
                        std::to_string(c.name.size()) + " bytes long; expected at most " +
                        std::to_string(kMaxNameBytes) +
                        " (it names the output folder, its staging folder and the video)");
    // Against the end the run goes to: --end-time when given.
    const double t_end = end_time > 0 ? end_time : P.real("time.end");
    const std::string end_text = end_time > 0 ? "--end-time (" + format_value(end_time) + " s)"
                                              : "time.end (" + format_value(t_end) + " s)";
    for (const char* k : {"probes.interval", "output.interval"})
        if (P.real(k) > t_end)
            throw CaseError(key_where(c, k) + ": " + k + " = " + format_value(P.real(k)) +
                            ": expected at most " + end_text + " (--set " + k + "=" +
                            format_value(t_end) + " or less, or a later end)");
    if (c.fluid.empty() && n_bodies == 0)  // bodies alone (DEM in air) are a case too
        throw CaseError(f + ": no [[fluid_block]] block and no bodies: expected at least one "
                            "fluid block, [[body]] block or bodies.count > 0");
    const double eps = 1e-12;
    for (const auto& b : c.fluid) {
        if (!(b.x1 > b.x0)) throw CaseError(b.where + ": x1: expected x1 > x0");
        const double top = b.shape == "rect" ? b.y1 : b.y0 + std::max(b.depth_upstream,
                                                                      b.depth_downstream);
        if (b.shape == "rect" && !(b.y1 > b.y0)) throw CaseError(b.where + ": y1: expected y1 > y0");
        if (b.shape == "triangle" && b.depth_upstream <= 0 && b.depth_downstream <= 0)
            throw CaseError(b.where + ": depth_downstream: expected a depth > 0");
        if (b.x0 < -eps || b.x1 > L + eps || b.y0 < -eps || top > H + eps) {
            std::ostringstream os;
            os << b.where << ": block [" << b.x0 << ", " << b.x1 << "] x [" << b.y0 << ", " << top
               << "] m lies outside the flume [0, " << L << "] x [0, " << H
               << "] m: expected it inside the walls";
            throw CaseError(os.str());
        }
        // The gate is a slab of wall then dummy particles downstream of gate_x; its downstream
        // side holds nothing out, and a block inside the slab would take the gate's particles.
        if (has_gate && b.x1 > gate + eps)
            throw CaseError(
                b.where + ": x1 = " + format_value(b.x1) +
                ": the block reaches past the gate at flume.gate_x = " + format_value(gate) +
                " m: expected the fluid upstream of the gate (x1 <= flume.gate_x)");
    }
    check_run_size(c, end_time);  // before the loops below, which walk the lattice
    // A mistyped interval (1e-6 for 1e-2): every sample and frame time ends a step, every frame
    // time keeps a checkpoint (and writes a frame with rendering or output.vtp), every sample
    // is a row of load.csv. Refused before any work rather than found hours into the run.
    struct Many {
        const char* key;
        double most;
        const char* what;
        const char* fix;
    };
    for (const Many& m : {Many{"output.interval", kMaxFrames,
                               "frame times (each ends a step and keeps a checkpoint; with "
                               "rendering or output.vtp each writes a frame)",
                               "a larger output.interval"},
                          Many{"probes.interval", kMaxSamples,
                               "load samples (each ends a step and is a row of load.csv)",
                               "a larger probes.interval"}}) {
        const double n = std::floor(t_end / P.real(m.key) + 1e-9);  // after t = 0
        if (n > m.most)
            throw CaseError(key_where(c, m.key) + ": " + m.key + " = " +
                            format_value(P.real(m.key)) + " s: " + end_text + " gives " +
                            std::to_string(static_cast<long>(n)) + " " + m.what +
                            "; expected at most " + std::to_string(static_cast<long>(m.most)) +
                            " (" + m.fix + ")");
    }
    // Overlap: the blocks may touch but not share any area (blocks_overlap, an exact test of
    // the two shapes, where particles would be generated twice). And a block must hold at least
    // one of the scene's lattice points (i + 1/2) l0: one thinner than a particle would add no
    // water at all.
    for (std::size_t i = 0; i < c.fluid.size(); ++i) {
        const auto& a = c.fluid[i];
        // (the range runs past x1, which contains() tests itself, x1 included)
        if (!any_lattice_point(a.x0, a.x1 + 0.5 * l0, H, l0,
                               [&](double x, double y) { return a.contains(x, y); }))
            throw CaseError(a.where + ": the block holds no particle at particles.l0 = " +
                            format_value(l0) + " (expected a block at least one particle " +
                            "across, its particles at (i + 1/2) l0)");
        for (std::size_t j = i + 1; j < c.fluid.size(); ++j) {
            const auto& b = c.fluid[j];
            if (blocks_overlap(a, b))
                throw CaseError(b.where + ": overlaps " + a.where +
                                ": expected fluid blocks that do not share area (they may touch)");
        }
    }
    validate_bodies(c);
    validate_cache_dir(c);
    contact_sheet_times(c);
    peak_sheet_times(c);
    std::set<std::string> names;
    for (const auto& p : c.probes) {
        if (p.name.find_first_not_of(" \t") == std::string::npos)
            throw CaseError(p.where + ": name: expected a non-empty name (not blanks)");
        if (has_control_char(p.name))
            throw CaseError(p.where +
                            ": name: holds a control character (a tab, a newline, ...); "
                            "expected a name for a column of probes.csv");
        if (!names.insert(p.name).second)
            throw CaseError(p.where + ": name '" + p.name + "': expected a unique probe name");
        if (p.name.find_first_of(",\"\n") != std::string::npos)
            throw CaseError(p.where + ": name '" + p.name + "': expected no commas or quotes");
        if (p.kind == "pressure" && (p.x < 0 || p.x > L || p.y < 0 || p.y > H))
            throw CaseError(p.where + ": x, y: expected a point inside the flume");
        if (p.kind == "front" && (p.origin < 0 || p.origin > L))
            throw CaseError(p.where + ": origin = " + format_value(p.origin) +
                            ": expected a position along the flume, in [0, " + format_value(L) +
                            "] m (the front is measured from it)");
    }
}

bool has_control_char(const std::string& s) {
    return std::any_of(s.begin(), s.end(),
                       [](char ch) { return static_cast<unsigned char>(ch) < 0x20 || ch == 0x7f; });
}

}  // namespace surge::sim
