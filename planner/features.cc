#include "planner/features.h"

#include <pcl/features/fpfh_omp.h>
#include <pcl/search/octree.h>

#include <cmath>
#include <limits>
#include <unordered_map>

#include "planner/normals.h"
#include "planner/pcl_bridge.h"

namespace graspsim {

namespace {

struct VoxelKeyHash {
  size_t operator()(const Eigen::Vector3i& k) const {
    return (static_cast<size_t>(k.x()) * 73856093u) ^ (static_cast<size_t>(k.y()) * 19349663u) ^
           (static_cast<size_t>(k.z()) * 83492791u);
  }
};

}  // namespace

base::PointCloud VoxelDownsample(const base::PointCloud& cloud, double voxel_m) {
  base::PointCloud out;
  out.sensor_origin = cloud.sensor_origin;
  if (!(voxel_m > 0.0)) return out;
  const bool with_normals = cloud.normals.size() == cloud.size();
  const bool with_viewpoints = cloud.viewpoints.size() == cloud.size();
  const float nan = std::numeric_limits<float>::quiet_NaN();

  // accumulate sums per occupied voxel, in order of first appearance
  std::unordered_map<Eigen::Vector3i, size_t, VoxelKeyHash> index;
  std::vector<Eigen::Vector3d> sum_p, sum_n, sum_v;
  std::vector<int> count;
  const double inv = 1.0 / voxel_m;
  for (size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3f& p = cloud.points[i];
    if (!p.allFinite()) continue;
    const Eigen::Vector3i key(static_cast<int>(std::floor(p.x() * inv)), static_cast<int>(std::floor(p.y() * inv)),
                              static_cast<int>(std::floor(p.z() * inv)));
    auto [it, inserted] = index.emplace(key, sum_p.size());
    if (inserted) {
      sum_p.emplace_back(Eigen::Vector3d::Zero());
      sum_n.emplace_back(Eigen::Vector3d::Zero());
      sum_v.emplace_back(Eigen::Vector3d::Zero());
      count.push_back(0);
    }
    const size_t k = it->second;
    sum_p[k] += p.cast<double>();
    ++count[k];
    if (with_normals && cloud.normals[i].allFinite()) sum_n[k] += cloud.normals[i].cast<double>();
    if (with_viewpoints) sum_v[k] += cloud.viewpoints[i].cast<double>();
  }

  // one centroid per voxel
  out.points.reserve(sum_p.size());
  for (size_t k = 0; k < sum_p.size(); ++k) {
    out.points.push_back((sum_p[k] / count[k]).cast<float>());
    if (with_normals) {
      const double n = sum_n[k].norm();
      out.normals.push_back(n > 1e-9 ? Eigen::Vector3f((sum_n[k] / n).cast<float>()) : Eigen::Vector3f::Constant(nan));
    }
    if (with_viewpoints) out.viewpoints.push_back((sum_v[k] / count[k]).cast<float>());
  }
  return out;
}

std::vector<Fpfh> ComputeFpfh(const base::PointCloud& cloud, double radius_m, int threads) {
  QuietPcl();
  std::vector<Fpfh> out(cloud.size());
  Fpfh nan_hist;
  nan_hist.fill(std::numeric_limits<float>::quiet_NaN());
  if (cloud.size() < 2 || cloud.normals.size() != cloud.size()) {
    std::fill(out.begin(), out.end(), nan_hist);
    return out;
  }
  auto xyz = ToPclXyz(cloud);
  auto normals = ToPclNormals(cloud);
  pcl::FPFHEstimationOMP<pcl::PointXYZ, pcl::Normal, pcl::FPFHSignature33> fpfh(std::max(1, threads));
  fpfh.setInputCloud(xyz);
  fpfh.setInputNormals(normals);
  fpfh.setSearchMethod(std::make_shared<pcl::search::Octree<pcl::PointXYZ>>(0.5 * radius_m));
  fpfh.setRadiusSearch(radius_m);
  pcl::PointCloud<pcl::FPFHSignature33> hist;
  fpfh.compute(hist);
  for (size_t i = 0; i < cloud.size() && i < hist.size(); ++i) {
    bool finite = true;
    for (int b = 0; b < 33; ++b) {
      out[i][b] = hist[i].histogram[b];
      finite = finite && std::isfinite(out[i][b]);
    }
    if (!finite) out[i] = nan_hist;
  }
  return out;
}

FeatureCloud ComputeFeatures(const base::PointCloud& cloud, FeatureRole role, const FeatureParams& params) {
  FeatureCloud fc;
  for (const auto& p : cloud.points) fc.input_points += p.allFinite() ? 1 : 0;

  // working resolution; given normals are kept only to orient the estimated ones
  base::PointCloud down = VoxelDownsample(cloud, params.voxel_m);
  const std::vector<Eigen::Vector3f> given = down.normals;
  down.normals.clear();

  // oriented normals at a radius derived from the resolution
  NormalParams np;
  np.radius_m = params.normal_radius_factor * params.voxel_m;
  np.threads = params.threads;
  np.orientation =
      role == FeatureRole::kView ? NormalOrientation::kTowardsViewpoint : NormalOrientation::kAwayFromCentroid;
  fc.normal_radius_m = EstimateNormals(down, np);
  if (role == FeatureRole::kModel && given.size() == down.size())
    for (size_t i = 0; i < down.size(); ++i)
      if (given[i].allFinite() && down.normals[i].allFinite() && down.normals[i].dot(given[i]) < 0.f)
        down.normals[i] = -down.normals[i];

  // drop points without a normal: FPFH is undefined there
  base::PointCloud with_normals;
  with_normals.sensor_origin = down.sensor_origin;
  for (size_t i = 0; i < down.size(); ++i) {
    if (!down.normals[i].allFinite()) continue;
    with_normals.points.push_back(down.points[i]);
    with_normals.normals.push_back(down.normals[i]);
  }

  // descriptors; drop points whose histogram is undefined
  fc.feature_radius_m = params.feature_radius_factor * params.voxel_m;
  const std::vector<Fpfh> hist = ComputeFpfh(with_normals, fc.feature_radius_m, params.threads);
  fc.cloud.sensor_origin = down.sensor_origin;
  for (size_t i = 0; i < with_normals.size(); ++i) {
    if (!std::isfinite(hist[i][0])) continue;
    fc.cloud.points.push_back(with_normals.points[i]);
    fc.cloud.normals.push_back(with_normals.normals[i]);
    fc.fpfh.push_back(hist[i]);
  }
  return fc;
}

}  // namespace graspsim
