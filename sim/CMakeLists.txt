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
if(SURGE_OPENMP)
  target_link_libraries(surge_sim PUBLIC OpenMP::OpenMP_CXX)
else()
  target_compile_options(surge_sim PUBLIC -Wno-unknown-pragmas)
endif()
