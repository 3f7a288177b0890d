# The subcommands are a library, surge_cli, so the tests (tests/cli) call the same code the
# executable runs; the `surge` executable is main.cpp on top of it.
add_library(surge_cli STATIC
  cmd_run.cpp cmd_params.cpp cmd_render.cpp cmd_report.cpp cmd_bench.cpp cmd_compare.cpp sinks.cpp
  base64.cpp bench_reference.cpp cli_util.cpp csv_table.cpp pareto_plot.cpp run_folder.cpp)
target_include_directories(surge_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(surge_cli
  PUBLIC surge_sim CLI11::CLI11 surge_warnings
  PRIVATE PkgConfig::TOMLPP nlohmann_json::nlohmann_json)
if(SURGE_BUILD_RENDER AND TARGET surge_render)
  # PUBLIC: surge_render's link interface carries the GLX shim object and its exported names,
  # which every executable on top of surge_cli (surge, surge_cli_tests) needs.
  target_link_libraries(surge_cli PUBLIC surge_render)
  target_compile_definitions(surge_cli PUBLIC SURGE_HAVE_RENDER=1)
endif()

add_executable(surge main.cpp)
target_link_libraries(surge PRIVATE surge_cli)
