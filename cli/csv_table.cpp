#include "cli/csv_table.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <stdexcept>

namespace surge::cli {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<std::string_view> split(std::string_view line) {
    std::vector<std::string_view> cells;
    std::size_t start = 0;
    for (;;) {
        const std::size_t comma = line.find(',', start);
        cells.push_back(
            line.substr(start, comma == std::string_view::npos ? comma : comma - start));
        if (comma == std::string_view::npos) break;
        start = comma + 1;
    }
    return cells;
}

std::string_view trim(std::string_view s) {
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
        s.remove_suffix(1);
    return s;
}

}  // namespace

const std::vector<double>* CsvTable::column(std::string_view name) const {
    for (std::size_t k = 0; k < names.size(); ++k)
        if (names[k] == name) return &columns[k];
    return nullptr;
}

CsvTable read_csv(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error(path + ": cannot open");
    CsvTable table;
    std::string line;
    int line_no = 0;
    bool have_header = false;
    while (std::getline(in, line)) {
        ++line_no;
        const std::string_view text = trim(line);
        if (text.empty() || text.front() == '#') continue;
        const auto cells = split(text);
        if (!have_header) {
            for (const auto c : cells) table.names.emplace_back(trim(c));
            table.columns.resize(table.names.size());
            have_header = true;
            continue;
        }
        if (cells.size() != table.names.size())
            throw std::runtime_error(path + ":" + std::to_string(line_no) + ": expected " +
                                     std::to_string(table.names.size()) + " cells, found " +
                                     std::to_string(cells.size()));
        for (std::size_t k = 0; k < cells.size(); ++k) {
            const std::string_view c = trim(cells[k]);
            double v = kNaN;
            if (!c.empty()) {
                const auto [ptr, ec] = std::from_chars(c.data(), c.data() + c.size(), v);
                if (ec != std::errc() || ptr != c.data() + c.size())
                    throw std::runtime_error(path + ":" + std::to_string(line_no) + ": '" +
                                             std::string(c) + "' is not a number");
            }
            table.columns[k].push_back(v);
        }
    }
    if (!have_header) throw std::runtime_error(path + ": no header line");
    return table;
}

double interpolate(const std::vector<double>& x, const std::vector<double>& y, double xq) {
    const std::size_t n = std::min(x.size(), y.size());
    if (n == 0 || !(xq >= x.front()) || !(xq <= x[n - 1])) return kNaN;
    const auto it = std::lower_bound(x.begin(), x.begin() + n, xq);
    const std::size_t i = static_cast<std::size_t>(it - x.begin());
    if (x[i] == xq || i == 0) return y[i];
    const double w = (xq - x[i - 1]) / (x[i] - x[i - 1]);
    return y[i - 1] + w * (y[i] - y[i - 1]);
}

double mean_from(const std::vector<double>& x, const std::vector<double>& y, double x_from) {
    double sum = 0.0;
    std::size_t count = 0;
    for (std::size_t i = 0; i < std::min(x.size(), y.size()); ++i) {
        if (x[i] >= x_from && std::isfinite(y[i])) {
            sum += y[i];
            ++count;
        }
    }
    return count ? sum / count : kNaN;
}

}  // namespace surge::cli
