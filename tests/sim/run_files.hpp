#pragma once
// Reading a run's output files in the tests: CSV rows as numbers, summary.json.
#include <cctype>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

namespace surge::test {

// Numeric rows of a CSV file; '#' lines are skipped, a non-numeric row is the header (stored in
// *header when given).
inline std::vector<std::vector<double>> read_csv(const std::filesystem::path& p,
                                                 std::vector<std::string>* header) {
    std::ifstream f(p);
    std::string line;
    std::vector<std::vector<double>> rows;
    while (std::getline(f, line)) {
        if (line.empty() || line[0] == '#') continue;
        std::stringstream ss(line);
        std::string cell;
        std::vector<std::string> cells;
        while (std::getline(ss, cell, ',')) cells.push_back(cell);
        if (!std::isdigit(static_cast<unsigned char>(cells[0][0])) && cells[0][0] != '-') {
            if (header) *header = cells;
            continue;
        }
        std::vector<double> r;
        for (auto& c : cells) r.push_back(std::stod(c));
        rows.push_back(r);
    }
    return rows;
}

inline nlohmann::json read_json(const std::filesystem::path& p) {
    std::ifstream f(p);
    return nlohmann::json::parse(f);
}

}  // namespace surge::test
