#pragma once
/// Stage 5, plan: ranked grasp-pair search (paper §4) on a cloud, or on the
/// model placed by an alignment, with the grasps written in the frame asked for.
#include <Eigen/Geometry>
#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>

#include "base/grasp.h"
#include "pipeline/align.h"
#include "planner/cloud.h"
#include "planner/grasp_search.h"
#include "sim/scene.h"
#include "sim/world_model.h"

namespace graspsim::pipeline {

struct PlanStageParams {
  /// the planner's parameters. Without a placement, planner.frame names the
  /// cloud's frame. With one, the planner runs in W (X_WS known) or S, and
  /// planner.frame is ignored.
  PlanParams planner;
  /// with a placement: the frame of the written grasps: "O" (the object's
  /// TRUE frame, needs X_WO_true: grasps planned at the estimated pose and
  /// executed against the real object, so alignment errors become physics
  /// failures), "W" (needs X_WS) or "S"; "" : the planning frame
  std::string frame;
  void Validate() const;
};

struct PlanStageResult {
  base::GraspSet grasps;  ///< in grasps.frame, with X_WF when that frame's pose in W is known
  PlanStats stats;
  PlanParams planner;
  /// with a placement: the planning frame ("W" or "S") and X_WO_estimated (when X_WS is known)
  std::string planned_in;
  std::optional<Eigen::Isometry3d> X_WO_estimated;
  bool placed = false;
};

/// Plans on `cloud_M` (frame M) as it is, or placed by `placement`: at
/// X_WS * X_SM in W when the placement knows X_WS, else at X_SM in S. Throws
/// InputError ("plan") for bad parameters or a frame the placement cannot give.
PlanStageResult Plan(const base::PointCloud& cloud_M, const std::optional<Placement>& placement,
                     const PlanStageParams& params);

/// grasps.json: GraspSetToJson's keys (frame, X_W<frame> when known, mode,
/// graspable, resolution_m, seconds, seed, grasps), "cloud" (the input file
/// as named by the caller), points, normals, search, radius_m,
/// search_seconds, best_angle_rad, pairs_found, pairs_accepted, verdict,
/// normals_away_from_centroid, params; with a placement planned_in and
/// X_WO_estimated. Without wall time seconds and search_seconds are null.
nlohmann::json PlanToJson(const PlanStageResult& result, const std::string& cloud_file, bool wall_time = true);

/// The plan stage's parameters in a run: the scene's planner section (top unless `top` > 0,
/// min_width), the world's friction for the cone and the hand's opening as the widest pair; grasps
/// written in the true object frame O.
PlanStageParams PlanParamsForRun(const sim::WorldModel& world, int top, int threads, uint64_t seed);

/// The model placed exactly where the scene has the target (no alignment error): X_SM from the
/// work sensor's X_WS and the target's X_WO, converged. What `run --stages plan+simulate`, batch's
/// plan+simulate items and the bench plan on.
Placement PlacementAtTruePose(const sim::Scene& scene);
/// report.json's stages.plan: graspable, grasps, best_angle_rad, pairs_accepted, resolution_m,
/// max_width_m, verdict (the caller adds seconds).
nlohmann::json PlanBrief(const PlanStageResult& result, const PlanStageParams& params);
/// The run table's line of the plan stage.
std::string PlanTableLine(const PlanStageResult& result);

}  // namespace graspsim::pipeline
