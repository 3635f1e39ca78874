#pragma once
/// Cloud files (PCD, PLY), statistics and validation (no PCL in this header).
/// The PointCloud type itself is in base/cloud.h.
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "base/cloud.h"

namespace graspsim {

/// A cloud file's contents in double precision, as the file stores them.
struct CloudFile {
  std::vector<Eigen::Vector3d> points;                      ///< x, y, z of each point
  std::vector<Eigen::Vector3d> normals;                     ///< normal_x/y/z, empty when the file has none
  Eigen::Vector3d sensor_origin = Eigen::Vector3d::Zero();  ///< PCD VIEWPOINT, PLY camera
  uint32_t width = 0, height = 0;                           ///< the image shape when height > 1 (organized), else 0 x 0
};

/// Read a PCD (ASCII, binary or binary_compressed) or PLY (ASCII, binary of
/// either endian) cloud, chosen by extension. The x, y, z fields (and
/// normal_x/y/z when present) may be stored as float, double or any integer
/// type, one value per point; each is read as its type. Any other fields (colour,
/// intensity, ...) are ignored. Throws InputError naming the file and the field on a
/// field with several values per point or a type the reader does not know, and on a
/// missing, empty, truncated or malformed file.
CloudFile ReadCloudFile(const std::string& path);

/// ReadCloudFile, rounded to the single precision graspsim keeps clouds in (a
/// relative error of at most 6e-8; a double beyond float's range is refused). Non-finite
/// points are kept (ValidateCloud or RemoveNonFinite deal with them). A cloud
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
