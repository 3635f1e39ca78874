#pragma once
/// The compiled world model (the constant half of the MuJoCo mjModel/mjData
/// split): one scene file plus one hand, turned once per process into
/// immutable data that the renderer, the virtual sensors and every trial read
/// and never change. It owns the meshes (scaled, frame O of each object),
/// mass properties, collision shapes (convex hulls and any convex
/// decomposition), the obstacles' geometry, the hand and the contact
/// parameters. A trial takes a `const WorldModel&`, one grasp and its
/// parameters, and owns only its own Bullet world.
///
/// Frames: W world, O an object's mesh frame, B an object's principal
/// centre-of-mass frame (what Bullet simulates), H palm, G grasp frame.
#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

#include "base/diagnostics.h"
#include "sim/bullet_hand.h"
#include "sim/collision_shapes.h"
#include "sim/mesh.h"
#include "sim/scene.h"

namespace graspsim::sim {

/// How a contact's friction coefficient follows from its two bodies, stated
/// once. Every body carries a coefficient: each hand link the scene's
/// `hand.friction` (default 1.0), each object its `objects[].friction`
/// (default 0.5), each obstacle its `obstacles[].friction` (default 0.5).
/// Bullet gives a contact the product of its two bodies' coefficients,
/// clamped to [-10, 10] (btManifoldResult::calculateCombinedFriction, stored as
/// btManifoldPoint::m_combinedFriction); Combine is exactly that. So with the
/// default hand a finger on an object with `friction: 0.6` has mu = 0.6. The
/// planner's friction cone uses the hand-on-target mu unless the scene gives
/// `planner.friction` (WorldModel::planner_friction).
struct FrictionModel {
  double hand = 1.0;  ///< coefficient of every hand link (scene hand.friction)
  /// mu of a contact between bodies with coefficients a and b: a * b clamped to [-10, 10], as Bullet
  static double Combine(double a, double b);
  /// mu between a hand link and a body of coefficient `body`
  double HandContact(double body) const { return Combine(hand, body); }
};

/// A dynamic body compiled once from a scene object: mesh, convex parts and
/// mass properties.
struct BodyModel {
  std::string name;
  std::string mesh_path;
  TriangleMesh mesh_O;  ///< scaled mesh, frame O
  MeshLoadReport load;  ///< what loading did (welded vertices, dropped triangles)
  /// the solid physics uses (sim/mass_properties.h): "none" (the mesh is
  /// closed), "reoriented", "capped", "hull", or "override" (the scene gives
  /// mass, center_of_mass and inertia of a mesh with no volume)
  std::string surrogate = "none";
  std::string surrogate_note;  ///< the warning that says which surrogate and its volume
  double volume_m3 = 0.0;      ///< of the solid (0 for "override")
  double mass_kg = 0.0;
  bool mass_overridden = false, center_of_mass_overridden = false, inertia_overridden = false;  ///< given by the scene
  Eigen::Isometry3d X_OB = Eigen::Isometry3d::Identity();  ///< principal COM frame in O
  Eigen::Vector3d inertia_B = Eigen::Vector3d::Zero();     ///< principal moments, kg·m²
  /// convex parts (points in B): one hull for a convex mesh, several for a concave one
  std::vector<std::vector<Eigen::Vector3d>> parts_B;
  bool convex = true;              ///< hull volume within the decomposition's convex_ratio of the solid's volume
  double hull_volume_ratio = 1.0;  ///< hull volume / solid volume
  std::string decomposition;       ///< the method used: "hull", "vhacd", "hacd", or "hull (no parts from ...)"
  /// the decomposition's quality figures, timing and cache use (parts empty: they are parts_B)
  ConvexDecomposition collision;
  double friction = 0.5;                                   ///< the body's own coefficient (FrictionModel combines)
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();  ///< initial pose from the scene
};

/// A static obstacle compiled once (frame of the obstacle).
struct ObstacleModel {
  SceneObstacle spec;
  TriangleMesh mesh;  ///< for drawing and sensing (boxes and cylinders tessellated)
  /// mesh obstacles only: convex parts (points in the obstacle frame), one hull
  /// when convex, a decomposition when concave (a rack, a hatch frame)
  std::vector<std::vector<Eigen::Vector3d>> parts;
  ConvexDecomposition collision;  ///< mesh obstacles: figures of the decomposition
};

/// Mesh of an obstacle in its own frame (boxes and cylinders tessellated, mesh
/// obstacles loaded with their scale). WorldModel::Compile calls it once per obstacle.
TriangleMesh ObstacleMesh(const SceneObstacle& obstacle, base::Diagnostics* diagnostics = nullptr);

/// Counters of the expensive compile steps, process-wide (for tests and
/// progress): a model compiled once must not redo them per trial or render.
struct CompileCounters {
  long mesh_loads = 0;                ///< LoadMesh calls
  long decompositions = 0;            ///< DecomposeConvex calls
  long decomposition_cache_hits = 0;  ///< of those, answered from the cache
  long decompositions_computed = 0;   ///< of those, computed
};
CompileCounters GetCompileCounters();

/// An object's mesh as the world model loads it: scaled to metres, frame O,
/// zero-area triangles dropped (a warning to `diagnostics`). Throws InputError.
TriangleMesh LoadObjectMesh(const SceneObject& object, base::Diagnostics* diagnostics = nullptr,
                            MeshLoadReport* report = nullptr);

/// The planner's friction coefficient for a scene: planner.friction when
/// given, else FrictionModel{hand.friction}.HandContact(target friction).
double PlannerFriction(const Scene& scene);

/// Options of a compile that do not change the result, only how it is reached.
struct CompileOptions {
  /// Folder of the convex-decomposition cache (docs/decomposition.md); empty:
  /// no cache. The command line passes DefaultCacheDir() unless --cache says otherwise.
  std::string cache_dir;
};

/// One scene object compiled as WorldModel::Compile does it (the `prepare`
/// command shows exactly this): mesh loaded once, its solid or the scene's
/// override, principal frame, convex parts. Throws InputError.
BodyModel CompileObject(const SceneObject& object, const CompileOptions& options = {},
                        base::Diagnostics* diagnostics = nullptr);

class WorldModel {
 public:
  /// Loads every mesh of the scene (objects, mesh obstacles, hand link meshes)
  /// once, computes mass properties and collision shapes (one DecomposeConvex
  /// per object), checks the hand. Throws InputError (file and problem) for a
  /// missing or unusable mesh, and for a hand without a <graspsim> description.
  /// `warnings` (optional) receives one line per non-fatal problem (the hand's
  /// clamped masses, a concave object simulated with its hull); nothing is printed.
  static std::shared_ptr<const WorldModel> Compile(const Scene& scene, const HandModel& hand,
                                                   base::Diagnostics* diagnostics = nullptr,
                                                   const CompileOptions& options = {});
  /// Loads the scene's hand URDF, then compiles.
  static std::shared_ptr<const WorldModel> Compile(const Scene& scene, base::Diagnostics* diagnostics = nullptr,
                                                   const CompileOptions& options = {});

