// `surge compare ACTUAL REFERENCE`: an image-based smoke test. Compares a rendered PNG (a frame,
// a contact sheet, load.png) with a reference kept from a good run, within a tolerance, and
// exits 0 when they match, 1 when they differ, 2 when either cannot be read; with --diff it
// writes a picture of where they differ. The image tests of the renderer use the same check
// (render/image_compare.hpp).
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>

#include "cli/cli_util.hpp"
#include "cli/commands.hpp"

#ifdef SURGE_HAVE_RENDER
#include "render/image_compare.hpp"
#include "render/png_writer.hpp"
#endif

namespace surge::cli {

namespace fs = std::filesystem;

int compare_images_command(const CompareArgs& a) {
#ifndef SURGE_HAVE_RENDER
    (void)a;
    std::cerr << "surge compare: this surge was built without render/ (SURGE_BUILD_RENDER=OFF)\n";
    return kExitBadInput;
#else
    if (!a.diff.empty()) {
        // Checked before the comparison: a picture that cannot be written fails now, and an
        // existing file that is not a PNG (someone's notes) is not written over.
        std::error_code ec;
        const fs::path diff(a.diff);
        const fs::path parent = diff.has_parent_path() ? diff.parent_path() : fs::path(".");
        std::string why;
        if (fs::is_symlink(diff, ec) && !fs::exists(diff, ec))
            why = "a symbolic link to " + fs::read_symlink(diff, ec).string() +
                  ", which does not exist (or loops); expected the path of the PNG to write";
        else if (diff.filename().string().size() > 255)
            why = "its name is " + std::to_string(diff.filename().string().size()) +
                  " bytes long; expected at most 255";
        else if (fs::is_directory(diff, ec))
            why = "is a folder; expected the path of the PNG to write";
        else if (!fs::is_directory(parent, ec))
            why = "its folder " + parent.string() + " does not exist";
        else if (::access(parent.c_str(), W_OK) != 0)
            why = "its folder " + parent.string() + " is not writable";
        else if (fs::exists(diff, ec) && !is_png_file(diff))
            why = "exists and is not a PNG: not written over";
        else if (fs::exists(diff, ec)) {
            // An earlier difference picture: opened for writing without truncating it, so
            // whether it can be replaced is known before the comparison, which it must not hide.
            const int fd = ::open(diff.c_str(), O_WRONLY | O_CLOEXEC);
            if (fd < 0)
                why = std::string("cannot be written: ") + std::strerror(errno);
            else
                ::close(fd);
        } else {
            // Created and removed again: a folder that takes no new file (a read-only or
            // special file system, which access() passes for root) fails now.
            const int fd = ::open(diff.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
            if (fd < 0) {
                why = std::string("cannot be created: ") + std::strerror(errno);
            } else {
                ::close(fd);
                fs::remove(diff, ec);
            }
        }
        if (!why.empty()) {
            std::cerr << "surge compare: --diff " << a.diff << ": " << why << "\n";
            return kExitBadInput;
        }
        for (const std::string& in : {a.actual, a.reference})
            if (a.diff == in || fs::equivalent(a.diff, in, ec)) {
                std::cerr << "surge compare: --diff " << a.diff
                          << ": is one of the images compared; expected another file\n";
                return kExitBadInput;
            }
    }
    // A pipe or a device would be read until it ends, which it may never do (a FIFO no one
    // writes): only files are compared.
    for (const std::string& in : {a.actual, a.reference}) {
        std::error_code ec;
        if (fs::exists(in, ec) && !fs::is_regular_file(in, ec) && !fs::is_directory(in, ec)) {
            std::cerr << "surge compare: " << in
                      << ": not a regular file (a pipe, a device?): expected a PNG file\n";
            return kExitBadInput;
        }
    }
    render::Image actual, reference;
    try {
        actual = render::read_png(a.actual);
        reference = render::read_png(a.reference);
    } catch (const std::exception& e) {
        std::cerr << "surge compare: " << e.what() << "\n";
        return kExitBadInput;
    }
    render::ImageTolerance tol;
    if (a.per_pixel >= 0) tol.per_pixel = a.per_pixel;
    if (a.max_fraction >= 0) tol.max_fraction = a.max_fraction;
    const render::ImageComparison c = render::compare_images(actual, reference, tol);
    if (!c.same_size) {
        std::cout << "surge compare: " << a.actual << " is " << actual.width << "x" << actual.height
                  << ", " << a.reference << " is " << reference.width << "x" << reference.height
                  << ": differ\n";
        if (!a.diff.empty())
            std::cout << "surge compare: no difference image for pictures of two sizes: " << a.diff
                      << " is not written"
                      << (fs::exists(a.diff) ? " (what is there is older)" : "") << "\n";
        return kExitDiffer;
    }
    std::cout << "surge compare: " << a.actual << " against " << a.reference << ": " << c.summary()
              << " (tolerance " << tol.per_pixel << " per channel, at most "
              << 100.0 * tol.max_fraction << " % of the pixels): " << (c.match ? "match" : "differ")
              << "\n";
    if (!a.diff.empty()) {
        try {
            render::write_png(a.diff, c.diff, render::PngSpeed::Small);
            std::cout << "surge compare: the differences are in " << a.diff
                      << " (red: beyond the tolerance, amber: within it)\n";
        } catch (const std::exception& e) {
            std::cerr << "surge compare: " << e.what() << "\n";
            return kExitOutputFailed;
        }
    }
    return c.match ? kExitOk : kExitDiffer;
#endif
}

void add_compare_command(CLI::App& app, int& exit_code) {
    auto args = std::make_shared<CompareArgs>();
    CLI::App* cmd = app.add_subcommand(
        "compare",
        "Compare a rendered PNG with a reference within a tolerance (image smoke test): exit 0 "
        "when they match, 1 when they differ, 2 when one cannot be read");
    cmd->add_option("actual", args->actual, "The image to check (PNG)")->required();
    cmd->add_option("reference", args->reference, "The reference image (PNG)")->required();
#ifdef SURGE_HAVE_RENDER
    const render::ImageTolerance defaults;
    const std::string per_pixel_default = " (default " + std::to_string(defaults.per_pixel) + ")";
    std::ostringstream fraction_default;
    fraction_default << " (default " << defaults.max_fraction << ")";
#else
    const std::string per_pixel_default;
    const std::ostringstream fraction_default;
#endif
    cmd->add_option(
           "--per-pixel", args->per_pixel,
           "A pixel differs when a channel is off by more than this, 0-255" + per_pixel_default)
        ->check(whole_number(0, 255));
    cmd->add_option("--max-fraction", args->max_fraction,
                    "At most this fraction of the pixels may differ, 0-1" + fraction_default.str())
        ->check(fraction());
    cmd->add_option("--diff", args->diff, "Write a picture of the differences here (PNG)")
        ->check(CLI::Validator(
            [](std::string& text) -> std::string {
                return text.empty() ? "'': expected the path of the PNG to write" : "";
            },
            "PNG"));
    cmd->callback([args, &exit_code] { exit_code = compare_images_command(*args); });
}

}  // namespace surge::cli
