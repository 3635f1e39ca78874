#pragma once
/// The parameters of a trial and of its robustness sampling, as plain values (no Bullet, no scene):
/// what a scene's trial section sets (sim/scene.h), what the simulate stage's options overlay
/// (pipeline/simulate.h, ResolveSimulation) and what a trial runs with (sim/trial.h). Each value
/// is declared once, here, with its default (docs/physics.md, docs/robustness.md).
#include <cmath>
#include <optional>
#include <string>

namespace graspsim::sim {

/// The disturbance protocol (docs/physics.md, "Protocols"). kGraspsim: the palm shakes the grasp
/// along and about the axes of G (bang-bang pulses) and the verdict uses the slip in the palm, the
/// grip forces and the contacts. kDexGraspBench: the zero-gravity force-closure test of DexGraspBench
/// (BODex, ICRA 2025): for each of -x, +x, -y, +y, -z, +z of W in turn the grasp is made afresh and
/// an external force of 10 m/s² × the object's mass pushes the object for 2 s with the palm held
/// still; a direction passes while the object stays within 0.10 m and 180° of its initial pose, the
/// grasp passes (held) when all six do, stopping at the first failure.
enum class Protocol { kGraspsim, kDexGraspBench };
/// "graspsim", "dexgraspbench" (scene trial.protocol, trials.json's params.protocol)
const char* ToString(Protocol protocol);
/// The protocol of a name; nullopt for an unknown name.
std::optional<Protocol> ProtocolFromString(const std::string& name);
/// "graspsim or dexgraspbench": the names, for messages.
std::string ProtocolNames();

/// The convergence gate (docs/physics.md, "Near a tolerance and the convergence gate"): which trials
/// are run a second time at refined settings (the step TrialParams::refine_factor times smaller, the
/// solver's iterations that many times more), the refined verdict then being the trial's. kOff: none;
/// kNear: the trials whose deciding figures lie near a tolerance (TrialParams::near_band); kAll: every
/// trial.
enum class Verify { kOff, kNear, kAll };
/// "off", "near", "all" (scene trial.convergence.verify, --verify, trials.json)
const char* ToString(Verify verify);
/// The gate of a name; nullopt for an unknown name.
std::optional<Verify> VerifyFromString(const std::string& name);
/// "off, near or all": the names, for messages.
std::string VerifyNames();

/// The bounds of the convergence gate's values (docs/limits.md).
inline constexpr int kMinRefineFactor = 2;
inline constexpr int kMaxRefineFactor = 16;

/// A disturbance pulse (TrialParams::pulse_s) lasts at least this many steps.
inline constexpr int kMinStepsPerPulse = 10;

/// Trial parameters; defaults documented in docs/physics.md.
struct TrialParams {
  Protocol protocol = Protocol::kGraspsim;
  // the DexGraspBench protocol (kDexGraspBench)
  double external_accel = 10.0;              ///< m/s²: the external force is this × the object's mass
  double external_force_s = 2.0;             ///< s per direction
  double external_translation_tol_m = 0.10;  ///< a direction fails beyond this object translation
  double external_rotation_tol_rad = M_PI;   ///< or this rotation (180°: any rotation passes)
  // disturbance and verdict (docs/design.md §5 defaults; a scene's trial section sets them)
  double linear_accel = 2.0;        ///< m/s² palm acceleration along ±x, ±y, ±z of H
  double angular_accel = 20.0;      ///< rad/s² palm rotation about H's axes through G
  double translation_tol_m = 0.01;  ///< held: object origin moves at most this in H
  double rotation_tol_rad = 10.0 * M_PI / 180.0;
  // phases
  double backoff_m = 0.06;    ///< pre-grasp: palm backed off along -z of G
  double approach_s = 0.20;   ///< approach duration (smooth, zero end velocities)
  double close_speed = 1.0;   ///< rad/s (m/s) target speed of the closing joints
  double close_max_s = 1.00;  ///< close gives up after this (no_contact)
  double squeeze_s = 0.03;    ///< close continues this long after thumb and a finger first touch
  /// Narrow pairs (up to the hand's pinch width) are pinched by the fingertips when the hand has a
  /// <pinch>; false: every pair is grasped with the fingers' pads (the grasp type before the pinch)
  bool pinch = true;
  double pinch_speed_m_s = 0.05;    ///< pinch close: the tips' separation shrinks at this rate
  double pinch_clearance_m = 0.01;  ///< pinch pre-grasp: each tip this far outside the pair
  double pinch_squeeze_m = 0.02;    ///< pinch close: the commanded separation ends this far inside the pair
  /// the pinch is used only when the part leaves at least this gap above the palm's face at the pinch
  /// pose (within the palm's outline); a part that reaches closer is grasped with the pads at G
  double pinch_palm_gap_m = 0.005;
  /// pinch close: the pinch joints' motor limit, fraction of effort (the hold's level, so that the
  /// close hands over to the hold without a jump in the grip)
  double pinch_close_fraction = 0.5;
  double settle_s = 0.15;  ///< hold before the reference pose is taken
  /// disturbance quarter period: +a, -a, -a, +a of this each, per axis; the palm travels a·pulse_s²
  /// out and back (5 mm and 2.9 deg at the defaults, inside the tolerances: the carry rule below is
  /// what fails an object that the grip does not accelerate; docs/physics.md, "Held means carried")
  double pulse_s = 0.05;
  /// held needs the object carried: on every steady stretch of the linear pulses the mean contact
  /// force is within this fraction of m·a (TrialResult::wrench.force_rel); in (0, 1]. The torque
  /// residual is reported, not gated: for small inertias it follows the grip's compliance rather
  /// than the carry (a bar rocking 3 deg in a firm pinch misses I·alpha by 66 % on one stretch)
  double carry_residual = 0.5;
  // actuation
  double torque_scale = 1.0;   ///< multiplies every URDF effort (motor limits and holding torques)
  double hold_fraction = 0.5;  ///< holding torque of the closing finger joints, fraction of effort
  /// multiplies the holding torques and the thumb's holding limit after the close
  /// (a weak grip that still closes: hold_scale << 1)
  double hold_scale = 1.0;
  /// How the fingers hold after the close. false (default): only each finger's proximal closing joint
  /// presses with the holding torque; its other closing joints are position-held where the close left
  /// them (limit effort x hold_scale), so the finger pushes along its contact normal and does not curl
  /// past the object. true: every closing joint presses with a constant torque (before issue 13; the
  /// torque on the distal joints curls the fingers and drags the contacts, which lost free objects in
  /// settle). Kept for comparison in `bench physics`.
  bool squeeze_all_joints = false;
  /// held needs the thumb and the fingers opposing it each to carry at least this normal force (N) at
  /// every step of the disturbance (TrialResult::min_normal_force_n)
  double min_hold_force_n = 0.1;
  // contact and health
  double penetration_tol_m = 0.002;      ///< pre-grasp: deeper contact is a collision
  /// the approach: a hand link that touches the floating object and moves it beyond either of these
  /// (translation of its origin, rotation, from where it floated before the approach) ends the trial
  /// as pushed
  double push_translation_tol_m = 0.005;
  double push_rotation_tol_rad = 5.0 * M_PI / 180.0;
  double unstable_penetration_m = 0.02;  ///< deeper penetration during a trial is unstable
  double max_speed_m_s = 20.0;           ///< faster bodies are unstable
  double lost_distance_m = 0.05;         ///< object further than this from its reference: lost (trial stops)
  bool stop_early = true;                ///< stop a trial whose outcome is decided
  /// the hand as one Bullet multibody per branch of its kinematic palm (false: one multibody for the
  /// whole hand, the slower reference path kept as a test oracle; docs/physics.md)
  bool split_hand = true;
  /// solver stops iterating when the squared residual falls below this (0: always all iterations)
  double solver_residual_threshold = 0.0;
  /// record the states at the end of close and after the disturbance (TrialResult::after_close,
  /// after_disturb) and, with timeline_dt_s > 0, the timeline (TrialResult::timeline)
  bool record_snapshots = true;
  /// the timeline's sampling interval of simulated time, s (docs/physics.md, "Timeline"); 0: no timeline
  double timeline_dt_s = 0.02;
  /// run the analytic check at the end of settle (TrialResult::analytic); ε costs about 15-80 ms
  bool analytic = true;
  // near a tolerance and the convergence gate (docs/physics.md, "Near a tolerance and the convergence gate")
  /// a deciding figure is near its tolerance within this fraction of the tolerance on either side
  /// (the slips against translation_tol_m and rotation_tol_rad, the weakest grip against
  /// min_hold_force_n; DexGraspBench: the slips against its external tolerances); in (0, 1]
  double near_band = 0.25;
  Verify verify = Verify::kOff;  ///< which trials the gate runs again at refined settings
  int refine_factor = 4;         ///< the gate's refinement: step / refine_factor, iterations × refine_factor
  /// this trial's step is world.time_step / step_refinement and its solver runs world.solver_iterations
  /// × step_refinement iterations (1: the world's; the gate's reruns: refine_factor)
  int step_refinement = 1;
  /// Throws InputError when a value is out of range.
  void Validate() const;
};

/// The longest trial of the protocol divided by world.time_step may be at most this many steps.
inline constexpr double kMaxStepsPerTrial = 2.0e6;

/// Simulated seconds of the longest trial that `params` schedule with their protocol and phase
/// durations: the approach, the whole close, the settle and the disturbance (DexGraspBench: the
/// grasp made afresh for each of six directions).
double MaxTrialSeconds(const TrialParams& params);

/// The solver's work of one trial, steps x iterations per step (the cost of a trial is about
/// proportional to it: about 2 microseconds of one core per unit, measured at the defaults), may be
/// at most this: 1e8 is minutes of one core for one trial. The defaults use 5.1e5 (5,100 steps of
/// 0.5 ms at 100 iterations); the convergence gate's reruns use refine_factor^2 times that.
inline constexpr double kMaxSolverWorkPerTrial = 1.0e8;

/// Throws InputError(source, ...) when the trials of `params` at a step of `time_step_s` exceed
/// kMaxStepsPerTrial, or, with `solver_iterations` per step, kMaxSolverWorkPerTrial.
void CheckProtocolSteps(const TrialParams& params, double time_step_s, int solver_iterations,
                        const std::string& source);

/// Robustness sampling (sim/robustness.h, docs/robustness.md): each grasp repeated `samples` times
/// under seeded perturbations of the grasp pose, the target's friction and its mass. Scene
/// `trial.robustness`, command line `simulate --robustness N` and its `--robustness-*` options.
struct RobustnessParams {
  int samples = 0;                  ///< perturbed repeats per grasp; 0: off (1..kMaxRobustnessSamples when on)
  double position_sigma_m = 0.002;  ///< standard deviation of the grasp frame's offset along each axis of G, m
  double rotation_sigma_deg = 2.0;  ///< standard deviation of the grasp frame's rotation angle (random axis), deg
  double friction_range = 0.2;      ///< target friction x U(1 - r, 1 + r), r in [0, 1)
  double mass_range = 0.2;          ///< target mass (and inertia) x U(1 - r, 1 + r), r in [0, 1)
  /// summary.best_held: the held grasp with the highest robustness (ties: lowest index) instead of
  /// the first held grasp
  bool best_by_robustness = false;
};

/// Limits of RobustnessParams (documented in docs/robustness.md).
inline constexpr int kMaxRobustnessSamples = 1000;
inline constexpr double kMaxRobustnessPositionSigmaM = 0.05;
inline constexpr double kMaxRobustnessRotationSigmaDeg = 45.0;

/// The values of RobustnessParams, for range checks and their messages.
enum class RobustnessKey { kSamples, kPositionSigma, kRotationSigma, kFrictionRange, kMassRange };
/// The scene key of a value under trial.robustness: "samples", "position_sigma_m", ...
const char* RobustnessKeyName(RobustnessKey key);

/// "" when `value` is allowed for `key`, else the problem, e.g. "must be between 1 and 1000, got 0",
/// "must be >= 0, got -0.001", "must be in [0, 1), got 1". samples: an integer in
/// 1..kMaxRobustnessSamples; position sigma in [0, kMaxRobustnessPositionSigmaM] m; rotation sigma in
/// [0, kMaxRobustnessRotationSigmaDeg] deg; ranges in [0, 1); every value finite.
std::string RobustnessValueProblem(RobustnessKey key, double value);

/// Throws InputError(source, "<scene key>: <problem>") for the first value out of range (samples 0
/// is allowed: off).
void ValidateRobustnessParams(const RobustnessParams& params, const std::string& source);

}  // namespace graspsim::sim
