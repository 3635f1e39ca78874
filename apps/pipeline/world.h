#pragma once
/// The scene and the hand, loaded once per process: the one place where the
/// pipeline loads the physics side's inputs (scene file, hand URDF, object
/// meshes) and draws the scene. Every stage that needs the world takes a
/// `const World&`.
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "sim/bullet_hand.h"
#include "sim/mesh.h"
#include "sim/render.h"
#include "sim/scene.h"

namespace graspsim::pipeline {

struct World {
  sim::Scene scene;
  sim::HandModel hand;                      ///< has a <graspsim> hand description
  std::vector<sim::TriangleMesh> meshes_O;  ///< every object's scaled mesh, frame O, scene order

  const sim::SceneObject& target() const { return scene.target(); }
  const sim::TriangleMesh& target_mesh_O() const { return meshes_O.at(scene.target_index); }
  /// the target's true pose in W (the scene's)
  const Eigen::Isometry3d& X_WO() const { return scene.target().X_WO; }
  /// the work sensor's pose in W (scene sensors.work)
  const Eigen::Isometry3d& X_WS() const { return scene.work.X_WS; }
};

/// Loads the scene, its hand and every object mesh. Throws InputError (file
/// and problem) for a bad scene, mesh or URDF, and for a hand without a
/// <graspsim> description.
World LoadWorld(const std::string& scene_path);

/// Adds the world's objects (at their scene poses; labels: objects 0..n-1,
/// obstacles from sim::kObstacleLabel0) and obstacles to a renderer.
void AddWorldToRenderer(sim::Renderer& renderer, const World& world);

}  // namespace graspsim::pipeline
