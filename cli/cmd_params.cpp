// `surge params`: the parameter table as Markdown (committed as docs/parameters.md).
#include <iostream>

#include "cli/commands.hpp"
#include "sim/params.hpp"

namespace surge::cli {

void add_params_command(CLI::App& app, int& exit_code) {
    auto* cmd = app.add_subcommand("params", "Print every case parameter as a Markdown table");
    cmd->callback([&exit_code] {
        std::cout << sim::parameters_markdown();
        exit_code = kExitOk;
    });
}

}  // namespace surge::cli
