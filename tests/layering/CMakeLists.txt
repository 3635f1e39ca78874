# The layering is enforced by include roots (cmake/Layers.cmake): a header of a layer above, or
# another library's private header, is not on a library's include path, so including it does not
# compile. Each case below is an object library left out of the default build; its CTest test
# builds it. The *_ok cases must build (the setup itself works); every other case must fail with
# the compiler's "No such file or directory" for the header it names.
function(graspsim_layering_case name lib header)
  add_library(layering_${name} OBJECT EXCLUDE_FROM_ALL ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cc)
  target_link_libraries(layering_${name} PRIVATE ${lib})
  add_test(NAME layering.${name}
           COMMAND ${CMAKE_COMMAND} --build ${PROJECT_BINARY_DIR} --target layering_${name})
  # one build of the tree at a time
  set_tests_properties(layering.${name} PROPERTIES RESOURCE_LOCK graspsim_build_tree LABELS layering)
  if(header)
    set_tests_properties(layering.${name} PROPERTIES PASS_REGULAR_EXPRESSION "${header}: No such file or directory")
  endif()
endfunction()

graspsim_layering_case(base_ok graspsim::base "")
graspsim_layering_case(sim_ok graspsim::sim "")
graspsim_layering_case(planner_ok graspsim::planner "")
graspsim_layering_case(pipeline_ok graspsim::pipeline "")
graspsim_layering_case(base_includes_planner graspsim::base "planner/cloud.h")
graspsim_layering_case(base_includes_sim graspsim::base "sim/mesh.h")
graspsim_layering_case(sim_includes_planner graspsim::sim "planner/align.h")
graspsim_layering_case(planner_includes_sim graspsim::planner "sim/trial.h")
graspsim_layering_case(sim_includes_pipeline graspsim::sim "pipeline/run.h")
graspsim_layering_case(planner_includes_pipeline graspsim::planner "pipeline/plan.h")
graspsim_layering_case(base_includes_pipeline graspsim::base "pipeline/run.h")
graspsim_layering_case(pipeline_includes_cli graspsim::pipeline "apps/cli.h")
if(GRASPSIM_BUILD_BENCH)
  graspsim_layering_case(bench_ok graspsim_bench "")
  graspsim_layering_case(bench_includes_cli graspsim_bench "apps/cli.h")
endif()
graspsim_layering_case(pipeline_includes_private graspsim::pipeline "planner/pcl_bridge.h")
