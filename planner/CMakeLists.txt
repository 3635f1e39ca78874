# graspsim::planner — clouds, features, alignment and grasp search (DESIGN.md §3).
# Sources are listed by glob so that each module can be added as a file pair.
file(GLOB GRASPSIM_PLANNER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(graspsim_planner ${GRASPSIM_PLANNER_SOURCES})
add_library(graspsim::planner ALIAS graspsim_planner)
target_include_directories(graspsim_planner PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(graspsim_planner
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE graspsim_pcl Threads::Threads)
