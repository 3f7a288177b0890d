#include "cli/bench_reference.hpp"

#include <cmath>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli/cli_util.hpp"
#include "cli/csv_table.hpp"

namespace fs = std::filesystem;

namespace surge::cli {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = 3.14159265358979323846;

// The gravity component normal to the bed, which is what sets hydrostatic pressure in the
// flume frame (the tank cases have no slope, so this is g there).
double g_normal(const sim::Case& c) {
    return c.params.real("physics.gravity") *
           std::cos(c.params.real("physics.slope_deg") * kPi / 180.0);
}

ErrorMeasure failed(const std::string& name, const std::string& why) { return {name, kNaN, why}; }

double last_time(const std::vector<double>& t) { return t.empty() ? kNaN : t.back(); }

std::vector<ErrorMeasure> hydrostatic(const sim::Case& c, const fs::path& dir) {
    std::vector<ErrorMeasure> out;
    const double rho = c.params.real("fluid.density");
    const double g = g_normal(c);
    if (c.fluid.empty()) return {failed("p_bottom_rel", "case has no fluid block")};
    const double H = c.fluid.front().y1;

    const sim::ProbeSpec* probe = nullptr;
    for (const auto& p : c.probes)
        if (p.name == "bottom" && p.kind == "pressure") probe = &p;
    if (!probe) {
        out.push_back(failed("p_bottom_rel", "case has no pressure probe 'bottom'"));
    } else {
        try {
            const CsvTable t = read_csv((dir / "probes.csv").string());
            const auto* ts = t.column("t_s");
            const auto* ps = t.column("bottom_Pa");
            if (!ts || !ps) throw std::runtime_error("probes.csv: no t_s or bottom_Pa column");
            const double mean = mean_from(*ts, *ps, 0.5 * last_time(*ts));
            const double ref = rho * g * (H - probe->y);
            out.push_back({"p_bottom_rel", (mean - ref) / ref,
                           "mean " + sig(mean) + " Pa vs " + sig(ref) + " Pa"});
        } catch (const std::exception& e) {
            out.push_back(failed("p_bottom_rel", e.what()));
        }
    }
    try {
        const CsvTable t = read_csv((dir / "load.csv").string());
        const auto* ts = t.column("t_s");
        const auto* ls = t.column("load_N");
        if (!ts || !ls) throw std::runtime_error("load.csv: no t_s or load_N column");
        const double mean = mean_from(*ts, *ls, 0.5 * last_time(*ts));
        const double ref = 0.5 * rho * g * H * H * c.params.real("load.width");
        out.push_back({"wall_load_rel", (mean - ref) / ref,
                       "mean " + sig(mean) + " N vs " + sig(ref) + " N"});
    } catch (const std::exception& e) {
        out.push_back(failed("wall_load_rel", e.what()));
    }
    return out;
}

ErrorMeasure dam_break(const sim::Case& c, const fs::path& dir, const fs::path& case_dir) {
    const char* name = "front_Z_rms";
    if (c.fluid.empty()) return failed(name, "case has no fluid block");
    const double a = c.fluid.front().x1;
    const double g = c.params.real("physics.gravity");
    const fs::path ref_path = case_dir / "reference" / "martin_moyce_1952.csv";
    try {
        const CsvTable ref = read_csv(ref_path.string());
        const CsvTable run = read_csv((dir / "probes.csv").string());
        const auto* T = ref.column("T");
        const auto* Z = ref.column("Z");
        const auto* ts = run.column("t_s");
        const auto* front = run.column("front_m");
        if (!T || !Z) throw std::runtime_error(ref_path.string() + ": no T or Z column");
        if (!ts || !front) throw std::runtime_error("probes.csv: no t_s or front_m column");
        const double t_per_T = 1.0 / std::sqrt(2.0 * g / a);
        // RMS of Z over the reference points, the run's time shifted by dT (in T units).
        auto rms = [&](double dT, int& used) {
            double sum = 0.0;
            used = 0;
            for (std::size_t i = 0; i < T->size(); ++i) {
                const double x = interpolate(*ts, *front, ((*T)[i] - dT) * t_per_T);
                if (!std::isfinite(x)) continue;  // the run ended before this reference point
                const double d = x / a - (*Z)[i];
                sum += d * d;
                ++used;
            }
            return used ? std::sqrt(sum / used) : kNaN;
        };
        int used = 0;
        const double err = rms(0.0, used);
        if (used == 0) return failed(name, "the run ended before the first reference point");
        // Diagnostic only, in the note: the experiment's time origin is uncertain (the gate
        // removal), so the best shift dT in [0, 0.5] tells an offset from a wrong front speed.
        double best = err, best_dT = 0.0;
        for (int k = 1; k <= 50; ++k) {
            int u = 0;
            const double e = rms(0.01 * k, u);
            if (u == used && e < best) {
                best = e;
                best_dT = 0.01 * k;
            }
        }
        std::ostringstream note;
        note.precision(3);
        note << used << " of " << T->size() << " reference points; shifted by the best dT = "
             << best_dT << " (T units): " << best;
        return {name, err, note.str()};
    } catch (const std::exception& e) {
        return failed(name, e.what());
    }
}

// Two bodies meeting head-on: e = -(relative velocity after) / (relative velocity before), from
// the first and last samples of the probes b0 and b1 (body_vx), against the input dem.restitution.
ErrorMeasure restitution(const sim::Case& c, const fs::path& dir) {
    const char* name = "restitution_rel";
    try {
        const CsvTable run = read_csv((dir / "probes.csv").string());
        const auto* b0 = run.column("b0_m_s");
        const auto* b1 = run.column("b1_m_s");
        if (!b0 || !b1 || b0->size() < 2)
            throw std::runtime_error("probes.csv: no b0_m_s and b1_m_s columns (body_vx probes)");
        const double before = b0->front() - b1->front(), after = b0->back() - b1->back();
        if (before <= 0) throw std::runtime_error("the bodies do not approach each other");
        // Still approaching at the end (the run ended before the contact, or inside it): no
        // bounce to measure, rather than e = -1.
        if (after > 0)
            throw std::runtime_error("the bodies still approach each other at the end of the "
                                     "run: no complete contact to measure (run longer)");
        const double e_in = c.params.real("dem.restitution");
        const double e = -after / before;
        std::ostringstream note;
        note.precision(4);
        note << "e = " << e << " for input " << e_in;
        return {name, e / e_in - 1.0, note.str()};
    } catch (const std::exception& e) {
        return failed(name, e.what());
    }
}

ErrorMeasure water_slope(const sim::Case& c, const fs::path& dir) {
    const char* name = "final_load_rel";
    const sim::FluidBlock* tri = nullptr;
    for (const auto& b : c.fluid)
        if (b.shape == "triangle") tri = &b;
    if (!tri) return failed(name, "case has no triangle fluid block");
    try {
        const auto j = nlohmann::json::parse(read_file(dir / "summary.json"));
        const double final_load = j.at("load").at("final_load_N").get<double>();
        const double h = tri->depth_downstream;
        const double ref = 0.5 * c.params.real("fluid.density") * g_normal(c) * h * h *
                           c.params.real("load.width");
        return {name, (final_load - ref) / ref, sig(final_load) + " N vs " + sig(ref) + " N"};
    } catch (const std::exception& e) {
        return failed(name, e.what());
    }
}

}  // namespace

