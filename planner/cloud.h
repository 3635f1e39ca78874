#pragma once
/// Cloud files (PCD, PLY), statistics and validation (no PCL in this header).
/// The PointCloud type itself is in base/cloud.h.
#include <Eigen/Core>
#include <cstddef>
#include <string>
#include <vector>

#include "base/cloud.h"

namespace graspsim {

/// Load a PCD (ASCII or binary) or PLY cloud, chosen by extension. Fields
/// x,y,z are required; normal_x/y/z are read when present. Throws InputError
/// naming the file on a missing, empty, truncated or malformed file. Non-finite
/// points are kept (ValidateCloud or RemoveNonFinite deal with them). A PCD
/// with HEIGHT > 1 gives an organized cloud (WIDTH, HEIGHT kept, base/cloud.h).
base::PointCloud LoadCloud(const std::string& path);

/// Save as binary PCD or binary PLY by extension, atomically. Points (and
/// normals when present) round-trip bit-exactly through LoadCloud. A PCD of an
/// organized cloud has its WIDTH and HEIGHT (and round-trips organized); a
/// PLY is a list of points (unorganized).
void SaveCloud(const std::string& path, const base::PointCloud& cloud);

struct CloudStats {
  size_t points = 0;
  size_t nonfinite_points = 0;
  size_t nonfinite_normals = 0;
  bool has_normals = false;
  Eigen::Vector3d min = Eigen::Vector3d::Zero();  ///< bounds of the finite points
  Eigen::Vector3d max = Eigen::Vector3d::Zero();
  double mean_spacing_m = 0.0;  ///< mean distance to the nearest other finite point
};

CloudStats ComputeCloudStats(const base::PointCloud& cloud);

/// Mean nearest-neighbour distance over finite points (kd-tree); 0 when fewer
/// than two finite points.
double MeanNearestNeighbourSpacing(const base::PointCloud& cloud);

/// Throws InputError naming `source` when the cloud has fewer than
/// `min_points` points, non-finite points, or non-finite/zero normals.
void ValidateCloud(const base::PointCloud& cloud, const std::string& source, size_t min_points);

}  // namespace graspsim
