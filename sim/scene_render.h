#pragma once
/// Drawing a scene: its objects, obstacles and a hand's collision shapes, as
/// meshes for the renderer (snapshots) and the virtual sensors (labels), from
/// the compiled world model (sim/world_model.h).
#include <vector>

#include "sim/render.h"
#include "sim/scene.h"
#include "sim/trial.h"
#include "sim/world_model.h"

namespace graspsim::sim {

/// Label of a scene item in a depth view: objects 0..n-1 in scene order,
/// obstacles kObstacleLabel0 + i.
constexpr int kObstacleLabel0 = 1000;

struct SceneDrawOptions {
  bool objects = true;
  bool target = true;  ///< with objects: draw the target too
  bool obstacles = true;
  Eigen::Vector3f target_rgb{0.85f, 0.55f, 0.15f};
  Eigen::Vector3f object_rgb{0.55f, 0.6f, 0.7f};
  Eigen::Vector3f obstacle_rgb{0.78f, 0.8f, 0.82f};
};

/// Adds the compiled world's objects (at their scene poses X_WO, or
/// `X_WO_target` for the target when given) and obstacles; no file is read.
void AddSceneToRenderer(Renderer& renderer, const WorldModel& world, const SceneDrawOptions& options,
                        const Eigen::Isometry3d* X_WO_target = nullptr);

/// Adds a hand's collision shapes (world poses from a trial snapshot).
void AddHandShapes(Renderer& renderer, const std::vector<ShapeInstance>& shapes, const Eigen::Vector3f& rgb);

/// What the simulator collides with, against the mesh: a 2x2 picture, each
/// panel `panel_width` x `panel_height`. Top row: the mesh (grey) from two
/// opposite directions; bottom row: its convex parts from the same cameras,
/// each part in its own colour. Frame O. Leaves the renderer empty.
Image RenderConvexParts(Renderer& renderer, const BodyModel& body, int panel_width = 640, int panel_height = 480);

}  // namespace graspsim::sim
