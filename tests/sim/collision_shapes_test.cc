// Object collision geometry: one hull for a convex mesh; V-HACD (default) or HACD parts for a concave
// one, with quality figures that say how well the parts follow the mesh; a Bullet contact in the inner
// corner of an L lands on the mesh, not on a hull that bridges the notch. And the hand as a trial's
// Bullet world holds it: one multibody per branch of a kinematic palm.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "base/diagnostics.h"
#include "base/error.h"
#include "sim/bullet_hand.h"
#include "sim/bullet_internal.h"
#include "sim/collision_shapes.h"
#include "sim/mesh.h"

namespace graspsim::sim {
namespace {

// An L in the xy plane, 20 mm thick: arms 80 mm long and 20 mm wide along +x and +y from the origin.
constexpr double kArm = 0.08, kWidth = 0.02, kThick = 0.02;
TriangleMesh MakeL(int segments = 4, int rows = 2) {
  const std::vector<Eigen::Vector2d> outline = {{0, 0},           {kArm, 0},      {kArm, kWidth},
                                                {kWidth, kWidth}, {kWidth, kArm}, {0, kArm}};
  return MakeExtrusion(outline, Eigen::Vector2d(kWidth / 2, kWidth / 2), kThick, segments, rows);
}
double LVolume() { return (kArm * kWidth + (kArm - kWidth) * kWidth) * kThick; }

double PointTriangleDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                             const Eigen::Vector3d& c) {
  // brute force: projection inside the triangle, else the nearest edge
  const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
  const Eigen::Vector3d q = p - n.dot(p - a) * n;
  const bool inside =
      n.dot((b - a).cross(q - a)) >= 0 && n.dot((c - b).cross(q - b)) >= 0 && n.dot((a - c).cross(q - c)) >= 0;
  if (inside) return (p - q).norm();
  auto seg = [&](const Eigen::Vector3d& u, const Eigen::Vector3d& v) {
    const double t = std::clamp((p - u).dot(v - u) / (v - u).squaredNorm(), 0.0, 1.0);
    return (u + t * (v - u) - p).norm();
  };
  return std::min({seg(a, b), seg(b, c), seg(c, a)});
}
double DistanceToMesh(const TriangleMesh& m, const Eigen::Vector3d& p) {
  double best = 1e9;
  for (const auto& t : m.triangles)
    best = std::min(best, PointTriangleDistance(p, m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]]));
  return best;
}

TEST(CollisionShapes, ConvexMeshIsOneHull) {
  const TriangleMesh box = MakeBox(Eigen::Vector3d(0.06, 0.04, 0.02));
  EXPECT_NEAR(ConvexHullVolume(box.vertices), 0.06 * 0.04 * 0.02, 1e-12);
  const ConvexDecomposition d = DecomposeConvex(box, ComputeMassProperties(box, 1000)->volume_m3);
  EXPECT_TRUE(d.convex);
  EXPECT_EQ(d.method, "hull");
  EXPECT_FALSE(d.from_cache);
  ASSERT_EQ(d.parts.size(), 1u);
  EXPECT_NEAR(d.hull_volume_ratio, 1.0, 1e-9);
  EXPECT_NEAR(d.parts_volume_ratio, 1.0, 1e-9);
  // the hull is the box: both distances vanish (up to rounding)
  EXPECT_LT(d.max_mesh_to_hulls_m, 1e-9);
  EXPECT_LT(d.max_hulls_to_mesh_m, 1e-9);
}

TEST(CollisionShapes, ExtrusionIsClosedWithTheExpectedVolume) {
  const TriangleMesh l = MakeL();
  EXPECT_TRUE(CheckMesh(l).closed);
  EXPECT_TRUE(CheckMesh(l).consistently_oriented);
  const auto mp = ComputeMassProperties(l, 1000);
  ASSERT_TRUE(mp);
  EXPECT_FALSE(mp->inward_oriented);
  EXPECT_NEAR(mp->volume_m3, LVolume(), 1e-12);
  EXPECT_EQ(l.triangles.size(), 2u * 6 * 4 * (2 + 1));
}

