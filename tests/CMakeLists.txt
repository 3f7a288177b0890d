find_package(GTest REQUIRED)
include(GoogleTest)

# One test binary per library; tests/sim mirrors sim/, tests/render mirrors render/, ...
file(GLOB SURGE_SIM_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sim/*.cpp)
add_executable(surge_sim_tests ${SURGE_SIM_TESTS})
target_link_libraries(surge_sim_tests PRIVATE surge_sim GTest::gmock GTest::gtest_main)
target_compile_definitions(surge_sim_tests PRIVATE
  SURGE_TEST_OUTPUT_DIR="${CMAKE_CURRENT_BINARY_DIR}/sim-output")
# The stability stress sweeps (tests/sim/test_stress.cpp, suites Stress*) are labelled "stress"
# and the debris cases on a short flume (test_paper_cases.cpp, PaperDebris*) "slow"
# (`ctest -L stress`, `ctest -L slow`; ./test.sh leaves both out); the rest is "sim".
gtest_discover_tests(surge_sim_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "-Stress*:PaperDebris*"
  PROPERTIES LABELS "sim")
gtest_discover_tests(surge_sim_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "Stress*"
  PROPERTIES LABELS "stress" TIMEOUT 3600)
gtest_discover_tests(surge_sim_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "PaperDebris*"
  PROPERTIES LABELS "slow" TIMEOUT 3600)

if(SURGE_BUILD_RENDER AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/render/CMakeLists.txt)
  add_subdirectory(render)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cli/CMakeLists.txt)
  add_subdirectory(cli)
endif()
