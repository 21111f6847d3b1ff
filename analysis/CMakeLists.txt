cairn_add_library(cairn_analysis cairn::analysis)
target_link_libraries(cairn_analysis PUBLIC cairn::core cairn::shapes PRIVATE Boost::boost)
cairn_link_openmp(cairn_analysis)
