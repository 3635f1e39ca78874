#pragma once
/// Scene files (YAML, docs/design.md §7): world, hand, objects, obstacles,
/// sensors, planner and trial parameters. Paths are resolved relative to the
/// scene file; poses are X_W* in metres and radians (rpy_deg in the file).
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "sim/collision_shapes.h"
#include "sim/depth_sensor.h"
#include "sim/trial_params.h"

namespace graspsim::sim {

/// Bounds of a scene's values (docs/limits.md): a value beyond them is an error with the scene's
/// file and line, found when the scene is loaded, before any work.
inline constexpr int kMaxSolverIterations = 1000;   ///< world.solver_iterations
inline constexpr double kMinTimeStepS = 1e-5;       ///< world.time_step, s
inline constexpr double kMaxTimeStepS = 0.01;       ///< world.time_step, s
inline constexpr int kMaxSceneObjects = 100;        ///< objects
inline constexpr int kMaxSceneObstacles = 1000;     ///< obstacles
inline constexpr int kMaxSceneMeshObstacles = 100;  ///< obstacles of them with a mesh (decomposed)
inline constexpr int kMaxPlannerTop = 1000;         ///< planner.top

struct WorldParams {
  Eigen::Vector3d gravity = Eigen::Vector3d::Zero();  ///< m/s², zero in orbit
  /// the defaults are the converged settings (docs/physics.md, "Converged defaults"): on 75 planned
  /// grasps of the bundled scenes, the held verdict at 0.5 ms, 100 warm-started iterations agrees with
  /// the verdict at a quarter of the old 1 ms step (four times its 50 iterations, cold) on 72; the old
  /// 1 ms, 50 cold on 58
  double time_step_s = 0.0005;  ///< fixed step, s
  int solver_iterations = 100;
  /// world.warm_start: each step's solve starts from the last step's impulses, for the hand's
  /// (multibody) contacts and motors too, at full weight (default); false: Bullet's defaults, which
  /// solve the multibody's rows cold every step
  bool warm_start = true;
};

struct SceneObject {
  std::string name;
  std::string mesh;                                 ///< resolved path
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();  ///< mesh units -> metres, per axis
  /// where the object frame O is in the mesh (scene key origin: file | bbox | centroid)
  MeshOrigin origin = MeshOrigin::kFile;
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  std::optional<double> mass_kg;        ///< exactly one of mass_kg / density_kg_m3 is set
  std::optional<double> density_kg_m3;  ///< (neither given: density 1000)
  /// Overrides of the mesh's mass properties (a scan, an open shell, a part
  /// that is not of uniform density): the centre of mass in O (m) and the
  /// inertia about it, axes of O (kg·m², symmetric positive definite).
  std::optional<Eigen::Vector3d> center_of_mass_O;
  std::optional<Eigen::Matrix3d> inertia_com_O;
  /// how a concave mesh is split into convex parts (docs/decomposition.md)
  DecompositionParams decomposition;
  double friction = 0.5;
  bool target = false;
};

struct SceneObstacle {
  enum Kind { kBox, kCylinder, kMesh };
  std::string name;
  Kind kind = kBox;
  Eigen::Vector3d box_size = Eigen::Vector3d::Zero();  ///< full size, m
  double radius_m = 0.0, length_m = 0.0;               ///< cylinder along its z
  std::string mesh;                                    ///< resolved path
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();
  Eigen::Isometry3d X_W = Eigen::Isometry3d::Identity();  ///< obstacle frame in W
  double friction = 0.5;
  DecompositionParams decomposition;  ///< for a mesh obstacle
};

using Object = SceneObject;  ///< short names
using Obstacle = SceneObstacle;

struct RigSensorParams {
  double cube_side_m = 1.6;
  double noise_mm = 1.5;
  double resolution_m = 0.0025;
  NoiseModel noise_model = NoiseModel::kGaussian;  ///< sensors.rig.noise_model: gaussian or kinect_v2
};

struct WorkSensorParams {
  Eigen::Isometry3d X_WS = Eigen::Isometry3d::Identity();  ///< default xyz [0,-0.8,1.1], rpy_deg [-90,0,0]
  double noise_mm = 1.5;
  NoiseModel noise_model = NoiseModel::kGaussian;  ///< sensors.work.noise_model: gaussian or kinect_v2
};

struct ScenePlannerParams {
  /// planner.friction: the planner's friction-cone coefficient; when absent the
  /// compiled world derives it from the hand's and the target's (WorldModel::planner_friction)
  std::optional<double> friction;
  int top = 10;
  double min_width_m = 0.01;
};

struct Scene {
  std::string path;  ///< the scene file
  WorldParams world;
  std::string hand_urdf;       ///< resolved; default ../urdf/nuaa_hand.urdf relative to the scene
  double hand_friction = 1.0;  ///< hand.friction: coefficient of every hand link (>= 0; see FrictionModel)
  std::vector<SceneObject> objects;
  std::vector<SceneObstacle> obstacles;
  RigSensorParams rig;
  WorkSensorParams work;
  ScenePlannerParams planner;
  /// trial: the trial parameters with the scene's trial section applied (protocol, linear_accel,
  /// angular_accel, tolerance.translation_m, tolerance.rotation_deg); every other value its default
  TrialParams trial;
  /// trial.robustness (samples 0 when the scene has none)
  RobustnessParams robustness;
  int target_index = 0;  ///< index into objects
  const SceneObject& target() const { return objects.at(target_index); }
};

/// Loads and validates a scene. Throws InputError "<file>:<line>: <problem>"
/// for unknown or duplicate keys, wrong types, numbers that overflow, missing
/// required keys, non-positive sizes or masses, negative frictions or planner
/// widths, several targets, values beyond the bounds above, or mesh/URDF files
/// that are missing or are directories.
Scene LoadScene(const std::string& path);

}  // namespace graspsim::sim