TEST(CollisionShapes, SignedDistanceToPartsIsExactOutsideAndNegativeInside) {
  const TriangleMesh box = MakeBox(Eigen::Vector3d(0.02, 0.02, 0.02));  // [-1 cm, 1 cm]^3
  const std::vector<std::vector<Eigen::Vector3d>> parts = {box.vertices};
  EXPECT_NEAR(SignedDistanceToParts(parts, Eigen::Vector3d(0.03, 0, 0)), 0.02, 1e-12);                    // a face
  EXPECT_NEAR(SignedDistanceToParts(parts, Eigen::Vector3d(0.02, 0.02, 0)), std::sqrt(2) * 0.01, 1e-12);  // an edge
  EXPECT_NEAR(SignedDistanceToParts(parts, Eigen::Vector3d(0.02, 0.02, 0.02)), std::sqrt(3) * 0.01, 1e-12);
  EXPECT_NEAR(SignedDistanceToParts(parts, Eigen::Vector3d(0.005, 0, 0)), -0.005, 1e-12);
}

// The figures of the L: tolerances are stated against the L's 80 mm size and 20 mm arm width.
TEST(CollisionShapes, ConcaveLShapeWithVhacdFollowsTheMesh) {
  const TriangleMesh l = MakeL();
  const ConvexDecomposition d = DecomposeConvex(l, LVolume());
  EXPECT_FALSE(d.convex);
  EXPECT_EQ(d.method, "vhacd");
  EXPECT_GT(d.hull_volume_ratio, 1.6);  // hull of the L polygon: 46 cm² against 28 cm²
  EXPECT_LT(d.hull_volume_ratio, 1.7);
  ASSERT_GE(d.parts.size(), 2u);
  EXPECT_GT(d.parts_volume_ratio, 0.9);
  EXPECT_LT(d.parts_volume_ratio, 1.15);  // much tighter than the single hull's 1.64
  // the parts miss at most 2 mm of the mesh (2.5 % of the size; V-HACD's voxels are ~1.7 mm here)
  EXPECT_LT(d.max_mesh_to_hulls_m, 0.002);
  // and bridge no gap: a hull's outer surface is within 2 mm of the mesh (the single hull: 30 mm)
  EXPECT_LT(d.max_hulls_to_mesh_m, 0.002);

  // an independent sample of the surface lies within the reported distance (+0.5 mm: another sample)
  const base::PointCloud samples = SampleSurface(l, 4000, 11);
  for (size_t i = 0; i < samples.size(); ++i) {
    const Eigen::Vector3d p = samples.points[i].cast<double>();
    ASSERT_LE(SignedDistanceToParts(d.parts, p), d.max_mesh_to_hulls_m + 0.0005) << p.transpose();
  }
  for (const auto& v : l.vertices) ASSERT_LE(SignedDistanceToParts(d.parts, v), d.max_mesh_to_hulls_m + 1e-12);

  // the middle of the notch (centroid of the triangle the hull bridges) is 20 mm from the mesh:
  // outside every part by at least 15 mm, while the single hull contains it
  const Eigen::Vector3d notch((kArm + 2 * kWidth) / 3, (kArm + 2 * kWidth) / 3, 0);
  EXPECT_NEAR(DistanceToMesh(l, notch), 0.02, 1e-9);
  EXPECT_GT(SignedDistanceToParts(d.parts, notch), 0.015);
  EXPECT_LT(SignedDistanceToParts({l.vertices}, notch), 0.0);
}

TEST(CollisionShapes, SingleHullOfTheLReportsTheBridge) {
  const TriangleMesh l = MakeL();
  DecompositionParams p;
  p.method = "hull";
  const ConvexDecomposition d = DecomposeConvex(l, LVolume(), p);
  EXPECT_EQ(d.method, "hull");
  ASSERT_EQ(d.parts.size(), 1u);
  EXPECT_FALSE(d.convex);
  EXPECT_NEAR(d.parts_volume_ratio, d.hull_volume_ratio, 1e-9);
  EXPECT_LT(d.max_mesh_to_hulls_m, 1e-9);  // the hull covers the mesh
  // the bridging face's midpoint (50, 50) mm is 30 mm from both inner faces, the farthest a point of
  // the hull's outer surface gets from the mesh; the samples come within 2 mm of it
  EXPECT_GT(d.max_hulls_to_mesh_m, 0.028);
  EXPECT_LT(d.max_hulls_to_mesh_m, 0.030 + 1e-9);
}

