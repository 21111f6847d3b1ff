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

# The Python module (python/): on by default when pybind11 and the Python headers are
# found. Its static libraries link into a shared module, so they are built PIC.
include(python/CairnPython.cmake)
if(CAIRN_PYTHON_AVAILABLE AND CMAKE_CXX_FLAGS MATCHES "-fsanitize=")
  # The interpreter is not instrumented: opt in with -DCAIRN_PYTHON=ON (the tests then preload libasan).
  option(CAIRN_PYTHON "Build the Python module (import cairn)" OFF)
  message(STATUS "Python module off in sanitizer builds (-DCAIRN_PYTHON=ON to build it anyway)")
elseif(CAIRN_PYTHON_AVAILABLE)
  option(CAIRN_PYTHON "Build the Python module (import cairn)" ON)
else()
  option(CAIRN_PYTHON "Build the Python module (import cairn; needs pybind11-dev python3-dev)" OFF)
  message(STATUS "Python module off: pybind11 or the Python headers not found (scripts/setup installs them)")
endif()
if(CAIRN_PYTHON)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()

# Reproducible floating point: no contraction into FMA, never fast-math.
add_compile_options(-ffp-contract=off -fno-fast-math -Wall -Wextra)
# Eigen's small fixed-size operations (the 3-vectors of the physics) inlined everywhere: GCC
# otherwise leaves some out of line in the large contact kernels. Measured: the frictional
# trapezoid step 3 % faster, the results the same to the bit (bench/RESULTS.md, "Contacts: the
# frictional whole-step ratio"). Set for every target, so all code sees one definition.
add_compile_definitions("EIGEN_STRONG_INLINE=__attribute__((always_inline)) inline")

include(cmake/CairnDependencies.cmake)
include(cmake/CairnVersion.cmake)

add_subdirectory(core)
add_subdirectory(integrator)
add_subdirectory(shapes)
add_subdirectory(analysis)
add_subdirectory(stats)
add_subdirectory(render)
add_subdirectory(suite)
add_subdirectory(cli)
include(cmake/CairnInstall.cmake)

if(CAIRN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(CAIRN_BUILD_BENCH)
  add_subdirectory(bench)
endif()
# After enable_testing(): python/ adds the pytest suite (tests/python/) to ctest.
if(CAIRN_PYTHON)
  add_subdirectory(python)
endif()
