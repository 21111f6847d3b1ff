file(GLOB CAIRN_CLI_SOURCES CONFIGURE_DEPENDS *.cpp)
add_executable(cairn ${CAIRN_CLI_SOURCES})
target_link_libraries(cairn PRIVATE cairn::render cairn::suite cairn::stats cairn::analysis cairn::shapes cairn::integrator
                      cairn::core CLI11::CLI11 nlohmann_json::nlohmann_json)
cairn_link_openmp(cairn)
