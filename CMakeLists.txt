cmake_minimum_required(VERSION 3.25)
project(cairn VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Tree-gravity soft-sphere DEM and analysis of collapsing pebble clouds")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(CAIRN_OPENMP "Build with OpenMP threading" ON)
option(CAIRN_BUILD_TESTS "Build the GoogleTest suites" ON)
option(CAIRN_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(CAIRN_FUZZ "Build libFuzzer targets (needs clang)" OFF)

# Reproducible floating point: no contraction into FMA, never fast-math.
add_compile_options(-ffp-contract=off -fno-fast-math -Wall -Wextra)

include(cmake/CairnDependencies.cmake)
include(cmake/CairnVersion.cmake)

add_subdirectory(core)
add_subdirectory(integrator)
add_subdirectory(shapes)
add_subdirectory(analysis)
add_subdirectory(stats)
add_subdirectory(render)
add_subdirectory(cli)
include(cmake/CairnInstall.cmake)

if(CAIRN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(CAIRN_BUILD_BENCH)
  add_subdirectory(bench)
endif()
