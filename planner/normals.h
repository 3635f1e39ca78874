#pragma once
/// Surface normals of a cloud (PCL NormalEstimationOMP), oriented consistently.
#include <vector>

#include "planner/cloud.h"
#include "planner/neighbours.h"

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
  /// an index over cloud.points to query instead of building one (the caller
  /// shares it with other estimators); null: built here
  const NeighbourIndex* index = nullptr;
  /// an organized cloud (base/cloud.h) oriented kTowardsViewpoint without
  /// per-point viewpoints gets integral-image normals (EstimateNormalsOrganized,
  /// planner/organized_normals.h, same radius); false forces the radius method
  bool use_integral_image = true;
};

/// Fills cloud.normals (unit, one per point). Points with too few neighbours
/// get NaN normals: call RemoveNonFinite before FPFH or grasp search.
/// Returns the radius used. Deterministic for any thread count.
/// An organized cloud oriented towards cloud.sensor_origin (no per-point
/// viewpoints, use_integral_image) goes to EstimateNormalsOrganized instead:
/// NaN normals also at depth edges and at pixels without a return.
double EstimateNormals(base::PointCloud& cloud, const NormalParams& params);

/// Surface variation of each point's neighbourhood within `radius_m` (0: 3x
/// the mean nearest-neighbour spacing, as EstimateNormals): l0 / (l0 + l1 + l2)
/// of the neighbours' covariance eigenvalues (PCL's "curvature"). 0 on a plane;
/// about 0.085 on a right-angled edge and more at a vertex; at most 1/3. NaN
/// where a point has too few neighbours. Deterministic for any thread count.
std::vector<float> SurfaceVariation(const base::PointCloud& cloud, double radius_m, int threads);

}  // namespace graspsim
