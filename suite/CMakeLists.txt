cairn_add_library(cairn_suite cairn::suite)
target_link_libraries(cairn_suite PUBLIC cairn::stats cairn::core PRIVATE cairn::integrator)
# The source tree, for data/ and scripts/ when cairn runs from its build folder (an absolute
# path: __FILE__ is relative under ccache's base_dir, so it cannot serve here).
set_source_files_properties(process.cpp PROPERTIES COMPILE_DEFINITIONS "CAIRN_SOURCE_ROOT=\"${PROJECT_SOURCE_DIR}\"")
