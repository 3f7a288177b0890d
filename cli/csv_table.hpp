#pragma once
// Numeric CSV tables: the files surge writes (load.csv, probes.csv) and the reference data in
// cases/*/reference/. One header line of column names; lines starting with '#' are comments,
// which is how the reference files cite their source. An empty cell reads as NaN.
#include <string>
#include <string_view>
#include <vector>

namespace surge::cli {

struct CsvTable {
    std::vector<std::string> names;
    std::vector<std::vector<double>> columns;  // columns[k] belongs to names[k]

    // nullptr when the table has no such column.
    const std::vector<double>* column(std::string_view name) const;
    std::size_t rows() const { return columns.empty() ? 0 : columns.front().size(); }
};

// Throws std::runtime_error naming the file and line of what could not be read.
CsvTable read_csv(const std::string& path);

// y(xq) by linear interpolation; x ascending. NaN outside [x.front(), x.back()] so that a
// reference point past the end of a run is never compared with an extrapolated value.
double interpolate(const std::vector<double>& x, const std::vector<double>& y, double xq);

// Mean of y over the samples with x >= x_from; NaN when there are none.
double mean_from(const std::vector<double>& x, const std::vector<double>& y, double x_from);

}  // namespace surge::cli
