cairn_add_library(cairn_integrator cairn::integrator)
target_link_libraries(cairn_integrator PUBLIC cairn::core)
cairn_link_openmp(cairn_integrator)
