#include "planner/metrics.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "planner/neighbours.h"

namespace graspsim {

namespace {

std::vector<Eigen::Vector3d> FinitePoints(const base::PointCloud& c) {
  std::vector<Eigen::Vector3d> out;
  out.reserve(c.size());
  for (const auto& p : c.points)
    if (p.allFinite()) out.push_back(p.cast<double>());
  return out;
}

}  // namespace

double Add(const base::PointCloud& model_M, const Eigen::Isometry3d& X_est, const Eigen::Isometry3d& X_true) {
  const auto pts = FinitePoints(model_M);
  if (pts.empty()) return 0.0;
  double sum = 0.0;
  for (const auto& p : pts) sum += (X_est * p - X_true * p).norm();
  return sum / static_cast<double>(pts.size());
}

double AddS(const base::PointCloud& model_M, const Eigen::Isometry3d& X_est, const Eigen::Isometry3d& X_true) {
  const auto pts = FinitePoints(model_M);
  if (pts.empty()) return 0.0;
  // the true placement in a kd-tree (float), each distance then in double;
  // one batch query (a per-point KdTreeFLANN query enters an OpenMP region
  // each time: a futex wake and wait per point)
  std::vector<Eigen::Vector3d> placed(pts.size()), estimated(pts.size());
  std::vector<Eigen::Vector3f> placed_f(pts.size()), estimated_f(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) {
    placed[i] = X_true * pts[i];
    estimated[i] = X_est * pts[i];
    placed_f[i] = placed[i].cast<float>();
    estimated_f[i] = estimated[i].cast<float>();
  }
  const std::vector<int> nearest = NeighbourIndex(placed_f).NearestTo(estimated_f);
  double sum = 0.0;
  for (size_t i = 0; i < pts.size(); ++i) sum += (estimated[i] - placed[nearest[i]]).norm();
  return sum / static_cast<double>(pts.size());
}

double Diameter(const base::PointCloud& cloud) {
  const auto pts = FinitePoints(cloud);
  if (pts.size() < 2) return 0.0;
  // a lower bound from the extreme points along 13 directions
  const Eigen::Vector3d dirs[13] = {{1, 0, 0}, {0, 1, 0},  {0, 0, 1}, {1, 1, 0},  {1, -1, 0}, {1, 0, 1}, {1, 0, -1},
                                    {0, 1, 1}, {0, 1, -1}, {1, 1, 1}, {1, 1, -1}, {1, -1, 1}, {-1, 1, 1}};
  std::vector<size_t> extremes;
  for (const auto& d : dirs) {
    size_t lo = 0, hi = 0;
    for (size_t i = 1; i < pts.size(); ++i) {
      if (pts[i].dot(d) < pts[lo].dot(d)) lo = i;
      if (pts[i].dot(d) > pts[hi].dot(d)) hi = i;
    }
    extremes.push_back(lo);
    extremes.push_back(hi);
  }
  double best2 = 0.0;
  for (size_t a : extremes)
    for (size_t b : extremes) best2 = std::max(best2, (pts[a] - pts[b]).squaredNorm());
  // exact: |p_i - p_j| <= r_i + r_j (r: distance to the box centre); visit
  // pairs by decreasing r and stop where r_i + r_j cannot beat the best
  Eigen::AlignedBox3d box;
  for (const auto& p : pts) box.extend(p);
  const Eigen::Vector3d c = box.center();
  std::vector<double> r(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) r[i] = (pts[i] - c).norm();
  std::vector<size_t> order(pts.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return r[a] > r[b] || (r[a] == r[b] && a < b); });
  for (size_t ii = 0; ii < order.size(); ++ii) {
    const size_t i = order[ii];
    const double bound = r[i] + r[order[0]];
    if (bound * bound <= best2) break;
    for (size_t jj = ii + 1; jj < order.size(); ++jj) {
      const size_t j = order[jj];
      const double b = r[i] + r[j];
      if (b * b <= best2) break;
      best2 = std::max(best2, (pts[i] - pts[j]).squaredNorm());
    }
  }
  return std::sqrt(best2);
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace graspsim