TEST(CollisionShapes, ConcaveLShapeWithHacd) {
  const TriangleMesh l = MakeL();
  DecompositionParams p;
  p.method = "hacd";
  const ConvexDecomposition d = DecomposeConvex(l, LVolume(), p);
  EXPECT_EQ(d.method, "hacd");
  ASSERT_GE(d.parts.size(), 2u);
  EXPECT_GT(d.parts_volume_ratio, 0.9);
  EXPECT_LT(d.parts_volume_ratio, 1.3);
}

// HACD's time grows faster than its triangles: beyond kMaxHacdTriangles it is refused before it
// starts (one line naming the option and what to do), and at the cap it is taken
TEST(CollisionShapes, HacdBeyondItsTriangleBudgetIsRefusedAtOnce) {
  const TriangleMesh big = MakeIcosphere(0.05, 6);  // 81920 triangles
  ASSERT_GT(big.triangles.size(), static_cast<size_t>(kMaxHacdTriangles));
  DecompositionParams p;
  p.method = "hacd";
  try {
    DecomposeConvex(big, 4.0 / 3.0 * M_PI * 0.05 * 0.05 * 0.05, p);
    ADD_FAILURE() << "hacd ran on " << big.triangles.size() << " triangles";
  } catch (const base::InputError& e) {
    EXPECT_EQ(e.source(), "decomposition.method");
    EXPECT_NE(std::string(e.problem()).find("hacd on a mesh of 81920 triangles, more than 20000"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.problem()).find("use vhacd, or decimate the mesh"), std::string::npos) << e.what();
  }
}

TEST(CollisionShapes, VhacdIsDeterministic) {
  const TriangleMesh l = MakeL(6, 3);
  DecompositionParams p;
  p.method = "vhacd";
  const ConvexDecomposition a = DecomposeConvex(l, LVolume(), p);
  const ConvexDecomposition b = DecomposeConvex(l, LVolume(), p);
  ASSERT_EQ(a.parts.size(), b.parts.size());
  for (size_t i = 0; i < a.parts.size(); ++i) EXPECT_TRUE(a.parts[i] == b.parts[i]) << "part " << i;  // bit-identical
  EXPECT_EQ(a.max_mesh_to_hulls_m, b.max_mesh_to_hulls_m);
  EXPECT_EQ(a.max_hulls_to_mesh_m, b.max_hulls_to_mesh_m);
}

TEST(CollisionShapes, ProgressIsReported) {
  std::vector<std::string> lines;
  base::Diagnostics diag([&](base::Diagnostics::Kind k, const std::string& line) {
    if (k == base::Diagnostics::Kind::kProgress) lines.push_back(line);
  });
  const ConvexDecomposition d = DecomposeConvex(MakeL(), LVolume(), {}, "", &diag);
  ASSERT_GE(lines.size(), 2u);  // the start and the measurement of the figures, at least
  EXPECT_NE(lines.front().find("decompose"), std::string::npos);
  EXPECT_NE(lines.front().find("vhacd"), std::string::npos);
  EXPECT_NE(lines.back().find("measuring"), std::string::npos);
  // throttled: besides those two, at most one line per 0.5 s of the call (V-HACD reports far more often)
  EXPECT_LE(lines.size(), 3u + static_cast<size_t>(d.seconds / 0.5));
  EXPECT_TRUE(diag.warnings().empty());
}

