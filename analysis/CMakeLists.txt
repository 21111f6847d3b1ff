file(GLOB CAIRN_ANALYSIS_SOURCES CONFIGURE_DEPENDS *.cpp)
add_library(cairn_analysis ${CAIRN_ANALYSIS_SOURCES})
add_library(cairn::analysis ALIAS cairn_analysis)
target_link_libraries(cairn_analysis PUBLIC cairn::core cairn::shapes PRIVATE Boost::boost nlohmann_json::nlohmann_json ${HDF5_C_LIBRARIES})
# catalogue_io.cpp writes catalogue.h5 through core/hdf5_util.hpp, which includes hdf5.h.
target_include_directories(cairn_analysis PRIVATE ${HDF5_INCLUDE_DIRS})
target_compile_definitions(cairn_analysis PRIVATE ${HDF5_DEFINITIONS})
cairn_link_openmp(cairn_analysis)
