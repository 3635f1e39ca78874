#include "sim/trial_params.h"

#include <cmath>
#include <string>
#include <utility>

#include "base/enum_names.h"
#include "base/error.h"
#include "base/format.h"

namespace graspsim::sim {

namespace {
// the one table of each enum's names
constexpr std::pair<Protocol, const char*> kProtocolNames[] = {{Protocol::kGraspsim, "graspsim"},
                                                               {Protocol::kDexGraspBench, "dexgraspbench"}};
constexpr std::pair<Verify, const char*> kVerifyNames[] = {
    {Verify::kOff, "off"}, {Verify::kNear, "near"}, {Verify::kAll, "all"}};
constexpr std::pair<RobustnessKey, const char*> kRobustnessKeyNames[] = {
    {RobustnessKey::kSamples, "samples"},
    {RobustnessKey::kPositionSigma, "position_sigma_m"},
    {RobustnessKey::kRotationSigma, "rotation_sigma_deg"},
    {RobustnessKey::kFrictionRange, "friction_range"},
    {RobustnessKey::kMassRange, "mass_range"}};
}  // namespace

const char* ToString(Protocol protocol) { return base::NameOf(kProtocolNames, protocol); }
std::optional<Protocol> ProtocolFromString(const std::string& name) { return base::ValueOf(kProtocolNames, name); }
std::string ProtocolNames() { return base::NameList(kProtocolNames); }
const char* ToString(Verify verify) { return base::NameOf(kVerifyNames, verify); }
std::optional<Verify> VerifyFromString(const std::string& name) { return base::ValueOf(kVerifyNames, name); }
std::string VerifyNames() { return base::NameList(kVerifyNames); }

void TrialParams::Validate() const {
  const auto pos = [](double v, const char* what) {
    if (!(v > 0.0) || !std::isfinite(v))
      throw base::InputError("trial parameters", std::string(what) + " must be positive");
  };
  pos(translation_tol_m, "translation tolerance");
  pos(rotation_tol_rad, "rotation tolerance");
  pos(approach_s, "approach_s");
  pos(close_speed, "close_speed");
  pos(close_max_s, "close_max_s");
  pos(settle_s, "settle_s");
  pos(pulse_s, "pulse_s");
  pos(push_translation_tol_m, "push_translation_tol_m");
  pos(push_rotation_tol_rad, "push_rotation_tol_rad");
  if (!(carry_residual > 0.0 && carry_residual <= 1.0))
    throw base::InputError("trial parameters", "carry_residual must be in (0, 1]");
  pos(torque_scale, "torque_scale");
  pos(hold_scale, "hold_scale");
  if (!(min_hold_force_n >= 0) || !std::isfinite(min_hold_force_n))
    throw base::InputError("trial parameters", "min_hold_force_n must be >= 0");
  if (linear_accel < 0 || angular_accel < 0) throw base::InputError("trial parameters", "accelerations must be >= 0");
  if (!(external_accel >= 0) || !std::isfinite(external_accel))
    throw base::InputError("trial parameters", "external_accel must be >= 0");
  pos(external_force_s, "external_force_s");
  pos(external_translation_tol_m, "external_translation_tol_m");
  pos(external_rotation_tol_rad, "external_rotation_tol_rad");
  if (backoff_m < 0) throw base::InputError("trial parameters", "backoff_m must be >= 0");
  if (!(timeline_dt_s >= 0) || !std::isfinite(timeline_dt_s))
    throw base::InputError("trial parameters", "timeline_dt_s must be >= 0 (0: no timeline)");
  pos(pinch_speed_m_s, "pinch_speed_m_s");
  pos(pinch_close_fraction, "pinch_close_fraction");
  if (!(pinch_palm_gap_m >= 0) || !std::isfinite(pinch_palm_gap_m))
    throw base::InputError("trial parameters", "pinch_palm_gap_m must be >= 0");
  if (!(pinch_clearance_m >= 0) || !(pinch_squeeze_m >= 0) || !std::isfinite(pinch_clearance_m) ||
      !std::isfinite(pinch_squeeze_m))
    throw base::InputError("trial parameters", "pinch_clearance_m and pinch_squeeze_m must be >= 0");
  if (!(near_band > 0.0 && near_band <= 1.0))
    throw base::InputError("trial parameters", "near_band must be in (0, 1], got " + base::FormatG(near_band));
  if (refine_factor < kMinRefineFactor || refine_factor > kMaxRefineFactor)
    throw base::InputError("trial parameters", "refine_factor must be from " + std::to_string(kMinRefineFactor) +
                                                   " to " + std::to_string(kMaxRefineFactor) + ", got " +
                                                   std::to_string(refine_factor));
  if (step_refinement < 1 || step_refinement > kMaxRefineFactor)
    throw base::InputError("trial parameters", "step_refinement must be from 1 to " + std::to_string(kMaxRefineFactor) +
                                                   ", got " + std::to_string(step_refinement));
}

double MaxTrialSeconds(const TrialParams& p) {
  const double grasp = p.approach_s + p.close_max_s + p.settle_s;
  if (p.protocol == Protocol::kDexGraspBench)
    return 6.0 * (grasp + p.external_force_s);  // the grasp made afresh per direction
  return grasp + 6.0 * 4.0 * p.pulse_s;         // six axes, four quarter pulses each
}

void CheckProtocolSteps(const TrialParams& params, double time_step_s, int solver_iterations,
                        const std::string& source) {
  const double steps = MaxTrialSeconds(params) / time_step_s;
  if (steps > kMaxStepsPerTrial)
    throw base::InputError(source, std::string(ToString(params.protocol)) + " with the scene's world.time_step " +
                                       base::FormatG(time_step_s) + " s gives " + base::FormatG(std::ceil(steps)) +
                                       " steps per trial, above the limit of " + base::FormatG(kMaxStepsPerTrial));
  const double work = std::ceil(steps) * solver_iterations;
  if (work > kMaxSolverWorkPerTrial)
    throw base::InputError(
        source, std::string(ToString(params.protocol)) + " with a step of " + base::FormatG(time_step_s) + " s and " +
                    std::to_string(solver_iterations) + " solver iterations gives " + base::FormatG(work, 3) +
                    " step-iterations per trial, above the limit of " + base::FormatG(kMaxSolverWorkPerTrial) +
                    " (a larger world.time_step or fewer world.solver_iterations)");
}

const char* RobustnessKeyName(RobustnessKey key) { return base::NameOf(kRobustnessKeyNames, key); }

std::string RobustnessValueProblem(RobustnessKey key, double v) {
  if (!std::isfinite(v)) return "must be finite, got " + base::FormatG(v);
  switch (key) {
    case RobustnessKey::kSamples:
      if (v != std::floor(v) || v < 1 || v > kMaxRobustnessSamples)
        return "must be an integer between 1 and " + std::to_string(kMaxRobustnessSamples) + ", got " +
               base::FormatG(v);
      return "";
    case RobustnessKey::kPositionSigma:
      if (v < 0) return "must be >= 0, got " + base::FormatG(v);
      if (v > kMaxRobustnessPositionSigmaM)
        return "must be at most " + base::FormatG(kMaxRobustnessPositionSigmaM) + " m, got " + base::FormatG(v);
      return "";
    case RobustnessKey::kRotationSigma:
      if (v < 0) return "must be >= 0, got " + base::FormatG(v);
      if (v > kMaxRobustnessRotationSigmaDeg)
        return "must be at most " + base::FormatG(kMaxRobustnessRotationSigmaDeg) + " deg, got " + base::FormatG(v);
      return "";
    case RobustnessKey::kFrictionRange:
    case RobustnessKey::kMassRange:
      if (!(v >= 0 && v < 1)) return "must be in [0, 1), got " + base::FormatG(v);
      return "";
  }
  return "";
}

void ValidateRobustnessParams(const RobustnessParams& p, const std::string& source) {
  const std::pair<RobustnessKey, double> values[] = {{RobustnessKey::kPositionSigma, p.position_sigma_m},
                                                     {RobustnessKey::kRotationSigma, p.rotation_sigma_deg},
                                                     {RobustnessKey::kFrictionRange, p.friction_range},
                                                     {RobustnessKey::kMassRange, p.mass_range}};
  if (p.samples != 0) {
    const std::string problem = RobustnessValueProblem(RobustnessKey::kSamples, p.samples);
    if (!problem.empty()) throw base::InputError(source, std::string("robustness samples ") + problem);
  }
  for (const auto& [key, value] : values) {
    const std::string problem = RobustnessValueProblem(key, value);
    if (!problem.empty())
      throw base::InputError(source, std::string("robustness ") + RobustnessKeyName(key) + " " + problem);
  }
}

}  // namespace graspsim::sim
