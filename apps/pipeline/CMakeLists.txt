# graspsim::pipeline — the stages as functions on value types (scan, view,
# extract, align, plan, simulate, report) and `run`, built from exactly those.
# Each subcommand of apps/ is one stage plus file I/O (docs/pipeline.md).
add_library(graspsim_pipeline scan.cc view.cc extract.cc align.cc plan.cc simulate.cc report.cc run.cc)
add_library(graspsim::pipeline ALIAS graspsim_pipeline)
target_include_directories(graspsim_pipeline PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(graspsim_pipeline
  PUBLIC graspsim::sim graspsim::planner Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE Threads::Threads)
