#pragma once
// One file per subcommand; each registers itself on the CLI11 app and returns the exit code
// through the shared `exit_code`.
#include <CLI/CLI.hpp>

namespace surge::cli {

// Exit codes of the `surge` executable.
inline constexpr int kExitOk = 0;
inline constexpr int kExitBadInput = 2;    // case file, --set value, output directory
inline constexpr int kExitUnstable = 3;    // the run went unstable and stopped
inline constexpr int kExitOutputFailed = 4;  // a requested output (video, images) failed

void add_run_command(CLI::App& app, int& exit_code);
void add_params_command(CLI::App& app, int& exit_code);

}  // namespace surge::cli
