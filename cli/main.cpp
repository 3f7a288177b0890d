// surge: command-line entry point. Subcommands live in cli/cmd_*.cpp.
#include <CLI/CLI.hpp>
#include <filesystem>
#include <iostream>

#include "cli/commands.hpp"
#include "sim/params.hpp"

int main(int argc, char** argv) {
    CLI::App app{"surge: MPS debris-flow surge simulator and headless renderer "
                 "(Beppu et al. 2011)"};
    app.set_version_flag("--version", std::string("surge ") + SURGE_VERSION);
    app.require_subcommand(1);
    int exit_code = surge::cli::kExitOk;
    surge::cli::add_run_command(app, exit_code);
    surge::cli::add_params_command(app, exit_code);
    surge::cli::add_render_command(app, exit_code);
    surge::cli::add_report_command(app, exit_code);
    surge::cli::add_bench_command(app, exit_code);
    surge::cli::add_compare_command(app, exit_code);
    // A mistyped command: CLI11 would only say that one is required.
    if (argc > 1 && argv[1][0] != '-') {
        std::string names;
        bool known = false;
        for (const CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
            known = known || sub->get_name() == argv[1];
            names += (names.empty() ? "" : ", ") + sub->get_name();
        }
        if (!known) {
            std::cerr << "surge: unknown command '" << argv[1] << "': expected one of " << names
                      << " (see surge --help)\n";
            return surge::cli::kExitBadInput;
        }
    }
    // `surge params > /dev/full`, `surge --help > /dev/full`: the text was not written, which
    // is not a success.
    auto with_stdout_written = [](int code) {
        std::cout.flush();
        if (std::cout) return code;
        std::cerr << "surge: cannot write to standard output\n";
        return code == surge::cli::kExitOk ? surge::cli::kExitOutputFailed : code;
    };
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        // --help and --version end the parse too, with 0: printed on standard output.
        const int code = app.exit(e);
        // A mistyped option (--endtime): CLI11 lists it among the arguments it did not expect.
        if (dynamic_cast<const CLI::ExtrasError*>(&e) && argc > 1) {
            const CLI::App* sub = nullptr;
            try {
                sub = app.get_subcommand(argv[1]);
            } catch (const CLI::OptionNotFound&) {
            }
            for (int k = 2; sub && k < argc; ++k) {
                const std::string given = argv[k];
                if (given.rfind("--", 0) != 0) continue;
                const std::string name = given.substr(0, given.find('='));
                std::string best;
                std::size_t best_d = 3;  // at most two edits
                for (const CLI::Option* o : sub->get_options())
                    for (const std::string& l : o->get_lnames())
                        if (const auto d = surge::sim::edit_distance(name, "--" + l); d < best_d) {
                            best_d = d;
                            best = "--" + l;
                        }
                if (!best.empty() && best != name)
                    std::cerr << "surge " << argv[1] << ": " << name << ": did you mean " << best
                              << "?\n";
            }
        }
        return code == 0 ? with_stdout_written(surge::cli::kExitOk) : surge::cli::kExitBadInput;
    } catch (const std::filesystem::filesystem_error& e) {
        // A path given that cannot be used (a link that loops, a name over 255 bytes) and
        // that a command met before its own checks: said as the command's own errors are,
        // the path first, then why.
        std::string who = "surge";
        for (const CLI::App* sub : app.get_subcommands()) who += " " + sub->get_name();
        std::cerr << who << ": ";
        if (!e.path1().empty())
            std::cerr << e.path1().string() << ": cannot use this path: " << e.code().message()
                      << "\n";
        else
            std::cerr << e.what() << "\n";
        return surge::cli::kExitBadInput;
    } catch (const std::exception& e) {
        std::cerr << "surge: unexpected error: " << e.what() << "\n";
        return surge::cli::kExitOutputFailed;
    }
    return with_stdout_written(exit_code);
}
