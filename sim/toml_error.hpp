#pragma once
// The one way a TOML syntax error is reported, for case files and bench studies, and the one
// check of a number TOML reads wrongly without a word.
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

// The longest line a case file or study may have. A key nested N tables deep takes a line of at
// least 2N bytes (a header or dotted key spells its whole path, and toml++ caps inline tables at
// 256 levels), and toml++ 3.3 overflows its stack past about 30,000 levels: a segfault, not an
// error. Capping the line caps the depth at 10,000, which it reads.
constexpr std::size_t kMaxTomlLineBytes = 20000;
// "FILE:LINE: a line of N bytes; ..." for the first line longer than that, or "".
inline std::string overlong_toml_line(const std::string& file) {
    std::ifstream in(file, std::ios::binary);
    std::string line;
    for (std::size_t n = 1; std::getline(in, line); ++n)
        if (line.size() > kMaxTomlLineBytes)
            return file + ":" + std::to_string(n) + ": a line of " + std::to_string(line.size()) +
                   " bytes; expected at most " + std::to_string(kMaxTomlLineBytes) +
                   " (a longer line could hold a key nested deeper than the TOML reader "
                   "takes)";
    return "";
}

// Whether a float node that reads as 0 was written as a non-zero number too small for a double
// (1e-400): toml++ rounds it to 0 without a word, which would turn a mistyped tolerance or
// viscosity into a different model. The literal is read back from the file.
// Returns that literal, or "" when it is none.
inline std::string literal_underflows(const toml::node& n) {
    const toml::source_region& src = n.source();
    if (!src.path || src.begin.line == 0 || src.begin.line != src.end.line) return "";
    std::ifstream in(*src.path);
    std::string line;
    for (toml::source_index k = 0; k < src.begin.line && std::getline(in, line); ++k) {
    }
    if (!in || src.begin.column == 0 || src.end.column <= src.begin.column) return "";
    const std::string literal =
        line.substr(src.begin.column - 1, src.end.column - src.begin.column);
    for (char ch : literal) {
        if (ch == 'e' || ch == 'E') break;  // only the mantissa's digits count
        if (ch >= '1' && ch <= '9') return literal;
    }
    return "";
}

}  // namespace surge::sim
