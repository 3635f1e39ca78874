#pragma once
// A picture's camera as the CLI writes it (`X_WC`, `width`, `height`, `fx`, `fy`, `cx`, `cy`: the
// `camera` of `graspsim snapshot`'s stdout, each picture of report.json's stages.snapshots.images).
#include <nlohmann/json.hpp>

#include "base/pose.h"
#include "sim/render.h"

namespace graspsim::testing {

inline sim::Camera CameraFromJson(const nlohmann::json& c) {
  sim::Camera cam;
  cam.X_WC = base::PoseFromJson(c["X_WC"], "camera");
  cam.width = c["width"];
  cam.height = c["height"];
  cam.fx = c["fx"];
  cam.fy = c["fy"];
  cam.cx = c["cx"];
  cam.cy = c["cy"];
  return cam;
}

}  // namespace graspsim::testing
