cmake_minimum_required(VERSION 3.22)
# C is needed: Debian's VTK config looks for MPI C.
project(surge VERSION 0.1.0 LANGUAGES C CXX)

option(SURGE_BUILD_RENDER "Build the OSMesa/VTK renderer and video output (render/)" ON)
option(SURGE_BUILD_TESTS "Build the GoogleTest suites (tests/)" ON)
option(SURGE_OPENMP "Use OpenMP in the particle loops" ON)
option(SURGE_NATIVE "Optimise for this machine's CPU (-march=native)" OFF)
option(SURGE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer (scripts/check_sanitizers.sh)" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# Warnings and language level for every project target. Standard C++20, not GNU's dialect:
# -std=gnu++20 lets GCC contract a*b+c into an FMA (-ffp-contract=fast) wherever the target
# has one (SURGE_NATIVE), which would change the results' rounding with the build machine.
set(CMAKE_CXX_EXTENSIONS OFF)
add_library(surge_warnings INTERFACE)
target_compile_features(surge_warnings INTERFACE cxx_std_20)
target_compile_options(surge_warnings INTERFACE
  $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor>)
if(SURGE_NATIVE)
  target_compile_options(surge_warnings INTERFACE -march=native)
endif()
if(SURGE_SANITIZE)
  target_compile_options(surge_warnings INTERFACE
    -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  target_link_options(surge_warnings INTERFACE -fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
if(SURGE_OPENMP)
  find_package(OpenMP REQUIRED COMPONENTS CXX)
endif()

add_subdirectory(sim)
if(SURGE_BUILD_RENDER)
  add_subdirectory(render)
endif()
add_subdirectory(cli)

if(SURGE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
