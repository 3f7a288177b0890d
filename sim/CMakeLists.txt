# surge_sim: the simulation. Eigen + std (+ OpenMP, toml++ for case files, nlohmann_json for
# summary.json). No VTK, no FFmpeg, no CLI11.
file(GLOB SURGE_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(surge_sim STATIC ${SURGE_SIM_SOURCES})
target_include_directories(surge_sim PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(surge_sim
  PUBLIC Eigen3::Eigen surge_warnings
  PRIVATE PkgConfig::TOMLPP nlohmann_json::nlohmann_json)
target_compile_definitions(surge_sim PUBLIC SURGE_VERSION="${PROJECT_VERSION}"
  SURGE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# sqrt never sets errno and no floating-point operation traps here (the project enables no
# floating-point exceptions): the compiler can then use the square-root instruction alone (no
# check and library call per root), evaluate both sides of a select and vectorise loops over
# them. Every result is the same bit for bit (IEEE operations are exactly rounded either
# way); unlike -ffast-math, nothing is reordered or approximated.
target_compile_options(surge_sim PRIVATE -fno-math-errno -fno-trapping-math)
if(SURGE_OPENMP)
  target_link_libraries(surge_sim PUBLIC OpenMP::OpenMP_CXX)
else()
  target_compile_options(surge_sim PUBLIC -Wno-unknown-pragmas)
endif()
