# The graspsim executable: the command-line interface only (docs/design.md, "Layers").
file(GLOB GRASPSIM_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
if(NOT GRASPSIM_BUILD_BENCH)
  # without bench/ (the ASan preset: no test runs a benchmark) there is no `graspsim bench`
  list(REMOVE_ITEM GRASPSIM_APP_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/cmd_bench.cc)
endif()
add_executable(graspsim ${GRASPSIM_APP_SOURCES})
graspsim_include_roots(graspsim apps)
target_link_libraries(graspsim PRIVATE graspsim_report_html graspsim::pipeline graspsim::sim graspsim::planner graspsim::base
                                       CLI11::CLI11 Threads::Threads)
if(GRASPSIM_BUILD_BENCH)
  target_link_libraries(graspsim PRIVATE graspsim_bench)
  target_compile_definitions(graspsim PRIVATE GRASPSIM_HAVE_BENCH=1)
endif()
set_target_properties(graspsim PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
# The heavy headers every subcommand parses (CLI11, JSON, Eigen), precompiled once for the ~25
# sources of the executable: each of them parsed these on its own before.
target_precompile_headers(graspsim PRIVATE <CLI/CLI.hpp> <nlohmann/json.hpp> <Eigen/Geometry> <filesystem> <string>
                                           <vector>)
# the bundled scenes and models, for `run`'s default scene
target_compile_definitions(graspsim PRIVATE GRASPSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
