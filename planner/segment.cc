#include "planner/segment.h"

#include <pcl/ModelCoefficients.h>
#include <pcl/filters/extract_indices.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "base/seed.h"
#include "planner/pcl_bridge.h"

namespace graspsim {

namespace {

double Extent(const PointCloud& c, const std::vector<int>& idx) {
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e30f), hi = Eigen::Vector3f::Constant(-1e30f);
  for (int i : idx) {
    lo = lo.cwiseMin(c.points[i]);
    hi = hi.cwiseMax(c.points[i]);
  }
  return idx.empty() ? 0.0 : static_cast<double>((hi - lo).norm());
}

}  // namespace

double CloudExtent(const PointCloud& cloud) {
  std::vector<int> idx;
  for (size_t i = 0; i < cloud.size(); ++i)
    if (cloud.points[i].allFinite()) idx.push_back(static_cast<int>(i));
  return Extent(cloud, idx);
}

SegmentResult ExtractObjectView(const PointCloud& view, const SegmentParams& p) {
  QuietPcl();
  SegmentResult r;
  // work on the finite points, remembering their indices in the input
  std::vector<int> alive;
  for (size_t i = 0; i < view.size(); ++i)
    if (view.points[i].allFinite()) alive.push_back(static_cast<int>(i));

  // remove large planes one by one (PCL's RANSAC draws with rand(): seed it)
  std::srand(static_cast<unsigned>(StageSeed(p.seed, Stream::kExtract)));
  for (int k = 0; k < p.max_planes && alive.size() >= p.min_plane_points; ++k) {
    PointCloud sub;
    sub.points.reserve(alive.size());
    for (int i : alive) sub.points.push_back(view.points[i]);
    auto xyz = ToPclXyz(sub);
    pcl::SACSegmentation<pcl::PointXYZ> seg;
    seg.setOptimizeCoefficients(true);
    seg.setModelType(pcl::SACMODEL_PLANE);
    seg.setMethodType(pcl::SAC_RANSAC);
    seg.setDistanceThreshold(p.plane_distance_m);
    seg.setMaxIterations(200);
    seg.setInputCloud(xyz);
    pcl::PointIndices inliers;
    pcl::ModelCoefficients coeffs;
    seg.segment(inliers, coeffs);
    if (inliers.indices.size() < p.min_plane_points) break;
    std::vector<int> plane_idx;
    for (int i : inliers.indices) plane_idx.push_back(alive[i]);
    // a small flat face of the object itself is not structure
    if (Extent(view, plane_idx) < p.min_plane_extent_m) break;
    std::vector<char> is_plane(alive.size(), 0);
    for (int i : inliers.indices) is_plane[i] = 1;
    std::vector<int> rest;
    for (size_t i = 0; i < alive.size(); ++i)
      if (!is_plane[i]) rest.push_back(alive[i]);
    r.plane_points_removed += alive.size() - rest.size();
    ++r.planes_removed;
    alive = std::move(rest);
  }
  if (alive.empty()) return r;

  // Euclidean clusters of what is left
  PointCloud sub;
  for (int i : alive) sub.points.push_back(view.points[i]);
  auto xyz = ToPclXyz(sub);
  auto tree = std::make_shared<pcl::search::KdTree<pcl::PointXYZ>>();
  tree->setInputCloud(xyz);
  pcl::EuclideanClusterExtraction<pcl::PointXYZ> ec;
  ec.setClusterTolerance(p.cluster_tolerance_m);
  ec.setMinClusterSize(static_cast<int>(p.min_cluster_points));
  ec.setMaxClusterSize(static_cast<int>(alive.size()));
  ec.setSearchMethod(tree);
  ec.setInputCloud(xyz);
  std::vector<pcl::PointIndices> clusters;
  ec.extract(clusters);
  r.clusters = clusters.size();
  if (clusters.empty()) return r;

  // choose: a cluster no larger than the model (a partial view is never
  // larger than the object, within noise), the most points among those
  int best = -1;
  double best_key = -1.0;
  for (size_t c = 0; c < clusters.size(); ++c) {
    std::vector<int> idx;
    for (int i : clusters[c].indices) idx.push_back(alive[i]);
    const double extent = Extent(view, idx);
    const bool fits = p.model_extent_m <= 0.0 || extent <= 1.2 * p.model_extent_m + 0.01;
    const double key = (fits ? 1e9 : 0.0) + static_cast<double>(idx.size());
    if (key > best_key) {
      best_key = key;
      best = static_cast<int>(c);
    }
  }
  for (int i : clusters[best].indices) r.indices.push_back(alive[i]);
  std::sort(r.indices.begin(), r.indices.end());
  r.chosen_extent_m = Extent(view, r.indices);
  for (int i : r.indices) {
    r.object.points.push_back(view.points[i]);
    if (view.has_normals()) r.object.normals.push_back(view.normals[i]);
    if (!view.viewpoints.empty()) r.object.viewpoints.push_back(view.viewpoints[i]);
  }
  r.object.sensor_origin = view.sensor_origin;
  r.found = true;
  return r;
}

}  // namespace graspsim