std::string reference_case(const sim::Case& c, fs::path* folder) {
    // By the case's name, or its folder's (a copy of a case that renamed itself), else by the
    // nearest case it extends that has one: a variant of the dam break (extends =
    // "../dam_break") is measured against Martin & Moyce as the dam break is. The data are
    // those of the nearest case from there up the chain that has a reference/ folder (a
    // variant kept in a folder of the same name, x/dam_break, has none of its own).
    auto folder_of = [&](std::size_t k) {
        return k == 0 ? fs::path(c.dir) : fs::path(c.files[k]).parent_path();
    };
    for (std::size_t k = 0; k < c.files.size(); ++k)
        for (const char* known : {"hydrostatic", "dam_break", "water_slope", "restitution"}) {
            if (!((k == 0 && c.name == known) || folder_of(k).filename() == known)) continue;
            if (folder) {
                *folder = folder_of(k);
                std::error_code ec;
                for (std::size_t m = k; m < c.files.size(); ++m)
                    if (fs::is_directory(folder_of(m) / "reference", ec)) {
                        *folder = folder_of(m);
                        break;
                    }
            }
            return known;
        }
    return "";
}

std::vector<ErrorMeasure> reference_errors(const sim::Case& c, const std::string& run_dir) {
    fs::path case_dir;
    const std::string ref = reference_case(c, &case_dir);
    const fs::path dir(run_dir);
    if (ref == "hydrostatic") return hydrostatic(c, dir);
    if (ref == "dam_break") return {dam_break(c, dir, case_dir)};
    if (ref == "water_slope") return {water_slope(c, dir)};
    if (ref == "restitution") return {restitution(c, dir)};
    return {};
}

}  // namespace surge::cli
