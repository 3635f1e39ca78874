#include "sim/world_model.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "base/error.h"
#include "base/format.h"
#include "sim/collision_shapes.h"
#include "sim/mass_properties.h"

namespace graspsim::sim {

namespace {

// principal frame of an inertia about the COM (axes of O): X_OB with det +1
void PrincipalFrame(const Eigen::Vector3d& com_O, const Eigen::Matrix3d& inertia_O, double mass,
                    Eigen::Isometry3d& X_OB, Eigen::Vector3d& moments) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(inertia_O);
  Eigen::Matrix3d R = es.eigenvectors();
  if (R.determinant() < 0) R.col(2) = -R.col(2);
  X_OB = Eigen::Isometry3d::Identity();
  X_OB.linear() = R;
  X_OB.translation() = com_O;
  moments = es.eigenvalues().cwiseMax(1e-12 * std::max(mass, 1e-9));
}

}  // namespace

// one scene object: mesh (loaded once), its solid (or the scene's override) in the principal frame, convex parts
BodyModel CompileObject(const SceneObject& o, const CompileOptions& options, base::Diagnostics* diagnostics) {
  BodyModel b;
  b.name = o.name;
  b.mesh_path = o.mesh;
  b.friction = o.friction;
  b.X_WO = o.X_WO;
  b.mesh_O = LoadObjectMesh(o, diagnostics, &b.load);
  const std::string who = o.mesh + ": object '" + o.name + "'";
  const double density = o.density_kg_m3.value_or(1000.0);
  const bool overridden = o.mass_kg && o.center_of_mass_O && o.inertia_com_O;
  if (diagnostics && b.mesh_O.triangles.size() > 20000)
    diagnostics->Progress("compile", "object '" + o.name + "': " + std::to_string(b.mesh_O.triangles.size()) +
                                         " triangles: solid and collision shapes");
  const auto solid = SolidFromMesh(b.mesh_O, density);
  if (!solid && !overridden)
    throw base::InputError(o.mesh, "object '" + o.name +
                                       "': the mesh encloses no volume (flat or degenerate); give mass, center_of_mass "
                                       "and inertia in the scene");
  b.surrogate = solid ? solid->surrogate : "override";
  b.surrogate_note = solid ? solid->note : "";
  b.volume_m3 = solid ? solid->mass.volume_m3 : 0.0;
  if (!overridden && diagnostics && !b.surrogate_note.empty()) diagnostics->Warning(who + ": " + b.surrogate_note);
  b.mass_kg = o.mass_kg ? *o.mass_kg : solid->mass.mass_kg;
  const Eigen::Vector3d com_O = o.center_of_mass_O ? *o.center_of_mass_O : solid->mass.com_O;
  // inertia scales with the mass for a given shape
  const Eigen::Matrix3d inertia_O =
      o.inertia_com_O ? *o.inertia_com_O : Eigen::Matrix3d(solid->mass.inertia_com * (b.mass_kg / solid->mass.mass_kg));
  b.mass_overridden = o.mass_kg.has_value();
  b.center_of_mass_overridden = o.center_of_mass_O.has_value();
  b.inertia_overridden = o.inertia_com_O.has_value();
  PrincipalFrame(com_O, inertia_O, b.mass_kg, b.X_OB, b.inertia_B);
  // collision parts in B: the hull when convex, decomposition parts when concave; computed on the
  // closed solid (an open mesh's caps included), so voxel fills do not leak through holes
  const TriangleMesh& solid_O = solid ? solid->solid_mesh : b.mesh_O;
  const TriangleMesh mesh_B = TransformMesh(solid_O, b.X_OB.inverse());
  const double volume = b.volume_m3 > 0 ? b.volume_m3 : ConvexHullVolume(mesh_B.vertices);
  ConvexDecomposition dec = DecomposeConvex(mesh_B, volume, o.decomposition, options.cache_dir, diagnostics);
  b.hull_volume_ratio = dec.hull_volume_ratio;
  b.convex = dec.convex;
  b.parts_B = std::move(dec.parts);
  dec.parts.clear();
  b.decomposition = dec.method;
  b.collision = std::move(dec);
  if (!b.convex && b.decomposition.rfind("hull", 0) == 0 && o.decomposition.method != "hull" && diagnostics) {
    diagnostics->Warning(who + " is concave (hull/solid volume " + base::FormatG(b.hull_volume_ratio, 4) +
                         ") but the decomposition found no parts; simulated with its convex hull");
  }
  return b;
}

double FrictionModel::Combine(double a, double b) {
  // btManifoldResult::calculateCombinedFriction
  constexpr double kMaxFriction = 10.0;
  return std::clamp(a * b, -kMaxFriction, kMaxFriction);
}

TriangleMesh LoadObjectMesh(const SceneObject& o, base::Diagnostics* diagnostics, MeshLoadReport* report) {
  MeshLoadOptions lo;
  lo.scale = o.scale;
  lo.diagnostics = diagnostics;
  lo.report = report;
  lo.check_scale = true;
  lo.origin = o.origin;
  return LoadMesh(o.mesh, lo);
}

