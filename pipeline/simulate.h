#pragma once
/// Stage 6, simulate: each grasp executed by the URDF hand in the zero-g
/// world against the scene's (true) target (docs/physics.md).
#include <functional>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

#include "base/diagnostics.h"
#include "base/grasp.h"
#include "sim/robustness.h"
#include "sim/trial.h"
#include "sim/world_model.h"

namespace graspsim::pipeline {

struct SimulateParams {
  int top = 0;          ///< simulate only the first K grasps (0: all)
  bool margin = false;  ///< also find each held grasp's holding margin (bisection, slower)
  int threads = 1;      ///< results do not depend on it
  uint64_t seed = 1;    ///< the run seed, recorded; the robustness samples draw from it (nominal trials draw nothing)
  /// Robustness sampling (sim/robustness.h, docs/robustness.md): each grasp also repeated `samples`
  /// times under seeded perturbations. nullopt: the scene's trial.robustness (off when the scene has none).
  std::optional<sim::RobustnessParams> robustness;
  /// The disturbance protocol; nullopt: the scene's trial.protocol (default graspsim).
  std::optional<sim::Protocol> protocol;
  /// the trials' timeline interval, s (sim::TrialParams::timeline_dt_s; 0: no timeline)
  double timeline_dt_s = sim::TrialParams{}.timeline_dt_s;
};

struct SimulateResult {
  std::vector<base::Grasp> grasps_O;     ///< the grasps executed, target frame O
  std::vector<sim::TrialResult> trials;  ///< trial i is grasp i
  sim::TrialParams trial_params;
  /// index of the first held trial, or with robustness.params.best_by_robustness the held trial with
  /// the highest robustness (ties: the lowest index); -1 when none is held
  int best_held = -1;
  /// the robustness of every trial when sampling was on
  std::optional<sim::RobustnessRun> robustness;
  int held = 0;
  double wall_seconds = 0.0;
  uint64_t seed = 1;
};

/// The grasps of a set in the target's frame O: frame O as it is, frame W
/// through the scene's X_WO, any other frame F through the set's X_WF.
/// Throws InputError naming `source` for a frame F other than O and W without X_WF.
std::vector<base::Grasp> GraspsInTargetFrame(const base::GraspSet& set, const sim::WorldModel& world,
                                             const std::string& source);

/// Hears of trial k as soon as trials 0..k are done: in index order whatever
/// the thread count, one call at a time, from a worker thread
/// (sim::TrialObserver::on_trial_done). Before the margins are found.
using TrialDoneCallback = std::function<void(size_t index, const sim::TrialResult& result)>;

/// `--margin` bisects the palm's disturbance acceleration, which the DexGraspBench protocol
/// does not use (it pushes with a fixed force): throws InputError("--margin", ...) when margins
/// are asked for under it. `protocol` is the option's value ("" : the scene's trial.protocol).
void CheckMarginProtocol(bool margin, const std::string& protocol, const sim::Scene& scene);

/// Runs the trials (and margins) of `grasps` (any frame GraspsInTargetFrame accepts).
/// With `diagnostics`, reports progress: "simulate: 4/10 trials done: #5 held
/// (...); 3.1 s elapsed, about 4.6 s left" in completion order, at most about
/// four lines a second (the first and the last trial always), and the same
/// for margins and robustness samples (after the margins). `on_trial_done`
/// changes nothing in the result. Throws InputError for robustness params out
/// of range, best_by_robustness without samples, or margins under the DexGraspBench protocol.
SimulateResult Simulate(const sim::WorldModel& world, const base::GraspSet& grasps, const SimulateParams& params,
                        const std::string& source, base::Diagnostics* diagnostics = nullptr,
                        const TrialDoneCallback& on_trial_done = {});

/// trials.json: sim::TrialsDocument's keys and "grasps_file" (the grasps file
/// as named by the caller). Without wall time every wall-clock figure is null.
nlohmann::json SimulateToJson(const SimulateResult& result, const sim::WorldModel& world,
                              const std::string& grasps_file, bool wall_time = true);

/// Per-trial finger forces as CSV.
std::string SimulateForcesCsv(const SimulateResult& result);

}  // namespace graspsim::pipeline
