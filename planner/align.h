#pragma once
/// Locating a known object model in a partial view (paper §3).
///
/// Frames: the model cloud is in the model frame M (= the object frame O for
/// a model built by `graspsim scan`); the view is in the sensor frame S with
/// the sensor at the origin looking along +z. The result X_SM maps model
/// points into the view: p_S = X_SM * p_M. Units: metres, seconds.
#include <Eigen/Geometry>
#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <string>

#include "planner/cloud.h"
#include "planner/feature_cache.h"

namespace graspsim {

struct AlignParams {
  /// "default" (mutual-FPFH RANSAC with pre-rejection, several hypotheses,
  /// point-to-plane ICP, view-aware rescoring) or "sac-ia" (the paper's
  /// method and nothing else: PCL SampleConsensusInitialAlignment, then one
  /// PCL IterativeClosestPoint; one hypothesis, scored like the default's);
  /// "prerejective" for the bench (see prerejective_iterations)
  std::string method = "default";
  /// working resolution (voxel side), m; 0: the model's bounding-box diagonal
  /// / 30 (5 mm for a 15 cm object), but not below 1.2x the view's mean point
  /// spacing (then rounded up to that voxel x 2^(k/4), so that views at
  /// about the same range share the model's cached features)
  double voxel_m = 0.0;
  /// the run seed: random choices draw from StageSeed(seed, Stream::kAlign)
  /// (base/seed.h); same seed, same result, any thread count
  uint64_t seed = 1;
  /// worker threads for features and, in the default method, RANSAC and
  /// hypothesis refinement (>= 1); sac-ia's coarse step and ICP are PCL's,
  /// single-threaded
  int threads = 1;

  /// where the model's features come from when they were computed before
  /// (planner/feature_cache.h): this process's memory (on by default) and a
  /// disk folder ("" by default: none; the command line passes its --cache)
  FeatureCacheOptions model_cache;

  /// normal radius = this x voxel
  double normal_radius_factor = 2.5;
  /// FPFH radius = this x voxel
  double feature_radius_factor = 4.0;

  /// default: RANSAC samples drawn over the FPFH correspondences, at most
  int ransac_iterations = 20000;
  /// default: the samples are drawn in blocks of ransac_block; after each
  /// block RANSAC stops once its best pose lands at least ransac_stop_votes
  /// (a fraction) of the vote probes on the model (> 1: never stops early)
  int ransac_block = 2000;
  double ransac_stop_votes = 0.95;
  /// default: distinct coarse poses taken from RANSAC, each screened by a
  /// short ICP (the best and the alternatives for ambiguity)
  int hypotheses = 12;
  /// default: every hypothesis first gets the first screen_iterations of its
  /// ICP schedule on about screen_points view points (an even subsample) and
  /// a score on those; the refine_best best distinct ones then the rest of
  /// the schedule on about refine_points and the full score; the chosen pose
  /// is polished with polish_iterations on the whole view
  int screen_iterations = 8;
  int screen_points = 150;
  int refine_best = 4;
  int refine_points = 300;
  int polish_iterations = 8;
  /// default: the best this many refined poses are also tried turned by
  /// half and quarter turns about the model's principal axes (through its
  /// centroid), each refined and scored like the others (0: off)
  int flip_hypotheses = 1;
  /// default: edge-length similarity of a sample's triangle in the view and
  /// in the model (shorter / longer >= this)
  double edge_similarity = 0.9;
  /// default: FPFH candidates per view point (its nearest model descriptors)
  int match_neighbours = 30;
  /// default: a view point's best match is distinctive when mutual or when
  /// d1/d2 < ratio_test (Lowe); half of the samples start from one
  double ratio_test = 0.9;

  /// "prerejective" (library and `bench align` only, not a CLI method): PCL
  /// SampleConsensusPrerejective, then sac-ia's one ICP, scored like the others
  int prerejective_iterations = 50000;

