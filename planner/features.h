#pragma once
/// Local surface features for alignment (paper §3, eq. 4-8): clouds reduced
/// to a working resolution, oriented normals and FPFH descriptors (PCL).
/// No PCL types in this header.
#include <array>
#include <vector>

#include "planner/cloud.h"

namespace graspsim {

/// One Fast Point Feature Histogram (3 x 11 bins of alpha, phi, theta).
using Fpfh = std::array<float, 33>;

/// Voxel-grid reduction: one point per occupied cube of side `voxel_m`
/// (the centroid of its points, in the cloud's frame). Normals, when present,
/// are summed over the cube and renormalised (NaN when they cancel or none of
/// them is finite). Non-finite points are skipped. Output order is the order
/// in which cubes are first met, so the result is deterministic.
base::PointCloud VoxelDownsample(const base::PointCloud& cloud, double voxel_m);

/// FPFH of every point of `cloud` (which must have finite normals) over
/// neighbours within `radius_m`, searched in the same cloud. A point without
/// neighbours gets a histogram of NaN. Deterministic for any thread count.
std::vector<Fpfh> ComputeFpfh(const base::PointCloud& cloud, double radius_m, int threads);

/// What a cloud is, which decides how its normals are oriented.
enum class FeatureRole {
  /// a sensor's view: normals towards cloud.sensor_origin (per-point
  /// viewpoints when present)
  kView,
  /// an object model: normals outward; given normals (when finite) fix the
  /// sign of the estimated ones, else they point away from the centroid
  kModel,
};

struct FeatureParams {
  /// working resolution (voxel side), m; must be > 0
  double voxel_m = 0.005;
  /// normal radius = normal_radius_factor * voxel_m (default 12.5 mm at 5 mm)
  double normal_radius_factor = 2.5;
  /// FPFH radius = feature_radius_factor * voxel_m (default 20 mm at 5 mm);
  /// must exceed the normal radius (Rusu et al. 2009)
  double feature_radius_factor = 4.0;
  int threads = 1;
};

/// A cloud at the working resolution with one finite normal and one finite
/// FPFH per point (points without them are dropped).
struct FeatureCloud {
  base::PointCloud cloud;  ///< points and unit normals, frame of the input
  std::vector<Fpfh> fpfh;  ///< one per point
  double normal_radius_m = 0.0;
  double feature_radius_m = 0.0;
  size_t input_points = 0;  ///< finite points of the input
};

/// Downsample, estimate oriented normals (PCL, radius from the resolution),
/// then FPFH. The input may hold non-finite points and normals; they are
/// ignored. Deterministic for any thread count.
FeatureCloud ComputeFeatures(const base::PointCloud& cloud, FeatureRole role, const FeatureParams& params);

}  // namespace graspsim
