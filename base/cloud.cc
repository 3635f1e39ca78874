#include "base/cloud.h"

namespace graspsim::base {

size_t RemoveNonFinite(PointCloud& cloud) {
  size_t kept = 0;
  const bool nrm = cloud.has_normals();
  const bool vp = !cloud.viewpoints.empty();
  for (size_t i = 0; i < cloud.size(); ++i) {
    const bool ok = cloud.points[i].allFinite() && (!nrm || cloud.normals[i].allFinite());
    if (!ok) continue;
    cloud.points[kept] = cloud.points[i];
    if (nrm) cloud.normals[kept] = cloud.normals[i];
    if (vp) cloud.viewpoints[kept] = cloud.viewpoints[i];
    ++kept;
  }
  const size_t dropped = cloud.size() - kept;
  cloud.points.resize(kept);
  if (nrm) cloud.normals.resize(kept);
  if (vp) cloud.viewpoints.resize(kept);
  if (dropped > 0) cloud.width = cloud.height = 0;  // the pixel grid is gone
  return dropped;
}

PointCloud TransformCloud(const PointCloud& in, const Eigen::Matrix4d& X_BA) {
  PointCloud out = in;
  // in double, so that a rigid transform and its inverse round-trip closely
  const Eigen::Matrix3d R = X_BA.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = X_BA.topRightCorner<3, 1>();
  auto move = [&](const Eigen::Vector3f& p) -> Eigen::Vector3f { return (R * p.cast<double>() + t).cast<float>(); };
  for (auto& p : out.points) p = move(p);
  for (auto& n : out.normals) n = (R * n.cast<double>()).cast<float>();
  for (auto& v : out.viewpoints) v = move(v);
  out.sensor_origin = move(in.sensor_origin);
  return out;
}

}  // namespace graspsim::base
