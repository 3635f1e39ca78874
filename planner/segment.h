#pragma once
/// Extracting the object's partial view from a work-sensor view of the whole
/// scene (paper §3, "the partial view model ... extracted from the working
/// environment"): large planes (walls, panels) are removed by RANSAC, the
/// rest is split into Euclidean clusters, and the cluster whose size best
/// matches the known model is kept.
#include <string>
#include <vector>

#include "planner/cloud.h"

namespace graspsim {

struct SegmentParams {
  /// a plane is structure when it holds at least this many points ...
  size_t min_plane_points = 1500;
  /// ... and spans more than this (m): bigger than any graspable object
  double min_plane_extent_m = 0.3;
  double plane_distance_m = 0.006;  ///< RANSAC inlier band around a plane
  int max_planes = 6;
  double cluster_tolerance_m = 0.012;  ///< points closer than this join a cluster
  size_t min_cluster_points = 50;
  /// the model's extent (CloudExtent of the model cloud, m): a cluster fits
  /// when its own extent is at most 1.2x this + 1 cm; 0: keep the largest
  double model_extent_m = 0.0;
  /// the run seed: RANSAC draws from StageSeed(seed, Stream::kExtract) (base/seed.h)
  uint64_t seed = 1;
};

struct SegmentResult {
  PointCloud object;         ///< the extracted partial view, frame of the input
  std::vector<int> indices;  ///< indices of `object` in the input cloud
  size_t planes_removed = 0;
  size_t plane_points_removed = 0;
  size_t clusters = 0;
  double chosen_extent_m = 0.0;
  bool found = false;
};

/// The extent the segmentation compares sizes by: the diagonal of the
/// axis-aligned bounding box of the finite points, m (0 when there are none).
double CloudExtent(const PointCloud& cloud);

/// The input is a view in its sensor frame S (points only are used).
SegmentResult ExtractObjectView(const PointCloud& scene_view_S, const SegmentParams& params);

}  // namespace graspsim
