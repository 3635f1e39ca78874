# graspsim::base — errors, diagnostics, poses, file I/O, seeds, metrics, and the cloud and grasp
# value types: the layer under perception/planning (planner/) and physics/sensing (sim/).
# No PCL, Bullet, assimp or OSMesa here (docs/design.md, "Layers").
file(GLOB GRASPSIM_BASE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(graspsim_base ${GRASPSIM_BASE_SOURCES})
add_library(graspsim::base ALIAS graspsim_base)
graspsim_include_roots(graspsim_base base)
target_link_libraries(graspsim_base PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json PRIVATE Threads::Threads)
# base/version.h: the project() VERSION, generated beside the links to base's public headers (after
# graspsim_include_roots, which remakes that folder at every configure; ccache sees the same content).
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/version.h.in ${PROJECT_BINARY_DIR}/include/base/base/version.h @ONLY)
set_property(TARGET graspsim_base APPEND PROPERTY GRASPSIM_PUBLIC_HEADERS ${PROJECT_BINARY_DIR}/include/base/base/version.h)
