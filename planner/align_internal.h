#pragma once
/// Internal to the alignment module (planner/align*.cc): the paper's SAC-IA
/// coarse step, kept in its own translation unit (heavy PCL templates).
#include <Eigen/Geometry>
#include <string>

#include "planner/align.h"
#include "planner/features.h"

namespace graspsim::internal {

/// PCL SampleConsensusInitialAlignment with FPFH, samples drawn from the view
/// and matched into the model as in the paper. Returns X_SM; `note` says when
/// PCL silently halved the minimum sample distance. Seeds rand() with
/// params.seed right before (PCL samples with rand()).
Eigen::Isometry3d SacIaCoarse(const FeatureCloud& model_M, const FeatureCloud& view_S, double voxel_m,
                              const AlignParams& params, std::string& note);

}  // namespace graspsim::internal
