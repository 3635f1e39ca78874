#include "planner/normals.h"

#include <pcl/features/normal_3d_omp.h>
#include <pcl/search/octree.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "planner/organized_normals.h"
#include "planner/pcl_bridge.h"

namespace graspsim {

namespace {
// PCL's covariance analysis of every point's neighbours within `radius`
pcl::PointCloud<pcl::Normal> PclNormals(const PointCloud& cloud, double radius, int threads) {
  pcl::NormalEstimationOMP<pcl::PointXYZ, pcl::Normal> ne(std::max(1, threads));
  ne.setInputCloud(ToPclXyz(cloud));
  ne.setSearchMethod(std::make_shared<pcl::search::Octree<pcl::PointXYZ>>(0.5 * radius));
  ne.setRadiusSearch(radius);
  pcl::PointCloud<pcl::Normal> normals;
  ne.compute(normals);
  return normals;
}
}  // namespace

double EstimateNormals(PointCloud& cloud, const NormalParams& params) {
  // an image of points seen from sensor_origin: integral images, the same radius
  if (params.use_integral_image && IsOrganized(cloud) && params.orientation == NormalOrientation::kTowardsViewpoint &&
      cloud.viewpoints.empty()) {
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

  const pcl::PointCloud<pcl::Normal> normals = PclNormals(cloud, radius, params.threads);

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

std::vector<float> SurfaceVariation(const PointCloud& cloud, double radius_m, int threads) {
  QuietPcl();
  double radius = radius_m;
  if (radius <= 0.0) radius = 3.0 * MeanNearestNeighbourSpacing(cloud);
  std::vector<float> out(cloud.size(), std::numeric_limits<float>::quiet_NaN());
  if (cloud.size() < 3 || !(radius > 0.0)) return out;
  const pcl::PointCloud<pcl::Normal> normals = PclNormals(cloud, radius, threads);
  for (size_t i = 0; i < cloud.size(); ++i) out[i] = normals[i].curvature;
  return out;
}

}  // namespace graspsim
