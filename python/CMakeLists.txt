# The Python module: cairn/_cairn*.so built from the C++ libraries with pybind11, next
# to the pure-Python package files, in <build>/python/cairn/ (PYTHONPATH=<build>/python)
# and installed by `cmake --install` into <prefix>/${CAIRN_PYTHON_INSTALL_DIR}/cairn.
cairn_require(CAIRN_PYTHON_AVAILABLE "pybind11 and the Python 3 headers (or configure with -DCAIRN_PYTHON=OFF)"
              "pybind11-dev python3-dev python3-numpy")

set(CAIRN_PYTHON_PACKAGE_DIR ${CMAKE_CURRENT_BINARY_DIR}/cairn)
set(CAIRN_PYTHON_INSTALL_DIR "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/site-packages"
    CACHE STRING "Folder under the install prefix that receives the cairn package")

# NO_EXTRAS: no LTO and no strip, so the module is compiled with the presets' flags only.
pybind11_add_module(cairn_python MODULE NO_EXTRAS
  module.cpp arrays.cpp bind_core.cpp bind_analysis.cpp bind_shapes.cpp bind_integrator.cpp)
set_target_properties(cairn_python PROPERTIES
  OUTPUT_NAME _cairn
  LIBRARY_OUTPUT_DIRECTORY ${CAIRN_PYTHON_PACKAGE_DIR})
target_link_libraries(cairn_python PRIVATE
  cairn::stats cairn::analysis cairn::shapes cairn::integrator cairn::core)
cairn_link_openmp(cairn_python)

# The pure-Python part, copied next to the extension at build time.
file(GLOB CAIRN_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cairn/*.py)
set(copied)
foreach(src ${CAIRN_PYTHON_SOURCES})
  get_filename_component(name ${src} NAME)
  add_custom_command(OUTPUT ${CAIRN_PYTHON_PACKAGE_DIR}/${name}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${src} ${CAIRN_PYTHON_PACKAGE_DIR}/${name}
                     DEPENDS ${src} COMMENT "python: cairn/${name}")
  list(APPEND copied ${CAIRN_PYTHON_PACKAGE_DIR}/${name})
endforeach()
add_custom_target(cairn_python_package ALL DEPENDS ${copied})
add_dependencies(cairn_python cairn_python_package)

install(TARGETS cairn_python LIBRARY DESTINATION ${CAIRN_PYTHON_INSTALL_DIR}/cairn)
install(FILES ${CAIRN_PYTHON_SOURCES} DESTINATION ${CAIRN_PYTHON_INSTALL_DIR}/cairn)

# Sanitizer builds (debug-asan preset): the module links the sanitizer runtimes like the
# executables do, and the (uninstrumented) interpreter gets libasan preloaded in the tests.
set(CAIRN_PYTEST_ENV)
string(REGEX MATCH "-fsanitize=[^ ]+" CAIRN_SANITIZE "${CMAKE_CXX_FLAGS}")
if(CAIRN_SANITIZE)
  target_link_options(cairn_python PRIVATE ${CAIRN_SANITIZE})
  if(CAIRN_SANITIZE MATCHES "address")
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so
                    OUTPUT_VARIABLE CAIRN_LIBASAN OUTPUT_STRIP_TRAILING_WHITESPACE)
    # Python's own allocations are never freed at exit: leak checking is for the C++ tests.
    list(APPEND CAIRN_PYTEST_ENV LD_PRELOAD=${CAIRN_LIBASAN} ASAN_OPTIONS=detect_leaks=0)
  endif()
endif()

# The pytest suite (tests/python/), one ctest test per file, labelled `python`. pytest's
# exit code 5 (no tests collected) is a failure like any other non-zero code.
if(CAIRN_BUILD_TESTS)
  file(GLOB CAIRN_PYTESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/python/test_*.py)
  foreach(test_file ${CAIRN_PYTESTS})
    get_filename_component(stem ${test_file} NAME_WE)
    add_test(NAME python_${stem}
             COMMAND ${CMAKE_COMMAND} -E env
                     PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR}
                     CAIRN_BINARY=$<TARGET_FILE:cairn>
                     CAIRN_SOURCE_DIR=${PROJECT_SOURCE_DIR}
                     CAIRN_TEST_DATA_DIR=${PROJECT_SOURCE_DIR}/tests/data
                     MPLBACKEND=Agg
                     PYTHONDONTWRITEBYTECODE=1
                     ${CAIRN_PYTEST_ENV}
                     ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider
                     --basetemp=${CMAKE_CURRENT_BINARY_DIR}/pytest-tmp-${stem} ${test_file})
    set_tests_properties(python_${stem} PROPERTIES LABELS python TIMEOUT 900)
  endforeach()
endif()
