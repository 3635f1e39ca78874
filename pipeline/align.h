#pragma once
/// Stage 4, align: the model located in the partial view (paper §3), X_SM;
/// with the sensor's pose X_WS the model is placed in the world at
/// X_WO_estimated = X_WS * X_SM; with the true pose (a simulated scene) the
/// error is scored by planner/metrics.h.
#include <Eigen/Geometry>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>

#include "planner/align.h"
#include "planner/cloud.h"

namespace graspsim::pipeline {

/// When an alignment counts as correct (docs/pipeline.md).
struct AlignTolerance {
  double translation_m = 0.01;  ///< and ...
  double rotation_deg = 5.0;    ///< ... within both, or:
  double adds_fraction = 0.02;  ///< ADD-S below this fraction of the model's Diameter (symmetric objects)
};

/// What is known about the frames besides the view: the sensor's pose X_WS,
/// and in a simulated scene the object's true pose X_WO_true.
struct AlignFrames {
  std::optional<Eigen::Isometry3d> X_WS;
  std::optional<Eigen::Isometry3d> X_WO_true;
};

struct AlignStageParams {
  AlignParams align;  ///< method, voxel, seed (the run seed), threads, ...
  AlignTolerance tolerance;
};

/// The alignment's error against the true pose, in W.
struct AlignError {
  double translation_m = 0.0;
  double rotation_deg = 0.0;
  double add_m = 0.0;    ///< metrics Add
  double add_s_m = 0.0;  ///< metrics AddS
  double adds_tolerance_m = 0.0;
  bool within_tolerance = false;
};

struct AlignStageResult {
  AlignResult result;  ///< X_SM and the alignment's figures
  AlignFrames frames;
  std::optional<Eigen::Isometry3d> X_WO_estimated;  ///< X_WS * X_SM when X_WS is known
  std::optional<AlignError> error;                  ///< when X_WS and X_WO_true are known
  AlignTolerance tolerance;
};

/// Aligns `model_M` to `view_S` (InputError naming "model" or "view" for
/// unusable clouds, as AlignModelToView) and scores the result when the
/// frames allow. The model's features come from params.align.model_cache when
/// they were computed before; a cache entry that cannot be used is a warning
/// through `diagnostics`.
AlignStageResult Align(const base::PointCloud& model_M, const base::PointCloud& view_S, const AlignStageParams& params,
                       const AlignFrames& frames = {}, base::Diagnostics* diagnostics = nullptr);

/// alignment.json: AlignResultToJson's keys (without threads: the result does
/// not depend on them), "model" and "view" (the input files as named by the
/// caller), and when known X_WS, X_WO_estimated, X_WO_true and error. Without
/// wall time every seconds figure and model_features (whether the model's
/// features came from a cache: a rerun differs) are null.
nlohmann::json AlignToJson(const AlignStageResult& result, const std::string& model_file, const std::string& view_file,
                           bool wall_time = true);

/// What a planner needs from an alignment.json: X_SM and, when present,
/// X_WS and X_WO_true. Throws InputError naming `source` for a document
/// without a valid transform or with a malformed pose.
struct Placement {
  Eigen::Isometry3d X_SM = Eigen::Isometry3d::Identity();
  AlignFrames frames;
  bool converged = false;
};
Placement PlacementFromJson(const nlohmann::json& alignment, const std::string& source);
/// The same, from a result in memory.
Placement PlacementOf(const AlignStageResult& result);

/// report.json's stages.align: method, converged, fitness, rmse_m, ambiguous, confidence, the
/// error's translation, rotation, ADD, ADD-S and within_tolerance (needs result.error), seconds
/// (null without wall time).
nlohmann::json AlignBrief(const AlignStageResult& result, bool wall_time);
/// The run table's line of the align stage (needs result.error).
std::string AlignTableLine(const AlignStageResult& result);

}  // namespace graspsim::pipeline
