// EstimateNormals and SurfaceVariation (batch kd-tree neighbour lists and
// PCL's plane fit) against PCL's NormalEstimation run directly, point by
// point, with the same radius: the simple reference the fast path must equal.
#include <gtest/gtest.h>
#include <pcl/features/normal_3d.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>

#include <cmath>
#include <limits>
#include <random>

#include "planner/cloud.h"
#include "planner/neighbours.h"
#include "planner/normals.h"
#include "sim/mesh.h"

namespace graspsim {
namespace {

// a noisy box and sphere side by side, with a few stray points (fewer than 3
// neighbours: no normal) and non-finite points
base::PointCloud TestCloud() {
  base::PointCloud c = sim::SampleSurface(sim::MakeBox({0.10, 0.06, 0.04}), 6000, 5);
  base::PointCloud s = sim::SampleSurface(sim::MakeIcosphere(0.03, 3), 3000, 6);
  for (auto& p : s.points) c.points.push_back(p + Eigen::Vector3f(0.12f, 0.f, 0.f));
  std::mt19937_64 rng(7);
  std::normal_distribution<float> g(0.f, 0.0004f);
  for (auto& p : c.points) p += Eigen::Vector3f(g(rng), g(rng), g(rng));
  for (int k = 0; k < 5; ++k) c.points.emplace_back(0.5f + 0.1f * k, 0.3f, 0.2f);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  c.points.insert(c.points.begin() + 100, Eigen::Vector3f(nan, 0.f, 0.f));
  c.points.emplace_back(0.f, std::numeric_limits<float>::infinity(), 0.f);
  c.normals.clear();
  return c;
}

// PCL's NormalEstimation, one radius query per point through a kd-tree
pcl::PointCloud<pcl::Normal> PclReference(const base::PointCloud& c, double radius) {
  auto xyz = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  for (const auto& p : c.points) xyz->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  xyz->is_dense = false;
  pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
  ne.setInputCloud(xyz);
  ne.setSearchMethod(std::make_shared<pcl::search::KdTree<pcl::PointXYZ>>());
  ne.setRadiusSearch(radius);
  pcl::PointCloud<pcl::Normal> out;
  ne.compute(out);
  return out;
}

TEST(NormalsPcl, EstimateNormalsEqualsPclNormalEstimation) {
  const base::PointCloud input = TestCloud();
  const double radius = 3.0 * MeanNearestNeighbourSpacing(input);
  const pcl::PointCloud<pcl::Normal> ref = PclReference(input, radius);
  ASSERT_EQ(ref.size(), input.size());
  for (int threads : {1, 3}) {
    base::PointCloud c = input;
    NormalParams p;
    p.radius_m = radius;
    p.threads = threads;
    EXPECT_DOUBLE_EQ(EstimateNormals(c, p), radius);
    const std::vector<float> sv = SurfaceVariation(input, radius, threads);
    size_t defined = 0, undefined = 0;
    for (size_t i = 0; i < c.size(); ++i) {
      const Eigen::Vector3f r = ref[i].getNormalVector3fMap();
      if (!r.allFinite()) {
        EXPECT_FALSE(c.normals[i].allFinite()) << "point " << i;
        EXPECT_TRUE(std::isnan(sv[i])) << "point " << i;
        ++undefined;
        continue;
      }
      ASSERT_TRUE(c.normals[i].allFinite()) << "point " << i;
      ++defined;
      // the same line (orientation is EstimateNormals' own choice)
      EXPECT_GT(std::abs(c.normals[i].normalized().dot(r.normalized())), 1.f - 1e-5f) << "point " << i;
      EXPECT_NEAR(sv[i], ref[i].curvature, 1e-5f) << "point " << i;
    }
    EXPECT_GT(defined, 8900u);
    EXPECT_GE(undefined, 7u);  // 5 strays and 2 non-finite points
  }
}

TEST(NormalsPcl, NeighbourListsEqualPclKdTreeQueries) {
  const base::PointCloud c = TestCloud();
  auto xyz = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  std::vector<int> finite;
  for (size_t i = 0; i < c.size(); ++i)
    if (c.points[i].allFinite()) {
      xyz->push_back(pcl::PointXYZ(c.points[i].x(), c.points[i].y(), c.points[i].z()));
      finite.push_back(static_cast<int>(i));
    }
  pcl::search::KdTree<pcl::PointXYZ> tree;
  tree.setInputCloud(xyz);
  const double radius = 0.003;
  const auto radius_lists = RadiusNeighbours(c.points, radius, 2);
  const auto knn_lists = NearestNeighbours(c.points, 6, 2);
  ASSERT_EQ(radius_lists.size(), c.size());
  pcl::Indices idx;
  std::vector<float> d2;
  for (size_t a = 0; a < finite.size(); a += 7) {
    const int i = finite[a];
    tree.radiusSearch((*xyz)[a], radius, idx, d2);
    std::vector<int> want;
    for (int j : idx) want.push_back(finite[j]);
    std::vector<int> got = radius_lists.list(i);
    std::sort(want.begin(), want.end());
    std::sort(got.begin(), got.end());
    EXPECT_EQ(got, want) << "point " << i;
    tree.nearestKSearch((*xyz)[a], 6, idx, d2);
    ASSERT_EQ(knn_lists.count(i), 6u);
    // the same distances, nearest first (ties may order differently)
    for (size_t k = 0; k < 6; ++k)
      EXPECT_FLOAT_EQ((c.points[knn_lists.begin(i)[k]] - c.points[i]).squaredNorm(), d2[k]) << "point " << i;
  }
  EXPECT_EQ(radius_lists.count(100), 0u);  // the non-finite point
  EXPECT_EQ(knn_lists.count(100), 0u);
  // the resolution from the same query equals MeanNearestNeighbourSpacing
  double spacing = 0.0;
  NeighbourIndex(c.points).Nearest(6, 3, &spacing);
  EXPECT_DOUBLE_EQ(spacing, MeanNearestNeighbourSpacing(c));
  // thread count does not change the lists
  EXPECT_EQ(RadiusNeighbours(c.points, radius, 1), radius_lists);
  EXPECT_EQ(NearestNeighbours(c.points, 6, 5), knn_lists);
}

// NearestTo (other points queried in one batch) against a brute-force scan
TEST(NormalsPcl, NearestToOtherPointsIsTheBruteForceNearest) {
  const base::PointCloud c = TestCloud();
  std::vector<Eigen::Vector3f> queries;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<float> u(-0.05f, 0.2f);
  for (int k = 0; k < 300; ++k) queries.emplace_back(u(rng), u(rng), u(rng));
  queries.emplace_back(std::numeric_limits<float>::quiet_NaN(), 0.f, 0.f);
  const std::vector<int> got = NeighbourIndex(c.points).NearestTo(queries);
  ASSERT_EQ(got.size(), queries.size());
  for (size_t q = 0; q + 1 < queries.size(); ++q) {
    float best = std::numeric_limits<float>::infinity();
    for (const auto& p : c.points)
      if (p.allFinite()) best = std::min(best, (p - queries[q]).squaredNorm());
    ASSERT_GE(got[q], 0) << "query " << q;
    EXPECT_FLOAT_EQ((c.points[got[q]] - queries[q]).squaredNorm(), best) << "query " << q;
  }
  EXPECT_EQ(got.back(), -1);  // the non-finite query
  EXPECT_EQ(NeighbourIndex({}).NearestTo(queries), std::vector<int>(queries.size(), -1));
}

}  // namespace
}  // namespace graspsim
