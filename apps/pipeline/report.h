#pragma once
/// Stage 7, report: the pictures (paper Fig. 5 and 7, the hand on the object,
/// the scene) and the human table of a run.
#include <nlohmann/json.hpp>
#include <string>

#include "pipeline/align.h"
#include "pipeline/plan.h"
#include "pipeline/simulate.h"
#include "sim/world_model.h"

namespace graspsim::pipeline {

struct SnapshotParams {
  int width = 1280;  ///< pixels
  int height = 960;
};

/// What the pictures show; null members are skipped.
struct SnapshotInputs {
  const sim::WorldModel* world = nullptr;
  const PointCloud* model_O = nullptr;
  const PointCloud* view_S = nullptr;  ///< the extracted partial view (Fig. 5)
  const AlignStageResult* align = nullptr;
  const PlanStageResult* plan = nullptr;     ///< grasps in the true frame O (Fig. 7)
  const SimulateResult* simulate = nullptr;  ///< the shown trial: the best held, else the first
};

/// Writes alignment.png, grasps.png, hand_closed.png, hand_disturbed.png and
/// scene.png into out_dir (those the inputs allow); returns {name: {file,
/// width, height, X_WC}}.
nlohmann::json SaveSnapshots(const std::string& out_dir, const SnapshotInputs& inputs, const SnapshotParams& params);

/// "%.*f"
std::string Fixed(double v, int digits);

}  // namespace graspsim::pipeline
