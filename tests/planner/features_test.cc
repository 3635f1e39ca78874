#include "planner/features.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "sim/mesh.h"

namespace graspsim {
namespace {

TEST(VoxelDownsample, AveragesPointsAndNormalsPerCube) {
  base::PointCloud c;
  c.points = {{0.001f, 0.001f, 0.001f},
              {0.003f, 0.003f, 0.003f},
              {0.012f, 0.f, 0.f},
              Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN())};
  c.normals = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0, 0, 1}};
  const base::PointCloud d = VoxelDownsample(c, 0.005);
  ASSERT_EQ(d.size(), 2u);
  EXPECT_TRUE(d.points[0].isApprox(Eigen::Vector3f(0.002f, 0.002f, 0.002f), 1e-5f));
  EXPECT_TRUE(d.normals[0].isApprox(Eigen::Vector3f(1, 1, 0).normalized(), 1e-5f));
  EXPECT_TRUE(d.points[1].isApprox(Eigen::Vector3f(0.012f, 0.f, 0.f), 1e-6f));
}

TEST(ComputeFeatures, ModelNormalsPointOutwardAndEveryPointHasAFiniteHistogram) {
  const base::PointCloud dense = sim::SampleSurface(sim::MakeBox({0.1, 0.08, 0.06}), 20000, 3);
  FeatureParams p;
  p.voxel_m = 0.006;
  const FeatureCloud f = ComputeFeatures(dense, FeatureRole::kModel, p);
  ASSERT_GT(f.cloud.size(), 200u);
  ASSERT_EQ(f.fpfh.size(), f.cloud.size());
  EXPECT_DOUBLE_EQ(f.normal_radius_m, 2.5 * 0.006);
  EXPECT_DOUBLE_EQ(f.feature_radius_m, 4.0 * 0.006);
  size_t outward = 0;
  for (size_t i = 0; i < f.cloud.size(); ++i) {
    outward += f.cloud.normals[i].dot(f.cloud.points[i]) > 0.f;
    float sum = 0.f;
    for (float b : f.fpfh[i]) {
      ASSERT_TRUE(std::isfinite(b));
      sum += b;
    }
    EXPECT_NEAR(sum, 300.f, 1.f);  // three 11-bin histograms, each summing to 100 (PCL)
  }
  EXPECT_EQ(outward, f.cloud.size());
}

TEST(ComputeFeatures, ViewNormalsFaceTheSensorAndFlatAndCurvedDiffer) {
  // a plane and a sphere cap seen from the origin
  base::PointCloud plane, sphere;
  for (int i = -30; i <= 30; ++i)
    for (int j = -30; j <= 30; ++j) {
      plane.points.emplace_back(0.002f * i, 0.002f * j, 1.0f);
      const Eigen::Vector3f d = Eigen::Vector3f(0.02f * i, 0.02f * j, -1.f).normalized();
      sphere.points.push_back(Eigen::Vector3f(0, 0, 1.1f) + 0.06f * d);
    }
  FeatureParams p;
  p.voxel_m = 0.005;
  const FeatureCloud fp = ComputeFeatures(plane, FeatureRole::kView, p);
  const FeatureCloud fs = ComputeFeatures(sphere, FeatureRole::kView, p);
  ASSERT_GT(fp.cloud.size(), 50u);
  ASSERT_GT(fs.cloud.size(), 50u);
  for (const auto& n : fp.cloud.normals) EXPECT_LT(n.z(), -0.99f);
  // histograms of the centre points differ clearly between flat and curved
  auto centre = [](const FeatureCloud& f) {
    size_t best = 0;
    for (size_t i = 0; i < f.cloud.size(); ++i)
      if (f.cloud.points[i].head<2>().norm() < f.cloud.points[best].head<2>().norm()) best = i;
    return f.fpfh[best];
  };
  const Fpfh a = centre(fp), b = centre(fs);
  double d = 0;
  for (int k = 0; k < 33; ++k) d += std::abs(a[k] - b[k]);
  EXPECT_GT(d, 20.0);
}

TEST(ComputeFeatures, DeterministicForAnyThreadCount) {
  const base::PointCloud dense = sim::SampleSurface(sim::MakeCylinder(0.04, 0.1, 32), 15000, 4);
  FeatureParams p;
  p.voxel_m = 0.006;
  p.threads = 1;
  const FeatureCloud a = ComputeFeatures(dense, FeatureRole::kModel, p);
  p.threads = 2;
  const FeatureCloud b = ComputeFeatures(dense, FeatureRole::kModel, p);
  ASSERT_EQ(a.fpfh.size(), b.fpfh.size());
  EXPECT_EQ(a.cloud.points, b.cloud.points);
  EXPECT_EQ(a.fpfh, b.fpfh);
}

}  // namespace
}  // namespace graspsim
