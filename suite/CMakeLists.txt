cairn_add_library(cairn_suite cairn::suite)
target_link_libraries(cairn_suite PUBLIC cairn::stats cairn::core PRIVATE cairn::integrator)
