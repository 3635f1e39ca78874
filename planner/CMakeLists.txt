# graspsim::planner — perception and planning: cloud files, normals, rig fusion, FPFH, extraction,
# alignment, grasp-pair search and ranking (docs/design.md, "Layers"). PCL stays inside: the
# headers that carry PCL types (pcl_bridge.h, pcd_header.h, *_internal.h) are private.
file(GLOB GRASPSIM_PLANNER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(graspsim_planner ${GRASPSIM_PLANNER_SOURCES})
add_library(graspsim::planner ALIAS graspsim_planner)
graspsim_include_roots(graspsim_planner planner PRIVATE_HEADERS pcl_bridge.h pcd_header.h)
target_link_libraries(graspsim_planner
  PUBLIC graspsim::base
  PRIVATE graspsim_pcl Threads::Threads)
