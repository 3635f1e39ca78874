#include "pipeline/scan.h"

#include <nlohmann/json.hpp>

#include <chrono>

#include "base/clock.h"
#include "base/error.h"
#include "base/pose.h"
#include "planner/cloud_check.h"
#include "planner/fuse.h"
#include "sim/depth_sensor.h"

namespace graspsim::pipeline {

sim::ScanParams ScanParamsFromScene(const sim::Scene& scene, uint64_t seed, int threads) {
  sim::ScanParams p;
  p.cube_side_m = scene.rig.cube_side_m;
  p.noise_mm = scene.rig.noise_mm;
  p.sensor.noise_model = scene.rig.noise_model;
  p.resolution_m = scene.rig.resolution_m;
  p.seed = seed;
  p.threads = threads;
  return p;
}

sim::ScanResult Scan(const sim::TriangleMesh& mesh_O, const sim::ScanParams& params, base::Diagnostics* diagnostics) {
  const auto t0 = base::Clock::now();
  // sensing: the six views, each in its sensor frame
  sim::ScanResult result = sim::CaptureRigViews(mesh_O, params, diagnostics);
  if (diagnostics != nullptr) {
    size_t seen = 0;
    for (size_t n : result.view_points) seen += n;
    diagnostics->Progress("scan", "fusing the six views (" + std::to_string(seen) + " points) and estimating normals");
  }
  // perception: fused in A (paper eq. 1), voxel grid, normals towards the seeing sensor
  std::vector<PosedView> views(6);
  for (int i = 0; i < 6; ++i) views[i] = {result.views_S[i], result.X_A_sensor[i]};
  FuseParams fp;
  fp.resolution_m = params.resolution_m;
  fp.normal_radius_m = params.normal_radius_m;
  fp.threads = params.threads;
  FusedCloud fused = FuseViews(views, fp);
  result.fused_points = fused.fused_points;
  result.dropped_without_normal = fused.dropped_without_normal;
  if (result.fused_points < 3)
    throw base::InputError("scan", "the sensors saw almost nothing of the mesh (is it tiny or huge?)");
  // in O unless the paper's frame A was asked for
  result.model = params.frame == 'A'
                     ? std::move(fused.model_A)
                     : base::TransformCloud(fused.model_A, result.X_AO.inverse(Eigen::Isometry).matrix());
  result.seconds = base::SecondsSince(t0);
  return result;
}

base::PointCloud LoadModelCloud(const std::string& path) {
  base::PointCloud model = LoadCloud(path);
  base::RemoveNonFinite(model);
  CheckCloudBounds(model, path, NonFinitePoints::kSkip, "");
  ValidateCloud(model, path, 100);
  return model;
}

nlohmann::json ScanToJson(const sim::ScanResult& r, const sim::ScanParams& p, bool wall_time) {
  nlohmann::json views = nlohmann::json::array();
  nlohmann::json poses = nlohmann::json::object();
  nlohmann::json counts = nlohmann::json::array();
  for (int i = 0; i < 6; ++i) {
    const std::string name(1, sim::kRigSensorNames[i]);
    views.push_back({{"name", name}, {"points", r.view_points[i]}, {"X_A" + name, base::PoseToJson(r.X_A_sensor[i])}});
    poses["X_A" + name] = base::PoseToJson(r.X_A_sensor[i]);
    counts.push_back(r.view_points[i]);
  }
  nlohmann::json j;
  j["frame"] = std::string(1, p.frame);
  j["cube_side_m"] = p.cube_side_m;
  j["noise_mm"] = p.noise_mm;
  j["noise_model"] = sim::ToString(p.sensor.noise_model);
  j["resolution_m"] = p.resolution_m;
  j["seed"] = p.seed;
  j["sensor"] = p.sensor.IntrinsicsJson();
  j["views"] = views;
  j["view_points"] = counts;
  j["poses"] = poses;
  j["X_AO"] = base::PoseToJson(r.X_AO);
  j["fused_points"] = r.fused_points;
  j["points"] = r.model.size();
  j["dropped_without_normal"] = r.dropped_without_normal;
  j["seconds"] = wall_time ? nlohmann::json(r.seconds) : nlohmann::json(nullptr);
  return j;
}

nlohmann::json ScanBrief(const sim::ScanResult& scan, const sim::ScanParams& sp) {
  nlohmann::json per_view = nlohmann::json::object();
  for (int i = 0; i < 6; ++i) per_view[std::string(1, sim::kRigSensorNames[i])] = scan.view_points[i];
  return {{"source", "rig"},
          {"points", scan.model.size()},
          {"fused_points", scan.fused_points},
          {"view_points", per_view},
          {"resolution_m", sp.resolution_m},
          {"noise_mm", sp.noise_mm},
          {"noise_model", sim::ToString(sp.sensor.noise_model)},
          {"X_AO", base::PoseToJson(scan.X_AO)}};
}

std::string ScanTableLine(size_t model_points) {
  return "  scan      " + std::to_string(model_points) + " model points (frame O)\n";
}

}  // namespace graspsim::pipeline
