# `cmake --install build/default --prefix P` (docs/api.md, "Using the installed package"):
#   P/include/graspsim/{base,planner,sim,pipeline}/*.h   the public headers (no PCL, Bullet, assimp,
#                                                        OSMesa or urdfdom type in any of them)
#   P/lib/libgraspsim_{base,planner,sim,pipeline}.a      the libraries
#   P/lib/cmake/graspsim/graspsimConfig.cmake, graspsimConfigVersion.cmake, graspsimTargets*.cmake
#                                                        find_package(graspsim 0.2): graspsim::base,
#                                                        graspsim::planner, graspsim::sim, graspsim::pipeline
#   P/bin/graspsim                                       the command line; finds its data in ../share/graspsim
#   P/share/graspsim/{urdf,models,scenes}                the hand, the meshes, the scenes (same layout as
#                                                        the source tree: the scenes' relative paths hold)
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(GRASPSIM_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/graspsim)
set(GRASPSIM_INSTALL_DATADIR ${CMAKE_INSTALL_DATADIR}/graspsim)
set(GRASPSIM_INSTALL_INCLUDEDIR ${CMAKE_INSTALL_INCLUDEDIR}/graspsim)

set(GRASPSIM_EXPORTED_LIBRARIES graspsim_base graspsim_planner graspsim_sim graspsim_pipeline)
foreach(lib ${GRASPSIM_EXPORTED_LIBRARIES})
  get_target_property(headers ${lib} GRASPSIM_PUBLIC_HEADERS)
  get_target_property(prefix ${lib} GRASPSIM_HEADER_PREFIX)
  install(FILES ${headers} DESTINATION ${GRASPSIM_INSTALL_INCLUDEDIR}/${prefix})
  string(REPLACE "graspsim_" "" export_name ${lib})
  set_target_properties(${lib} PROPERTIES EXPORT_NAME ${export_name})
endforeach()

# The private helper targets of Dependencies.cmake are exported too, under graspsim::detail_*: the
# libraries are static, so a program that links them needs PCL's, Bullet's and OSMesa's libraries at
# link time ($<LINK_ONLY:...> in the export: their include directories and definitions do not reach
# the program). graspsimConfig.cmake finds PCL again (find_dependency) for the pcl_* targets.
set_target_properties(graspsim_pcl PROPERTIES EXPORT_NAME detail_pcl)
set_target_properties(graspsim_bullet PROPERTIES EXPORT_NAME detail_bullet)
set_target_properties(graspsim_osmesa PROPERTIES EXPORT_NAME detail_osmesa)

install(TARGETS ${GRASPSIM_EXPORTED_LIBRARIES} graspsim_pcl graspsim_bullet graspsim_osmesa
        EXPORT graspsimTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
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
