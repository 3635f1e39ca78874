#include "planner/segment.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <random>

#include "base/pose.h"
#include "planner/align_synth.h"
#include "planner/metrics.h"
#include "sim/depth_sensor.h"
#include "sim/mesh.h"
#include "sim/scene_render.h"
#include "sim/render.h"

namespace graspsim {
namespace {

// a wall, a handrail (a long thin cylinder) and a box object, as a sensor
// would see them (points only)
base::PointCloud StationView(size_t* object_points) {
  base::PointCloud c;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<float> u(-0.6f, 0.6f);
  std::normal_distribution<float> n(0.f, 0.0015f);
  for (int i = 0; i < 6000; ++i) c.points.emplace_back(u(rng), u(rng), 1.5f + n(rng));  // wall
  const base::PointCloud rail = sim::SampleSurface(
      sim::TransformMesh(sim::MakeCylinder(0.015, 0.8, 24), base::PoseFromXyzRpy({-0.35, 0, 1.3}, {M_PI / 2, 0, 0})),
      1500, 2);
  c.points.insert(c.points.end(), rail.points.begin(), rail.points.end());
  const base::PointCloud box = sim::SampleSurface(
      sim::TransformMesh(sim::MakeBox({0.08, 0.06, 0.04}), base::PoseFromXyzRpy({0.15, 0.05, 1.0}, {0.3, 0.2, 0.1})),
      1200, 3);
  *object_points = box.size();
  c.points.insert(c.points.end(), box.points.begin(), box.points.end());
  return c;
}

TEST(Segment, RemovesTheWallAndKeepsTheObjectNotTheRail) {
  size_t object_points = 0;
  const base::PointCloud view = StationView(&object_points);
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
  const base::PointCloud view = StationView(&n);
  SegmentParams p;
  p.model_extent_m = 0.11;
  EXPECT_EQ(ExtractObjectView(view, p).indices, ExtractObjectView(view, p).indices);
}

TEST(Segment, NothingButAWallFindsNothing) {
  base::PointCloud c;
  for (int i = 0; i < 60; ++i)
    for (int j = 0; j < 60; ++j) c.points.emplace_back(0.01f * i, 0.01f * j, 1.0f);
  SegmentParams p;
  p.model_extent_m = 0.1;
  EXPECT_FALSE(ExtractObjectView(c, p).found);
}

// A depth view (Gaussian 1.5 mm) of `mesh` at X_SO, a wall 0.3 m behind it,
// a handrail bar (r 16 mm, 0.4 m) under it and a 6 cm box beside it, both
// touching it (1 mm overlap); labels: 0 part, 1 wall, 2 bar, 3 box
sim::DepthView ClutterView(sim::Renderer& renderer, const sim::TriangleMesh& mesh, const Eigen::Isometry3d& X_SO,
                           uint64_t seed) {
  sim::AddTouchingClutterScene(renderer, mesh, X_SO, 0.3, true);
  sim::DepthSensorParams dp;
  dp.noise_mm = 1.5;
  return sim::CaptureDepthViewLabelled(renderer, Eigen::Isometry3d::Identity(), dp, seed);
}

struct Score {
  double precision = 0.0, recall = 0.0;
};

Score Scored(const SegmentResult& r, const std::vector<int>& labels) {
  size_t in_view = 0, kept = 0;
  for (int l : labels) in_view += l == 0;
  for (int i : r.indices) kept += labels.at(i) == 0;
  return {r.indices.empty() ? 0.0 : double(kept) / double(r.indices.size()),
          in_view == 0 ? 0.0 : double(kept) / double(in_view)};
}

SegmentParams ParamsFor(const base::PointCloud& model, uint64_t seed) {
  SegmentParams p;
  p.model_extent_m = CloudExtent(model);
  p.model_diameter_m = Diameter(model);
  p.seed = seed;
  return p;
}

struct NamedShape {
  std::string name;
  sim::TriangleMesh mesh;
};

std::vector<NamedShape> ClutterShapes() {
  std::vector<NamedShape> out;
  out.push_back({"box", sim::MakeBox({0.12, 0.08, 0.05})});
  out.push_back({"cylinder", sim::MakeCylinder(0.035, 0.14, 48)});
  // a bumpy ellipsoid (smooth, organic)
  sim::TriangleMesh blob = sim::MakeIcosphere(1.0, 4);
  for (auto& v : blob.vertices) {
    const Eigen::Vector3d u = v.normalized();
    const double k = 1.0 + 0.12 * std::sin(3.0 * u.x() + 1.0) * std::sin(2.0 * u.y()) + 0.08 * std::cos(4.0 * u.z());
    v = Eigen::Vector3d(0.075 * u.x(), 0.055 * u.y(), 0.045 * u.z()) * k;
  }
  out.push_back({"ellipsoid", blob});
  return out;
}

// the part touching a handrail and a box: the extracted view is the part's
// (high recall and precision against the rendered labels), for shapes of
// different kinds (flat-faced, round, organic) and several poses; the
// cluster test alone (split_touching false) keeps the wrong thing
TEST(Segment, ThePartTouchingAHandrailAndABoxIsCutOutOfThem) {
  sim::Renderer renderer(512, 424);
  int good = 0, cases = 0, good_unsplit = 0;
  double seconds = 0.0, seconds_unsplit = 0.0;
  for (const auto& shape : ClutterShapes()) {
    const base::PointCloud model = sim::SampleSurface(shape.mesh, 20000, 7);
    std::mt19937_64 rng(11);
    std::vector<double> precision, recall;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Isometry3d X_SO = RandomObjectPose(rng);
      const sim::DepthView view = ClutterView(renderer, shape.mesh, X_SO, 100 + k);
      SegmentParams p = ParamsFor(model, 3);
      const auto t0 = std::chrono::steady_clock::now();
      const SegmentResult r = ExtractObjectView(view.cloud, p);
      seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const Score s = Scored(r, view.labels);
      precision.push_back(s.precision);
      recall.push_back(s.recall);
      EXPECT_GE(r.clusters_split, 1u) << shape.name << " pose " << k;
      EXPECT_GE(r.bars_removed, 1u) << shape.name << " pose " << k;
      p.split_touching = false;
      const auto t1 = std::chrono::steady_clock::now();
      const Score u = Scored(ExtractObjectView(view.cloud, p), view.labels);
      seconds_unsplit += std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
      std::printf("%s pose %d: precision %.3f recall %.3f (cluster test only: %.3f %.3f), bars %zu, pieces %zu\n",
                  shape.name.c_str(), k, s.precision, s.recall, u.precision, u.recall, r.bars_removed, r.pieces);
      ++cases;
      good += s.precision >= 0.9 && s.recall >= 0.8;
      good_unsplit += u.precision >= 0.9 && u.recall >= 0.8;
    }
    std::sort(precision.begin(), precision.end());
    std::sort(recall.begin(), recall.end());
    // the median pose of each shape
    EXPECT_GE(recall[1], 0.8) << shape.name;
    EXPECT_GE(precision[1], 0.9) << shape.name;
  }
  std::printf("%d of %d cases with precision >= 0.9 and recall >= 0.8 (cluster test only: %d); %.3f s per extract "
              "(cluster test only: %.3f s)\n",
              good, cases, good_unsplit, seconds / cases, seconds_unsplit / cases);
  EXPECT_GE(good, cases - 2);
  EXPECT_LE(good_unsplit, cases / 3);
}

TEST(Segment, TheSplitIsDeterministicForASeed) {
  sim::Renderer renderer(512, 424);
  const auto shapes = ClutterShapes();
  const base::PointCloud model = sim::SampleSurface(shapes[0].mesh, 20000, 7);
  std::mt19937_64 rng(4);
  const sim::DepthView view = ClutterView(renderer, shapes[0].mesh, RandomObjectPose(rng), 9);
  const SegmentParams p = ParamsFor(model, 5);
  const SegmentResult a = ExtractObjectView(view.cloud, p);
  const SegmentResult b = ExtractObjectView(view.cloud, p);
  EXPECT_EQ(a.indices, b.indices);
  EXPECT_EQ(a.bars_removed, b.bars_removed);
  EXPECT_EQ(a.pieces, b.pieces);
}

}  // namespace
}  // namespace graspsim
