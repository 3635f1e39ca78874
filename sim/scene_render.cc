#include "sim/scene_render.h"

namespace graspsim::sim {

TriangleMesh ObstacleMesh(const SceneObstacle& o) {
  switch (o.kind) {
    case SceneObstacle::kBox:
      return MakeBox(o.box_size);
    case SceneObstacle::kCylinder:
      return MakeCylinder(o.radius_m, o.length_m, 48);
    case SceneObstacle::kMesh: {
      MeshLoadOptions lo;
      lo.scale = o.scale;
      lo.allow_degenerate = true;
      return LoadMesh(o.mesh, lo);
    }
  }
  return {};
}

std::vector<TriangleMesh> LoadSceneObjectMeshes(const Scene& scene) {
  std::vector<TriangleMesh> meshes;
  for (const auto& obj : scene.objects) {
    MeshLoadOptions lo;
    lo.scale = obj.scale;
    lo.allow_degenerate = true;
    meshes.push_back(LoadMesh(obj.mesh, lo));
  }
  return meshes;
}

void AddSceneToRenderer(Renderer& r, const Scene& scene, const SceneDrawOptions& opt,
                        const std::vector<TriangleMesh>& meshes_O, const Eigen::Isometry3d* X_WO_target) {
  if (opt.objects) {
    for (size_t i = 0; i < scene.objects.size() && i < meshes_O.size(); ++i) {
      const bool is_target = static_cast<int>(i) == scene.target_index;
      if (is_target && !opt.target) continue;
      const Eigen::Isometry3d X_WO = is_target && X_WO_target ? *X_WO_target : scene.objects[i].X_WO;
      r.AddMesh(meshes_O[i], X_WO, is_target ? opt.target_rgb : opt.object_rgb, static_cast<int>(i));
    }
  }
  if (opt.obstacles) {
    for (size_t i = 0; i < scene.obstacles.size(); ++i)
      r.AddMesh(ObstacleMesh(scene.obstacles[i]), scene.obstacles[i].X_W, opt.obstacle_rgb,
                kObstacleLabel0 + static_cast<int>(i));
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