  /// sac-ia: iterations, samples per iteration, FPFH neighbours to choose from
  int sacia_iterations = 500;
  int sacia_samples = 3;
  int sacia_k_correspondences = 5;
  /// sac-ia: minimum distance between samples = this x voxel
  double sacia_min_sample_factor = 4.0;
  /// sac-ia: SAC-IA's truncated error counts a point up to this x voxel (PCL
  /// is given the square: it compares the value with squared distances)
  double sacia_max_correspondence_factor = 2.0;
  /// sac-ia's one ICP (PCL IterativeClosestPoint, point to point, the whole
  /// working view, at most icp_iterations): pairs farther than this x voxel
  /// are not used
  double sacia_icp_max_correspondence_factor = 3.0;
  /// sac-ia's ICP stops when a step moves less than sqrt(this) m and turns by
  /// less than acos(1 - this) (PCL's transformation epsilon: 1e-10 is 10 um
  /// and 0.0008 deg) ...
  double sacia_icp_transformation_epsilon = 1e-10;
  /// ... or when the mean squared pair distance changes by less than this
  /// fraction (PCL's Euclidean fitness epsilon, relative)
  double sacia_icp_fitness_epsilon = 1e-6;

  /// ICP iterations (both methods; for sac-ia PCL's maximum). The default's
  /// own point-to-plane ICP shrinks its correspondence distance from
  /// icp_start_factor x voxel to icp_end_factor x voxel
  int icp_iterations = 30;
  double icp_start_factor = 3.0;
  double icp_end_factor = 1.5;

  /// a view point is an inlier when the placed model lies within this x voxel
  double inlier_factor = 1.5;
  /// accept the pose (converged) when fitness >= min_fitness
  double min_fitness = 0.3;
  /// default: flag ambiguous when a distinct pose scores >= this x the best
  /// score (sac-ia has one pose: never ambiguous)
  double ambiguity_ratio = 0.9;
  /// default: poses are distinct when they differ by more than this rotation
  /// (deg) or by more than distinct_translation_factor x the model diameter
  double distinct_rotation_deg = 15.0;
  double distinct_translation_factor = 0.1;

