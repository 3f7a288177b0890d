#pragma once
// Helpers of the sim tests: a run's output files (CSV rows as numbers, summary.json), and the
// OpenMP wait policy lifted for a test that needs the CG's thread team.
#include <cctype>
#include <cstdlib>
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
