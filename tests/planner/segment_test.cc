#include "planner/segment.h"

#include <gtest/gtest.h>

#include <random>

#include "base/pose.h"
#include "sim/mesh.h"

namespace graspsim {
namespace {

// a wall, a handrail (a long thin cylinder) and a box object, as a sensor
// would see them (points only)
PointCloud StationView(size_t* object_points) {
  PointCloud c;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<float> u(-0.6f, 0.6f);
  std::normal_distribution<float> n(0.f, 0.0015f);
  for (int i = 0; i < 6000; ++i) c.points.emplace_back(u(rng), u(rng), 1.5f + n(rng));  // wall
  const PointCloud rail = sim::SampleSurface(
      sim::TransformMesh(sim::MakeCylinder(0.015, 0.8, 24), PoseFromXyzRpy({-0.35, 0, 1.3}, {M_PI / 2, 0, 0})), 1500,
      2);
  c.points.insert(c.points.end(), rail.points.begin(), rail.points.end());
  const PointCloud box = sim::SampleSurface(
      sim::TransformMesh(sim::MakeBox({0.08, 0.06, 0.04}), PoseFromXyzRpy({0.15, 0.05, 1.0}, {0.3, 0.2, 0.1})), 1200,
      3);
  *object_points = box.size();
  c.points.insert(c.points.end(), box.points.begin(), box.points.end());
  return c;
}

TEST(Segment, RemovesTheWallAndKeepsTheObjectNotTheRail) {
  size_t object_points = 0;
  const PointCloud view = StationView(&object_points);
  SegmentParams p;
  p.model_extent_m = std::sqrt(0.08 * 0.08 + 0.06 * 0.06 + 0.04 * 0.04);
  const SegmentResult r = ExtractObjectView(view, p);
  ASSERT_TRUE(r.found);
  EXPECT_GE(r.planes_removed, 1u);
  EXPECT_GE(r.clusters, 2u);
  // every kept point is a box point (the last object_points of the view)
  const size_t first_box = view.size() - object_points;
  size_t from_box = 0;
  for (int i : r.indices) from_box += static_cast<size_t>(i) >= first_box;
  EXPECT_EQ(from_box, r.indices.size());
  EXPECT_GT(r.indices.size(), object_points * 95 / 100);
}

TEST(Segment, DeterministicForASeed) {
  size_t n = 0;
  const PointCloud view = StationView(&n);
  SegmentParams p;
  p.model_extent_m = 0.11;
  EXPECT_EQ(ExtractObjectView(view, p).indices, ExtractObjectView(view, p).indices);
}

TEST(Segment, NothingButAWallFindsNothing) {
  PointCloud c;
  for (int i = 0; i < 60; ++i)
    for (int j = 0; j < 60; ++j) c.points.emplace_back(0.01f * i, 0.01f * j, 1.0f);
  SegmentParams p;
  p.model_extent_m = 0.1;
  EXPECT_FALSE(ExtractObjectView(c, p).found);
}

}  // namespace
}  // namespace graspsim
