#pragma once
/// Stage 3, extract: the object's partial view cut out of a sensor's view of
/// the scene (planner/segment.h: RANSAC planes removed, Euclidean clusters,
/// a cluster too large for the model split where the part touches other
/// things, the largest piece that fits the model kept). Frame S in and out.
#include <Eigen/Geometry>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "planner/cloud.h"
#include "planner/segment.h"
#include "sim/depth_sensor.h"

namespace graspsim::pipeline {

struct ExtractParams {
  SegmentParams segment;          ///< model_extent_m, model_diameter_m are set from the model by Extract
  size_t min_object_points = 30;  ///< fewer points on the object: not found
};

struct ExtractResult {
  SegmentResult segment;  ///< the segmentation's figures; segment.object is the partial view
  bool found = false;     ///< a cluster fits the model and has at least min_object_points points
  uint64_t seed = 1;      ///< the run seed
};

/// Extracts the object's partial view from `scene_view_S` for the model
/// `model_M` (its extent bounds the cluster size).
ExtractResult Extract(const base::PointCloud& scene_view_S, const base::PointCloud& model_M,
                      const ExtractParams& params);

/// Summary: found, scene_points, object_points, planes_removed,
/// plane_points_removed, clusters, chosen_extent_m, clusters_split,
/// bars_removed, pieces_joined, seed.
nlohmann::json ExtractToJson(const ExtractResult& result, size_t scene_points);

/// Precision and recall of the extraction against per-point labels of the
/// scene view (ground truth, for scoring only): {precision, recall}.
nlohmann::json ScoreExtraction(const ExtractResult& result, const std::vector<int>& labels, int target_label);

/// report.json's stages.view: ExtractToJson, ScoreExtraction against the view's labels (target
/// `target_label`) and X_WS (the caller adds seconds).
nlohmann::json ViewBrief(const ExtractResult& result, const sim::DepthView& scene_view, int target_label,
                         const Eigen::Isometry3d& X_WS);
/// The run table's line of the view and extract stages.
std::string ViewTableLine(const ExtractResult& result, size_t scene_points);

}  // namespace graspsim::pipeline
