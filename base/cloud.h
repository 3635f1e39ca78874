#pragma once
/// Point clouds as plain value types (no PCL). The frame of a cloud is given by
/// context (docs/design.md, frames); units are metres. File I/O, statistics and
/// validation are in planner/cloud.h.
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace graspsim::base {

struct PointCloud {
  /// points p_F in the cloud's frame F, metres
  std::vector<Eigen::Vector3f> points;
  /// unit normals n_F, either empty or one per point
  std::vector<Eigen::Vector3f> normals;
  /// where the sensor that saw the cloud sits, in frame F (PCD VIEWPOINT);
  /// the origin for a view in its sensor frame S
  Eigen::Vector3f sensor_origin = Eigen::Vector3f::Zero();
  /// optional per-point origin of the sensor that saw the point (frame F);
  /// either empty or one per point; kept in memory only (not in files)
  std::vector<Eigen::Vector3f> viewpoints;
  /// The image a sensor's cloud came from (PCD WIDTH and HEIGHT): the cloud
  /// is organized when height > 1 and width * height == size(); point
  /// v * width + u is then pixel (u, v), NaN where the pixel has no return.
  /// 0 x 0 (the default) or anything else: an unorganized list of points.
  /// Whatever drops or reorders points makes the result unorganized (0 x 0);
  /// TransformCloud keeps it (the pixel grid does not move with the frame).
  uint32_t width = 0, height = 0;

  size_t size() const { return points.size(); }
  bool empty() const { return points.empty(); }
  bool has_normals() const { return !normals.empty(); }
};

/// True when the cloud is an image of points (see PointCloud::width).
inline bool IsOrganized(const PointCloud& cloud) {
  return cloud.height > 1 && static_cast<size_t>(cloud.width) * cloud.height == cloud.size();
}

/// Drop points whose coordinates (or normals, when present) are not finite.
/// Returns how many were dropped. When any is dropped the cloud becomes
/// unorganized (width = height = 0); when none is, it is left as it was.
size_t RemoveNonFinite(PointCloud& cloud);

/// Apply X_BA to a cloud in frame A, giving the cloud in frame B (normals rotated).
PointCloud TransformCloud(const PointCloud& cloud_A, const Eigen::Matrix4d& X_BA);

}  // namespace graspsim::base