double PlannerFriction(const Scene& scene) {
  if (scene.planner.friction) return *scene.planner.friction;
  return FrictionModel{scene.hand_friction}.HandContact(scene.target().friction);
}

CompileCounters GetCompileCounters() {
  return {MeshLoadCount(), DecomposeConvexCount(), DecompositionCacheHits(), DecompositionsComputed()};
}

TriangleMesh ObstacleMesh(const SceneObstacle& o, base::Diagnostics* diagnostics) {
  switch (o.kind) {
    case SceneObstacle::kBox:
      return MakeBox(o.box_size);
    case SceneObstacle::kCylinder:
      return MakeCylinder(o.radius_m, o.length_m, 48);
    case SceneObstacle::kMesh: {
      MeshLoadOptions lo;
      lo.scale = o.scale;
      lo.diagnostics = diagnostics;
      return LoadMesh(o.mesh, lo);
    }
  }
  return {};
}

std::shared_ptr<const WorldModel> WorldModel::Compile(const Scene& scene, base::Diagnostics* diagnostics,
                                                      const CompileOptions& options) {
  return Compile(scene, HandModel::Load(scene.hand_urdf), diagnostics, options);
}

std::shared_ptr<const WorldModel> WorldModel::Compile(const Scene& scene, const HandModel& hand,
                                                      base::Diagnostics* diagnostics, const CompileOptions& options) {
  // the hand first: a URDF that cannot run trials fails before any mesh is read
  if (!hand.has_hand_description()) {
    throw base::InputError(hand.urdf().source, "the URDF has no <graspsim> hand description (urdf/README.md)");
  }
  if (diagnostics)
    for (const auto& w : hand.warnings()) diagnostics->Warning(w);
  std::shared_ptr<WorldModel> w(new WorldModel());
  w->scene_ = scene;
  w->hand_ = hand;
  w->friction_.hand = scene.hand_friction;
  w->hand_hulls_ = LoadHandMeshHulls(hand);
  for (const auto& o : scene.objects) w->objects_.push_back(CompileObject(o, options, diagnostics));
  for (const auto& o : scene.obstacles) {
    ObstacleModel m;
    m.spec = o;
    m.mesh = ObstacleMesh(o, diagnostics);
    if (o.kind == SceneObstacle::kMesh) {
      const auto solid = SolidFromMesh(m.mesh, 1.0);
      const TriangleMesh& solid_mesh = solid ? solid->solid_mesh : m.mesh;
      const double volume = solid ? solid->mass.volume_m3 : ConvexHullVolume(m.mesh.vertices);
      m.collision = DecomposeConvex(solid_mesh, volume, o.decomposition, options.cache_dir, diagnostics);
      m.parts = std::move(m.collision.parts);
      m.collision.parts.clear();
    }
    w->obstacles_.push_back(std::move(m));
  }
  w->planner_friction_ = PlannerFriction(scene);
  return w;
}

std::shared_ptr<const WorldModel> WorldModel::WithTargetScaled(double mass_scale, double friction_scale) const {
  if (!std::isfinite(mass_scale) || !(mass_scale > 0.0))
    throw base::InputError("WorldModel::WithTargetScaled",
                           "mass scale must be positive and finite, got " + base::FormatG(mass_scale, 4));
  if (!std::isfinite(friction_scale) || friction_scale < 0.0)
    throw base::InputError("WorldModel::WithTargetScaled",
                           "friction scale must be >= 0 and finite, got " + base::FormatG(friction_scale, 4));
  std::shared_ptr<WorldModel> w(new WorldModel(*this));
  BodyModel& b = w->objects_.at(scene_.target_index);
  b.mass_kg *= mass_scale;
  b.inertia_B *= mass_scale;  // same shape and mass distribution: the moments scale with the mass
  b.friction *= friction_scale;
  if (!scene_.planner.friction) w->planner_friction_ = w->friction_.HandContact(b.friction);
  return w;
}

std::shared_ptr<const WorldModel> WorldModel::WithWorld(const WorldParams& world) const {
  if (!(world.time_step_s > 0.0) || !(world.time_step_s <= kMaxTimeStepS))
    throw base::InputError("WorldModel::WithWorld", "time step must lie in (0, " + base::FormatG(kMaxTimeStepS) +
                                                        "] s, got " + base::FormatG(world.time_step_s, 4));
  if (world.solver_iterations < 1 || world.solver_iterations > kMaxSolverIterations)
    throw base::InputError("WorldModel::WithWorld", "solver iterations must lie in [1, " +
                                                        std::to_string(kMaxSolverIterations) + "], got " +
                                                        std::to_string(world.solver_iterations));
  if (!world.gravity.allFinite()) throw base::InputError("WorldModel::WithWorld", "gravity must be finite");
  std::shared_ptr<WorldModel> w(new WorldModel(*this));
  w->scene_.world = world;
  return w;
}

}  // namespace graspsim::sim
