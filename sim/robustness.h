#pragma once
/// Robustness as a number (issue 13, docs/robustness.md): each grasp is repeated N times under
/// seeded perturbations of the grasp pose (an offset and a rotation of the grasp frame G), the
/// target's friction coefficient and its mass (inertia with it); the fraction of the repeats that
/// are held is the grasp's robustness. Sample k of grasp i draws from its own generator seeded from
/// (run seed, i, k) only, and runs sim::RunTrial on a perturbed copy of the compiled world
/// (WorldModel::WithTargetScaled), so the figures are identical for any thread count, and the first
/// M samples of a run with N > M samples are the M samples of a run with M.
///
/// Frames: O the target's frame, G the grasp frame.
#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "base/grasp.h"
#include "base/seed.h"
#include "sim/scene.h"
#include "sim/trial.h"
#include "sim/trial_params.h"
#include "sim/world_model.h"

namespace graspsim::sim {

/// The random stream of the robustness samples (index: grasp i).
inline constexpr base::Stream kRobustnessStream = base::Stream::kRobustness;

/// One sample's perturbation. Drawn by DrawPerturbation; all zero and scales 1 for zero sigmas and ranges.
struct Perturbation {
  int grasp = 0;                                       ///< grasp index i
  int sample = 0;                                      ///< sample index k
  uint64_t seed = 0;                                   ///< the generator's seed: SampleSeed(run seed, i, k)
  Eigen::Vector3d offset_G = Eigen::Vector3d::Zero();  ///< translation of G, along G's axes, m
  Eigen::Vector3d axis_G = Eigen::Vector3d::UnitZ();   ///< rotation axis (unit, in G, uniform on the sphere)
  double angle_rad = 0.0;                              ///< rotation about axis_G through G's origin
  double friction_scale = 1.0;                         ///< multiplies the target's friction coefficient
  double mass_scale = 1.0;                             ///< multiplies the target's mass and inertia
};

/// Seed of grasp i's samples: StageSeed(run_seed, kRobustnessStream, i) (trials.json's
/// trials[i].robustness.seed). Sample k seeds std::mt19937_64 with SplitMix64(GraspSeed + k).
uint64_t RobustnessGraspSeed(uint64_t run_seed, int grasp);
uint64_t RobustnessSampleSeed(uint64_t run_seed, int grasp, int sample);

/// Sample k of grasp i, from a std::mt19937_64 seeded with RobustnessSampleSeed(run_seed, i, k).
/// Draw order (fixed, every draw made even for zero sigmas): offset x, y, z ~ N(0, position_sigma_m²)
/// each (so the offset's RMS length is sqrt(3) sigma); axis: three N(0, 1) normalised; angle ~
/// N(0, rotation_sigma²); friction scale 1 + r (2u - 1) and mass scale likewise, u ~ U[0, 1).
/// Uniforms are the top 53 bits of the generator, normals Box-Muller of two uniforms, so the draws do
/// not depend on the standard library's distributions.
Perturbation DrawPerturbation(const RobustnessParams& params, uint64_t run_seed, int grasp, int sample);

/// The grasp (frame O) with its frame moved to X_OG' = X_OG · translation(offset_G) · rotation(axis_G,
/// angle): p, t, the normals, the approach and X_CG moved rigidly together (a consistent grasp of the
/// same width). The grasp itself, unchanged, when offset and angle are zero.
base::Grasp PerturbedGrasp(const base::Grasp& grasp_O, const Perturbation& perturbation);

/// One perturbed repeat of a grasp.
struct RobustnessSample {
  Perturbation perturbation;
  Outcome outcome = Outcome::kNoContact;
  Phase failed_phase = Phase::kNone;
  double max_slip_from_close_m = 0.0;
  double max_slip_from_close_rad = 0.0;
  double min_normal_force_n = 0.0;
  long steps = 0;
  double sim_seconds = 0.0;
  double wall_seconds = 0.0;
};

/// The robustness of one grasp.
struct GraspRobustness {
  int index = 0;      ///< grasp index i (= TrialResult::index)
  uint64_t seed = 0;  ///< RobustnessGraspSeed(run seed, i)
  int samples = 0;
  int held = 0;
  double fraction = 0.0;                         ///< held / samples
  /// the Wilson 95 % interval of the fraction (base::WilsonInterval of held, samples): where the
  /// probability of holding under these perturbations lies, given `samples` repeats
  double ci95_low = 0.0, ci95_high = 1.0;
  double sim_seconds = 0.0, wall_seconds = 0.0;  ///< summed over the samples
  std::vector<RobustnessSample> runs;            ///< sample k is runs[k]
};

/// Every grasp's robustness of one run.
struct RobustnessRun {
  RobustnessParams params;
  uint64_t seed = 1;                    ///< the run seed
  std::vector<GraspRobustness> grasps;  ///< grasps[i] is grasp i
  double wall_seconds = 0.0;            ///< of the whole run
  /// grasps[k] with index == `index`, or nullptr
  const GraspRobustness* Find(int index) const;
};

/// Hears of each sample as it finishes (any worker thread, one call at a time, in completion order);
/// observes only. `finished` counts 1..total.
using RobustnessObserver = std::function<void(size_t finished, size_t total, const RobustnessSample& sample)>;

/// Runs params.samples perturbed repeats of every grasp (grasp i of grasps_O has index i), the
/// grasps x samples flattened onto `threads` threads. Each repeat is sim::RunTrial on
/// world.WithTargetScaled(mass_scale, friction_scale) (the world itself when both are 1) with the
/// PerturbedGrasp and `trial_params` (snapshots off). Results do not depend on `threads`. Throws
/// InputError for params out of range or samples 0.
RobustnessRun RunRobustness(const WorldModel& world, const std::vector<base::Grasp>& grasps_O,
                            const TrialParams& trial_params, const RobustnessParams& params, uint64_t run_seed,
                            int threads, const RobustnessObserver& observer = {});

/// The held trial whose robustness is surest: the highest lower bound of its 95 % interval (ties: the
/// higher fraction, then the lowest index), or -1 when no trial is held. A held trial without
/// robustness counts as 0 of 1. With the same number of samples per grasp this is the highest
/// fraction.
int MostRobustHeldTrial(const std::vector<TrialResult>& trials, const RobustnessRun& run);

/// trials.json's params.robustness: {samples, position_sigma_m, position_sigma_per_axis (true),
/// rotation_sigma_deg, friction_range, mass_range, best_by_robustness}.
nlohmann::json RobustnessParamsToJson(const RobustnessParams& params);

/// trials[i].robustness: {samples, held, fraction, fraction_ci95 ([low, high], Wilson 95 %), seed, outcomes (count per
/// outcome), sim_seconds, wall_seconds (null without wall time), runs: [{sample, outcome, failed_phase, offset_m (in
/// G), axis, angle_deg, friction_scale, mass_scale, max_slip_from_close_m, max_slip_from_close_rad, min_normal_force_n,
/// steps}]}.
nlohmann::json GraspRobustnessToJson(const GraspRobustness& robustness, bool wall_time = true);

}  // namespace graspsim::sim
