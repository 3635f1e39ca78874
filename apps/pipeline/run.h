#pragma once
/// `graspsim run`: the stages in order on one scene — scan (six-sensor rig,
/// paper §2) -> view (work sensor) -> extract (the object's partial view) ->
/// align (paper §3) -> plan on the placed model (paper §4), grasps in the
/// true object frame O -> simulate against the true object -> report.json,
/// pictures and the table. Each stage is the function its subcommand calls,
/// and each file is the stage's ToJson, so a chain of subcommands by hand
/// writes the same files (docs/pipeline.md).
#include <nlohmann/json.hpp>
#include <string>

#include "base/diagnostics.h"

#include "pipeline/align.h"

namespace graspsim::pipeline {

struct RunOptions {
  std::string scene_path;
  std::string out_dir;
  uint64_t seed = 1;
  int threads = 1;
  int top = 0;             ///< grasps to plan and execute; 0: the scene's planner.top
  std::string model_path;  ///< use this model cloud (frame O) instead of scanning
  std::string align_method = "default";
  int image_width = 1280;  ///< snapshot size, pixels
  int image_height = 960;
  bool snapshots = true;
  bool margin = false;       ///< holding margin of the held grasps (slower)
  bool wall_time = true;     ///< false: wall-clock figures are null (byte-identical reports)
  AlignTolerance tolerance;  ///< when the alignment counts as correct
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
};

/// Runs the stages and writes every output into out_dir (created if missing;
/// each file written atomically). Throws InputError for bad input (scene,
/// meshes, URDF, an unwritable folder) before any long work.
RunSummary Run(const RunOptions& options, Diagnostics& diagnostics);

}  // namespace graspsim::pipeline
