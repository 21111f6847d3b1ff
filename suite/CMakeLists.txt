cairn_add_library(cairn_suite cairn::suite)
target_link_libraries(cairn_suite PUBLIC cairn::stats cairn::core PRIVATE cairn::integrator)
# find_cairn_resource's last resort: the absolute source tree (__FILE__ is relative under CCACHE_BASEDIR).
set_source_files_properties(process.cpp PROPERTIES COMPILE_DEFINITIONS CAIRN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
