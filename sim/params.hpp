#pragma once
// The one table of parameters. Every case-file key is declared here once (name, type, default,
// unit, valid range, description); the case loader, `--set key=value`, `surge params`
// (docs/parameters.md) and the error messages are all generated from it.
#include <cstdint>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace surge::sim {

enum class ParamType { Real, Int, Bool, String };

struct ParamSpec {
    std::string key;          // "section.name"; block keys are "block[].name"
    ParamType type;
    std::string default_value;  // as written in TOML; empty for block keys without default
    std::string unit;
    std::string description;
    double min = -std::numeric_limits<double>::infinity();
    double max = std::numeric_limits<double>::infinity();
    std::vector<std::string> choices;  // for String parameters with a fixed set of values
    bool min_exclusive = false;        // min itself not allowed (e.g. > 0)
};

using ParamValue = std::variant<double, std::int64_t, bool, std::string>;

// Error in a parameter: the message names the source (file or --set), the key and what was
// expected.
class ParamError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

const std::vector<ParamSpec>& parameter_table();
const ParamSpec* find_param(std::string_view key);
// A scalar parameter (a case-file [section] key or --set key), not a block key such as
// "probe[].x"; nullptr when there is none.
const ParamSpec* find_scalar_param(std::string_view key);
// Levenshtein distance, for "did you mean" suggestions (keys, options).
std::size_t edit_distance(std::string_view a, std::string_view b);
// "unknown parameter 'key' (did you mean '...'?) (see `surge params`)": the hint names the
// table's key nearest in spelling, or the keys of that name in other sections.
std::string unknown_parameter(const std::string& key);
std::string type_name(ParamType t);

// Checks a value against its spec; returns "" or what was expected.
std::string check_value(const ParamSpec& spec, const ParamValue& value);
// Parses the text form of a value (for --set) into the spec's type; throws ParamError.
ParamValue parse_value(const ParamSpec& spec, const std::string& text, const std::string& source);
std::string format_value(const ParamValue& v);

// Scalar parameters of one case: defaults from the table, overridden by the case file (and the
// files it extends) and by --set.
class Params {
public:
    Params();  // all defaults
    // Sets a value after checking key, type and range; `source` names the file or "--set".
    void set(const std::string& key, const ParamValue& value, const std::string& source);

    double real(const std::string& key) const;
    std::int64_t integer(const std::string& key) const;
    bool flag(const std::string& key) const;
    const std::string& str(const std::string& key) const;

    const std::map<std::string, ParamValue>& values() const { return values_; }
    // Where the value of `key` was last set (a file, "file:line", "--set"), "" for a default:
    // for errors found later, by a check that spans several keys.
    std::string source_of(const std::string& key) const;

private:
    const ParamValue& get(const std::string& key, ParamType type) const;
    std::map<std::string, ParamValue> values_;
    std::map<std::string, std::string> sources_;
};

// The table as a Markdown document (docs/parameters.md).
std::string parameters_markdown();

}  // namespace surge::sim
