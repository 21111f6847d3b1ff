# Benchmarks and accuracy-cost studies: bench/bench_<name>.cpp -> bench_<name>.
# Run them by hand (see bench/RESULTS.md); they are never part of ctest.
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${bench_sources})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE cairn::render cairn::stats cairn::analysis cairn::shapes
                        cairn::integrator cairn::core)
  cairn_link_openmp(${name})
endforeach()
