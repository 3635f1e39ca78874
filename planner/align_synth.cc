#include "planner/align_synth.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace graspsim {

base::PointCloud RenderSyntheticOrganizedView(const std::vector<Eigen::Vector3d>& vertices_O,
                                              const std::vector<Eigen::Vector3i>& triangles,
                                              const Eigen::Isometry3d& X_SO, const SyntheticCamera& cam,
                                              std::mt19937_64& rng, std::vector<Eigen::Vector3f>* true_normals_S) {
  const double inf = std::numeric_limits<double>::infinity();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::vector<double> depth(static_cast<size_t>(cam.width) * cam.height, inf);
  std::vector<float> cos_incidence(depth.size(), 0.f);
  std::vector<Eigen::Vector3f> normal(true_normals_S != nullptr ? depth.size() : 0, Eigen::Vector3f::Constant(nan));
  std::vector<Eigen::Vector3d> v_S(vertices_O.size());
  for (size_t i = 0; i < vertices_O.size(); ++i) v_S[i] = X_SO * vertices_O[i];

  // rasterise front-facing triangles by exact ray-plane intersection per pixel
  for (const auto& t : triangles) {
    const Eigen::Vector3d &a = v_S[t[0]], &b = v_S[t[1]], &c = v_S[t[2]];
    if (a.z() < cam.min_range_m || b.z() < cam.min_range_m || c.z() < cam.min_range_m) continue;
    Eigen::Vector3d n = (b - a).cross(c - a);
    const double area2 = n.norm();
    if (area2 < 1e-14) continue;
    n /= area2;
    if (n.dot(a) >= 0.0) continue;  // facing away from the sensor
    auto project = [&](const Eigen::Vector3d& p) {
      return Eigen::Vector2d(cam.fx * p.x() / p.z() + cam.cx, cam.fy * p.y() / p.z() + cam.cy);
    };
    const Eigen::Vector2d pa = project(a), pb = project(b), pc = project(c);
    const int u0 = std::max(0, static_cast<int>(std::ceil(std::min({pa.x(), pb.x(), pc.x()}))));
    const int u1 = std::min(cam.width - 1, static_cast<int>(std::floor(std::max({pa.x(), pb.x(), pc.x()}))));
    const int w0 = std::max(0, static_cast<int>(std::ceil(std::min({pa.y(), pb.y(), pc.y()}))));
    const int w1 = std::min(cam.height - 1, static_cast<int>(std::floor(std::max({pa.y(), pb.y(), pc.y()}))));
    auto edge = [](const Eigen::Vector2d& p, const Eigen::Vector2d& q, const Eigen::Vector2d& r) {
      return (q.x() - p.x()) * (r.y() - p.y()) - (q.y() - p.y()) * (r.x() - p.x());
    };
    const double area = edge(pa, pb, pc);
    if (std::abs(area) < 1e-12) continue;
    for (int v = w0; v <= w1; ++v)
      for (int u = u0; u <= u1; ++u) {
        const Eigen::Vector2d q(u, v);
        const double e0 = edge(pb, pc, q) / area, e1 = edge(pc, pa, q) / area, e2 = edge(pa, pb, q) / area;
        if (e0 < 0.0 || e1 < 0.0 || e2 < 0.0) continue;
        const Eigen::Vector3d ray((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0);
        const double z = n.dot(a) / n.dot(ray);
        const size_t k = static_cast<size_t>(v) * cam.width + u;
        if (z > 0.0 && z < depth[k]) {
          depth[k] = z;
          cos_incidence[k] = static_cast<float>(-n.dot(ray) / ray.norm());
          if (true_normals_S != nullptr) normal[k] = n.cast<float>();
        }
      }
  }

  // back-project the hits, with noise along the ray
  base::PointCloud out;
  out.points.assign(depth.size(), Eigen::Vector3f::Constant(nan));
  out.width = static_cast<uint32_t>(cam.width);
  out.height = static_cast<uint32_t>(cam.height);
  const double min_cos = std::cos(cam.max_incidence_deg * M_PI / 180.0);
  std::normal_distribution<double> noise(0.0, cam.noise_sigma_m);
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u) {
      const size_t k = static_cast<size_t>(v) * cam.width + u;
      if (!std::isfinite(depth[k]) || cos_incidence[k] < min_cos) {
        if (true_normals_S != nullptr) normal[k].setConstant(nan);
        continue;
      }
      const Eigen::Vector3d ray((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0);
      const Eigen::Vector3d p = depth[k] * ray;
      const double e = cam.noise_sigma_m > 0.0 ? noise(rng) : 0.0;
      out.points[k] = (p + e * ray.normalized()).cast<float>();
    }
  if (true_normals_S != nullptr) *true_normals_S = std::move(normal);
  return out;
}

base::PointCloud RenderSyntheticView(const std::vector<Eigen::Vector3d>& vertices_O,
                                     const std::vector<Eigen::Vector3i>& triangles, const Eigen::Isometry3d& X_SO,
                                     const SyntheticCamera& cam, std::mt19937_64& rng) {
  const base::PointCloud frame = RenderSyntheticOrganizedView(vertices_O, triangles, X_SO, cam, rng);
  base::PointCloud out;
  for (const auto& p : frame.points)
    if (p.allFinite()) out.points.push_back(p);
  return out;
}

Eigen::Isometry3d RandomObjectPose(std::mt19937_64& rng, double min_range_m, double max_range_m, double lateral_m) {
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> range(min_range_m, max_range_m), lateral(-lateral_m, lateral_m);
  // a normalised 4D Gaussian is uniform on the unit quaternions, hence on SO(3)
  Eigen::Quaterniond q;
  do q = Eigen::Quaterniond(g(rng), g(rng), g(rng), g(rng));
  while (q.norm() < 1e-6);
  q.normalize();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = q.toRotationMatrix();
  const double x = lateral(rng), y = lateral(rng), z = range(rng);
  X.translation() = Eigen::Vector3d(x, y, z);
  return X;
}

}  // namespace graspsim
