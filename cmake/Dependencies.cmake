# Every dependency comes from a Debian 12 package (scripts/install-deps.sh).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PNG REQUIRED)
find_package(Threads REQUIRED)
find_package(assimp REQUIRED)
find_package(urdfdom REQUIRED)

# PCL: only the components we use; its config drags VTK in, quietly.
find_package(PCL 1.13 REQUIRED COMPONENTS common io kdtree search features registration filters sample_consensus segmentation)
add_library(graspsim_pcl INTERFACE)
# (include directories for the build tree only: the installed package exports these
# helpers for the link of its static libraries alone; cmake/Install.cmake)
target_include_directories(graspsim_pcl SYSTEM INTERFACE "$<BUILD_INTERFACE:${PCL_INCLUDE_DIRS}>")
target_link_libraries(graspsim_pcl INTERFACE ${PCL_LIBRARIES})
target_compile_definitions(graspsim_pcl INTERFACE ${PCL_DEFINITIONS})
# Debian's PCL and FLANN are built with OpenMP. A TU of ours that instantiates
# their templates (pcl::search::FlannSearch compiles FLANN's search code
# inline) must be too: otherwise its OpenMP-free copy of a FLANN function
# interposes on libpcl's (one definition rule) and silently changes how PCL
# itself runs in the whole process, the SAC-IA baseline included.
find_package(OpenMP REQUIRED)
target_link_libraries(graspsim_pcl INTERFACE OpenMP::OpenMP_CXX)

# Bullet: Debian's config gives no imported targets. Use the double-precision
# libraries (notes/bullet.md): the define must reach every TU that includes Bullet.
find_path(BULLET_INCLUDE_DIR btBulletDynamicsCommon.h PATH_SUFFIXES bullet REQUIRED)
foreach(lib BulletDynamics BulletCollision LinearMath)
  find_library(BULLET_${lib}_LIB NAMES ${lib}-float64 REQUIRED)
  list(APPEND BULLET_DP_LIBS ${BULLET_${lib}_LIB})
endforeach()
find_library(BULLET_HACD_LIB NAMES HACD-float64 HACD)
add_library(graspsim_bullet INTERFACE)
target_include_directories(graspsim_bullet SYSTEM INTERFACE $<BUILD_INTERFACE:${BULLET_INCLUDE_DIR}>)
target_link_libraries(graspsim_bullet INTERFACE ${BULLET_DP_LIBS})
target_compile_definitions(graspsim_bullet INTERFACE $<BUILD_INTERFACE:BT_USE_DOUBLE_PRECISION>)

# OSMesa: off-screen software GL, no display needed.
find_path(OSMESA_INCLUDE_DIR GL/osmesa.h REQUIRED)
find_library(OSMESA_LIB OSMesa REQUIRED)
add_library(graspsim_osmesa INTERFACE)
target_include_directories(graspsim_osmesa SYSTEM INTERFACE $<BUILD_INTERFACE:${OSMESA_INCLUDE_DIR}>)
target_link_libraries(graspsim_osmesa INTERFACE ${OSMESA_LIB})

if(GRASPSIM_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
