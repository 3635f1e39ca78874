#pragma once
/// `graspsim run`: the stages in order on one scene — scan (six-sensor rig,
/// paper §2) -> view (work sensor) -> extract (the object's partial view) ->
/// align (paper §3) -> plan on the placed model (paper §4), grasps in the
/// true object frame O -> simulate against the true object -> report.json,
/// pictures and the table. Each stage is the function its subcommand calls,
/// and each file is the stage's ToJson, so a chain of subcommands by hand
/// writes the same files (docs/pipeline.md).
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "base/diagnostics.h"

#include "pipeline/align.h"
#include "pipeline/report.h"
#include "pipeline/simulate.h"
#include "sim/scene_render.h"

namespace graspsim::pipeline {

/// The stages a run performs (a batch manifest's `stages`).
enum class RunStages {
  kRun,           ///< every stage: scan, view, extract, align, plan, simulate
  kPlanSimulate,  ///< scan, plan on the model placed at the TRUE pose (a perfect alignment), simulate
  kSimulate,      ///< the trials of the grasps in RunOptions::grasps_path (frame O, W or F with X_WF)
};

struct RunOptions {
  std::string scene_path;
  std::string out_dir;
  uint64_t seed = 1;
  int threads = 1;
  int top = 0;             ///< grasps to plan and execute; 0: the scene's planner.top
  std::string model_path;  ///< use this model cloud (frame O) instead of scanning
  /// a recorded view of the scene (PCD or PLY, in the work sensor's frame S, organized or not) used
  /// instead of the rendered one; its pixels without a return (NaN) are skipped
  std::string scene_view_path;
  /// X_WS of the sensor that recorded scene_view_path; none: the scene's sensors.work pose
  std::optional<Eigen::Isometry3d> sensor_pose;
  RunStages stages = RunStages::kRun;
  std::string grasps_path;  ///< with RunStages::kSimulate: the grasps to execute (read before the folder is touched)
  std::string align_method = "default";
  int image_width = 1280;  ///< snapshot size, pixels
  int image_height = 960;
  bool snapshots = true;
  /// what the hand pictures draw of the hand: its URDF visuals or its collision shapes
  sim::HandGeometry hand_geometry = sim::HandGeometry::kVisual;
  /// the simulate stage's options over the scene's trial section (protocol, margin, robustness,
  /// timeline; ResolveSimulation checks them before the folder is made)
  SimulateOptions simulate;
  bool wall_time = true;     ///< false: wall-clock figures are null (byte-identical reports)
  AlignTolerance tolerance;  ///< when the alignment counts as correct
  std::string cache_dir;     ///< content cache: convex decompositions, the model's alignment features ("": none)
  /// Writes the run's page into the folder (out_dir, what there is to draw, {scene, seed, verdict,
  /// best_trial}) and returns its file name; called after the pictures, before report.json, which lists
  /// it as outputs.report_html. Empty: no page. `graspsim run` sets WriteReportPage (report_html.h).
  std::function<std::string(const std::string&, const SnapshotInputs&, const nlohmann::json&)> report_page;
};

/// How a run ended; report.json verdict.result is its name.
enum class Verdict { kHeld, kObjectNotFound, kObjectNotLocated, kNotGraspable, kNoneHeld };
/// "held", "object_not_found", "object_not_located", "not_graspable", "none_held"
const char* VerdictName(Verdict verdict);

struct RunSummary {
  Verdict verdict = Verdict::kHeld;
  int exit_code = 0;      ///< 0 a grasp held; 3 otherwise
  nlohmann::json report;  ///< report.json as written
  std::string table;      ///< the human summary printed on stdout
  /// each stage's wall time, s, keyed by stage (scan, view, align, plan, simulate, snapshots), and
  /// each trial's: measured even when report.json has no wall-clock figures (RunOptions::wall_time)
  nlohmann::json stage_seconds;
  std::vector<double> trial_wall_seconds;
};

/// Receives the table as it grows: one line at a time, each with its '\n'
/// (the trials' header line starts with the blank line before it). Called on
/// the calling thread, except the trial rows, which come from a worker
/// thread, one at a time, in grasp order (with robustness samples: from the
/// calling thread once the samples are done); the lines together are
/// RunSummary::table.
using TableSink = std::function<void(const std::string& line)>;

/// Runs the stages (RunOptions::stages; each stage's report fragment and table line are the stage's
/// own: ScanBrief and ScanTableLine, ViewBrief, AlignBrief, PlanBrief, SimulateBrief and the trial
/// rows) and writes every output into out_dir (created if missing;
/// each file written atomically). Throws InputError for bad input (scene,
/// meshes, URDF, an unwritable folder, robustness out of range or
/// best_by_robustness without samples) before any long work; the robustness
/// options are checked before the folder is made.
/// With robustness samples the trial table gets a `robust` column (the
/// fraction held) and its rows come when the samples are done.
/// The folder holds one run (docs/outputs.md): right after the scene is read,
/// the folder is locked (base::RunFolderLock, base/run_folder.h; a second run into it is refused at
/// once); when every input has been checked, the files an earlier run left
/// there (RunOutputFiles, and stale temporaries, RemoveStaleTemporaries) are
/// removed before the first write; report.json, written last, records the
/// `run_id`. A folder without report.json holds the files of one unfinished
/// run. Other files in the folder are kept.
/// Order (docs/pipeline.md, "What is printed when"): each stage's table line
/// to `on_table` when the stage ends; alignment.png, grasps.png and scene.png
/// (without the hand) before the trials; each trial's row when it and all
/// before it are done; trials.json, then hand_closed.png, hand_disturbed.png
/// and scene.png with the hand, then report.json and the verdict line.
/// Progress goes to `diagnostics` (scan views, stages, trials with the time
/// left).
RunSummary Run(const RunOptions& options, base::Diagnostics& diagnostics, const TableSink& on_table = {});

/// The names of the files `run` writes into its folder (model.pcd ... scene.png).
const std::vector<std::string>& RunOutputFiles();

/// base::RemoveStaleTemporaries of the files `run` writes (RunOutputFiles):
/// what a run killed in the middle of a write left in `dir`.
std::vector<std::string> RemoveStaleTemporaries(const std::string& dir);

/// Removes from `dir` the files of RunOutputFiles() that are there (report.json
/// first, so that a folder is never a finished run with files missing); returns
/// the names removed. Run calls it holding the base::RunFolderLock, after checking its
/// inputs and before its first write. Throws InputError(file, "cannot remove
/// ...") when one cannot be removed.
std::vector<std::string> RemoveRunOutputs(const std::string& dir);

}  // namespace graspsim::pipeline
