// Object collision geometry: one hull for a convex mesh, HACD parts for a concave one.
#include <gtest/gtest.h>

#include "sim/collision_shapes.h"
#include "sim/mesh.h"

namespace graspsim::sim {
namespace {

TEST(CollisionShapes, ConvexMeshIsOneHull) {
  const TriangleMesh box = MakeBox(Eigen::Vector3d(0.06, 0.04, 0.02));
  EXPECT_NEAR(ConvexHullVolume(box.vertices), 0.06 * 0.04 * 0.02, 1e-12);
  const ConvexDecomposition d = DecomposeConvex(box, ComputeMassProperties(box, 1000)->volume_m3);
  EXPECT_TRUE(d.convex);
  EXPECT_EQ(d.method, "hull");
  ASSERT_EQ(d.parts.size(), 1u);
  EXPECT_NEAR(d.hull_volume_ratio, 1.0, 1e-9);
}

TEST(CollisionShapes, ConcaveLShapeIsDecomposed) {
  // an L of two boxes: the hull is 2.1 times the volume
  TriangleMesh l = MakeBox(Eigen::Vector3d(0.10, 0.02, 0.02));
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(0.04, 0.04, 0.0);
  AppendMesh(l, TransformMesh(MakeBox(Eigen::Vector3d(0.02, 0.06, 0.02)), X));
  const double volume = ComputeMassProperties(l, 1000)->volume_m3;
  EXPECT_NEAR(volume, 0.10 * 0.02 * 0.02 + 0.02 * 0.06 * 0.02, 1e-12);
  const ConvexDecomposition d = DecomposeConvex(l, volume);
  EXPECT_FALSE(d.convex);
  EXPECT_GT(d.hull_volume_ratio, 1.5);
  EXPECT_EQ(d.method, "hacd");
  ASSERT_GE(d.parts.size(), 2u);
  double parts = 0.0;
  for (const auto& p : d.parts) parts += ConvexHullVolume(p);
  EXPECT_GT(parts, 0.9 * volume);
  EXPECT_LT(parts, 1.3 * volume);  // much tighter than the single hull
}

}  // namespace
}  // namespace graspsim::sim
