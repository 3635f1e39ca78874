// planner/metrics.h against brute-force references, and the symmetric case.
#include "planner/metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "base/pose.h"

namespace graspsim {
namespace {

base::PointCloud RandomCloud(size_t n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-0.05f, 0.05f);
  base::PointCloud c;
  for (size_t i = 0; i < n; ++i) c.points.emplace_back(u(rng), 0.6f * u(rng), 0.4f * u(rng));
  return c;
}

// the surface of a 12 x 8 x 5 cm box, on a regular grid (symmetric under half turns)
base::PointCloud BoxSurface() {
  base::PointCloud c;
  const Eigen::Vector3f h(0.06f, 0.04f, 0.025f);
  const int n = 12;
  for (int axis = 0; axis < 3; ++axis)
    for (float side : {-1.f, 1.f})
      for (int a = 0; a <= n; ++a)
        for (int b = 0; b <= n; ++b) {
          Eigen::Vector3f p;
          p[axis] = side * h[axis];
          p[(axis + 1) % 3] = (-1.f + 2.f * a / n) * h[(axis + 1) % 3];
          p[(axis + 2) % 3] = (-1.f + 2.f * b / n) * h[(axis + 2) % 3];
          c.points.push_back(p);
        }
  return c;
}

TEST(Metrics, AddAndAddSMatchBruteForce) {
  const base::PointCloud c = RandomCloud(400, 3);
  const Eigen::Isometry3d X_true = base::PoseFromXyzRpy({0.1, -0.2, 0.9}, {0.3, -0.5, 1.2});
  const Eigen::Isometry3d X_est = base::PoseFromXyzRpy({0.103, -0.198, 0.902}, {0.32, -0.47, 1.25});
  double add = 0.0, adds = 0.0;
  for (const auto& p : c.points) {
    const Eigen::Vector3d a = X_est * p.cast<double>();
    add += (a - X_true * p.cast<double>()).norm();
    double best = 1e300;
    for (const auto& q : c.points) best = std::min(best, (a - X_true * q.cast<double>()).norm());
    adds += best;
  }
  add /= c.size();
  adds /= c.size();
  EXPECT_NEAR(Add(c, X_est, X_true), add, 1e-12);
  EXPECT_NEAR(AddS(c, X_est, X_true), adds, 1e-7);
  EXPECT_GT(add, 0.003);
  EXPECT_LT(adds, add);
  EXPECT_DOUBLE_EQ(Add(c, X_true, X_true), 0.0);
  EXPECT_DOUBLE_EQ(AddS(c, X_true, X_true), 0.0);
}

TEST(Metrics, BoxUnderAHalfTurnHasLargeAddAndZeroAddS) {
  const base::PointCloud box = BoxSurface();
  const Eigen::Isometry3d X_true = base::PoseFromXyzRpy({0.2, 0.1, 1.0}, {0.2, 0.4, -0.3});
  Eigen::Isometry3d half = Eigen::Isometry3d::Identity();
  half.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Isometry3d X_est = X_true * half;
  EXPECT_GT(Add(box, X_est, X_true), 0.04);  // points move by up to the box's diagonal in xy
  EXPECT_LT(AddS(box, X_est, X_true), 1e-6);
}

TEST(Metrics, DiameterIsTheLargestPairwiseDistance) {
  for (uint64_t seed : {1, 2, 3}) {
    const base::PointCloud c = RandomCloud(700, seed);
    double best = 0.0;
    for (const auto& p : c.points)
      for (const auto& q : c.points) best = std::max(best, (p.cast<double>() - q.cast<double>()).norm());
    EXPECT_DOUBLE_EQ(Diameter(c), best) << seed;
  }
  // a box's diameter is its diagonal; a sphere's twice its radius
  EXPECT_NEAR(Diameter(BoxSurface()), std::sqrt(0.12 * 0.12 + 0.08 * 0.08 + 0.05 * 0.05), 1e-6);
  base::PointCloud sphere;
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 40; ++j) {
      const double th = M_PI * (i + 0.5) / 40, ph = 2 * M_PI * j / 40;
      sphere.points.push_back(
          Eigen::Vector3f(0.1 * std::sin(th) * std::cos(ph), 0.1 * std::sin(th) * std::sin(ph), 0.1 * std::cos(th)));
    }
  EXPECT_NEAR(Diameter(sphere), 0.2, 1e-3);
  EXPECT_EQ(Diameter(base::PointCloud{}), 0.0);
}

TEST(Metrics, MedianOfOddAndEvenCounts) {
  EXPECT_EQ(Median({3, 1, 2}), 2.0);
  EXPECT_EQ(Median({4, 1, 3, 2}), 2.5);
  EXPECT_EQ(Median({}), 0.0);
}

}  // namespace
}  // namespace graspsim
