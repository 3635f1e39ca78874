#pragma once
/// report.html: the run's interactive report page (docs/report.md). One self-contained HTML file:
/// three.js r160 and the page's script embedded at build time (web/, cmake/EmbedWeb.cmake), the
/// run's data embedded as JSON (trials.json as written, plus the geometry the page draws). Built in
/// its own library (graspsim_report_html), linked by the graspsim program only; pipeline::Run and
/// RunBatch call it through RunOptions::report_page and BatchOptions::index_page.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "pipeline/report.h"

namespace graspsim::pipeline {

/// Points of each cloud the page embeds at most (every k-th point, k = ceil(n / cap)).
inline constexpr size_t kReportCloudCap = 20000;
/// The page draws every mesh of the scene with at most this many triangles (sim::DecimateForDisplay;
/// physics and the pictures keep the full mesh), so a 200k-triangle part stays a page of a few MB.
inline constexpr size_t kReportMeshTriangles = 30000;

/// The page's own data (everything but trials.json): scene meshes (vertices in units of 0.1 mm,
/// frame of the mesh, its pose in W), the target mesh in O, the model cloud (O), the partial view
/// (S, with X_WS), the estimated and true X_WO, the grasp pairs in W, the sensor, the hand's
/// kinematic tree and shapes from its URDF, and for each trial its closed/disturbed states taken
/// from the trial's snapshots (used where trials.json has no `states`). `info`: scene, seed,
/// verdict, best_trial (copied in). Deterministic: the same inputs give the same document.
nlohmann::json ReportPageData(const SnapshotInputs& inputs, const nlohmann::json& info);

/// The whole page: the template with the style, the scripts, `data` and `trials_json` (the text of
/// trials.json as written, or "null" when the run has no trials) embedded.
std::string ReportPageHtml(const nlohmann::json& data, const std::string& trials_json);

/// Writes out_dir/report.html (atomically; trials.json read back from out_dir when it is there) and
/// returns its name, "report.html". The signature of RunOptions::report_page.
std::string WriteReportPage(const std::string& out_dir, const SnapshotInputs& inputs, const nlohmann::json& info);

/// The batch's index page (out_dir/index.html), offline, one file: a table of the parts (items, held
/// trials of all, the held rate with its Wilson 95 % interval, the outcome counts, and the
/// hand_closed.png of the part's first item with a held trial, linked to its page) and a table of
/// the items (item.json documents, in item order: part, pose, seed, held trials of all, verdict,
/// and a link to its report.html, or its item.json when the item has no page). item_dirs[i] is
/// item i's folder (out_dir/items/<id> when not given; a merge's items stay in their shards'
/// folders); links are relative to out_dir. A click on a column's head sorts its table. The
/// signature of BatchOptions::index_page.
std::string BatchIndexHtml(const std::string& out_dir, const std::vector<nlohmann::json>& items,
                           const std::vector<std::string>& item_dirs = {});

}  // namespace graspsim::pipeline
