#include "planner/cloud_check.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "base/error.h"
#include "base/format.h"

namespace graspsim {

namespace {

// per-axis median of the finite points (the upper median for an even count); zero when none
Eigen::Vector3d MedianPoint(const base::PointCloud& cloud) {
  std::vector<double> axis;
  axis.reserve(cloud.size());
  Eigen::Vector3d m = Eigen::Vector3d::Zero();
  for (int a = 0; a < 3; ++a) {
    axis.clear();
    for (const auto& p : cloud.points)
      if (p.allFinite()) axis.push_back(p[a]);
    if (axis.empty()) return m;
    const auto mid = axis.begin() + static_cast<std::ptrdiff_t>(axis.size() / 2);
    std::nth_element(axis.begin(), mid, axis.end());
    m[a] = *mid;
  }
  return m;
}

bool IsFar(const Eigen::Vector3f& p, const Eigen::Vector3d& median, double* distance, double* coordinate) {
  const Eigen::Vector3d q = p.cast<double>();
  *coordinate = q.cwiseAbs().maxCoeff();
  *distance = (q - median).norm();
  return *coordinate > kMaxCloudCoordinateM || *distance > kMaxCloudDistanceM;
}

}  // namespace

FarPoint FindFarPoint(const base::PointCloud& cloud) {
  FarPoint far;
  const Eigen::Vector3d median = MedianPoint(cloud);
  for (size_t i = 0; i < cloud.size(); ++i) {
    if (!cloud.points[i].allFinite()) continue;
    if (IsFar(cloud.points[i], median, &far.distance_m, &far.coordinate_m)) {
      far.index = i;
      return far;
    }
  }
  return FarPoint{};
}

void CheckCloudBounds(const base::PointCloud& cloud, const std::string& source, NonFinitePoints nonfinite,
                      const std::string& drop_hint) {
  if (cloud.size() > kMaxCloudPoints)
    throw base::InputError(source, "has " + std::to_string(cloud.size()) + " points, more than the " +
                                       std::to_string(kMaxCloudPoints) + " a cloud may have (docs/limits.md)");
  if (nonfinite == NonFinitePoints::kReject) {
    for (size_t i = 0; i < cloud.size(); ++i) {
      const Eigen::Vector3f& p = cloud.points[i];
      if (p.allFinite()) continue;
      throw base::InputError(source, "point " + std::to_string(i) + " is not finite (" + base::FormatG(p.x()) + ", " +
                                         base::FormatG(p.y()) + ", " + base::FormatG(p.z()) + ")" +
                                         (drop_hint.empty() ? "" : "; --drop-nonfinite drops such points"));
    }
  }
  const FarPoint far = FindFarPoint(cloud);
  if (!far.found()) return;
  const std::string hint = drop_hint.empty() ? "" : "; " + drop_hint + " drops such points";
  const std::string at =
      "point " + std::to_string(far.index) + " at " + base::FormatG(far.distance_m) + " m from the others";
  if (far.coordinate_m > kMaxCloudCoordinateM)
    throw base::InputError(source, at + ": a coordinate of " + base::FormatG(far.coordinate_m) +
                                       " m is beyond the limit of " + base::FormatG(kMaxCloudCoordinateM) +
                                       " m (float32 resolves about 1 mm there)" + hint);
  throw base::InputError(source, at + ": beyond the limit of " + base::FormatG(kMaxCloudDistanceM) +
                                     " m from the cloud's median point (the search structures resolve no wider cloud)" +
                                     hint);
}

size_t DropFarPoints(base::PointCloud& cloud) {
  const Eigen::Vector3d median = MedianPoint(cloud);
  const bool normals = cloud.normals.size() == cloud.size(), viewpoints = cloud.viewpoints.size() == cloud.size();
  size_t kept = 0;
  for (size_t i = 0; i < cloud.size(); ++i) {
    double d = 0.0, c = 0.0;
    if (cloud.points[i].allFinite() && IsFar(cloud.points[i], median, &d, &c)) continue;
    cloud.points[kept] = cloud.points[i];
    if (normals) cloud.normals[kept] = cloud.normals[i];
    if (viewpoints) cloud.viewpoints[kept] = cloud.viewpoints[i];
    ++kept;
  }
  const size_t dropped = cloud.size() - kept;
  cloud.points.resize(kept);
  if (normals) cloud.normals.resize(kept);
  if (viewpoints) cloud.viewpoints.resize(kept);
  if (dropped > 0) cloud.width = cloud.height = 0;  // no longer an image (base/cloud.h)
  return dropped;
}

}  // namespace graspsim
