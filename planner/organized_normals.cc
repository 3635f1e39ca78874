#include "planner/organized_normals.h"

#include <pcl/features/integral_image_normal.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "base/error.h"
#include "planner/pcl_bridge.h"

namespace graspsim {

namespace {

// the median of `v` (reordered), 0 for none
double Median(std::vector<float>& v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return static_cast<double>(*mid);
}

}  // namespace

double EstimateNormalsOrganized(base::PointCloud& cloud, const OrganizedNormalParams& params) {
  if (!base::IsOrganized(cloud))
    throw base::InputError("cloud",
                           "integral-image normals need an organized cloud (an image of points, HEIGHT > 1); this "
                           "one is " +
                               std::to_string(cloud.width) + " x " + std::to_string(cloud.height) + " with " +
                               std::to_string(cloud.size()) + " points");
  QuietPcl();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  cloud.normals.assign(cloud.size(), Eigen::Vector3f::Constant(nan));
  const size_t w = cloud.width, h = cloud.height;

  // the view frame V: origin at the sensor, z along the mean viewing ray, so that
  // PCL's depth (z) is depth whatever frame the cloud is in
  const Eigen::Vector3d origin = cloud.sensor_origin.cast<double>();
  Eigen::Vector3d mean_ray = Eigen::Vector3d::Zero();
  for (const auto& p : cloud.points) {
    if (!p.allFinite()) continue;
    const Eigen::Vector3d d = p.cast<double>() - origin;
    if (d.norm() > 0.0) mean_ray += d.normalized();
  }
  if (!(mean_ray.norm() > 1e-9)) return 0.0;  // no returns (or all at the sensor)
  const Eigen::Matrix3d R_VF =
      Eigen::Quaterniond::FromTwoVectors(mean_ray.normalized(), Eigen::Vector3d::UnitZ()).toRotationMatrix();

  auto in = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  in->resize(cloud.size());
  in->width = cloud.width;
  in->height = cloud.height;
  in->is_dense = false;
  std::vector<float> depths;
  for (size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3f& p = cloud.points[i];
    if (p.allFinite()) {
      (*in)[i].getVector3fMap() = (R_VF * (p.cast<double>() - origin)).cast<float>();
      depths.push_back((*in)[i].z);
    } else {
      (*in)[i].getVector3fMap().setConstant(nan);
    }
  }

  // the pixel pitch: the median distance between adjacent pixels with returns
  std::vector<float> steps;
  steps.reserve(2 * cloud.size());
  for (size_t v = 0; v < h; ++v)
    for (size_t u = 0; u < w; ++u) {
      const size_t i = v * w + u;
      if (!cloud.points[i].allFinite()) continue;
      if (u + 1 < w && cloud.points[i + 1].allFinite()) steps.push_back((cloud.points[i + 1] - cloud.points[i]).norm());
      if (v + 1 < h && cloud.points[i + w].allFinite()) steps.push_back((cloud.points[i + w] - cloud.points[i]).norm());
    }
  const double pitch = Median(steps);
  if (!(pitch > 0.0)) return 0.0;  // no two adjacent returns
  const double radius_wanted = params.radius_m > 0.0 ? params.radius_m : 3.0 * pitch;
  const int half = std::max(1, static_cast<int>(std::lround(radius_wanted / pitch)));
  const int side = 2 * half + 1;

  // PCL's depth edge between adjacent pixels: |dz| > factor * 2 (|z| + 1); at the median depth, max_depth_change
  const double jump_m = params.max_depth_change_m > 0.0 ? params.max_depth_change_m : 10.0 * pitch;
  const double median_depth = Median(depths);
  const double factor = jump_m / (2.0 * (std::abs(median_depth) + 1.0));

  pcl::IntegralImageNormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
  ne.setNormalEstimationMethod(params.method == OrganizedNormalMethod::kAverage3dGradient
                                   ? pcl::IntegralImageNormalEstimation<pcl::PointXYZ, pcl::Normal>::AVERAGE_3D_GRADIENT
                                   : pcl::IntegralImageNormalEstimation<pcl::PointXYZ, pcl::Normal>::COVARIANCE_MATRIX);
  ne.setMaxDepthChangeFactor(static_cast<float>(factor));
  ne.setNormalSmoothingSize(static_cast<float>(side));
  ne.setDepthDependentSmoothing(params.depth_dependent_smoothing);
  // the image border mirrored: pixels near it keep their normals
  ne.setBorderPolicy(pcl::IntegralImageNormalEstimation<pcl::PointXYZ, pcl::Normal>::BORDER_POLICY_MIRROR);
  ne.setViewPoint(0.f, 0.f, 0.f);  // the sensor, in V
  ne.setInputCloud(in);
  pcl::PointCloud<pcl::Normal> normals;
  ne.compute(normals);
  if (normals.size() != cloud.size()) return half * pitch;

  const Eigen::Matrix3d R_FV = R_VF.transpose();
  for (size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3f& p = cloud.points[i];
    const Eigen::Vector3f n_V = normals[i].getNormalVector3fMap();
    if (!p.allFinite() || !n_V.allFinite() || n_V.norm() < 1e-6f) continue;
    Eigen::Vector3f n = (R_FV * n_V.cast<double>()).normalized().cast<float>();
    if (n.dot(cloud.sensor_origin - p) < 0.f) n = -n;
    cloud.normals[i] = n;
  }
  return half * pitch;
}

}  // namespace graspsim
