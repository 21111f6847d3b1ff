# One GoogleTest executable per test file: tests/<folder>/test_<name>.cpp becomes
# test_<folder>_<name>, labelled with its folder (plus "interop" for files that
# read the real files of other codes in tests/data/samples, "reliability" for files named test_reliability_* (faults: full disk, locks, signals, bad input), "e2e" for end-to-end runs of the cairn binary and "slurm"
# for those that need the test cluster of scripts/slurm-cluster).
set(CAIRN_TEST_DATA_DIR "${PROJECT_SOURCE_DIR}/tests/data")  # fixtures shipped with the repository

function(cairn_add_test_folder folder)
  file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/test_*.cpp)
  foreach(src ${test_sources})
    get_filename_component(stem ${src} NAME_WE)
    string(REGEX REPLACE "^test_" "" name ${stem})
    set(target test_${folder}_${name})
    add_executable(${target} ${src})
    target_link_libraries(${target} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main GTest::gmock)
    target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${HDF5_INCLUDE_DIRS})
    target_compile_definitions(${target} PRIVATE
      CAIRN_TEST_DATA_DIR="${CAIRN_TEST_DATA_DIR}"
      CAIRN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      CAIRN_BINARY="$<TARGET_FILE:cairn>")
    cairn_link_openmp(${target})
    set(labels ${folder})
    foreach(tag interop stiff slurm reliability e2e)  # a file whose name holds the tag gets its label
      if(name MATCHES "${tag}")
        list(APPEND labels ${tag})
      endif()
    endforeach()
    if(name MATCHES "e2e")
      add_dependencies(${target} cairn)
    endif()
    # gtest_discover_tests flattens a list-valued LABELS property, so the labels
    # are applied by a small include file run after discovery.
    gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 TEST_LIST ${target}_TESTS
                         PROPERTIES TIMEOUT 900)
    file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/${target}_labels.cmake
      "foreach(t IN LISTS ${target}_TESTS)\n  set_tests_properties(\"\${t}\" PROPERTIES LABELS \"${labels}\")\nendforeach()\n")
    set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${CMAKE_CURRENT_BINARY_DIR}/${target}_labels.cmake)
  endforeach()
endfunction()

cairn_add_test_folder(core cairn::core ${HDF5_C_LIBRARIES})
cairn_add_test_folder(integrator cairn::integrator cairn::core ${HDF5_C_LIBRARIES})
cairn_add_test_folder(shapes cairn::shapes cairn::core GSL::gsl CGAL::CGAL)
cairn_add_test_folder(analysis cairn::analysis cairn::shapes cairn::integrator cairn::core ${HDF5_C_LIBRARIES})
cairn_add_test_folder(stats cairn::stats cairn::analysis cairn::shapes cairn::core)
cairn_add_test_folder(suite cairn::suite cairn::stats cairn::integrator cairn::core ${HDF5_C_LIBRARIES})
cairn_add_test_folder(cli cairn::stats cairn::analysis cairn::shapes cairn::integrator cairn::core ${HDF5_C_LIBRARIES})
cairn_add_test_folder(render cairn::render cairn::analysis cairn::shapes cairn::core ${HDF5_C_LIBRARIES})
