#include "pipeline/plan.h"

#include <nlohmann/json.hpp>
#include <string>

#include "base/error.h"
#include "base/format.h"
#include "base/pose.h"

namespace graspsim::pipeline {

void PlanStageParams::Validate() const {
  planner.Validate();
  if (!frame.empty() && frame != "O" && frame != "W" && frame != "S")
    throw base::InputError(plan_field::kFrame, "with an alignment must be O, W or S, not '" + frame + "'");
}

PlanStageResult Plan(const base::PointCloud& cloud_M, const std::optional<Placement>& placement,
                     const PlanStageParams& params) {
  params.Validate();
  PlanStageResult r;
  r.planner = params.planner;
  if (!placement) {
    r.grasps = PlanGrasps(cloud_M, params.planner, &r.stats);
    return r;
  }
  // the model where the alignment put it: in W when the sensor's pose is known
  const AlignFrames& f = placement->frames;
  const std::string out_frame = params.frame.empty() ? (f.X_WS ? "W" : "S") : params.frame;
  if (out_frame == "W" && !f.X_WS)
    throw base::InputError(plan_field::kFrame, "grasps in W need the alignment's X_WS (an alignment in a known scene)");
  if (out_frame == "O" && !(f.X_WS && f.X_WO_true))
    throw base::InputError(plan_field::kFrame,
                           "grasps in the true object frame O need the alignment's X_WS and X_WO_true (an alignment in "
                           "a scene)");
  r.placed = true;
  Eigen::Isometry3d X_PM = placement->X_SM;  // P: the planning frame
  r.planned_in = "S";
  if (f.X_WS) {
    r.X_WO_estimated = *f.X_WS * placement->X_SM;
    X_PM = *r.X_WO_estimated;
    r.planned_in = "W";
  }
  PlanParams pp = params.planner;
  pp.frame = r.planned_in;
  const base::GraspSet grasps_P = PlanGrasps(base::TransformCloud(cloud_M, X_PM.matrix()), pp, &r.stats);

  // the grasps in the frame asked for: X_FP
  r.grasps = grasps_P;
  r.grasps.frame = out_frame;
  std::optional<Eigen::Isometry3d> X_FP;
  if (out_frame == "O") {
    const Eigen::Isometry3d X_OW = f.X_WO_true->inverse();
    X_FP = X_OW;
    r.grasps.X_WF = *f.X_WO_true;
  } else if (out_frame == "S" && r.planned_in == "W") {
    X_FP = f.X_WS->inverse();
  } else if (out_frame == "W" && r.planned_in == "S") {
    X_FP = *f.X_WS;
  }
  if (out_frame == "S" && f.X_WS) r.grasps.X_WF = *f.X_WS;
  if (X_FP)
    for (auto& g : r.grasps.grasps) g = base::TransformGrasp(g, *X_FP);
  return r;
}

nlohmann::json PlanToJson(const PlanStageResult& r, const std::string& cloud_file, bool wall_time) {
  nlohmann::json j = base::GraspSetToJson(r.grasps);
  const PlanStats& st = r.stats;
  const PlanParams& p = r.planner;
  j["cloud"] = cloud_file;
  j["points"] = st.points;
  j["normals"] = st.normals_orientation;
  j["search"] = p.search;
  j["radius_m"] = st.radius_m;
  j["search_seconds"] = st.search_seconds;
  j["stage_seconds"] = {{"resolution", st.resolution_seconds},
                        {"normals", st.normals_seconds},
                        {"orient", st.orient_seconds},
                        {"search", st.search_seconds},
                        {"approach", st.approach_seconds}};
  j["best_angle_rad"] = st.best_angle_rad;
  j["pairs_found"] = st.pairs_found;
  j["pairs_accepted"] = st.pairs_accepted;
  j["verdict"] = st.verdict;
  j["normals_away_from_centroid"] = st.away_from_centroid_fraction;
  if (p.mode == "paper") {
    // only what the paper's criterion uses: no widths, cone, count or suppression
    j["params"] = {{"min_angle_rad", st.min_angle_rad},
                   {"radius_factor", p.radius_factor},
                   {"max_curvature", p.paper_max_curvature}};
    j["edge_points"] = st.edge_points;
  } else {
    j["params"] = {{"friction", p.friction},
                   {"cone_half_angle_rad", st.cone_half_angle_rad},
                   {"min_angle_rad", st.min_angle_rad},
                   {"max_width_m", p.max_width_m},
                   {"min_width_m", p.min_width_m},
                   {"top", p.top},
                   {"radius_factor", p.radius_factor},
                   {"nms_distance_m", p.nms_distance_m},
                   {"nms_angle_rad", p.nms_angle_rad}};
  }
  if (r.placed) {
    j["planned_in"] = r.planned_in + ", on the model placed by the alignment" +
                      (r.X_WO_estimated ? std::string(" (at X_WO_estimated)") : std::string(" (at X_SM)")) +
                      "; expressed here in frame " + r.grasps.frame;
    if (r.X_WO_estimated) j["X_WO_estimated"] = base::PoseToJson(*r.X_WO_estimated);
  }
  if (!wall_time) {
    j["seconds"] = nullptr;
    j["search_seconds"] = nullptr;
    j["stage_seconds"] = nullptr;
  }
  return j;
}

Placement PlacementAtTruePose(const sim::Scene& scene) {
  Placement placement;
  placement.frames.X_WS = scene.work.X_WS;
  placement.frames.X_WO_true = scene.target().X_WO;
  placement.X_SM = scene.work.X_WS.inverse() * scene.target().X_WO;
  placement.converged = true;
  return placement;
}

PlanStageParams PlanParamsForRun(const sim::WorldModel& world, int top, int threads, uint64_t seed) {
  const sim::Scene& scene = world.scene();
  PlanStageParams pp;
  pp.planner.friction = world.planner_friction();
  pp.planner.top = top > 0 ? top : scene.planner.top;
  pp.planner.min_width_m = scene.planner.min_width_m;
  pp.planner.max_width_m = world.hand().max_opening_m();
  pp.planner.threads = threads;
  pp.planner.seed = seed;
  pp.frame = "O";
  return pp;
}

nlohmann::json PlanBrief(const PlanStageResult& plan, const PlanStageParams& params) {
  const base::GraspSet& g = plan.grasps;
  return {{"graspable", g.graspable},
          {"grasps", g.grasps.size()},
          {"best_angle_rad", plan.stats.best_angle_rad},
          {"pairs_accepted", plan.stats.pairs_accepted},
          {"resolution_m", g.resolution_m},
          {"max_width_m", params.planner.max_width_m},
          {"verdict", plan.stats.verdict}};
}

std::string PlanTableLine(const PlanStageResult& plan) {
  const base::GraspSet& g = plan.grasps;
  return "  plan      " + std::to_string(g.grasps.size()) + " grasps, best angle " +
         base::FormatFixed(plan.stats.best_angle_rad, 4) + " rad" +
         (g.graspable ? "" : " (not graspable: " + plan.stats.verdict + ")") + "\n";
}

}  // namespace graspsim::pipeline
