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
#include "sim/trial_params.h"
#include "sim/world_model.h"

namespace graspsim::pipeline {

/// The fields of the simulate stage's options, as errors name them (docs/pipeline.md, "The simulation's options").
/// The command line, batch manifests and Python spell them their own way and translate at their edge
/// (base::WithNames).
namespace field {
inline constexpr char kProtocol[] = "trial.protocol";
inline constexpr char kSamples[] = "trial.robustness.samples";
inline constexpr char kPositionSigma[] = "trial.robustness.position_sigma_m";
inline constexpr char kRotationSigma[] = "trial.robustness.rotation_sigma_deg";
inline constexpr char kFrictionRange[] = "trial.robustness.friction_range";
inline constexpr char kMassRange[] = "trial.robustness.mass_range";
inline constexpr char kBestByRobustness[] = "trial.robustness.best_by_robustness";
inline constexpr char kMargin[] = "simulate.margin";
inline constexpr char kTimelineDt[] = "simulate.timeline_dt";
inline constexpr char kVerify[] = "trial.convergence.verify";
}  // namespace field

/// What a caller sets on top of the scene's trial section (sim::Scene::trial and ::robustness): a
/// field left unset keeps the scene's value. One struct for every door (the `simulate` and `run`
/// commands, a batch manifest, Python), overlaid in one order: defaults, then the scene file, then
/// these options. ResolveSimulation applies them and makes every check once.
struct SimulateOptions {
  std::optional<sim::Protocol> protocol;     ///< trial.protocol
  std::optional<int> samples;                ///< trial.robustness.samples (1..sim::kMaxRobustnessSamples)
  std::optional<double> position_sigma_m;    ///< trial.robustness.position_sigma_m
  std::optional<double> rotation_sigma_deg;  ///< trial.robustness.rotation_sigma_deg
  std::optional<double> friction_range;      ///< trial.robustness.friction_range
  std::optional<double> mass_range;          ///< trial.robustness.mass_range
  bool best_by_robustness = false;           ///< trial.robustness.best_by_robustness (true: on)
  bool margin = false;                       ///< simulate.margin: each held grasp's holding margin (slower)
  double timeline_dt_s = sim::TrialParams{}.timeline_dt_s;  ///< simulate.timeline_dt, s (0: no timeline)
  std::optional<sim::Verify> verify;  ///< trial.convergence.verify: which trials the convergence gate runs again

  /// The checks that need no scene: every value given in range. Throws InputError(field, problem),
  /// e.g. ("trial.robustness.friction_range", "must be in [0, 1), got 1").
  void Validate() const;
};

/// What the simulate stage runs with.
struct SimulateSettings {
  sim::TrialParams trial;            ///< the scene's trial parameters, protocol and timeline applied
  sim::RobustnessParams robustness;  ///< samples 0: off
  bool margin = false;
};

/// The scene's trial section with `options` on top, every rule checked once: the values' ranges
/// (Validate), the protocol's longest trial against the scene's world.time_step
/// (sim::kMaxStepsPerTrial; with the convergence gate on, at its refined step), margins only under the graspsim
/// protocol (the DexGraspBench protocol pushes with a fixed force), and best_by_robustness or a perturbation's size
/// only with samples. Throws InputError(field, problem) for an option's value, InputError(scene file, problem) for the
/// scene's own.
SimulateSettings ResolveSimulation(const sim::Scene& scene, const SimulateOptions& options);

/// The most trials one Simulate call (one `simulate` or `run` command) runs: grasps x (1 +
/// robustness samples). A trial costs about a second of one core at the converged defaults, so
/// this is about a day; a batch's items are each their own command.
inline constexpr double kMaxTrialsPerCommand = 1.0e5;

struct SimulateParams {
  int top = 0;              ///< simulate only the first K grasps (0: all)
  SimulateOptions options;  ///< over the scene's trial section (ResolveSimulation)
  int threads = 1;          ///< results do not depend on it
  uint64_t seed = 1;  ///< the run seed, recorded; the robustness samples draw from it (nominal trials draw nothing)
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

/// Runs the trials (and margins) of `grasps` (any frame GraspsInTargetFrame accepts).
/// With `diagnostics`, reports progress: "simulate: 4/10 trials done: #5 held
/// (...); 3.1 s elapsed, about 4.6 s left" in completion order, at most about
/// four lines a second (the first and the last trial always), and the same
/// for margins and robustness samples (after the margins). `on_trial_done`
/// changes nothing in the result. Throws InputError for the options that
/// ResolveSimulation refuses.
SimulateResult Simulate(const sim::WorldModel& world, const base::GraspSet& grasps, const SimulateParams& params,
                        const std::string& source, base::Diagnostics* diagnostics = nullptr,
                        const TrialDoneCallback& on_trial_done = {});

/// trials.json: sim::TrialsDocument's keys and "grasps_file" (the grasps file
/// as named by the caller). Without wall time every wall-clock figure is null.
nlohmann::json SimulateToJson(const SimulateResult& result, const sim::WorldModel& world,
                              const std::string& grasps_file, bool wall_time = true);

/// Per-trial finger forces as CSV.
std::string SimulateForcesCsv(const SimulateResult& result);

/// The run table's header line of the trials (after a blank line), with a `robust` column when
/// the trials were sampled.
std::string TrialTableHeader(bool robust);
/// The run table's row of one trial: the slip columns are the larger of the slip from the end of
/// close and from the end of settle; `robustness` (null: no column) the grasp's sampled fraction.
std::string TrialTableRow(const sim::TrialResult& trial, const sim::GraspRobustness* robustness);
/// report.json's stages.simulate: trials, outcomes, best_held, sim_seconds, seconds (null without
/// wall time).
nlohmann::json SimulateBrief(const SimulateResult& result, bool wall_time);
/// The run table's line of the simulate stage (trials, held, the robustness samples).
std::string SimulateTableLine(const SimulateResult& result);

}  // namespace graspsim::pipeline
