#include "planner/normals.h"

#include <pcl/features/normal_3d.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "base/error.h"
#include "planner/neighbours.h"
#include "planner/organized_normals.h"
#include "planner/pcl_bridge.h"

namespace graspsim {

namespace {
// PCL's plane fit (the covariance of each point's neighbours within `radius`,
// as NormalEstimation computes it) on neighbour lists found in one batch of
// kd-tree queries. NormalEstimationOMP searches point by point through an
// octree, several times slower on the clouds planning gets.
pcl::PointCloud<pcl::Normal> PclNormals(const base::PointCloud& cloud, double radius, int threads,
                                        const NeighbourIndex* index) {
  const NeighbourLists nbrs = index ? index->Radius(radius, threads) : RadiusNeighbours(cloud.points, radius, threads);
  const auto xyz = ToPclXyz(cloud);
  pcl::PointCloud<pcl::Normal> normals;
  normals.resize(cloud.size());
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const long long n = static_cast<long long>(cloud.size());
#pragma omp parallel for num_threads(std::max(1, threads)) schedule(static)
  for (long long i = 0; i < n; ++i) {
    pcl::Normal& out = normals[i];
    out.normal_x = out.normal_y = out.normal_z = out.curvature = nan;
    if (nbrs.count(i) < 3) continue;  // as NormalEstimation: no plane through fewer than 3 points
    const pcl::Indices nb(nbrs.begin(i), nbrs.end(i));
    Eigen::Vector4f plane;
    float curvature = nan;
    if (!pcl::computePointNormal(*xyz, nb, plane, curvature)) continue;
    out.normal_x = plane[0];
    out.normal_y = plane[1];
    out.normal_z = plane[2];
    out.curvature = curvature;
  }
  return normals;
}
}  // namespace

double EstimateNormals(base::PointCloud& cloud, const NormalParams& params) {
  // an image of points seen from sensor_origin: integral images, the same radius
  if (params.use_integral_image && base::IsOrganized(cloud) &&
      params.orientation == NormalOrientation::kTowardsViewpoint && cloud.viewpoints.empty()) {
    OrganizedNormalParams op;
    op.radius_m = params.radius_m;
    return EstimateNormalsOrganized(cloud, op);
  }
  QuietPcl();
  double radius = params.radius_m;
  if (radius <= 0.0) radius = 3.0 * MeanNearestNeighbourSpacing(cloud);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  cloud.normals.assign(cloud.size(), Eigen::Vector3f::Constant(nan));
  if (cloud.size() < 3 || !(radius > 0.0)) return radius;

  if (params.index && params.index->size() != cloud.size())
    throw base::InputError("normals", "the neighbour index is not over this cloud's points");
  const pcl::PointCloud<pcl::Normal> normals = PclNormals(cloud, radius, params.threads, params.index);

  // orient each normal
  Eigen::Vector3f centroid = Eigen::Vector3f::Zero();
  size_t finite = 0;
  for (const auto& p : cloud.points)
    if (p.allFinite()) {
      centroid += p;
      ++finite;
    }
  if (finite > 0) centroid /= static_cast<float>(finite);
  const bool per_point = cloud.viewpoints.size() == cloud.size();
  for (size_t i = 0; i < cloud.size(); ++i) {
    Eigen::Vector3f n = normals[i].getNormalVector3fMap();
    if (!n.allFinite() || n.norm() < 1e-6f) continue;
    n.normalize();
    Eigen::Vector3f towards;
    if (params.orientation == NormalOrientation::kAwayFromCentroid)
      towards = cloud.points[i] - centroid;
    else
      towards = (per_point ? cloud.viewpoints[i] : cloud.sensor_origin) - cloud.points[i];
    if (n.dot(towards) < 0.f) n = -n;
    cloud.normals[i] = n;
  }
  return radius;
}

std::vector<float> SurfaceVariation(const base::PointCloud& cloud, double radius_m, int threads) {
  QuietPcl();
  double radius = radius_m;
  if (radius <= 0.0) radius = 3.0 * MeanNearestNeighbourSpacing(cloud);
  std::vector<float> out(cloud.size(), std::numeric_limits<float>::quiet_NaN());
  if (cloud.size() < 3 || !(radius > 0.0)) return out;
  const pcl::PointCloud<pcl::Normal> normals = PclNormals(cloud, radius, threads, nullptr);
  for (size_t i = 0; i < cloud.size(); ++i) out[i] = normals[i].curvature;
  return out;
}

}  // namespace graspsim