TEST(CollisionShapes, ParamsKeyAndChecks) {
  DecompositionParams a, b;
  EXPECT_EQ(ParamsKey(a), ParamsKey(b));
  b.max_parts = 8;
  EXPECT_NE(ParamsKey(a), ParamsKey(b));
  b = a;
  b.convex_ratio = std::nextafter(1.02, 2.0);  // the next double: still a different key
  EXPECT_NE(ParamsKey(a), ParamsKey(b));
  EXPECT_NO_THROW(CheckDecompositionParams(a, "scene.yaml"));
  auto bad = [](auto edit) {
    DecompositionParams p;
    edit(p);
    return p;
  };
  const std::vector<DecompositionParams> invalid = {
      bad([](DecompositionParams& p) { p.method = "fast"; }),
      bad([](DecompositionParams& p) { p.fill = "solid"; }),
      bad([](DecompositionParams& p) { p.convex_ratio = 0.9; }),
      bad([](DecompositionParams& p) { p.convex_ratio = std::nan(""); }),
      bad([](DecompositionParams& p) { p.max_parts = 0; }),
      bad([](DecompositionParams& p) { p.resolution = 100; }),
      bad([](DecompositionParams& p) { p.resolution = kMaxVhacdResolution + 1; }),  // (memory: ~80 B per voxel)
      bad([](DecompositionParams& p) { p.max_error_percent = 0.0; }),
      bad([](DecompositionParams& p) { p.max_vertices_per_part = 3; }),
      bad([](DecompositionParams& p) { p.min_clusters = 0; }),
      bad([](DecompositionParams& p) { p.concavity = -1; }),
  };
  for (const auto& p : invalid) {
    try {
      CheckDecompositionParams(p, "scene.yaml");
      ADD_FAILURE() << "accepted " << ParamsKey(p);
    } catch (const base::InputError& e) {
      EXPECT_EQ(e.source(), "scene.yaml");
      EXPECT_EQ(std::string(e.problem()).rfind("decomposition.", 0), 0u) << e.what();
    }
  }
  EXPECT_THROW(DecomposeConvex(MakeL(), LVolume(), invalid[0]), base::InputError);
}

// Contacts of a 4 mm sphere pushed 0.5 mm into both inner faces of the L's corner, against the parts
// as the trial builds them (hulls with a 1 mm margin in a compound): deepest penetration and the
// largest distance of a contact point on the L from the mesh surface.
struct CornerContact {
  int points = 0;
  double deepest_m = 0.0;
  double farthest_from_mesh_m = 0.0;
};
CornerContact PushSphereIntoCorner(const TriangleMesh& l, const std::vector<std::vector<Eigen::Vector3d>>& parts) {
  constexpr double kRadius = 0.004, kPush = 0.0005, kMargin = 0.001;
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher(&config);
  btDbvtBroadphase broadphase;
  btCollisionWorld world(&dispatcher, &broadphase, &config);
  std::vector<std::unique_ptr<btConvexHullShape>> hulls;
  btCompoundShape compound(false, static_cast<int>(parts.size()));
  for (const auto& part : parts) {
    hulls.push_back(MakeHullShape(part, kMargin));
    compound.addChildShape(btTransform::getIdentity(), hulls.back().get());
  }
  btCollisionObject body;
  body.setCollisionShape(&compound);
  btSphereShape sphere_shape(kRadius);
  btCollisionObject sphere;
  sphere.setCollisionShape(&sphere_shape);
  btTransform X = btTransform::getIdentity();
  X.setOrigin(btVector3(kWidth + kRadius - kPush, kWidth + kRadius - kPush, 0));
  sphere.setWorldTransform(X);
  world.addCollisionObject(&body);
  world.addCollisionObject(&sphere);

  struct Callback : btCollisionWorld::ContactResultCallback {
    const TriangleMesh* mesh;
    const btCollisionObject* body;
    CornerContact out;
    btScalar addSingleResult(btManifoldPoint& cp, const btCollisionObjectWrapper* a, int, int,
                             const btCollisionObjectWrapper*, int, int) override {
      const btVector3 on_body = a->getCollisionObject() == body ? cp.getPositionWorldOnA() : cp.getPositionWorldOnB();
      ++out.points;
      out.deepest_m = std::max(out.deepest_m, -static_cast<double>(cp.getDistance()));
      out.farthest_from_mesh_m = std::max(out.farthest_from_mesh_m, DistanceToMesh(*mesh, ToEigen(on_body)));
      return 0;
    }
  } cb;
  cb.mesh = &l;
  cb.body = &body;
  world.contactPairTest(&body, &sphere, cb);
  world.removeCollisionObject(&sphere);
  world.removeCollisionObject(&body);
  return cb.out;
}

TEST(CollisionShapes, ContactInTheInnerCornerIsOnTheMesh) {
  const TriangleMesh l = MakeL();
  const ConvexDecomposition d = DecomposeConvex(l, LVolume());
  ASSERT_EQ(d.method, "vhacd");
  const CornerContact c = PushSphereIntoCorner(l, d.parts);
  ASSERT_GT(c.points, 0);
  // 0.5 mm into the mesh + 1 mm hull margin; within 3 mm of the mesh (of the 4 mm sphere's size)
  EXPECT_LT(c.deepest_m, 0.003);
  EXPECT_LT(c.farthest_from_mesh_m, 0.003);

  // the single hull bridges the notch: the sphere is deep inside it (the nearest hull faces are the
  // 20 mm slab's top and bottom, 10 mm away), so Bullet pushes it out by over 10 mm
  const CornerContact h = PushSphereIntoCorner(l, {l.vertices});
  ASSERT_GT(h.points, 0);
  EXPECT_GT(h.deepest_m, 0.01);
}

