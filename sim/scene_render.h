#pragma once
/// Drawing a scene: its objects, obstacles and a hand's visual or collision shapes, as
/// meshes for the renderer (snapshots) and the virtual sensors (labels), from
/// the compiled world model (sim/world_model.h).
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "sim/render.h"
#include "sim/scene.h"
#include "sim/trial.h"
#include "sim/urdf_model.h"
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
/// `X_WO_target` for the target when given) and obstacles, obstacle i in the
/// i mod 4-th of four shades of obstacle_rgb (itself, bluer, warmer, darker);
/// no file is read.
void AddSceneToRenderer(Renderer& renderer, const WorldModel& world, const SceneDrawOptions& options,
                        const Eigen::Isometry3d* X_WO_target = nullptr);

/// The bench's and tests' clutter scene, in the sensor frame S: `mesh` at
/// X_SO (label 0, grey), a 4 x 4 m wall `wall_gap_m` behind the mesh's
/// farthest point (label 1) and, with `clutter`, a handrail bar (radius
/// 16 mm, 0.4 m long, along x) under the mesh's lowest point in the image and
/// a 6 cm box beside its rightmost point, both touching it with 1 mm of
/// overlap (labels 2 and 3). Clears the renderer first.
void AddTouchingClutterScene(Renderer& renderer, const TriangleMesh& mesh, const Eigen::Isometry3d& X_SO,
                             double wall_gap_m, bool clutter);

/// What a picture draws of the hand (`--hand-geometry`): its URDF visuals (TrialSnapshot::hand_visuals,
/// the default) or its collision shapes (TrialSnapshot::hand_shapes).
enum class HandGeometry { kVisual, kCollision };
/// "visual", "collision"
const char* ToString(HandGeometry geometry);
/// nullopt for another name
std::optional<HandGeometry> HandGeometryFromString(const std::string& name);
/// The snapshot's shapes of that kind (the collision shapes of a snapshot without visuals).
const std::vector<ShapeInstance>& HandShapesOf(const TrialSnapshot& snapshot, HandGeometry geometry);

/// A hand's shapes in W without a trial: the palm (root link) at X_WH, joint positions q (one per URDF
/// joint, mimic entries derived from their leaders; UrdfLinkPoses), each link's visuals (or its
/// collisions when it has none) or its collisions.
std::vector<ShapeInstance> HandShapesAt(const UrdfModel& urdf, const Eigen::Isometry3d& X_WH,
                                        const std::vector<double>& q, HandGeometry geometry);

/// Adds a hand's shapes (world poses from a trial snapshot: hand_shapes or hand_visuals), each in its
/// own colour (ShapeInstance::rgb) or else `rgb`, with `label` in the label buffer. Mesh shapes are
/// loaded once per file and scale in the process (sim/mesh.h LoadMesh; InputError when unusable).
void AddHandShapes(Renderer& renderer, const std::vector<ShapeInstance>& shapes, const Eigen::Vector3f& rgb,
                   int label = -1);

/// AddHandShapes with a colour per digit: `digit_of_link(urdf_link)` is 0 for the thumb, 1.. for the
/// fingers and -1 for the palm and the rest (HandModel::FingerOfLink). Shapes with a material colour
/// keep it. With label_base >= 0 the palm's shapes carry label label_base, the thumb's label_base + 1
/// and the fingers' label_base + 2 (what ChooseHandView counts).
void AddHandShapesByDigit(Renderer& renderer, const std::vector<ShapeInstance>& shapes,
                          const std::function<int(int)>& digit_of_link, const Eigen::Vector3f& palm_rgb,
                          const Eigen::Vector3f& thumb_rgb, const Eigen::Vector3f& finger_rgb, int label_base = -1);

/// The view direction (where the camera looks, W) of a picture of a hand on an object, chosen from
/// what the renderer holds (framed as FramingCamera frames it): of twelve directions about the pair
/// axis `pair_W` (every 30 degrees from `first`'s, each looking across the axis or leaning 31 degrees
/// along either way of it, and tilted to look a little down world -z), the one whose 160 x 120 label
/// render shows most of both the thumb and the fingers: with the thumb's shapes labelled thumb_label,
/// the fingers' thumb_label + 1, marks on the thumb's contacts thumb_label + 2 and on the fingers'
/// thumb_label + 3, a digit's count is its pixels plus four times its contacts' pixels, and the
/// score is min(thumb, fingers) + (thumb + fingers) / 10 (the first direction on ties). `first`
/// when neither is seen from anywhere.
Eigen::Vector3d ChooseHandView(Renderer& renderer, const Eigen::Vector3d& pair_W, const Eigen::Vector3d& first,
                               int thumb_label);

/// The distinct material colours among `shapes` in first-seen order, with their names ("" when
/// unnamed): what a legend lists besides the hand colour.
std::vector<std::pair<std::string, Eigen::Vector3f>> HandMaterials(const std::vector<ShapeInstance>& shapes);

/// What the simulator collides with, against the mesh: a 2x2 picture, each
/// panel `panel_width` x `panel_height`. Top row: the mesh (grey) from two
/// opposite directions; bottom row: its convex parts from the same cameras,
/// each part in its own colour. Frame O. Leaves the renderer empty.
Image RenderConvexParts(Renderer& renderer, const BodyModel& body, int panel_width = 640, int panel_height = 480);

}  // namespace graspsim::sim