  /// Throws InputError naming the bad field.
  void Validate() const;
};

struct AlignResult {
  bool converged = false;                                  ///< a pose was accepted (fitness >= min_fitness)
  Eigen::Isometry3d X_SM = Eigen::Isometry3d::Identity();  ///< model pose in the view frame
  /// the coarse pose X_SM was refined from: sac-ia, SAC-IA's result; default,
  /// the hypothesis (a RANSAC pose, or one of its turned variants) whose
  /// refinement was chosen, which is not always the best-voted one
  Eigen::Isometry3d X_SM_coarse = Eigen::Isometry3d::Identity();
  double fitness = 0.0;    ///< fraction of the view's points with the placed model within the inlier distance
  double rmse_m = 0.0;     ///< RMS distance of those inliers
  bool ambiguous = false;  ///< a distinct pose scores nearly as well (symmetry, too little seen); never for sac-ia
  double score = 0.0;      ///< fitness minus `unexplained` (the chosen pose)
  double runner_up_score = 0.0;  ///< best score of a distinct pose (0 when there is none, always for sac-ia)
  /// best score of a pose that places the model differently: distinct, and
  /// ADD-S from the chosen pose above 2% of the model's bounding-box diagonal
  /// (a pose the object's symmetry cannot tell apart is not a rival). 0 when
  /// there is none, always for sac-ia
  double rival_score = 0.0;
  /// the estimated probability that X_SM is right (ADD-S below 2% of the
  /// model's diameter; the pose itself within 5 deg and 1 cm for an
  /// asymmetric part): a logistic model of score, the gap to rival_score and
  /// view_model_ratio, fitted on training cases apart from `bench align`'s
  /// held-out ones (docs/alignment.md, "Confidence"). sac-ia: a cruder model
  /// (no rival, score and view_model_ratio only)
  double confidence = 0.0;
  /// points of the view over points of the model, both at the working
  /// resolution: how much of the object the view shows (about 0.3-0.45 for a
  /// whole unoccluded view)
  double view_model_ratio = 0.0;
  /// whole alignment: the view's features, the model's (or their look-up
  /// in the cache: model_features says which), coarse step and refinement
  double seconds = 0.0;
  double seconds_features = 0.0;  ///< the view's and the model's features (or the model's look-up)
  /// the model's features: "computed", or read from the cache ("memory",
  /// "disk"; planner/feature_cache.h); seconds_model_features is that part
  std::string model_features = "computed";
  double seconds_model_features = 0.0;
  double seconds_coarse = 0.0;
  double seconds_refine = 0.0;
  std::string method;
  std::string message;  ///< why it did not converge, or a short summary
  // details
  double voxel_m = 0.0;
  double normal_radius_m = 0.0;
  double feature_radius_m = 0.0;
  size_t model_points = 0;  ///< at the working resolution, with features
  size_t view_points = 0;
  size_t correspondences = 0;  ///< FPFH correspondences used by the coarse step
  int hypotheses_refined = 0;  ///< coarse poses that got ICP, screened ones and turned variants included (sac-ia: 1)
  int ransac_samples = 0;      ///< default: RANSAC samples drawn before it stopped (sac-ia: 0)
  /// fraction of the model points the sensor should see (facing it, not
  /// hidden by the model itself) that contradict the view: in front of what
  /// it saw, or where it saw nothing right next to the view
  double seen_through = 0.0;
  uint64_t seed = 1;
  int threads = 1;
};

/// Place the model (points in M; normals optional, used only to orient) in
/// the view (points in S, sensor at S's origin unless view_S.sensor_origin
/// says otherwise). Non-finite points are ignored. A failed alignment is a
/// result with converged = false; unusable input (too few finite points, a
/// view with fewer points at the working resolution than one FPFH
/// neighbourhood holds (MinViewPoints), a view at a very different scale
/// than the model: the message names the likely unit mismatch; bad params)
/// throws InputError. A model-feature cache entry that cannot be used gives
/// a warning through `diagnostics` (when given) and is computed again.
AlignResult AlignModelToView(const base::PointCloud& model_M, const base::PointCloud& view_S, const AlignParams& params,
                             base::Diagnostics* diagnostics = nullptr);

/// A station's preparation: the model's features at the resolution every
/// view at least as dense as the model's voxel gets (params.voxel_m, or the
/// model's bounding-box diagonal / 30), looked up in or added to
/// params.model_cache, so that AlignModelToView then only computes the
/// view's. With `rungs` > 1 (and params.voxel_m 0) also the next rungs - 1
/// coarser resolutions of the ladder sparser views are rounded to (each a
/// factor 2^(1/4)): views from farther away. Returns the first rung's
/// features. Throws InputError for a model AlignModelToView would refuse.
CachedFeatures PrecomputeModelFeatures(const base::PointCloud& model_M, const AlignParams& params, int rungs = 1,
                                       base::Diagnostics* diagnostics = nullptr);

/// Points the view needs at the working resolution: those of a flat disc of
/// the FPFH radius, pi x feature_radius_factor^2 (51 for the default 4
/// voxels). Fewer, and no view point has a full feature neighbourhood.
size_t MinViewPoints(const AlignParams& params);

/// The confidence model (AlignResult::confidence) for a method, from the
/// result's score, rival_score and view_model_ratio; exposed for tests and
/// the bench.
double AlignConfidence(const std::string& method, double score, double rival_score, double view_model_ratio);

/// JSON of a result: transform (X_SM, 4x4 row-major), coarse_transform
/// (X_SM_coarse, likewise), method, converged,
/// fitness, rmse_m, ambiguous, score, runner_up_score, rival_score,
/// confidence, view_model_ratio, seconds,
/// seconds_features, seconds_coarse, seconds_refine, model_features,
/// seconds_model_features, seed, and details.
nlohmann::json AlignResultToJson(const AlignResult& result);

}  // namespace graspsim
