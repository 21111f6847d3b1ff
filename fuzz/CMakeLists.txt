# libFuzzer targets, one per foreign-format reader (issue 8) and for the scene and suite
# parsers (issue 20). Needs clang++.
# Standalone (what scripts/fuzz-smoke does):
#   cmake -S fuzz -B BUILD -DCMAKE_CXX_COMPILER=clang++ && cmake --build BUILD -j2
# or from the top level with -DCAIRN_FUZZ=ON (the whole build must then use clang).
cmake_minimum_required(VERSION 3.25)
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  project(cairn_fuzz LANGUAGES CXX)
  set(CMAKE_CXX_STANDARD 20)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  set(CMAKE_CXX_EXTENSIONS OFF)
  add_compile_options(-ffp-contract=off -fno-fast-math)
  find_package(Eigen3 3.4 REQUIRED NO_MODULE)
  find_package(toml11 REQUIRED)
endif()
get_filename_component(CAIRN_FUZZ_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/.. ABSOLUTE)

if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "fuzz/: libFuzzer needs clang++ (got ${CMAKE_CXX_COMPILER_ID}); fuzz targets skipped")
  return()
endif()

set(CAIRN_FUZZ_SANITIZERS -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)

# The readers and what they use, built with coverage instrumentation.
add_library(cairn_fuzz_readers STATIC
  ${CAIRN_FUZZ_ROOT}/core/formats/byte_io.cpp
  ${CAIRN_FUZZ_ROOT}/core/formats/code_units.cpp
  ${CAIRN_FUZZ_ROOT}/core/formats/ss.cpp
  ${CAIRN_FUZZ_ROOT}/core/formats/tipsy.cpp
  ${CAIRN_FUZZ_ROOT}/core/formats/rebound.cpp
  ${CAIRN_FUZZ_ROOT}/core/particles.cpp
  ${CAIRN_FUZZ_ROOT}/core/atomic_file.cpp
  ${CAIRN_FUZZ_ROOT}/core/file_checks.cpp)
target_include_directories(cairn_fuzz_readers PUBLIC ${CAIRN_FUZZ_ROOT})
target_link_libraries(cairn_fuzz_readers PUBLIC Eigen3::Eigen)
target_compile_options(cairn_fuzz_readers PUBLIC -g -O1 ${CAIRN_FUZZ_SANITIZERS} -fsanitize=fuzzer-no-link)
target_link_options(cairn_fuzz_readers PUBLIC ${CAIRN_FUZZ_SANITIZERS})

foreach(reader ss ss_dem tipsy rebound)
  add_executable(fuzz_${reader} fuzz_${reader}.cpp)
  target_link_libraries(fuzz_${reader} PRIVATE cairn_fuzz_readers)
  target_compile_options(fuzz_${reader} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${reader} PRIVATE -fsanitize=fuzzer)
endforeach()

# The scene and suite parsers (TOML text in, a Scene / Suite or a cairn::Error out).
add_library(cairn_fuzz_parsers STATIC
  ${CAIRN_FUZZ_ROOT}/core/scene.cpp
  ${CAIRN_FUZZ_ROOT}/core/resolution.cpp
  ${CAIRN_FUZZ_ROOT}/stats/suite.cpp
  ${CAIRN_FUZZ_ROOT}/stats/csv_table.cpp
  ${CAIRN_FUZZ_ROOT}/core/text.cpp)
target_include_directories(cairn_fuzz_parsers PUBLIC ${CAIRN_FUZZ_ROOT})
target_link_libraries(cairn_fuzz_parsers PUBLIC Eigen3::Eigen toml11::toml11)
target_compile_options(cairn_fuzz_parsers PUBLIC -g -O1 ${CAIRN_FUZZ_SANITIZERS} -fsanitize=fuzzer-no-link)
target_link_options(cairn_fuzz_parsers PUBLIC ${CAIRN_FUZZ_SANITIZERS})

foreach(parser scene suite)
  add_executable(fuzz_${parser} fuzz_${parser}.cpp)
  target_link_libraries(fuzz_${parser} PRIVATE cairn_fuzz_parsers)
  target_compile_options(fuzz_${parser} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${parser} PRIVATE -fsanitize=fuzzer)
endforeach()

# Writes the seed corpus (tiny byte-level fixtures of every variant) into a folder.
add_executable(fuzz_seeds fuzz_seeds.cpp)
target_include_directories(fuzz_seeds PRIVATE ${CAIRN_FUZZ_ROOT})
