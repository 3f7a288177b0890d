#pragma once
// The one way a TOML syntax error is reported, for case files and bench studies.
#include <fstream>
#include <sstream>
#include <string>
#include <toml++/toml.h>

namespace surge::sim {

// "FILE:LINE:COLUMN: TOML syntax error: ..."
inline std::string toml_syntax_error(const std::string& file, const toml::parse_error& e) {
    std::string what(e.description());
    // toml++ 3.3 garbles a quoted key it cannot redefine ("titime.end" for "time.end"): name
    // the key as the file writes it, from the start of the line the error is on.
    if (what.find("cannot redefine existing") != std::string::npos) {
        std::ifstream in(file);
        std::string line;
        for (auto n = e.source().begin.line; n > 0 && std::getline(in, line); --n) {
        }
        const auto eq = line.find('=');
        const auto quote = what.find('\'');
        if (in && eq != std::string::npos && quote != std::string::npos) {
            std::string key = line.substr(0, eq);
            key.erase(0, key.find_first_not_of(" \t"));
            key.erase(key.find_last_not_of(" \t") + 1);
            what = what.substr(0, quote) + key + " (a key given twice)";
        }
    }
    std::ostringstream os;
    os << file << ":" << e.source().begin.line << ":" << e.source().begin.column
       << ": TOML syntax error: " << what;
    return os.str();
}

}  // namespace surge::sim
