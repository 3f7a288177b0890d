#pragma once
// Small pieces shared by the render, report and bench subcommands.
#include <filesystem>
#include <string>

namespace surge::cli {

// Creates the directory if needed and proves it writable; "" or the reason.
std::string prepare_out_dir(const std::filesystem::path& dir);

// The whole file as bytes; throws std::runtime_error naming the path.
std::string read_file(const std::filesystem::path& path);

// Shortest text that reads back as the same double ("0.0017859375", "1e-08"): the form a
// --set value is given in, so a study's grid value and the run's parameter print alike.
std::string shortest(double v);

// `v` with `digits` significant digits, for tables.
std::string sig(double v, int digits = 4);

// `path` relative to `base` (both made absolute first); for links between output folders.
std::string relative_link(const std::filesystem::path& path, const std::filesystem::path& base);

}  // namespace surge::cli
