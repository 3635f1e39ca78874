#pragma once
/// Stage 7, report: the pictures (paper Fig. 5 and 7, the hand on the object,
/// the scene) and the human table of a run.
#include <nlohmann/json.hpp>
#include <string>

#include "pipeline/align.h"
#include "pipeline/plan.h"
#include "pipeline/simulate.h"
#include "sim/scene_render.h"
#include "sim/world_model.h"

namespace graspsim::pipeline {

struct SnapshotParams {
  int width = 1280;  ///< pixels
  int height = 960;
  /// Text on the pictures: a title bar (picture, scene file, target part, what it shows), a legend of
  /// the colours, the pair numbers on grasps.png, the trial, its outcome and slip on the hand pictures
  /// (docs/outputs.md, "Pictures"). With labels the camera frames the items a little smaller and
  /// lower, to leave room for the title bar.
  bool labels = true;
  /// What the hand pictures draw of the hand: its URDF visuals (default) or its collision shapes
  /// (`--hand-geometry`; docs/outputs.md, "Pictures")
  sim::HandGeometry hand_geometry = sim::HandGeometry::kVisual;
};

/// What the pictures show; null members are skipped.
struct SnapshotInputs {
  const sim::WorldModel* world = nullptr;
  const base::PointCloud* model_O = nullptr;
  const base::PointCloud* view_S = nullptr;  ///< the extracted partial view (Fig. 5)
  const AlignStageResult* align = nullptr;
  const PlanStageResult* plan = nullptr;     ///< grasps in the true frame O (Fig. 7)
  const SimulateResult* simulate = nullptr;  ///< the shown trial: the best held, else the first
  /// trials.json's text as the run wrote it, for the report page (embedded from memory, never re-read
  /// from the folder); none: the page reads the folder's trials.json
  const std::string* trials_json = nullptr;
};

/// Writes alignment.png, grasps.png, hand_closed.png, hand_disturbed.png and
/// scene.png into out_dir (those the inputs allow); returns {name: {file,
/// width, height, X_WC}}.
nlohmann::json SaveSnapshots(const std::string& out_dir, const SnapshotInputs& inputs, const SnapshotParams& params);

/// SaveSnapshots in two passes, so that the pictures that do not depend on the
/// trials exist while they run: before the trials, alignment.png, grasps.png
/// and scene.png without a hand (inputs.simulate is ignored); after them,
/// hand_closed.png, hand_disturbed.png and scene.png again with the shown
/// trial's hand (only when there is one to draw). The two passes write the
/// same files, pixel for pixel, as SaveSnapshots, and the union of their
/// returns is its return (the after pass's scene entry equals the before
/// pass's: the scene's framing does not depend on the hand). One extra
/// scene render when the trials add the hand.
nlohmann::json SaveSnapshotsBeforeTrials(const std::string& out_dir, const SnapshotInputs& inputs,
                                         const SnapshotParams& params);
nlohmann::json SaveSnapshotsAfterTrials(const std::string& out_dir, const SnapshotInputs& inputs,
                                        const SnapshotParams& params);

/// hand.png of `graspsim hand`: the hand at its pre-grasp (left) and closed (right, every closing joint
/// at its upper limit; sim::HandPose), the thumb and the fingers in their colours, the grasp frame G's
/// axes on both (x red, y green, z blue: the approach), the pinch frame P as a point and its z.
/// Returns the picture's entry as SaveSnapshots does.
nlohmann::json SaveHandPicture(const std::string& out_dir, const sim::HandModel& hand, const std::string& hand_path,
                               const SnapshotParams& params);

}  // namespace graspsim::pipeline
