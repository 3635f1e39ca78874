# graspsim_bench — `graspsim bench STAGE`: one file per stage (align, mesh, physics, plan, prepare,
# render), each measuring the stage against the paper's baseline in the same run and returning its
# figures as JSON. On top of the pipeline, beside the CLI: apps/cmd_bench.cc is its command-line
# edge. An object library, because each stage registers itself from a static initialiser, which a
# static archive would drop (nothing refers to it by name).
file(GLOB GRASPSIM_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(graspsim_bench OBJECT ${GRASPSIM_BENCH_SOURCES})
graspsim_include_roots(graspsim_bench bench)
target_link_libraries(graspsim_bench PUBLIC graspsim::pipeline graspsim::sim graspsim::planner graspsim::base
                                            Threads::Threads)
target_precompile_headers(graspsim_bench PRIVATE <nlohmann/json.hpp> <Eigen/Geometry> <filesystem> <string> <vector>)
