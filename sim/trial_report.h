#pragma once
/// The trials document (trials.json) shared by `simulate` and `run`.
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "sim/robustness.h"
#include "sim/trial.h"

namespace graspsim::sim {

/// Every outcome, in report order.
const std::vector<Outcome>& TrialOutcomes();

/// Counts per outcome, keyed by the JSON names (every outcome present, zero when unseen).
nlohmann::json OutcomeCounts(const std::vector<TrialResult>& trials);

/// Index of the first held trial, or -1.
int BestHeldTrial(const std::vector<TrialResult>& trials);

/// summary.best_held: the first held trial, or with `robustness` whose params say
/// best_by_robustness the most robust held trial (MostRobustHeldTrial); -1 when none is held.
int BestHeldTrial(const std::vector<TrialResult>& trials, const RobustnessRun* robustness);

/// trials.json: scene, scene_hash (FileContentHash of the scene file; null when it cannot be read),
/// hand, frame O, seed, params, trials, summary (scene and hand from the compiled world). With
/// `wall_time` false every wall-clock figure is null (byte-identical reruns).
/// With `robustness` (docs/robustness.md): params.robustness, trials[i].robustness,
/// summary.best_by ("robustness" or "first_held") and summary.robustness {samples, held,
/// sim_seconds, wall_seconds}; without it the document is as before.
nlohmann::json TrialsDocument(const WorldModel& world, const TrialParams& params,
                              const std::vector<TrialResult>& trials, unsigned long long seed, bool wall_time,
                              double wall_seconds, const RobustnessRun* robustness = nullptr);

/// The hex hash (32 digits, base/content_cache.h ContentHasher) of a file's bytes: trials.json's
/// "scene_hash", by which `snapshot --trials` knows that a trials file was written for a scene.
/// Empty when the file cannot be read.
std::string FileContentHash(const std::string& path);

/// The trial line of the hand pictures: "trial 3  fingers  slipped  slip 7.66 mm / 27.97° from close
/// (failed in disturb)" (the phase part only when it failed); for a pushed trial `struck`
/// (PushSummary) replaces the slip: "trial 0  pinch  pushed  struck by hand link 'little_distal' at
/// t 0.130 s, moved 0.84 mm / 5.45 deg  (failed in approach)".
std::string TrialPictureLine(int index, const std::string& grasp_type, const std::string& outcome,
                             double slip_from_close_m, double slip_from_close_rad, const std::string& failed_phase,
                             const std::string& struck = "");

/// "struck by hand link 'little_distal' at t 0.130 s, moved 0.84 mm / 5.45 deg": a pushed trial's strike
/// (TrialResult::push), "" when there was none.
std::string PushSummary(const TrialResult::Push& push);

/// What physics uses for a compiled body, without process-dependent fields
/// (no timing, no cache use), so reports stay byte-identical: {"surrogate",
/// "volume_m3", "mass_kg", "collision": {"method", "convex", "parts",
/// "hull_volume_ratio", "parts_volume_ratio", "max_mesh_to_hulls_mm",
/// "max_hulls_to_mesh_mm"}}.
nlohmann::json BodyModelJson(const BodyModel& body);

/// Per-trial finger forces as CSV (trial, outcome, one column per finger, ...); with
/// `robustness` a last column `robustness` (the trial's fraction held, empty when it has none).
std::string ForcesCsv(const std::vector<TrialResult>& trials, const RobustnessRun* robustness = nullptr);

}  // namespace graspsim::sim
