# surge_render_tests: image tests against media/reference/ plus MP4, VTP, contact-sheet and
# RenderSink checks, all labelled "render" (`ctest -L render`). surge_render_bench is a
# benchmark, not a test: it prints ms per frame.
include(GoogleTest)
if(NOT TARGET GTest::gtest_main)
  find_package(GTest REQUIRED)
endif()
# References live in the source tree so a deliberate change shows in review;
# SURGE_UPDATE_REFERENCES=1 rewrites them.
if(NOT DEFINED SURGE_REFERENCE_DIR)
  set(SURGE_REFERENCE_DIR ${PROJECT_SOURCE_DIR}/media/reference)
endif()

file(GLOB SURGE_RENDER_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(surge_render_tests ${SURGE_RENDER_TEST_SOURCES})
find_package(PNG REQUIRED)  # png_test.cpp writes 16-bit PNGs as other tools do
target_link_libraries(surge_render_tests PRIVATE surge_render PNG::PNG GTest::gmock GTest::gtest_main)
target_compile_definitions(surge_render_tests PRIVATE
  SURGE_REFERENCE_DIR="${SURGE_REFERENCE_DIR}"
  SURGE_TEST_OUTPUT_DIR="${CMAKE_CURRENT_BINARY_DIR}/output")
gtest_discover_tests(surge_render_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "render")

add_executable(surge_render_bench render_bench.cpp)
target_link_libraries(surge_render_bench PRIVATE surge_render)
