#pragma once
/// `graspsim run`: the paper's whole scheme plus the physics, on one scene.
/// scan (six-sensor rig, paper §2) -> work view and extraction of the
/// object's partial view -> alignment (paper §3) -> grasp planning on the
/// placed model (paper §4) -> zero-g trials against the true object ->
/// report.json and snapshots.
#include <nlohmann/json.hpp>
#include <string>

namespace graspsim::sim {

struct RunOptions {
  std::string scene_path;
  std::string out_dir;
  unsigned long long seed = 1;
  int threads = 1;
  int top = 0;                   ///< grasps to execute; 0: the scene's planner.top
  std::string model_path;        ///< use this model cloud (frame O) instead of scanning
  std::string align_method = "default";
  int image_width = 1280;        ///< snapshot size, pixels
  int image_height = 960;
  bool snapshots = true;
  bool margin = false;           ///< holding margin of the held grasps (slower)
  bool wall_time = true;         ///< false: wall-clock figures are null (byte-identical reports)
  /// alignment is counted as correct within these (documented in docs/pipeline.md)
  double align_tol_translation_m = 0.01;
  double align_tol_rotation_deg = 5.0;
  /// ... or when ADD-S is below this fraction of the model's diameter (symmetric objects)
  double align_tol_adds_fraction = 0.02;
};

struct RunSummary {
  int exit_code = 0;        ///< 0 a grasp held; 3 none did (or the object was not found / not graspable)
  nlohmann::json report;    ///< report.json as written
  std::string table;        ///< the human summary printed on stdout
};

/// Runs the pipeline and writes every output into out_dir (created if
/// missing; each file written atomically). Throws InputError for bad input
/// (scene, meshes, URDF, an unwritable folder).
RunSummary RunPipeline(const RunOptions& options);

}  // namespace graspsim::sim
