cairn_add_library(cairn_stats cairn::stats)
target_link_libraries(cairn_stats PUBLIC cairn::analysis cairn::shapes cairn::core)
