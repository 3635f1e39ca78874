#pragma once
/// Extracting the object's partial view from a work-sensor view of the whole
/// scene (paper §3, "the partial view model ... extracted from the working
/// environment"): large planes (walls, panels) are removed by RANSAC, the
/// rest is split into Euclidean clusters, and the cluster whose size best
/// matches the known model is kept. A cluster larger than the model allows
/// (the part touching a handrail, a neighbour object) is split first: long
/// cylinders (bars, pipes longer than the model) are removed by RANSAC, the
/// rest is cut into smooth regions (PCL region growing) that are joined across
/// convex creases; pieces touching across concave creases (where objects
/// touch) are joined greedily while the union still fits the model.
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
  /// the model's diameter (largest distance between two of its points, m):
  /// a piece cut out of a too-large cluster fits when its own diameter is at
  /// most this + 2 x plane_distance_m; 0: such pieces use the extent test
  double model_diameter_m = 0.0;
  /// the run seed: RANSAC draws from StageSeed(seed, Stream::kExtract) (base/seed.h)
  uint64_t seed = 1;

  /// split clusters larger than the model allows (false: the cluster test only)
  bool split_touching = true;
  /// a cylinder of this radius range (m) whose inliers run longer along its
  /// axis than the model fits is structure (a handrail, a pipe) and removed
  double bar_min_radius_m = 0.005;
  double bar_max_radius_m = 0.06;
  double bar_distance_m = 0.005;  ///< RANSAC inlier band around a cylinder
  int max_bars = 3;
  /// region growing: neighbouring normals within this angle continue a region
  double region_angle_deg = 10.0;
  /// ... and points of surface variation above this (creases) end it
  double region_curvature = 0.05;
  /// two regions join (convex or flat contact) when at least half of their
  /// touching point pairs have (n_i - n_j) . (p_i - p_j)/|p_i - p_j| above
  /// -this (a concave crease gives about -2 sin(half its bend))
  double concave_tolerance = 0.25;
};

struct SegmentResult {
  base::PointCloud object;   ///< the extracted partial view, frame of the input
  std::vector<int> indices;  ///< indices of `object` in the input cloud
  size_t planes_removed = 0;
  size_t plane_points_removed = 0;
  size_t clusters = 0;
  double chosen_extent_m = 0.0;
  size_t clusters_split = 0;          ///< clusters larger than the model that were split
  size_t bars_removed = 0;            ///< long cylinders removed from them
  size_t bar_points_removed = 0;
  size_t pieces = 0;                  ///< convex pieces the split clusters gave
  bool chosen_from_split = false;     ///< the kept view is a union of pieces of a split cluster
  size_t pieces_joined = 0;           ///< other pieces or clusters joined to it (the part seen in parts)
  bool found = false;
};

/// The extent the segmentation compares sizes by: the diagonal of the
/// axis-aligned bounding box of the finite points, m (0 when there are none).
double CloudExtent(const base::PointCloud& cloud);

/// The input is a view in its sensor frame S (points only are used).
SegmentResult ExtractObjectView(const base::PointCloud& scene_view_S, const SegmentParams& params);

}  // namespace graspsim
