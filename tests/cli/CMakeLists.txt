# surge_cli_tests: the render, report and bench subcommands, labelled "cli" (`ctest -L cli`).
# bench and report are called as functions (cli/commands.hpp); render and the exit codes go
# through the real executable, whose path comes in as SURGE_EXE.
include(GoogleTest)
if(NOT TARGET GTest::gtest_main)
  find_package(GTest REQUIRED)
endif()

file(GLOB SURGE_CLI_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(surge_cli_tests ${SURGE_CLI_TEST_SOURCES})
target_link_libraries(surge_cli_tests PRIVATE surge_cli nlohmann_json::nlohmann_json
  GTest::gmock GTest::gtest_main)
add_dependencies(surge_cli_tests surge)
target_compile_definitions(surge_cli_tests PRIVATE
  SURGE_EXE="$<TARGET_FILE:surge>"
  SURGE_TEST_OUTPUT_DIR="${CMAKE_CURRENT_BINARY_DIR}/output")
gtest_discover_tests(surge_cli_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "cli" TIMEOUT 60)
