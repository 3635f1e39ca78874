#include "sim/scene_render.h"

namespace graspsim::sim {

void AddSceneToRenderer(Renderer& r, const WorldModel& world, const SceneDrawOptions& opt,
                        const Eigen::Isometry3d* X_WO_target) {
  const Scene& scene = world.scene();
  if (opt.objects) {
    for (size_t i = 0; i < world.objects().size(); ++i) {
      const bool is_target = static_cast<int>(i) == scene.target_index;
      if (is_target && !opt.target) continue;
      const BodyModel& b = world.objects()[i];
      const Eigen::Isometry3d X_WO = is_target && X_WO_target ? *X_WO_target : b.X_WO;
      r.AddMesh(b.mesh_O, X_WO, is_target ? opt.target_rgb : opt.object_rgb, static_cast<int>(i));
    }
  }
  if (opt.obstacles) {
    for (size_t i = 0; i < world.obstacles().size(); ++i) {
      const ObstacleModel& o = world.obstacles()[i];
      r.AddMesh(o.mesh, o.spec.X_W, opt.obstacle_rgb, kObstacleLabel0 + static_cast<int>(i));
    }
  }
}

void AddHandShapes(Renderer& r, const std::vector<ShapeInstance>& shapes, const Eigen::Vector3f& rgb) {
  for (const auto& s : shapes) {
    switch (s.type) {
      case ShapeInstance::kBox:
        r.AddMesh(MakeBox(s.dims), s.X_W, rgb);
        break;
      case ShapeInstance::kCylinder:
        r.AddMesh(MakeCylinder(s.dims.x(), s.dims.y(), 20), s.X_W, rgb);
        break;
      case ShapeInstance::kSphere:
        r.AddMesh(MakeIcosphere(s.dims.x(), 2), s.X_W, rgb);
        break;
      case ShapeInstance::kMesh:
        break;  // hand meshes are not kept in snapshots
    }
  }
}

}  // namespace graspsim::sim
