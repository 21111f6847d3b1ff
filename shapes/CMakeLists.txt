cairn_add_library(cairn_shapes cairn::shapes)
target_link_libraries(cairn_shapes PUBLIC cairn::core PRIVATE GSL::gsl CGAL::CGAL nlohmann_json::nlohmann_json)
