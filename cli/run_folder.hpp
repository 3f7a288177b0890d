#pragma once
// A finished run's folder read back: the parameters its summary.json recorded, and its load.csv
// as a RunRecord. `surge render` re-renders from them, `surge report` draws the load plot of a
// run made without rendering from them.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "sim/frame.hpp"
#include "sim/params.hpp"

namespace surge::cli {

// summary.json's "parameters" back into `p`, each checked as a case file's would be (type and
// range; throws sim::ParamError naming `source` and the key). Keys this surge does not know (a
// newer or older version wrote the summary) are skipped and counted in `skipped`.
void load_parameters(const nlohmann::json& params, sim::Params& p, const std::string& source,
                     int& skipped);

// load.csv and summary.json's impact and peak times as the run's record. A missing load.csv or
// one without the columns t_s, load_N and load_avg_N leaves the record's load empty and says
// so on stderr, prefixed with `who` ("surge render"); a load.csv that cannot be read throws.
sim::RunRecord load_record(const std::filesystem::path& dir, const nlohmann::json& summary,
                           const std::string& who);

}  // namespace surge::cli
