#include "apps/pipeline/world.h"

#include "planner/error.h"
#include "sim/scene_render.h"

namespace graspsim::pipeline {

World LoadWorld(const std::string& scene_path) {
  World w{sim::LoadScene(scene_path), {}, {}};
  w.hand = sim::HandModel::Load(w.scene.hand_urdf);
  if (!w.hand.has_hand_description())
    throw InputError(w.scene.hand_urdf, "the URDF has no <graspsim> hand description (urdf/README.md)");
  w.meshes_O = sim::LoadSceneObjectMeshes(w.scene);
  return w;
}

void AddWorldToRenderer(sim::Renderer& renderer, const World& world) {
  sim::AddSceneToRenderer(renderer, world.scene, sim::SceneDrawOptions{}, world.meshes_O);
}

}  // namespace graspsim::pipeline
