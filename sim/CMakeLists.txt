# graspsim::sim — meshes, scenes, URDF -> Bullet, zero-g trials, rendering (DESIGN.md §3).
file(GLOB GRASPSIM_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(graspsim_sim ${GRASPSIM_SIM_SOURCES})
add_library(graspsim::sim ALIAS graspsim_sim)
target_include_directories(graspsim_sim PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(graspsim_sim
  PUBLIC graspsim::planner Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE assimp::assimp urdfdom::urdfdom_model yaml-cpp graspsim_bullet graspsim_osmesa PNG::PNG graspsim_pcl Threads::Threads)
# Bullet extras: HACD convex decomposition of concave object meshes (sim/collision_shapes.cc).
if(BULLET_HACD_LIB)
  target_link_libraries(graspsim_sim PRIVATE ${BULLET_HACD_LIB})
  target_compile_definitions(graspsim_sim PRIVATE GRASPSIM_HAVE_HACD=1)
endif()
