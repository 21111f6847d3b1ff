# `cmake --install build/release --prefix PREFIX` lays out:
#   PREFIX/bin/cairn
#   PREFIX/include/cairn/<folder>/*.hpp          (#include "core/scene.hpp", as in the tree)
#   PREFIX/lib/libcairn_<folder>.a
#   PREFIX/lib/cmake/Cairn/                      (find_package(Cairn): cairn::core, cairn::integrator, ...)
#   PREFIX/share/cairn/data/, share/cairn/scripts/plot_figures.py
# The installed cairn finds share/cairn beside its bin/ (suite::find_cairn_resource).
# Everything here is the install component "cairn" (`cmake --install ... --component cairn`
# installs it alone, e.g. without the Python module).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(CAIRN_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/Cairn)
set(CAIRN_LIBRARY_FOLDERS core integrator shapes analysis stats suite render)

foreach(folder IN LISTS CAIRN_LIBRARY_FOLDERS)
  if(NOT TARGET cairn_${folder})
    continue()
  endif()
  # cairn::<folder> for users too; the build tree's include dir is the source root.
  set_target_properties(cairn_${folder} PROPERTIES EXPORT_NAME ${folder})
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${folder}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/cairn/${folder}
          COMPONENT cairn FILES_MATCHING PATTERN "*.hpp")
  list(APPEND CAIRN_INSTALLED_LIBRARIES cairn_${folder})
endforeach()

# core/CMakeLists.txt puts the source root on the include path; installed, it is include/cairn.
set_property(TARGET cairn_core PROPERTY INTERFACE_INCLUDE_DIRECTORIES
             "$<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>" "$<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/cairn>")

install(TARGETS cairn RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT cairn)
install(TARGETS ${CAIRN_INSTALLED_LIBRARIES} EXPORT CairnTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT cairn
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT cairn
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/cairn)
install(EXPORT CairnTargets NAMESPACE cairn:: DESTINATION ${CAIRN_INSTALL_CMAKEDIR} COMPONENT cairn)

configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/CairnConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/CairnConfig.cmake INSTALL_DESTINATION ${CAIRN_INSTALL_CMAKEDIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/CairnConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/CairnConfig.cmake ${PROJECT_BINARY_DIR}/CairnConfigVersion.cmake
        DESTINATION ${CAIRN_INSTALL_CMAKEDIR} COMPONENT cairn)

# What the installed cairn reads at run time: scenes, suites, the paper's tables, the plot script.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/data DESTINATION ${CMAKE_INSTALL_DATADIR}/cairn COMPONENT cairn)
install(PROGRAMS ${PROJECT_SOURCE_DIR}/scripts/plot_figures.py DESTINATION ${CMAKE_INSTALL_DATADIR}/cairn/scripts
        COMPONENT cairn)
