#pragma once
// Image comparison against the reference PNGs in media/reference/. Rendering with OSMesa is
// deterministic (docs/rendering.md), so the tolerances are tight; they still allow a few edge pixels
// to move, which is what a different llvmpipe SIMD width or FreeType build could do.
//
// On a mismatch the actual image and a diff image are written to the build tree and named in
// the failure message. SURGE_UPDATE_REFERENCES=1 rewrites the references on purpose.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>

#include "render/image.hpp"
#include "render/png_writer.hpp"

namespace surge::render::test {

struct Tolerance {
    int per_pixel = 24;           // a pixel differs when a channel is off by more than this
    double max_fraction = 0.002;  // at most this fraction of pixels may differ
};

inline std::filesystem::path output_dir() {
    std::filesystem::path dir(SURGE_TEST_OUTPUT_DIR);
    std::filesystem::create_directories(dir);
    return dir;
}

inline bool updating_references() {
    const char* env = std::getenv("SURGE_UPDATE_REFERENCES");
    return env && std::string(env) == "1";
}

inline ::testing::AssertionResult matches_reference(const Image& actual, const std::string& name,
                                                    Tolerance tol = {}) {
    const std::filesystem::path ref_path =
        std::filesystem::path(SURGE_REFERENCE_DIR) / (name + ".png");
    if (updating_references()) {
        std::filesystem::create_directories(ref_path.parent_path());
        write_png(ref_path.string(), actual, PngSpeed::Small);
        return ::testing::AssertionSuccess() << "reference updated: " << ref_path;
    }
    const std::filesystem::path actual_path = output_dir() / (name + "_actual.png");
    if (!std::filesystem::exists(ref_path)) {
        write_png(actual_path.string(), actual);
        return ::testing::AssertionFailure()
               << "no reference " << ref_path << "; actual image written to " << actual_path
               << " (run with SURGE_UPDATE_REFERENCES=1 to accept it)";
    }
    const Image ref = read_png(ref_path.string());
    if (ref.width != actual.width || ref.height != actual.height) {
        write_png(actual_path.string(), actual);
        return ::testing::AssertionFailure()
               << "size " << actual.width << "x" << actual.height << " differs from reference "
               << ref.width << "x" << ref.height << " (" << ref_path
               << "); actual: " << actual_path;
    }
    Image diff(actual.width, actual.height);
    std::size_t differing = 0;
    int max_diff = 0;
    for (int y = 0; y < actual.height; ++y) {
        for (int x = 0; x < actual.width; ++x) {
            const std::uint8_t* a = actual.pixel(x, y);
            const std::uint8_t* r = ref.pixel(x, y);
            int d = 0;
            for (int c = 0; c < 3; ++c) d = std::max(d, std::abs(int(a[c]) - int(r[c])));
            max_diff = std::max(max_diff, d);
            std::uint8_t* o = diff.pixel(x, y);
            const std::uint8_t grey = static_cast<std::uint8_t>(r[0] / 4 + r[1] / 4 + r[2] / 4);
            if (d > tol.per_pixel) {
                ++differing;
                o[0] = 255, o[1] = 0, o[2] = 0;  // red: outside the tolerance
            } else if (d > 0) {
                o[0] = 255, o[1] = 200, o[2] = 0;  // amber: within it
            } else {
                o[0] = o[1] = o[2] = grey;
            }
        }
    }
    const double fraction = double(differing) / (double(actual.width) * actual.height);
    if (fraction <= tol.max_fraction) {
        return ::testing::AssertionSuccess()
               << name << ": " << differing << " pixels differ, max difference " << max_diff;
    }
    const std::filesystem::path diff_path = output_dir() / (name + "_diff.png");
    write_png(actual_path.string(), actual);
    write_png(diff_path.string(), diff);
    std::ostringstream msg;
    msg << name << ": " << differing << " pixels (" << 100.0 * fraction
        << " %) differ by more than " << tol.per_pixel << " (allowed " << 100.0 * tol.max_fraction
        << " %), max difference " << max_diff << ".\n  reference: " << ref_path
        << "\n  actual:    " << actual_path << "\n  diff:      " << diff_path;
    return ::testing::AssertionFailure() << msg.str();
}

}  // namespace surge::render::test
