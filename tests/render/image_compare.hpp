#pragma once
// Image tests against the reference PNGs in media/reference/, with render::compare_images and
// its tolerance (render/image_compare.hpp).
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
#include "render/image_compare.hpp"
#include "render/png_writer.hpp"

namespace surge::render::test {

using Tolerance = ImageTolerance;  // render/image_compare.hpp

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
    const ImageComparison c = compare_images(actual, ref, tol);
    if (c.match) {
        return ::testing::AssertionSuccess()
               << name << ": " << c.differing << " pixels differ, max difference "
               << c.max_difference;
    }
    const std::filesystem::path diff_path = output_dir() / (name + "_diff.png");
    write_png(actual_path.string(), actual);
    write_png(diff_path.string(), c.diff);
    std::ostringstream msg;
    msg << name << ": " << c.differing << " pixels (" << 100.0 * c.fraction
        << " %) differ by more than " << tol.per_pixel << " (allowed " << 100.0 * tol.max_fraction
        << " %), max difference " << c.max_difference << ".\n  reference: " << ref_path
        << "\n  actual:    " << actual_path << "\n  diff:      " << diff_path;
    return ::testing::AssertionFailure() << msg.str();
}

}  // namespace surge::render::test