  const Scene& scene() const { return scene_; }
  const HandModel& hand() const { return hand_; }
  const FrictionModel& friction() const { return friction_; }
  /// Every scene object, in scene order; objects()[scene().target_index] is the target.
  const std::vector<BodyModel>& objects() const { return objects_; }
  const BodyModel& target() const { return objects_.at(scene_.target_index); }
  const std::vector<ObstacleModel>& obstacles() const { return obstacles_; }
  /// Hull points of the hand's mesh collision geometry (loaded once here).
  const HandMeshHulls& hand_hulls() const { return hand_hulls_; }
  /// The planner's friction coefficient: scene planner.friction when given,
  /// else friction().HandContact(target().friction).
  double planner_friction() const { return planner_friction_; }

  /// A perturbed copy for robustness sampling (sim/robustness.h): this model with the target's mass
  /// multiplied by `mass_scale` (its principal moments with it: the same shape and mass
  /// distribution, so X_OB stays) and its own friction coefficient by `friction_scale` (contacts
  /// combine it with the hand's as FrictionModel says; planner_friction() follows unless the scene
  /// fixes planner.friction). Cheap: nothing is loaded, recompiled or re-decomposed; it copies the
  /// compiled values (meshes, convex parts, hand; the time grows with their size: ~10 us for the
  /// 5 x 3 x 12 cm bar or the 32-part station target, against ~0.3 s for one trial) and changes
  /// three fields of the target's BodyModel. Convex parts, meshes, obstacles and hand equal this model's.
  /// scene() stays the scene as loaded. Throws InputError unless mass_scale > 0 and
  /// friction_scale >= 0 (both finite).
  std::shared_ptr<const WorldModel> WithTargetScaled(double mass_scale, double friction_scale) const;

  /// A copy of this model whose scene().world is `world` (step, solver iterations, warm start,
  /// gravity): the same compiled bodies, hand and obstacles, for comparing solver settings on the
  /// same trials (`graspsim bench physics`). Throws InputError unless the step lies in
  /// (0, kMaxTimeStepS] and the iterations in [1, kMaxSolverIterations], as a scene's must.
  std::shared_ptr<const WorldModel> WithWorld(const WorldParams& world) const;

 private:
  WorldModel() = default;
  Scene scene_;
  HandModel hand_;
  FrictionModel friction_;
  std::vector<BodyModel> objects_;
  std::vector<ObstacleModel> obstacles_;
  HandMeshHulls hand_hulls_;
  double planner_friction_ = 0.5;
};

}  // namespace graspsim::sim
