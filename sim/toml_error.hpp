#pragma once
// The one way a TOML syntax error is reported, for case files and bench studies.
#include <sstream>
#include <string>
#include <toml++/toml.h>

namespace surge::sim {

// "FILE:LINE:COLUMN: TOML syntax error: ..."
inline std::string toml_syntax_error(const std::string& file, const toml::parse_error& e) {
    std::ostringstream os;
    os << file << ":" << e.source().begin.line << ":" << e.source().begin.column
       << ": TOML syntax error: " << e.description();
    return os.str();
}

}  // namespace surge::sim
