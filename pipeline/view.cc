#include "pipeline/view.h"

#include <nlohmann/json.hpp>

#include "base/pose.h"
#include "base/seed.h"
#include "sim/depth_sensor.h"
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

}  // namespace graspsim::pipeline
