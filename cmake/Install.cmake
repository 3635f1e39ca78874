# `cmake --install build/default --prefix P` (docs/api.md, "Using the installed package"):
#   P/include/graspsim/{base,planner,sim,pipeline}/*.h   the public headers (no PCL, Bullet, assimp,
#                                                        OSMesa or urdfdom type in any of them)
#   P/lib/libgraspsim.so(.0.2, .0.2.0)                   the four layers in one shared library; PCL,
#                                                        VTK, Bullet, assimp, urdfdom, yaml-cpp and
#                                                        OSMesa are its private dependencies
#   P/lib/cmake/graspsim/graspsimConfig.cmake, graspsimConfigVersion.cmake, graspsimTargets*.cmake
#                                                        find_package(graspsim 0.2): graspsim::base,
#                                                        graspsim::planner, graspsim::sim, graspsim::pipeline
#                                                        (and graspsim::graspsim, the library itself)
#   P/bin/graspsim                                       the command line; finds its data in ../share/graspsim
#   P/share/graspsim/{urdf,models,scenes}                the hand, the meshes, the scenes (same layout as
#                                                        the source tree: the scenes' relative paths hold)
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(GRASPSIM_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/graspsim)
set(GRASPSIM_INSTALL_DATADIR ${CMAKE_INSTALL_DATADIR}/graspsim)
set(GRASPSIM_INSTALL_INCLUDEDIR ${CMAKE_INSTALL_INCLUDEDIR}/graspsim)

set(GRASPSIM_LAYERS base planner sim pipeline)

# libgraspsim.so: the static libraries of the layers, whole, in one shared object. It links PCL,
# Bullet, assimp, urdfdom, yaml-cpp and OSMesa itself (their shared libraries, from the static
# libraries' link interfaces), so a program that uses it needs none of their CMake configs: PCL's
# loads VTK's, which asks for MPI's C component and fails in a project that enables only CXX.
# cmake/libgraspsim.map exports the graspsim:: names alone: the PCL, FLANN and Eigen template code
# compiled into the layers stays inside (no program or other library binds to our copies of it).
add_library(graspsim_shared SHARED ${PROJECT_SOURCE_DIR}/cmake/libgraspsim.cc)
set_target_properties(graspsim_shared PROPERTIES
  OUTPUT_NAME graspsim EXPORT_NAME graspsim
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib
  LINK_DEPENDS ${PROJECT_SOURCE_DIR}/cmake/libgraspsim.map)
# (the archives whole, first on the line; then linked as usual, which brings their dependencies
# and adds no member twice. CMake's WHOLE_ARCHIVE feature would repeat a layer that another layer's
# link interface names, and every member of it would be defined twice.)
list(TRANSFORM GRASPSIM_LAYERS PREPEND graspsim_ OUTPUT_VARIABLE layer_libraries)
set(whole "")
foreach(lib ${layer_libraries})
  list(APPEND whole "$<TARGET_FILE:${lib}>")
endforeach()
target_link_options(graspsim_shared PRIVATE "LINKER:--whole-archive" ${whole} "LINKER:--no-whole-archive"
                    "LINKER:--version-script=${PROJECT_SOURCE_DIR}/cmake/libgraspsim.map")
target_link_libraries(graspsim_shared PRIVATE ${layer_libraries})

# The exported targets graspsim::<layer>: the layer's installed headers (include/graspsim, so that
# "planner/align.h" is found as in the build tree), their two header-only dependencies (Eigen 3 and
# nlohmann_json, found by graspsimConfig.cmake) and libgraspsim.so.
set(api_targets "")
foreach(layer ${GRASPSIM_LAYERS})
  set(lib graspsim_${layer})
  get_target_property(headers ${lib} GRASPSIM_PUBLIC_HEADERS)
  get_target_property(prefix ${lib} GRASPSIM_HEADER_PREFIX)
  install(FILES ${headers} DESTINATION ${GRASPSIM_INSTALL_INCLUDEDIR}/${prefix})
  add_library(${lib}_api INTERFACE)
  set_target_properties(${lib}_api PROPERTIES EXPORT_NAME ${layer})
  target_include_directories(${lib}_api INTERFACE $<INSTALL_INTERFACE:${GRASPSIM_INSTALL_INCLUDEDIR}>)
  target_link_libraries(${lib}_api INTERFACE graspsim_shared Eigen3::Eigen nlohmann_json::nlohmann_json)
  list(APPEND api_targets ${lib}_api)
endforeach()

install(TARGETS graspsim_shared ${api_targets}
        EXPORT graspsimTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS graspsim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(EXPORT graspsimTargets NAMESPACE graspsim:: DESTINATION ${GRASPSIM_INSTALL_CMAKEDIR})

foreach(dir urdf models scenes)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${dir}/ DESTINATION ${GRASPSIM_INSTALL_DATADIR}/${dir})
endforeach()

# Version rule (docs/api.md, "Version"): semantic versioning. Before 1.0 a minor release may change
# the API, so 0.x is compatible only within the same minor version (find_package(graspsim 0.2)
# accepts 0.2.0, 0.2.7, not 0.3.0); from 1.0 on, within the same major version.
if(PROJECT_VERSION_MAJOR EQUAL 0)
  set(GRASPSIM_VERSION_COMPATIBILITY SameMinorVersion)
else()
  set(GRASPSIM_VERSION_COMPATIBILITY SameMajorVersion)
endif()
write_basic_package_version_file(${PROJECT_BINARY_DIR}/graspsimConfigVersion.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY ${GRASPSIM_VERSION_COMPATIBILITY})
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/graspsimConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/graspsimConfig.cmake
                              INSTALL_DESTINATION ${GRASPSIM_INSTALL_CMAKEDIR}
                              PATH_VARS GRASPSIM_INSTALL_DATADIR GRASPSIM_INSTALL_INCLUDEDIR)
install(FILES ${PROJECT_BINARY_DIR}/graspsimConfig.cmake ${PROJECT_BINARY_DIR}/graspsimConfigVersion.cmake
        DESTINATION ${GRASPSIM_INSTALL_CMAKEDIR})
