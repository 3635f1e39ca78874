# graspsim::sim — world model, physics and sensing: meshes (assimp), mass properties and convex
# parts, scene files, the compiled world model, URDF -> Bullet, trials as phases, off-screen
# rendering (OSMesa), depth sensors (docs/design.md, "Layers"). Beside planner, not above it:
# it links only the base layer. Bullet types stay in the private bullet_internal.h.
file(GLOB GRASPSIM_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(graspsim_sim ${GRASPSIM_SIM_SOURCES})
add_library(graspsim::sim ALIAS graspsim_sim)
graspsim_include_roots(graspsim_sim sim PRIVATE_HEADERS trial_world.h trial_phases.h urdf_internal.h UNINSTALLED_HEADERS yaml_check.h)
target_link_libraries(graspsim_sim
  PUBLIC graspsim::base Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE assimp::assimp urdfdom::urdfdom_model yaml-cpp graspsim_bullet graspsim_osmesa PNG::PNG Threads::Threads)
# Bullet extras: HACD convex decomposition of concave object meshes (sim/collision_shapes.cc).
if(BULLET_HACD_LIB)
  target_link_libraries(graspsim_sim PRIVATE ${BULLET_HACD_LIB})
  target_compile_definitions(graspsim_sim PRIVATE GRASPSIM_HAVE_HACD=1)
endif()
# V-HACD 4 (single header, BSD-3): the default convex decomposition of concave meshes. Fetched by
# scripts/install-deps.sh into .deps/vhacd; its implementation is compiled in sim/vhacd_internal.cc
# only, through a SYSTEM include so that its warnings stay silent. No public header includes it.
set(GRASPSIM_VHACD_INCLUDE_DIR ${CMAKE_SOURCE_DIR}/.deps/vhacd CACHE PATH
    "Folder holding V-HACD 4's VHACD.h (scripts/install-deps.sh puts it in .deps/vhacd)")
if(NOT EXISTS ${GRASPSIM_VHACD_INCLUDE_DIR}/VHACD.h)
  message(FATAL_ERROR "V-HACD 4 header not found: ${GRASPSIM_VHACD_INCLUDE_DIR}/VHACD.h is missing; "
                      "run scripts/install-deps.sh (or set GRASPSIM_VHACD_INCLUDE_DIR to a folder holding VHACD.h)")
endif()
add_library(graspsim_vhacd INTERFACE)
target_include_directories(graspsim_vhacd SYSTEM INTERFACE ${GRASPSIM_VHACD_INCLUDE_DIR})
# header-only and compiled into sim: nothing of it at link time ($<BUILD_INTERFACE>: not exported)
target_link_libraries(graspsim_sim PRIVATE $<BUILD_INTERFACE:graspsim_vhacd>)
# qhull (reentrant libqhull_r, a PCL dependency; Debian libqhull-dev): the 6-D convex hull of the
# primitive contact wrenches for the Ferrari–Canny ε (sim/grasp_wrench.cc only; no public header).
find_path(GRASPSIM_QHULL_R_INCLUDE_DIR libqhull_r/libqhull_r.h)
find_library(GRASPSIM_QHULL_R_LIB qhull_r)
if(NOT GRASPSIM_QHULL_R_INCLUDE_DIR OR NOT GRASPSIM_QHULL_R_LIB)
  message(FATAL_ERROR "qhull (reentrant, libqhull_r) not found; install libqhull-dev (scripts/install-deps.sh)")
endif()
target_include_directories(graspsim_sim SYSTEM PRIVATE ${GRASPSIM_QHULL_R_INCLUDE_DIR})
target_link_libraries(graspsim_sim PRIVATE ${GRASPSIM_QHULL_R_LIB})
