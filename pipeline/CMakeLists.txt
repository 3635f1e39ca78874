# graspsim::pipeline — the stages as functions on value types, in data-flow order (scan, view,
# extract, align, plan, simulate, report) and `run`, built from exactly those. Above planner and
# sim; each subcommand of apps/ is one stage plus file I/O (docs/pipeline.md, docs/design.md).
add_library(graspsim_pipeline scan.cc view.cc extract.cc align.cc plan.cc simulate.cc report.cc run.cc batch_manifest.cc
                              batch_items.cc batch_results.cc batch.cc batch_merge.cc)
add_library(graspsim::pipeline ALIAS graspsim_pipeline)
graspsim_include_roots(graspsim_pipeline pipeline PRIVATE_HEADERS report_html.h)
target_link_libraries(graspsim_pipeline
  PUBLIC graspsim::sim graspsim::planner graspsim::base Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE Threads::Threads)

# graspsim_report_html — report.html, the run's interactive page (docs/report.md), and the batch's
# index.html. Its own library, linked by the graspsim program only (Run and RunBatch reach it through
# RunOptions::report_page and BatchOptions::index_page), so that a change of web/ recompiles one
# generated file: web_assets.cc holds web/ and three.js (.deps/three, scripts/install-deps.sh).
include(${PROJECT_SOURCE_DIR}/cmake/EmbedWeb.cmake)
set(GRASPSIM_THREE_DIR ${PROJECT_SOURCE_DIR}/.deps/three CACHE PATH
    "Folder holding three.js r160's three.module.min.js and OrbitControls.js (scripts/install-deps.sh puts them in .deps/three)")
if(NOT EXISTS ${GRASPSIM_THREE_DIR}/three.module.min.js OR NOT EXISTS ${GRASPSIM_THREE_DIR}/OrbitControls.js)
  message(FATAL_ERROR "three.js not found in ${GRASPSIM_THREE_DIR}: run scripts/install-deps.sh "
                      "(it fetches the npm package three@0.160.0 into .deps/three)")
endif()
set(web ${PROJECT_SOURCE_DIR}/web)
graspsim_embed_web(${CMAKE_CURRENT_BINARY_DIR}/web_assets.cc
  NAMES page_html report_css report_js three_js orbit_controls_js index_sort_js
  FILES ${web}/page.html ${web}/report.css ${web}/report.js ${GRASPSIM_THREE_DIR}/three.module.min.js
        ${GRASPSIM_THREE_DIR}/OrbitControls.js ${web}/index_sort.js)
add_library(graspsim_report_html STATIC report_html.cc ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cc)
set(report_html_root ${PROJECT_BINARY_DIR}/include/report_html)
file(MAKE_DIRECTORY ${report_html_root}/pipeline)
file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/report_html.h ${report_html_root}/pipeline/report_html.h SYMBOLIC)
target_include_directories(graspsim_report_html PUBLIC ${report_html_root})
target_link_libraries(graspsim_report_html PUBLIC graspsim::pipeline)
