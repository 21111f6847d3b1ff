# cairn::render: sphere rasteriser, colour maps, PNG (libpng), labels, movie (ffmpeg),
# XDMF for ParaView/VisIt, the HTML report and the shape gallery. See RENDER.md.
find_package(PNG QUIET)
cairn_require(PNG_FOUND "libpng" libpng-dev)
file(GLOB CAIRN_RENDER_SOURCES CONFIGURE_DEPENDS *.cpp)
add_library(cairn_render ${CAIRN_RENDER_SOURCES})
add_library(cairn::render ALIAS cairn_render)
target_link_libraries(cairn_render PUBLIC cairn::analysis cairn::core PRIVATE PNG::PNG ${HDF5_C_LIBRARIES})
target_include_directories(cairn_render PRIVATE ${HDF5_INCLUDE_DIRS})
target_compile_definitions(cairn_render PRIVATE ${HDF5_DEFINITIONS})
cairn_link_openmp(cairn_render)
