#pragma once
/// Surface normals of a cloud (PCL NormalEstimationOMP), oriented consistently.
#include "planner/cloud.h"

namespace graspsim {

enum class NormalOrientation {
  /// towards each point's own viewpoint (cloud.viewpoints), else towards
  /// cloud.sensor_origin: right for a view and for a fused rig scan
  kTowardsViewpoint,
  /// away from the cloud's centroid: a fallback for convex objects only
  kAwayFromCentroid,
};

struct NormalParams {
  /// neighbourhood radius, m; 0 picks 3x the mean nearest-neighbour spacing
  double radius_m = 0.0;
  NormalOrientation orientation = NormalOrientation::kTowardsViewpoint;
  int threads = 1;
};

/// Fills cloud.normals (unit, one per point). Points with too few neighbours
/// get NaN normals: call RemoveNonFinite before FPFH or grasp search.
/// Returns the radius used. Deterministic for any thread count.
double EstimateNormals(PointCloud& cloud, const NormalParams& params);

}  // namespace graspsim
