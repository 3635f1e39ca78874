// DecimateForDisplay: a display copy of a fine mesh within a triangle budget, close to the surface.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "sim/mesh.h"

namespace graspsim::sim {
namespace {

TEST(DecimateForDisplay, AFineSphereKeepsItsShapeWithinTheBudget) {
  const double r = 0.05;
  const TriangleMesh fine = MakeIcosphere(r, 7);  // 327680 triangles
  ASSERT_GT(fine.triangles.size(), 300000u);
  const TriangleMesh light = DecimateForDisplay(fine, 30000);
  EXPECT_LE(light.triangles.size(), 30000u);
  EXPECT_GT(light.triangles.size(), 10000u);  // the finest cell that fits, not a coarse one
  // every vertex stays near the sphere (a cell is about 1 mm here), and the bounds stay the sphere's
  double worst = 0.0;
  for (const auto& v : light.vertices) worst = std::max(worst, std::abs(v.norm() - r));
  EXPECT_LT(worst, 0.03 * r);
  const Eigen::AlignedBox3d a = Bounds(fine), b = Bounds(light);
  EXPECT_LT((a.min() - b.min()).norm(), 0.05 * r);
  EXPECT_LT((a.max() - b.max()).norm(), 0.05 * r);
  // a closed surface stays one: the area within 3 % of the fine sphere's
  EXPECT_NEAR(SurfaceArea(light) / SurfaceArea(fine), 1.0, 0.03);
  // every index is a vertex, no triangle repeats a corner
  for (const auto& t : light.triangles) {
    for (int k = 0; k < 3; ++k) ASSERT_LT(static_cast<size_t>(t[k]), light.vertices.size());
    EXPECT_TRUE(t[0] != t[1] && t[1] != t[2] && t[0] != t[2]);
  }
  // the same copy every time
  const TriangleMesh again = DecimateForDisplay(fine, 30000);
  ASSERT_EQ(again.triangles.size(), light.triangles.size());
  EXPECT_EQ(again.vertices, light.vertices);
}

TEST(DecimateForDisplay, AMeshWithinTheBudgetIsKeptAsItIs) {
  const TriangleMesh box = MakeBox({0.1, 0.2, 0.3});
  const TriangleMesh same = DecimateForDisplay(box, 12);
  EXPECT_EQ(same.vertices, box.vertices);
  ASSERT_EQ(same.triangles.size(), box.triangles.size());
  for (size_t i = 0; i < box.triangles.size(); ++i) EXPECT_EQ(same.triangles[i], box.triangles[i]);
}

}  // namespace
}  // namespace graspsim::sim
