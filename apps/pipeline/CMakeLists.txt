# graspsim::pipeline — the stages as functions on value types, in data-flow order (scan, view,
# extract, align, plan, simulate, report) and `run`, built from exactly those. Above planner and
# sim; each subcommand of apps/ is one stage plus file I/O (docs/pipeline.md, docs/design.md).
add_library(graspsim_pipeline scan.cc view.cc extract.cc align.cc plan.cc simulate.cc report.cc run.cc batch.cc)
add_library(graspsim::pipeline ALIAS graspsim_pipeline)
graspsim_include_roots(graspsim_pipeline pipeline)
target_link_libraries(graspsim_pipeline
  PUBLIC graspsim::sim graspsim::planner graspsim::base Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE Threads::Threads)
