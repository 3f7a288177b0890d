#pragma once
// The running test's own folder, SURGE_TEST_OUTPUT_DIR/<suite>.<test>/<sub>: tests run side by
// side (`ctest --parallel`, two checkouts on one machine) never share a case file, an output
// folder or a deposit cache. Kept after the run, to look into when a test fails.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace surge::test {

// Created; emptied first unless `empty` is false (a cache the test fills over several calls).
inline std::filesystem::path test_dir(const std::string& sub = {}, bool empty = true) {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::filesystem::path dir = std::filesystem::path(SURGE_TEST_OUTPUT_DIR) /
                                (std::string(info->test_suite_name()) + "." + info->name());
    if (!sub.empty()) dir /= sub;
    if (empty) std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir;
}

}  // namespace surge::test
