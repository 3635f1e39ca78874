# graspsim::sim — world model, physics and sensing: meshes (assimp), mass properties and convex
# parts, scene files, the compiled world model, URDF -> Bullet, trials as phases, off-screen
# rendering (OSMesa), depth sensors (docs/design.md, "Layers"). Beside planner, not above it:
# it links only the base layer. Bullet types stay in the private bullet_internal.h.
file(GLOB GRASPSIM_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(graspsim_sim ${GRASPSIM_SIM_SOURCES})
add_library(graspsim::sim ALIAS graspsim_sim)
graspsim_include_roots(graspsim_sim sim)
target_link_libraries(graspsim_sim
  PUBLIC graspsim::base Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE assimp::assimp urdfdom::urdfdom_model yaml-cpp graspsim_bullet graspsim_osmesa PNG::PNG Threads::Threads)
# Bullet extras: HACD convex decomposition of concave object meshes (sim/collision_shapes.cc).
if(BULLET_HACD_LIB)
  target_link_libraries(graspsim_sim PRIVATE ${BULLET_HACD_LIB})
  target_compile_definitions(graspsim_sim PRIVATE GRASPSIM_HAVE_HACD=1)
endif()