// The hand as Bullet builds it for a trial (BuildBulletHand, split): one multibody for the palm and
// one per branch of it, every base kinematic (with the palm's collider, or without one), the digits'
// coordinates all there, and each body where the one-multibody reference puts it at a bent pose.
TEST(SplitHand, OneMultibodyPerBranchOnKinematicBasesWithOrWithoutThePalmsCollider) {
  const std::string nuaa = std::string(GRASPSIM_SOURCE_DIR) + "/urdf/nuaa_hand.urdf";
  std::string text;
  {
    std::ifstream in(nuaa);
    std::stringstream ss;
    ss << in.rdbuf();
    text = ss.str();
  }
  const auto palm = text.find("<link name=\"palm\">");
  while (true) {
    const auto c = text.find("<collision>", palm);
    if (c > text.find("</link>", palm)) break;
    text.erase(c, text.find("</collision>", c) + std::string("</collision>").size() - c);
  }
  // (the NUAA hand has primitive shapes only: the copy needs no meshes beside it)
  const std::string bare =
      (std::filesystem::temp_directory_path() / ("graspsim-split-" + std::to_string(::getpid()) + ".urdf")).string();
  std::ofstream(bare) << text;
  for (const std::string& urdf : {nuaa, bare}) {
    const HandModel hand = HandModel::Load(urdf);
    int branches = 0, moving = 0;
    for (size_t b = 1; b < hand.bodies().size(); ++b) {
      branches += hand.bodies()[b].parent_body == 0;
      moving += hand.urdf().joints[hand.bodies()[b].urdf_joint].Moves();
    }
    EXPECT_EQ(branches, 5) << urdf;
    const auto split =
        BuildBulletHand(hand, LoadHandMeshHulls(hand), Eigen::Isometry3d::Identity(), nullptr, 0.001, 0.5, true);
    ASSERT_EQ(split->mbs.size(), 1u + branches) << urdf;
    int dofs = 0;
    for (const auto& mb : split->mbs) {
      EXPECT_TRUE(mb->isBaseKinematic()) << urdf;
      dofs += mb->getNumDofs();
    }
    EXPECT_EQ(split->mbs[0]->getNumLinks(), 0);  // the palm alone
    EXPECT_EQ(dofs, moving) << urdf;
    const auto one =
        BuildBulletHand(hand, LoadHandMeshHulls(hand), Eigen::Isometry3d::Identity(), nullptr, 0.001, 0.5, false);
    ASSERT_EQ(one->mbs.size(), 1u);
    EXPECT_EQ(one->mbs[0]->getNumDofs(), moving);
    // (the reference path's palm is kinematic only through a collider; without one it floats)
    EXPECT_EQ(one->mbs[0]->isBaseKinematic(), !hand.urdf().links[0].collisions.empty()) << urdf;
    for (int i = 0; i < one->num_links(); ++i) {
      if (one->dof_count(i) == 0) continue;
      one->SetJointPos(i, 0.3 + 0.01 * i);
      split->SetJointPos(i, 0.3 + 0.01 * i);
    }
    btAlignedObjectArray<btQuaternion> sq;
    btAlignedObjectArray<btVector3> sm;
    for (auto& mb : one->mbs) mb->forwardKinematics(sq, sm);
    for (auto& mb : split->mbs) mb->forwardKinematics(sq, sm);
    for (size_t b = 0; b < hand.bodies().size(); ++b) {
      const Eigen::Isometry3d X1 = one->BodyPose(static_cast<int>(b)), X2 = split->BodyPose(static_cast<int>(b));
      EXPECT_LT((X1.translation() - X2.translation()).norm(), 1e-12) << urdf << " body " << b;
      EXPECT_LT((X1.linear() - X2.linear()).norm(), 1e-12) << urdf << " body " << b;
    }
  }
  std::filesystem::remove(bare);
}

}  // namespace
}  // namespace graspsim::sim
