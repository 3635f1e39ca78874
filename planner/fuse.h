#pragma once
/// Fusing posed depth views into one model cloud (paper §2, eq. 1): each view
/// is moved into the common frame A, the views are concatenated, reduced on a
/// voxel grid (VoxelDownsample) and given normals (EstimateNormals) oriented
/// towards the sensor that saw each point.
#include <Eigen/Geometry>
#include <vector>

#include "planner/cloud.h"

namespace graspsim {

/// One sensor's view: points in its frame S_i, and the sensor's pose X_AS_i.
struct PosedView {
  base::PointCloud cloud_S;
  Eigen::Isometry3d X_AS = Eigen::Isometry3d::Identity();
};

struct FuseParams {
  double resolution_m = 0.0025;  ///< voxel-grid leaf, m; 0 keeps every point
  double normal_radius_m = 0.0;  ///< normal estimation radius, m; 0: 4 x resolution (at least 5 mm)
  int threads = 1;               ///< normal estimation threads; the result does not depend on it
};

struct FusedCloud {
  /// frame A: points, unit normals towards the seeing sensor, per-point viewpoints
  base::PointCloud model_A;
  size_t fused_points = 0;            ///< before the voxel grid
  size_t dropped_without_normal = 0;  ///< voxels whose normal could not be estimated
};

/// Fuses the views. A voxel's viewpoint is that of the raw point nearest to
/// its centroid. Points with too few neighbours for a normal are dropped.
FusedCloud FuseViews(const std::vector<PosedView>& views, const FuseParams& params);

}  // namespace graspsim
