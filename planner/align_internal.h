#pragma once
/// Internal to the alignment module (planner/align*.cc): the paper's method
/// (SAC-IA, then one ICP), kept in its own translation unit (heavy PCL
/// templates).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "planner/align.h"
#include "planner/features.h"

namespace graspsim::internal {

/// PCL SampleConsensusInitialAlignment with FPFH, samples drawn from the view
/// and matched into the model as in the paper. Returns PCL's own result, X_MS
/// (view into model) in float as PCL computed it; `note` says when PCL
/// silently halved the minimum sample distance. Seeds rand() with
/// StageSeed(params.seed, Stream::kAlign, 1) right before (PCL samples with
/// rand()).
Eigen::Matrix4f SacIaCoarse(const FeatureCloud& model_M, const FeatureCloud& view_S, double voxel_m,
                            const AlignParams& params, std::string& note);

/// PCL SampleConsensusPrerejective (Buch et al. 2013) with FPFH, view into
/// model, PCL tutorial settings (3 samples, 5 FPFH neighbours, edge
/// similarity params.edge_similarity, inliers within inlier_factor x voxel,
/// inlier fraction 0.25), prerejective_iterations; rand() seeded from the
/// seed. Returns X_MS (identity when nothing passed). Bench only.
Eigen::Matrix4f PrerejectiveCoarse(const FeatureCloud& model_M, const FeatureCloud& view_S, double voxel_m,
                                   const AlignParams& params);

/// One PCL IterativeClosestPoint (point to point, SVD) of the whole working
/// view onto the working model from `X_MS_guess`: maximum correspondence
/// distance sacia_icp_max_correspondence_factor x voxel, at most
/// icp_iterations, PCL's convergence criteria with
/// sacia_icp_transformation_epsilon and sacia_icp_fitness_epsilon. Returns
/// X_MS as PCL computed it.
Eigen::Matrix4f SacIaIcp(const FeatureCloud& model_M, const FeatureCloud& view_S, double voxel_m,
                         const AlignParams& params, const Eigen::Matrix4f& X_MS_guess);

/// FPFH candidates of every view point: its `k` nearest model descriptors
/// (exact, squared Euclidean distance; ties by the lower index), best first,
/// and whether its best match is distinctive: mutual nearest neighbours, or
/// Lowe's ratio d1/d2 < `ratio` (distances, not squares). The default
/// method's coarse step; the same result for any thread count.
struct Matches {
  std::vector<std::vector<int>> candidates;  ///< per view point
  std::vector<int> distinctive;              ///< view points, ascending
  size_t count = 0;                          ///< candidates in all
};
Matches MatchFeatures(const FeatureCloud& model_M, const FeatureCloud& view_S, int k, double ratio, int threads);

/// X_SM of PCL's float X_MS: inverted in double, rotation re-orthonormalised.
Eigen::Isometry3d RigidInverse(const Eigen::Matrix4f& X_MS);

}  // namespace graspsim::internal
