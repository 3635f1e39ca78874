// Cloud bounds checked before PCL sees a cloud (planner/cloud_check.h, docs/limits.md).
#include "planner/cloud_check.h"

#include <gtest/gtest.h>

#include <limits>
#include <string>

#include "base/error.h"

namespace graspsim {
namespace {

// eleven points inside 1 cm, then one at 1e20 m (index 11): the cloud that aborted PCL's octree
base::PointCloud ElevenAndOneFar() {
  base::PointCloud c;
  for (int i = 0; i < 11; ++i) c.points.emplace_back(0.001f * i * 0.9f, 0.0005f * (i % 3), 0.0003f * (i % 5));
  c.points.emplace_back(1e20f, 0.f, 0.f);
  return c;
}

std::string Problem(const base::PointCloud& c, NonFinitePoints nf = NonFinitePoints::kSkip) {
  try {
    CheckCloudBounds(c, "far.pcd", nf);
  } catch (const base::InputError& e) {
    EXPECT_EQ(e.source(), "far.pcd");
    return e.problem();
  }
  return "";
}

TEST(CloudCheck, FarPointNamedByIndexAndDistance) {
  const base::PointCloud c = ElevenAndOneFar();
  const FarPoint far = FindFarPoint(c);
  ASSERT_TRUE(far.found());
  EXPECT_EQ(far.index, 11u);
  EXPECT_NEAR(far.distance_m / 1e20, 1.0, 1e-6);
  const std::string p = Problem(c);
  EXPECT_EQ(p.rfind("point 11 at 1e+20 m from the others: ", 0), 0u) << p;
  EXPECT_NE(p.find("beyond the limit of 10000 m"), std::string::npos) << p;
  EXPECT_NE(p.find("--drop-outliers"), std::string::npos) << p;
}

TEST(CloudCheck, DistanceFromTheMedianBound) {
  base::PointCloud c;
  for (int i = 0; i < 20; ++i) c.points.emplace_back(0.01f * i, 0.f, 0.f);
  c.points.emplace_back(0.f, 999.f, 0.f);  // within 1000 m of the median point (0.1, 0, 0)
  EXPECT_FALSE(FindFarPoint(c).found());
  EXPECT_EQ(Problem(c), "");
  c.points.emplace_back(0.f, 0.f, -1001.f);  // index 21: beyond
  const FarPoint far = FindFarPoint(c);
  ASSERT_TRUE(far.found());
  EXPECT_EQ(far.index, 21u);
  const std::string p = Problem(c);
  EXPECT_EQ(p.rfind("point 21 at 1001 m from the others: beyond the limit of 1000 m", 0), 0u) << p;
}

TEST(CloudCheck, CoordinateBoundEvenWhenTheWholeCloudIsFar) {
  base::PointCloud c;
  for (int i = 0; i < 5; ++i) c.points.emplace_back(2e4f + i, 0.f, 0.f);
  const FarPoint far = FindFarPoint(c);
  ASSERT_TRUE(far.found());
  EXPECT_EQ(far.index, 0u);
  EXPECT_NE(Problem(c).find("a coordinate of 20000 m is beyond the limit of 10000 m"), std::string::npos) << Problem(c);
}

TEST(CloudCheck, NonFinitePointsSkippedOrRejected) {
  base::PointCloud c = ElevenAndOneFar();
  c.points.back() = Eigen::Vector3f(std::numeric_limits<float>::quiet_NaN(), 0.f, 0.f);
  c.points.emplace_back(std::numeric_limits<float>::infinity(), 0.f, 0.f);
  EXPECT_EQ(Problem(c, NonFinitePoints::kSkip), "");
  const std::string p = Problem(c, NonFinitePoints::kReject);
  EXPECT_EQ(p.rfind("point 11 is not finite (nan, 0, 0)", 0), 0u) << p;
}

TEST(CloudCheck, DropFarPointsKeepsTheRestInOrderWithTheirNormals) {
  base::PointCloud c = ElevenAndOneFar();
  c.points.emplace_back(0.002f, 0.002f, 0.002f);                            // index 12, near
  c.points.insert(c.points.begin() + 3, Eigen::Vector3f(0.f, -5e3f, 0.f));  // index 3, far
  for (size_t i = 0; i < c.size(); ++i) c.normals.emplace_back(0.f, 0.f, static_cast<float>(i));
  const base::PointCloud before = c;
  EXPECT_EQ(DropFarPoints(c), 2u);
  ASSERT_EQ(c.size(), 12u);
  ASSERT_EQ(c.normals.size(), 12u);
  EXPECT_EQ(c.points[3], before.points[4]);
  EXPECT_EQ(c.normals[3], before.normals[4]);
  EXPECT_EQ(c.points.back(), before.points.back());
  EXPECT_FALSE(FindFarPoint(c).found());
  EXPECT_EQ(DropFarPoints(c), 0u);
}

}  // namespace
}  // namespace graspsim
