#pragma once
/// Surface normals of an organized cloud (a sensor's image of points,
/// base/cloud.h) from integral images (PCL IntegralImageNormalEstimation):
/// one box filter per pixel instead of a neighbour search per point, so the
/// cost does not grow with the neighbourhood. No PCL in this header.
#include "planner/cloud.h"

namespace graspsim {

enum class OrganizedNormalMethod {
  /// eigenvector of the smallest eigenvalue of the covariance of the points in
  /// the window: the radius method's plane fit, on a square of pixels
  kCovarianceMatrix,
  /// cross product of the window's mean horizontal and vertical 3D gradients:
  /// faster, noisier on slanted surfaces
  kAverage3dGradient,
};

struct OrganizedNormalParams {
  OrganizedNormalMethod method = OrganizedNormalMethod::kCovarianceMatrix;
  /// neighbourhood radius, m, at the cloud's typical pixel pitch; 0: 3 pixel
  /// pitches, which is EstimateNormals' default (3x the mean nearest-neighbour
  /// spacing: in a view, neighbours are adjacent pixels)
  double radius_m = 0.0;
  /// two adjacent pixels whose depths differ by more than this (m, at the
  /// median depth) are a depth edge: no window reaches across it; 0: 10 pixel
  /// pitches (a surface seen at 84 deg from its normal still holds together)
  double max_depth_change_m = 0.0;
  /// grow the window with depth (PCL: + depth / 10 pixels); off by default
  bool depth_dependent_smoothing = false;
};

/// Fills cloud.normals (unit, one per point) of an organized cloud, each
/// oriented towards cloud.sensor_origin (n . (sensor_origin - p) > 0). NaN
/// normals at pixels without a return and where the window would be narrower
/// than 3 pixels (within 1-2 pixels of a depth edge or of a missing return).
///
/// The smoothing size (PCL's normal smoothing size: the side of the square
/// window, pixels) is chosen from the cloud: the pixel pitch is the median
/// distance between horizontally or vertically adjacent pixels that both have
/// a return (and no depth edge between them); the window's half side is
/// radius / pitch rounded (at least 1), its side 2 * half + 1 pixels. The
/// points are expressed in a view frame (origin at sensor_origin, z along the
/// mean viewing ray) so that "depth" is depth whatever the cloud's frame, and
/// the normals are rotated back. Returns the radius, m (half side x pitch).
/// Throws InputError("cloud", ...) when the cloud is not organized.
/// Deterministic.
double EstimateNormalsOrganized(base::PointCloud& cloud, const OrganizedNormalParams& params);

}  // namespace graspsim
