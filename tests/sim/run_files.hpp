#pragma once
// Helpers of the sim tests: a run's output files (CSV rows as numbers, summary.json), and the
// OpenMP wait policy lifted for a test that needs the CG's thread team.
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace surge::test {

// Numeric rows of a CSV file; '#' lines are skipped, and the first other line is the header
// when it is not numeric (stored in *header when given). Every later cell must be a number
// ("nan" and "inf" are read as such, so a check of the values sees them); anything else throws,
// naming the file and the line, so no row is passed over unseen.
inline std::vector<std::vector<double>> read_csv(const std::filesystem::path& p,
                                                 std::vector<std::string>* header) {
    std::ifstream f(p);
    if (!f) throw std::runtime_error(p.string() + ": cannot be read");
    std::string line;
    std::vector<std::vector<double>> rows;
    bool first = true;
    int line_no = 0;
    while (std::getline(f, line)) {
        ++line_no;
        if (line.empty() || line[0] == '#') continue;
        std::stringstream ss(line);
        std::string cell;
        std::vector<std::string> cells;
        while (std::getline(ss, cell, ',')) cells.push_back(cell);
        auto number = [](const std::string& c, double& v) {
            char* end = nullptr;
            v = std::strtod(c.c_str(), &end);
            return !c.empty() && end == c.c_str() + c.size();
        };
        std::vector<double> r;
        bool numeric = !cells.empty();
        for (const auto& c : cells) {
            double v = 0;
            numeric = numeric && number(c, v);
            r.push_back(v);
        }
        if (first && !numeric) {
            if (header) *header = cells;
            first = false;
            continue;
        }
        first = false;
        if (!numeric)
            throw std::runtime_error(p.string() + ":" + std::to_string(line_no) +
                                     ": a cell that is not a number: " + line);
        rows.push_back(r);
    }
    return rows;
}

// The CG forms no thread team under OMP_WAIT_POLICY=PASSIVE (the test command sets it, for
// speed on a shared machine); a test that compares thread counts sets "active" while it runs.
struct ActiveWaitPolicy {
    std::string saved;
    bool had = false;
    ActiveWaitPolicy() {
        if (const char* v = std::getenv("OMP_WAIT_POLICY")) {
            had = true;
            saved = v;
        }
        setenv("OMP_WAIT_POLICY", "active", 1);
    }
    ~ActiveWaitPolicy() {
        if (had)
            setenv("OMP_WAIT_POLICY", saved.c_str(), 1);
        else
            unsetenv("OMP_WAIT_POLICY");
    }
    ActiveWaitPolicy(const ActiveWaitPolicy&) = delete;
    ActiveWaitPolicy& operator=(const ActiveWaitPolicy&) = delete;
};

inline nlohmann::json read_json(const std::filesystem::path& p) {
    std::ifstream f(p);
    return nlohmann::json::parse(f);
}

}  // namespace surge::test
