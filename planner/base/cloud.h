#pragma once
/// Point clouds as plain value types (no PCL). The frame of a cloud is given by
/// context (docs/design.md, frames); units are metres. File I/O, statistics and
/// validation are in planner/cloud.h.
#include <Eigen/Core>
#include <cstddef>
#include <vector>

namespace graspsim {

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

  size_t size() const { return points.size(); }
  bool empty() const { return points.empty(); }
  bool has_normals() const { return !normals.empty(); }
};

/// Drop points whose coordinates (or normals, when present) are not finite.
/// Returns how many were dropped.
size_t RemoveNonFinite(PointCloud& cloud);

/// Apply X_BA to a cloud in frame A, giving the cloud in frame B (normals rotated).
PointCloud TransformCloud(const PointCloud& cloud_A, const Eigen::Matrix4d& X_BA);

}  // namespace graspsim
