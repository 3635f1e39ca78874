#include "sim/world_model.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cstdio>

#include "base/error.h"
#include "sim/collision_shapes.h"

namespace graspsim::sim {

namespace {

// principal frame of a mesh's inertia: X_OB with det +1
void PrincipalFrameOfMesh(const MassProperties& mp, double mass, double volume_mass_ratio, Eigen::Isometry3d& X_OB,
                          Eigen::Vector3d& moments) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(mp.inertia_com * volume_mass_ratio);
  Eigen::Matrix3d R = es.eigenvectors();
  if (R.determinant() < 0) R.col(2) = -R.col(2);
  X_OB = Eigen::Isometry3d::Identity();
  X_OB.linear() = R;
  X_OB.translation() = mp.com_O;
  moments = es.eigenvalues().cwiseMax(1e-12 * std::max(mass, 1e-9));
}

std::string Fmt(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.4g", v);
  return buf;
}

// one scene object: mesh (loaded once), mass properties in its principal frame, convex parts
BodyModel CompileBody(const SceneObject& o, Diagnostics* diagnostics) {
  BodyModel b;
  b.name = o.name;
  b.mesh_path = o.mesh;
  b.friction = o.friction;
  b.X_WO = o.X_WO;
  b.mesh_O = LoadObjectMesh(o, diagnostics);
  const double density = o.density_kg_m3.value_or(1000.0);
  const auto mp = ComputeMassProperties(b.mesh_O, density);
  if (!mp)
    throw InputError(o.mesh, "object '" + o.name +
                                 "': mesh is not closed and consistently oriented (no volume for mass properties)");
  if (!(mp->volume_m3 > 0.0)) throw InputError(o.mesh, "object '" + o.name + "': mesh has zero volume");
  b.mass_kg = o.mass_kg ? *o.mass_kg : mp->mass_kg;
  const double ratio = b.mass_kg / mp->mass_kg;  // inertia scales with the mass for a given shape
  PrincipalFrameOfMesh(*mp, b.mass_kg, ratio, b.X_OB, b.inertia_B);
  // collision parts in B: the hull when convex, HACD parts when concave
  const TriangleMesh mesh_B = TransformMesh(b.mesh_O, b.X_OB.inverse());
  const ConvexDecomposition dec = DecomposeConvex(mesh_B, mp->volume_m3);
  b.hull_volume_ratio = dec.hull_volume_ratio;
  b.convex = dec.convex;
  b.parts_B = dec.parts;
  b.decomposition = dec.method;
  if (!b.convex && dec.method != "hacd" && diagnostics) {
    diagnostics->Warning(o.mesh + ": object '" + o.name + "' is concave (hull/mesh volume " + Fmt(b.hull_volume_ratio) +
                         "); simulated with its convex hull");
  }
  return b;
}

}  // namespace

double FrictionModel::Combine(double a, double b) {
  // btManifoldResult::calculateCombinedFriction
  constexpr double kMaxFriction = 10.0;
  return std::clamp(a * b, -kMaxFriction, kMaxFriction);
}

TriangleMesh LoadObjectMesh(const SceneObject& o, Diagnostics* diagnostics) {
  MeshLoadOptions lo;
  lo.scale = o.scale;
  lo.allow_degenerate = true;
  lo.diagnostics = diagnostics;
  return LoadMesh(o.mesh, lo);
}

double PlannerFriction(const Scene& scene) {
  if (scene.planner.friction) return *scene.planner.friction;
  return FrictionModel{scene.hand_friction}.HandContact(scene.target().friction);
}

CompileCounters GetCompileCounters() { return {MeshLoadCount(), DecomposeConvexCount()}; }

TriangleMesh ObstacleMesh(const SceneObstacle& o, Diagnostics* diagnostics) {
  switch (o.kind) {
    case SceneObstacle::kBox:
      return MakeBox(o.box_size);
    case SceneObstacle::kCylinder:
      return MakeCylinder(o.radius_m, o.length_m, 48);
    case SceneObstacle::kMesh: {
      MeshLoadOptions lo;
      lo.scale = o.scale;
      lo.allow_degenerate = true;
      lo.diagnostics = diagnostics;
      return LoadMesh(o.mesh, lo);
    }
  }
  return {};
}

std::shared_ptr<const WorldModel> WorldModel::Compile(const Scene& scene, Diagnostics* diagnostics) {
  return Compile(scene, HandModel::Load(scene.hand_urdf), diagnostics);
}

std::shared_ptr<const WorldModel> WorldModel::Compile(const Scene& scene, const HandModel& hand,
                                                      Diagnostics* diagnostics) {
  // the hand first: a URDF that cannot run trials fails before any mesh is read
  if (!hand.has_hand_description()) {
    throw InputError(hand.urdf().source, "the URDF has no <graspsim> hand description (urdf/README.md)");
  }
  if (diagnostics)
    for (const auto& w : hand.warnings()) diagnostics->Warning(w);
  std::shared_ptr<WorldModel> w(new WorldModel());
  w->scene_ = scene;
  w->hand_ = hand;
  w->friction_.hand = scene.hand_friction;
  w->hand_hulls_ = LoadHandMeshHulls(hand);
  for (const auto& o : scene.objects) w->objects_.push_back(CompileBody(o, diagnostics));
  for (const auto& o : scene.obstacles) {
    ObstacleModel m;
    m.spec = o;
    m.mesh = ObstacleMesh(o, diagnostics);
    if (o.kind == SceneObstacle::kMesh) m.hull_points = m.mesh.vertices;
    w->obstacles_.push_back(std::move(m));
  }
  w->planner_friction_ = PlannerFriction(scene);
  return w;
}

}  // namespace graspsim::sim
