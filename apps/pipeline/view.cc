#include "apps/pipeline/view.h"

#include <nlohmann/json.hpp>

#include "planner/pose.h"
#include "planner/seed.h"

namespace graspsim::pipeline {

sim::DepthView WorkView(const World& world, uint64_t seed) {
  sim::DepthSensorParams dp;
  dp.noise_mm = world.scene.work.noise_mm;
  sim::Renderer sensor(dp.width, dp.height);
  AddWorldToRenderer(sensor, world);
  return sim::CaptureDepthViewLabelled(sensor, world.X_WS(), dp, StageSeed(seed, Stream::kWorkView));
}

nlohmann::json WorkViewToJson(const sim::DepthView& view, const World& world, uint64_t seed) {
  return {{"scene_points", view.cloud.size()},
          {"X_WS", PoseToJson(world.X_WS())},
          {"noise_mm", world.scene.work.noise_mm},
          {"frame", "S"},
          {"seed", seed}};
}

}  // namespace graspsim::pipeline
