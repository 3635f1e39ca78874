#include "planner/normals.h"

#include <gtest/gtest.h>

#include <random>

#include "sim/mesh.h"

namespace graspsim {
namespace {

TEST(Normals, SphereNormalsPointOutwardFromTheCentroid) {
  base::PointCloud c = sim::SampleSurface(sim::MakeIcosphere(0.05, 4), 3000, 1);
  c.normals.clear();
  NormalParams p;
  p.orientation = NormalOrientation::kAwayFromCentroid;
  EstimateNormals(c, p);
  ASSERT_EQ(c.normals.size(), c.size());
  size_t good = 0;
  for (size_t i = 0; i < c.size(); ++i) good += c.normals[i].dot(c.points[i].normalized()) > 0.95f;
  EXPECT_GT(good, c.size() * 98 / 100);
}

TEST(Normals, PlaneViewNormalsFaceTheSensor) {
  // a plane 1 m in front of a sensor at the origin, seen along +z
  base::PointCloud c;
  std::mt19937_64 rng(3);
  std::normal_distribution<float> noise(0.f, 0.0005f);
  for (int i = -20; i <= 20; ++i)
    for (int j = -20; j <= 20; ++j) c.points.emplace_back(0.005f * i, 0.005f * j, 1.0f + noise(rng));
  NormalParams p;
  p.threads = 2;
  EstimateNormals(c, p);
  for (size_t i = 0; i < c.size(); ++i) {
    ASSERT_TRUE(c.normals[i].allFinite());
    EXPECT_LT(c.normals[i].z(), -0.95f);
  }
  // thread count does not change the result
  base::PointCloud d = c;
  p.threads = 1;
  EstimateNormals(d, p);
  EXPECT_EQ(c.normals, d.normals);
}

TEST(Normals, PerPointViewpointsOrientAConcaveChannel) {
  // a U channel seen from inside: the floor's normals must face up (into the
  // channel), although the centroid lies above the floor
  base::PointCloud c;
  for (int i = -15; i <= 15; ++i)
    for (int j = -15; j <= 15; ++j) {
      c.points.emplace_back(0.004f * i, 0.004f * j, 0.f);
      c.viewpoints.emplace_back(0.f, 0.f, 1.f);
    }
  for (int side : {-1, 1})
    for (int i = 1; i <= 20; ++i)
      for (int j = -15; j <= 15; ++j) {
        c.points.emplace_back(side * 0.06f, 0.004f * j, 0.004f * i);
        c.viewpoints.emplace_back(0.f, 0.f, 1.f);
      }
  EstimateNormals(c, NormalParams{0.012, NormalOrientation::kTowardsViewpoint, 1});
  for (int k = 0; k < 31 * 31; ++k) {
    const Eigen::Vector3f& p = c.points[k];
    if (std::abs(p.x()) > 0.045f) continue;  // skip the corners
    EXPECT_GT(c.normals[k].z(), 0.95f);
  }
}

}  // namespace
}  // namespace graspsim
