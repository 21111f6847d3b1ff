file(GLOB CAIRN_STATS_SOURCES CONFIGURE_DEPENDS *.cpp)
add_library(cairn_stats ${CAIRN_STATS_SOURCES})
add_library(cairn::stats ALIAS cairn_stats)
target_link_libraries(cairn_stats PUBLIC cairn::analysis cairn::shapes cairn::core PRIVATE toml11::toml11 GSL::gsl)
