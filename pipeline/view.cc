#include "pipeline/view.h"

#include <nlohmann/json.hpp>

#include "base/pose.h"
#include "base/seed.h"
#include "sim/depth_sensor.h"
#include "sim/render.h"
#include "sim/scene_render.h"

namespace graspsim::pipeline {

sim::DepthView WorkView(const sim::WorldModel& world, uint64_t seed) {
  sim::DepthSensorParams dp;
  dp.noise_mm = world.scene().work.noise_mm;
  dp.noise_model = world.scene().work.noise_model;
  sim::Renderer sensor(dp.width, dp.height);
  sim::AddSceneToRenderer(sensor, world, sim::SceneDrawOptions{});
  return sim::CaptureDepthViewLabelled(sensor, world.scene().work.X_WS, dp,
                                       base::StageSeed(seed, base::Stream::kWorkView));
}

nlohmann::json WorkViewToJson(const sim::DepthView& view, const sim::WorldModel& world, uint64_t seed) {
  return {{"scene_points", view.cloud.size()},
          {"width", view.width},
          {"height", view.height},
          {"X_WS", base::PoseToJson(world.scene().work.X_WS)},
          {"noise_mm", world.scene().work.noise_mm},
          {"noise_model", sim::ToString(world.scene().work.noise_model)},
          {"frame", "S"},
          {"seed", seed}};
}

sim::DepthView MeshView(const sim::TriangleMesh& mesh, const Eigen::Isometry3d& X_WO, const Eigen::Isometry3d& X_WS,
                        const sim::DepthSensorParams& sensor, uint64_t seed) {
  sim::Renderer renderer(sensor.width, sensor.height);
  renderer.AddMesh(mesh, X_WO, Eigen::Vector3f(0.7f, 0.7f, 0.7f), 0);
  return sim::CaptureDepthViewLabelled(renderer, X_WS, sensor, base::StageSeed(seed, base::Stream::kWorkView));
}

nlohmann::json MeshViewToJson(const sim::DepthView& view, const Eigen::Isometry3d& X_WO, const Eigen::Isometry3d& X_WS,
                              const sim::DepthSensorParams& sensor, uint64_t seed) {
  return {{"points", view.cloud.size()},
          {"X_SO", base::PoseToJson(X_WS.inverse(Eigen::Isometry) * X_WO)},
          {"X_WS", base::PoseToJson(X_WS)},
          {"X_WO", base::PoseToJson(X_WO)},
          {"frame", "S"},
          {"noise_mm", sensor.noise_mm},
          {"noise_model", sim::ToString(sensor.noise_model)},
          {"seed", seed},
          {"sensor", sensor.IntrinsicsJson()}};
}

}  // namespace graspsim::pipeline
