#pragma once
/// Clouds the search structures cannot handle, caught before PCL sees them (docs/limits.md).
///
/// PCL's octree (normals, FPFH) and kd-trees work in float32: a point at 1e20 m
/// overflows their squared distances, and an extent of more than 2^31 leaves of
/// the octree's resolution exceeds its 32-level key (the `depth_arg <= maxDepth`
/// assertion). Two documented bounds keep every cloud inside what they resolve:
/// every coordinate within kMaxCloudCoordinateM of the cloud's origin, and every
/// point within kMaxCloudDistanceM of the cloud's median point (so the extent
/// is at most 2 km, 2^31 leaves of 1 µm). No PCL in this header.
#include <cstddef>
#include <string>

#include "base/cloud.h"

namespace graspsim {

/// Largest distance of a point from the cloud's median point (per-axis median of the finite points), m.
inline constexpr double kMaxCloudDistanceM = 1.0e3;
/// Largest |x|, |y|, |z| of a point, m (float32 resolves about 1 mm there).
inline constexpr double kMaxCloudCoordinateM = 1.0e4;

/// What to do with non-finite points (NaN or infinite coordinates).
enum class NonFinitePoints {
  kSkip,    ///< ignore them (a sensor's pixels without a return; the stage skips them)
  kReject,  ///< an error naming the first one
};

/// The first point beyond the bounds, or none (index == npos).
struct FarPoint {
  static constexpr size_t npos = static_cast<size_t>(-1);
  size_t index = npos;
  double distance_m = 0.0;    ///< from the cloud's median point, m
  double coordinate_m = 0.0;  ///< its largest |coordinate|, m
  bool found() const { return index != npos; }
};

/// The first point (lowest index) beyond kMaxCloudDistanceM from the median point or with a
/// coordinate beyond kMaxCloudCoordinateM; non-finite points are not far points.
FarPoint FindFarPoint(const base::PointCloud& cloud);

/// The most points a cloud given to plan, align or extract may have (the command line's files and
/// the Python module's arrays alike): 1e7, 240 MB of points and normals. The pair search at 3e7
/// points was measured at more than 5 minutes.
inline constexpr size_t kMaxCloudPoints = 10000000;

/// Throws InputError(source, "has N points, more than ...") beyond kMaxCloudPoints,
/// InputError(source, "point I at D m from the others: ...") for the first far point, and
/// InputError(source, "point I is not finite ...") for the first non-finite point under kReject.
/// `drop_hint`: the option that drops such points, named in the message ("" for none).
void CheckCloudBounds(const base::PointCloud& cloud, const std::string& source,
                      NonFinitePoints nonfinite = NonFinitePoints::kSkip,
                      const std::string& drop_hint = "--drop-outliers");

/// Removes every far point (FindFarPoint's test, against the median of the whole cloud) and the
/// matching normals and viewpoints; returns how many were removed. Non-finite points stay.
size_t DropFarPoints(base::PointCloud& cloud);

}  // namespace graspsim
