# One test binary per folder (tests/<folder>/*_test.cc -> <folder>_tests, mirroring the library
# folders): 6 links instead of 76, which on 2 cores saves minutes of CI under the sanitizers. CTest
# still runs every test case as its own process (gtest_discover_tests), named Suite.Case.
include(GoogleTest)
file(GLOB_RECURSE GRASPSIM_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
set(GRASPSIM_TEST_FOLDERS "")
foreach(src ${GRASPSIM_TEST_SOURCES})
  file(RELATIVE_PATH rel ${CMAKE_CURRENT_SOURCE_DIR} ${src})
  get_filename_component(dir ${rel} DIRECTORY)
  list(APPEND GRASPSIM_TEST_SOURCES_${dir} ${src})
  list(APPEND GRASPSIM_TEST_FOLDERS ${dir})
endforeach()
list(REMOVE_DUPLICATES GRASPSIM_TEST_FOLDERS)
# The heavy headers nearly every test parses, precompiled once and shared by the test targets whose
# flags match (a third off each test's compile time on 2 cores); sim and planner have Bullet's and
# PCL's flags and precompile their own.
set(GRASPSIM_TEST_PCH <gtest/gtest.h> <nlohmann/json.hpp> <Eigen/Geometry> <filesystem> <string> <vector>)
set(GRASPSIM_TEST_PCH_OWNER "")
set(GRASPSIM_TESTS_WITH_OWN_FLAGS sim_tests planner_tests)
foreach(dir ${GRASPSIM_TEST_FOLDERS})
  set(target ${dir}_tests)
  add_executable(${target} ${GRASPSIM_TEST_SOURCES_${dir}})
  target_link_libraries(${target} PRIVATE graspsim::pipeline graspsim::sim graspsim::planner graspsim::base GTest::gtest GTest::gtest_main Threads::Threads)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${target} PRIVATE
    GRASPSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    GRASPSIM_BIN="$<TARGET_FILE:graspsim>")
  add_dependencies(${target} graspsim)
  # each test file keeps its own translation unit (their helpers live in anonymous namespaces)
  set_target_properties(${target} PROPERTIES UNITY_BUILD OFF)
  if(target IN_LIST GRASPSIM_TESTS_WITH_OWN_FLAGS)
    target_precompile_headers(${target} PRIVATE ${GRASPSIM_TEST_PCH})
  elseif(NOT GRASPSIM_TEST_PCH_OWNER)
    target_precompile_headers(${target} PRIVATE ${GRASPSIM_TEST_PCH})
    set(GRASPSIM_TEST_PCH_OWNER ${target})
  else()
    target_precompile_headers(${target} REUSE_FROM ${GRASPSIM_TEST_PCH_OWNER})
  endif()
  gtest_discover_tests(${target} DISCOVERY_TIMEOUT 120 PROPERTIES LABELS ${dir})
endforeach()

# the Bullet contact check of sim/collision_shapes_test.cc builds shapes with sim's private bullet_internal.h
target_link_libraries(sim_tests PRIVATE graspsim_bullet)
# the report page's data and HTML (graspsim_report_html is otherwise linked by the program only)
target_link_libraries(pipeline_tests PRIVATE graspsim_report_html)
# planner/sacia_pure_test.cc runs PCL's SAC-IA and ICP directly, against align --method sac-ia;
# planner/normals_pcl_test.cc runs PCL's NormalEstimation directly, against EstimateNormals
target_link_libraries(planner_tests PRIVATE graspsim_pcl)

# include roots enforce the layering: forbidden includes must not compile
add_subdirectory(layering)

# report.html in a real browser (label browser)
add_subdirectory(browser)

# `graspsim bench --list`: every stage's benchmark is linked into the CLI and registered (label bench)
if(GRASPSIM_BUILD_BENCH)
  add_test(NAME bench_list COMMAND graspsim bench --list)
  set_tests_properties(bench_list PROPERTIES LABELS bench
                       PASS_REGULAR_EXPRESSION "align\t[^\n]*\nmesh\t[^\n]*\nphysics\t[^\n]*\nplan\t[^\n]*\nprepare\t[^\n]*\nrender\t")
endif()
