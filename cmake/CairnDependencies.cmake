# Every dependency is a Debian package; a missing one stops configure with the
# package name to install (scripts/setup installs them all).
macro(cairn_require found_var what debian_pkg)
  if(NOT ${found_var})
    message(FATAL_ERROR
      "Cairn needs ${what}, which was not found. On Debian 12 install it with:\n"
      "    sudo apt-get install ${debian_pkg}\n"
      "or run scripts/setup, which installs everything the build needs.")
  endif()
endmacro()

# find_package(<package> <args...>) and, when <package>_FOUND is false, the message above.
macro(cairn_find package what debian_pkg)
  find_package(${package} ${ARGN})
  cairn_require(${package}_FOUND "${what}" "${debian_pkg}")
endmacro()

cairn_find(Eigen3 "Eigen 3.4" libeigen3-dev 3.4 QUIET NO_MODULE)
cairn_find(HDF5 "HDF5 (C library)" libhdf5-dev QUIET COMPONENTS C)
cairn_find(GSL "GSL" libgsl-dev QUIET)
cairn_find(CGAL "CGAL" libcgal-dev QUIET)
cairn_find(Boost "Boost (graph)" libboost-graph-dev 1.74 QUIET)
if(NOT EXISTS "${Boost_INCLUDE_DIRS}/boost/graph/adjacency_list.hpp")
  cairn_require(FALSE "Boost.Graph headers" libboost-graph-dev)
endif()
cairn_find(toml11 "toml11" libtoml11-dev QUIET)
cairn_find(CLI11 "CLI11" libcli11-dev QUIET)
cairn_find(nlohmann_json "nlohmann-json" nlohmann-json3-dev 3 QUIET)

if(CAIRN_OPENMP)
  find_package(OpenMP QUIET COMPONENTS CXX)
  cairn_require(OpenMP_CXX_FOUND "OpenMP (comes with g++)" g++)
endif()

if(CAIRN_BUILD_TESTS)
  find_package(GTest QUIET)
  cairn_require(GTest_FOUND "GoogleTest" "googletest libgtest-dev libgmock-dev")
  include(GoogleTest)
endif()

# Helper: link OpenMP when enabled, otherwise compile the serial path.
function(cairn_link_openmp target)
  if(CAIRN_OPENMP)
    target_link_libraries(${target} PRIVATE OpenMP::OpenMP_CXX)
  endif()
endfunction()

# A library target from every .cpp in the calling folder (plus extra globs). A
# folder whose sources have not landed yet still configures (empty unit).
function(cairn_add_library target alias)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp ${ARGN})
  if(NOT sources)
    set(empty ${CMAKE_CURRENT_BINARY_DIR}/${target}_empty.cpp)
    file(WRITE ${empty} "// no sources yet\n")
    set(sources ${empty})
  endif()
  add_library(${target} ${sources})
  add_library(${alias} ALIAS ${target})
endfunction()
