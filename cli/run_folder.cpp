#include "cli/run_folder.hpp"

#include <iostream>
#include <stdexcept>
#include <string>

#include "cli/csv_table.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace surge::cli {

void load_parameters(const json& params, sim::Params& p, const std::string& source, int& skipped) {
    for (auto it = params.begin(); it != params.end(); ++it) {
        const sim::ParamSpec* spec = sim::find_scalar_param(it.key());
        if (!spec) {
            ++skipped;
            continue;
        }
        const json& v = it.value();
        sim::ParamValue value;
        switch (spec->type) {
            case sim::ParamType::Real:
                if (!v.is_number())
                    throw sim::ParamError(source + ": " + it.key() + ": not a number");
                value = v.get<double>();
                break;
            case sim::ParamType::Int:
                if (!v.is_number_integer())
                    throw sim::ParamError(source + ": " + it.key() + ": not an integer");
                value = v.get<std::int64_t>();
                break;
            case sim::ParamType::Bool:
                if (!v.is_boolean())
                    throw sim::ParamError(source + ": " + it.key() + ": not a boolean");
                value = v.get<bool>();
                break;
            case sim::ParamType::String:
                if (!v.is_string())
                    throw sim::ParamError(source + ": " + it.key() + ": not a string");
                value = v.get<std::string>();
                break;
        }
        p.set(it.key(), value, source);
    }
}

namespace {
// load.<key> of summary.json as a number: `fallback` when absent or null (no impact), else a
// message naming the key and what it holds (it was the JSON library's "type must be number,
// but is string", naming neither).
double load_number(const json& load, const char* key, double fallback, const fs::path& dir) {
    if (!load.contains(key) || load[key].is_null()) return fallback;
    if (!load[key].is_number())
        throw std::runtime_error((dir / "summary.json").string() + ": load." + key +
                                 ": expected a number of seconds, found " + load[key].dump());
    return load[key].get<double>();
}
}  // namespace

sim::RunRecord load_record(const fs::path& dir, const json& summary, const std::string& who) {
    sim::RunRecord rec;
    if (summary.contains("load") && summary["load"].is_object()) {
        rec.impact_time = load_number(summary["load"], "impact_time_s", -1.0, dir);
        const double after = load_number(summary["load"], "peak_time_after_impact_s", -1.0, dir);
        if (rec.impact_time >= 0.0 && after >= 0.0) rec.peak_time = rec.impact_time + after;
        // Written as null when there is no reference; a summary from before they were.
        for (auto [key, field] :
             {std::pair{"still_water_N", &rec.still_water_N},
              std::pair{"still_water_with_bodies_N", &rec.still_water_with_bodies_N}})
            if (summary["load"].contains(key) && summary["load"][key].is_number())
                *field = summary["load"][key].get<double>();
    }
    const fs::path csv = dir / "load.csv";
    if (!fs::is_regular_file(csv)) {
        std::cerr << who << ": " << csv.string() << ": missing; load.png will be empty\n";
        return rec;
    }
    const CsvTable t = read_csv(csv.string());
    const auto* ts = t.column("t_s");
    const auto* load = t.column("load_N");
    const auto* avg = t.column("load_avg_N");
    if (ts && load && avg) {
        rec.t = *ts;
        rec.load = *load;
        rec.load_avg = *avg;
    } else {
        std::cerr << who << ": " << csv.string()
                  << ": expected columns t_s,load_N,load_avg_N; load.png will be empty\n";
    }
    return rec;
}

}  // namespace surge::cli
