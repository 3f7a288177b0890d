find_package(GTest REQUIRED)
include(GoogleTest)

# One test binary per library; tests/sim mirrors sim/, tests/render mirrors render/, ...
file(GLOB SURGE_SIM_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sim/*.cpp)
add_executable(surge_sim_tests ${SURGE_SIM_TESTS})
target_link_libraries(surge_sim_tests PRIVATE surge_sim GTest::gtest_main)
target_compile_definitions(surge_sim_tests PRIVATE
  SURGE_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
gtest_discover_tests(surge_sim_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "sim")

if(SURGE_BUILD_RENDER AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/render/CMakeLists.txt)
  add_subdirectory(render)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cli/CMakeLists.txt)
  add_subdirectory(cli)
endif()
