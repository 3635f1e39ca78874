#include "pipeline/extract.h"

#include <nlohmann/json.hpp>

#include "base/pose.h"
#include "planner/metrics.h"

namespace graspsim::pipeline {

ExtractResult Extract(const base::PointCloud& scene_view_S, const base::PointCloud& model_M,
                      const ExtractParams& params) {
  ExtractResult r;
  SegmentParams seg = params.segment;
  seg.model_extent_m = CloudExtent(model_M);
  seg.model_diameter_m = Diameter(model_M);
  r.segment = ExtractObjectView(scene_view_S, seg);
  r.found = r.segment.found && r.segment.object.size() >= params.min_object_points;
  r.seed = seg.seed;
  return r;
}

nlohmann::json ExtractToJson(const ExtractResult& r, size_t scene_points) {
  return {{"found", r.found},
          {"scene_points", scene_points},
          {"object_points", r.segment.object.size()},
          {"planes_removed", r.segment.planes_removed},
          {"plane_points_removed", r.segment.plane_points_removed},
          {"clusters", r.segment.clusters},
          {"chosen_extent_m", r.segment.chosen_extent_m},
          {"clusters_split", r.segment.clusters_split},
          {"bars_removed", r.segment.bars_removed},
          {"pieces_joined", r.segment.pieces_joined},
          {"seed", r.seed}};
}

nlohmann::json ScoreExtraction(const ExtractResult& r, const std::vector<int>& labels, int target_label) {
  size_t in_view = 0, kept = 0;
  for (int l : labels) in_view += l == target_label;
  for (int i : r.segment.indices) kept += labels.at(i) == target_label;
  const size_t n = r.segment.indices.size();
  return {{"precision", n == 0 ? 0.0 : double(kept) / double(n)},
          {"recall", in_view == 0 ? 0.0 : double(kept) / double(in_view)}};
}

nlohmann::json ViewBrief(const ExtractResult& result, const sim::DepthView& scene_view, int target_label,
                         const Eigen::Isometry3d& X_WS) {
  nlohmann::json j = ExtractToJson(result, scene_view.cloud.size());
  // a recorded view has no renderer's labels to score against
  if (scene_view.labels.size() == scene_view.cloud.size())
    j.update(ScoreExtraction(result, scene_view.labels, target_label));
  else
    j.update({{"precision", nullptr}, {"recall", nullptr}});
  j["X_WS"] = base::PoseToJson(X_WS);
  return j;
}

std::string ViewTableLine(const ExtractResult& result, size_t scene_points) {
  return "  view      " + std::to_string(scene_points) + " points seen, " +
         std::to_string(result.segment.object.size()) + " on the object (" +
         std::to_string(result.segment.planes_removed) + " planes removed)\n";
}

}  // namespace graspsim::pipeline
