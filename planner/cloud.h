#pragma once
/// Point clouds as plain value types (no PCL in this header). The frame of a
/// cloud is given by context (DESIGN.md §2, §8); units are metres.
#include <Eigen/Core>
#include <cstddef>
#include <string>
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

/// Load a PCD (ASCII or binary) or PLY cloud, chosen by extension. Fields
/// x,y,z are required; normal_x/y/z are read when present. Throws InputError
/// naming the file on a missing, empty, truncated or malformed file. Non-finite
/// points are kept (ValidateCloud or RemoveNonFinite deal with them).
PointCloud LoadCloud(const std::string& path);

/// Save as binary PCD or binary PLY by extension, atomically. Points (and
/// normals when present) round-trip bit-exactly through LoadCloud.
void SaveCloud(const std::string& path, const PointCloud& cloud);

struct CloudStats {
  size_t points = 0;
  size_t nonfinite_points = 0;
  size_t nonfinite_normals = 0;
  bool has_normals = false;
  Eigen::Vector3d min = Eigen::Vector3d::Zero();  ///< bounds of the finite points
  Eigen::Vector3d max = Eigen::Vector3d::Zero();
  double mean_spacing_m = 0.0;  ///< mean distance to the nearest other finite point
};

CloudStats ComputeCloudStats(const PointCloud& cloud);

/// Mean nearest-neighbour distance over finite points (kd-tree); 0 when fewer
/// than two finite points.
double MeanNearestNeighbourSpacing(const PointCloud& cloud);

/// Throws InputError naming `source` when the cloud has fewer than
/// `min_points` points, non-finite points, or non-finite/zero normals.
void ValidateCloud(const PointCloud& cloud, const std::string& source, size_t min_points);

/// Drop points whose coordinates (or normals, when present) are not finite.
/// Returns how many were dropped.
size_t RemoveNonFinite(PointCloud& cloud);

/// Apply X_BA to a cloud in frame A, giving the cloud in frame B (normals rotated).
PointCloud TransformCloud(const PointCloud& cloud_A, const Eigen::Matrix4d& X_BA);

}  // namespace graspsim
