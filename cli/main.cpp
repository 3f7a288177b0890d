// surge: command-line entry point. Subcommands live in cli/cmd_*.cpp.
#include <CLI/CLI.hpp>
#include <filesystem>
#include <iostream>

#include "cli/commands.hpp"
#include "sim/params.hpp"

namespace {

// The commands' names, "run, params, ...".
std::string command_names(CLI::App& app) {
    std::string names;
    for (const CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; }))
        names += (names.empty() ? "" : ", ") + sub->get_name();
    return names;
}

// CLI11's own words for a command line it cannot take, said as the commands' errors are: the
// option or argument first, then what was expected. Messages of the options' own checks
// ("--threads: 'abc': expected a whole number ...") are already so, and pass unchanged.
std::string parse_error_text(const CLI::ParseError& e, const std::string& commands) {
    const std::string m = e.what();
    auto ends_with = [&m](const std::string& tail) {
        return m.size() >= tail.size() && m.compare(m.size() - tail.size(), tail.size(), tail) == 0;
    };
    if (m == "A subcommand is required") return "expected a command: one of " + commands;
    if (ends_with(" is required")) {  // "case is required", "--out is required"
        const std::string name = m.substr(0, m.size() - 12);
        return (name.rfind('-', 0) == 0 ? name + " is missing" : "no " + name + " given") +
               ": expected it on the command line";
    }
    if (const auto colon = m.find(": "); colon != std::string::npos) {
        const std::string what = m.substr(0, colon), rest = m.substr(colon + 2);
        if (rest.rfind("At Most 1 required but received ", 0) == 0)
            return what + ": given " + rest.substr(32) + " times; expected it once";
        if (ends_with(" missing"))  // "--threads: 1 required INT:INT in 1 to 256 missing"
            return what + ": a value is missing after it; expected " +
                   (what == "--set"                           ? std::string("key=value")
                    : rest.find("INT") != std::string::npos   ? std::string("a whole number")
                    : rest.find("FLOAT") != std::string::npos ? std::string("a number")
                                                              : std::string("a value"));
    }
    return m;
}

}  // namespace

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
        bool known = false;
        for (const CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; }))
            known = known || sub->get_name() == argv[1];
        if (!known) {
            std::cerr << "surge: unknown command '" << argv[1] << "': expected one of "
                      << command_names(app) << " (see surge --help)\n";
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
        if (e.get_exit_code() == 0) {
            app.exit(e);
            return with_stdout_written(surge::cli::kExitOk);
        }
        // The rest as the commands' own errors are said: who, what, what was expected.
        const bool named = argc > 1 && argv[1][0] != '-';
        const std::string who = named ? std::string("surge ") + argv[1] : std::string("surge");
        std::cerr << who << ": " << parse_error_text(e, command_names(app)) << " (see " << who
                  << " --help)\n";
        const int code = surge::cli::kExitBadInput;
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
        return code;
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
