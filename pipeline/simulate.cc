#include "pipeline/simulate.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "base/clock.h"
#include "base/error.h"
#include "base/format.h"
#include "sim/trial_report.h"

namespace graspsim::pipeline {

std::vector<base::Grasp> GraspsInTargetFrame(const base::GraspSet& set, const sim::WorldModel& world,
                                             const std::string& source) {
  if (set.frame == "O") return set.grasps;
  const Eigen::Isometry3d X_OW = world.scene().target().X_WO.inverse();
  Eigen::Isometry3d X_OF;
  if (set.frame == "W") {
    X_OF = X_OW;
  } else if (set.X_WF) {
    X_OF = X_OW * *set.X_WF;
  } else {
    throw base::InputError(source,
                           "grasps are in frame '" + set.frame + "' but the file does not declare X_W" + set.frame +
                               " (the pose of that frame in W); simulate takes frames O, W, or one with its pose");
  }
  std::vector<base::Grasp> out;
  out.reserve(set.grasps.size());
  for (const auto& g : set.grasps) out.push_back(base::TransformGrasp(g, X_OF));
  return out;
}

namespace {

using base::Clock;
using base::SecondsSince;
constexpr double kProgressInterval_s = 0.25;  // at most four progress lines a second

std::string Seconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f s", s);
  return buf;
}

// "#5 held (slip 2.47 mm, 5.06 deg)", "#2 slipped in disturb (slip 8.12 mm, 10.21 deg)", "#3 collision in pre_grasp":
// the slip of the table's slip_mm and slip_deg, the larger of the slips from the end of settle and of close
std::string TrialLine(const sim::TrialResult& r) {
  std::string line = "#" + std::to_string(r.index) + " " + sim::ToString(r.outcome);
  if (r.failed_phase != sim::Phase::kNone) line += std::string(" in ") + sim::ToString(r.failed_phase);
  if (r.outcome == sim::Outcome::kHeld || r.outcome == sim::Outcome::kSlipped || r.outcome == sim::Outcome::kLost) {
    char buf[96];
    std::snprintf(buf, sizeof buf, " (slip %.2f mm, %.2f deg)", std::max(r.max_slip_m, r.max_slip_from_close_m) * 1000,
                  std::max(r.max_slip_rad, r.max_slip_from_close_rad) * 180 / M_PI);
    line += buf;
  }
  if (r.push.valid) line += " (" + sim::PushSummary(r.push) + ")";
  return line;
}

// Progress of n pieces of work done in any order: "4/10 <what> done: <detail>; 3.1 s elapsed,
// about 4.6 s left", the first and the last always, in between at most four lines a second.
class ProgressReporter {
 public:
  ProgressReporter(base::Diagnostics* diagnostics, std::string what, size_t total)
      : diagnostics_(diagnostics), what_(std::move(what)), total_(total), t0_(Clock::now()) {}
  // one piece done (any thread)
  void Done(const std::string& detail) {
    if (diagnostics_ == nullptr) return;
    std::lock_guard<std::mutex> lock(mutex_);
    const size_t finished = ++finished_;
    const double elapsed = SecondsSince(t0_);
    if (finished != 1 && finished != total_ && elapsed - last_s_ < kProgressInterval_s) return;
    last_s_ = elapsed;
    std::string line = std::to_string(finished) + "/" + std::to_string(total_) + " " + what_ + " done: " + detail +
                       "; " + Seconds(elapsed) + " elapsed";
    if (finished < total_)
      line += ", about " + Seconds(elapsed / static_cast<double>(finished) * static_cast<double>(total_ - finished)) +
              " left";
    diagnostics_->Progress("simulate", line);
  }

 private:
  base::Diagnostics* diagnostics_;
  std::string what_;
  size_t total_;
  Clock::time_point t0_;
  double last_s_ = -1.0;
  size_t finished_ = 0;
  std::mutex mutex_;
};

}  // namespace

void SimulateOptions::Validate() const {
  const auto check = [](const std::optional<double>& value, sim::RobustnessKey key, const char* name) {
    if (!value) return;
    const std::string problem = sim::RobustnessValueProblem(key, *value);
    if (!problem.empty()) throw base::InputError(name, problem);
  };
  if (samples) check(static_cast<double>(*samples), sim::RobustnessKey::kSamples, field::kSamples);
  check(position_sigma_m, sim::RobustnessKey::kPositionSigma, field::kPositionSigma);
  check(rotation_sigma_deg, sim::RobustnessKey::kRotationSigma, field::kRotationSigma);
  check(friction_range, sim::RobustnessKey::kFrictionRange, field::kFrictionRange);
  check(mass_range, sim::RobustnessKey::kMassRange, field::kMassRange);
  if (!(timeline_dt_s >= 0) || !std::isfinite(timeline_dt_s))
    throw base::InputError(field::kTimelineDt, "must be >= 0 (0: no timeline), got " + base::FormatG(timeline_dt_s));
}

SimulateSettings ResolveSimulation(const sim::Scene& scene, const SimulateOptions& o) {
  o.Validate();
  SimulateSettings s;
  // the trial: the scene's, the protocol and the timeline on top
  s.trial = scene.trial;
  if (o.protocol) {
    s.trial.protocol = *o.protocol;
    sim::CheckProtocolSteps(s.trial, scene.world.time_step_s, scene.world.solver_iterations, field::kProtocol);
  }
  s.trial.timeline_dt_s = o.timeline_dt_s;
  // the convergence gate: its reruns take refine_factor times the steps
  if (o.verify) {
    s.trial.verify = *o.verify;
    if (s.trial.verify != sim::Verify::kOff)
      sim::CheckProtocolSteps(s.trial, scene.world.time_step_s / s.trial.refine_factor,
                              scene.world.solver_iterations * s.trial.refine_factor, field::kVerify);
  }
  // robustness: the scene's trial.robustness, each option given on top
  s.robustness = scene.robustness;
  if (o.samples) s.robustness.samples = *o.samples;
  if (o.position_sigma_m) s.robustness.position_sigma_m = *o.position_sigma_m;
  if (o.rotation_sigma_deg) s.robustness.rotation_sigma_deg = *o.rotation_sigma_deg;
  if (o.friction_range) s.robustness.friction_range = *o.friction_range;
  if (o.mass_range) s.robustness.mass_range = *o.mass_range;
  if (o.best_by_robustness) s.robustness.best_by_robustness = true;
  sim::ValidateRobustnessParams(s.robustness, scene.path);
  if (s.robustness.samples == 0) {
    const char* needs = o.best_by_robustness   ? field::kBestByRobustness
                        : o.position_sigma_m   ? field::kPositionSigma
                        : o.rotation_sigma_deg ? field::kRotationSigma
                        : o.friction_range     ? field::kFrictionRange
                        : o.mass_range         ? field::kMassRange
                                               : nullptr;
    if (needs != nullptr) throw base::InputError(needs, std::string("needs ") + field::kSamples + " N");
  }
  // the margin bisects the palm's disturbance, which the DexGraspBench protocol does not use
  s.margin = o.margin;
  if (s.margin && s.trial.protocol == sim::Protocol::kDexGraspBench)
    throw base::InputError(field::kMargin, std::string("bisects the palm's disturbance acceleration, which the "
                                                       "dexgraspbench protocol does not use (it pushes with 10 m/s^2 x "
                                                       "mass); use ") +
                                               field::kProtocol + " graspsim");
  return s;
}

SimulateResult Simulate(const sim::WorldModel& world, const base::GraspSet& set, const SimulateParams& p,
                        const std::string& source, base::Diagnostics* diagnostics,
                        const TrialDoneCallback& on_trial_done) {
  const SimulateSettings settings = ResolveSimulation(world.scene(), p.options);
  SimulateResult r;
  r.seed = p.seed;
  r.grasps_O = GraspsInTargetFrame(set, world, source);
  if (p.top > 0 && static_cast<int>(r.grasps_O.size()) > p.top) r.grasps_O.resize(p.top);
  r.trial_params = settings.trial;
  const sim::RobustnessParams& rp = settings.robustness;
  // the command's work: every grasp's trial and its robustness repeats, refused before the first
  const double trials = static_cast<double>(r.grasps_O.size()) * (1.0 + rp.samples);
  if (trials > kMaxTrialsPerCommand)
    throw base::InputError("simulate",
                           std::to_string(r.grasps_O.size()) + " grasps x (1 + " + std::to_string(rp.samples) +
                               " robustness samples) is " + base::FormatG(trials) + " trials, more than " +
                               base::FormatG(kMaxTrialsPerCommand) +
                               " in one command (about a day of one core): give a smaller top or fewer robustness "
                               "samples, or split the grasps over a batch's shards");

  // trials, then margins of the held ones
  const auto t0 = Clock::now();
  const size_t n = r.grasps_O.size();
  if (diagnostics != nullptr && n > 0) {
    const int workers = std::max(1, std::min<int>(p.threads, static_cast<int>(n)));
    diagnostics->Progress("simulate", std::to_string(n) + (n == 1 ? " trial" : " trials") + " on " +
                                          std::to_string(workers) + (workers == 1 ? " thread" : " threads"));
  }
  ProgressReporter trial_progress(diagnostics, "trials", n);
  sim::TrialObserver observer;
  if (diagnostics != nullptr)
    observer.on_finished = [&](size_t, const sim::TrialResult& t) { trial_progress.Done(TrialLine(t)); };
  observer.on_trial_done = on_trial_done;
  r.trials = sim::RunTrials(world, r.grasps_O, r.trial_params, p.threads, observer);
  if (settings.margin) {
    std::vector<int> held;
    for (const auto& t : r.trials)
      if (t.outcome == sim::Outcome::kHeld) held.push_back(t.index);
    std::vector<double> margins(held.size(), 0.0);
    std::atomic<size_t> next{0};
    ProgressReporter margin_progress(diagnostics, "margins", held.size());
    const auto worker = [&] {
      for (size_t i = next++; i < held.size(); i = next++) {
        margins[i] = sim::HoldingMargin(world, r.grasps_O[held[i]], r.trial_params);
        char detail[64];
        std::snprintf(detail, sizeof detail, "#%d holds %.1f m/s^2", held[i], margins[i]);
        margin_progress.Done(detail);
      }
    };
    std::vector<std::thread> pool;
    for (int k = 1; k < std::min<int>(p.threads, static_cast<int>(held.size())); ++k) pool.emplace_back(worker);
    worker();
    for (auto& th : pool) th.join();
    for (size_t i = 0; i < held.size(); ++i) r.trials[held[i]].margin_m_s2 = margins[i];
  }
  if (rp.samples > 0) {
    ProgressReporter sample_progress(diagnostics, "robustness samples", n * static_cast<size_t>(rp.samples));
    sim::RobustnessObserver on_sample;
    if (diagnostics != nullptr)
      on_sample = [&](size_t, size_t, const sim::RobustnessSample& s) {
        sample_progress.Done("#" + std::to_string(s.perturbation.grasp) + " sample " +
                             std::to_string(s.perturbation.sample) + " " + sim::ToString(s.outcome));
      };
    r.robustness = sim::RunRobustness(world, r.grasps_O, r.trial_params, rp, p.seed, p.threads, on_sample);
  }
  r.wall_seconds = SecondsSince(t0);
  r.best_held = sim::BestHeldTrial(r.trials, r.robustness ? &*r.robustness : nullptr);
  for (const auto& t : r.trials) r.held += t.outcome == sim::Outcome::kHeld;
  return r;
}

nlohmann::json SimulateToJson(const SimulateResult& r, const sim::WorldModel& world, const std::string& grasps_file,
                              bool wall_time) {
  nlohmann::json j = sim::TrialsDocument(world, r.trial_params, r.trials, r.seed, wall_time, r.wall_seconds,
                                         r.robustness ? &*r.robustness : nullptr);
  j["grasps_file"] = grasps_file;
  return j;
}

std::string SimulateForcesCsv(const SimulateResult& r) {
  return sim::ForcesCsv(r.trials, r.robustness ? &*r.robustness : nullptr);
}

std::string TrialTableHeader(bool robust) {
  return std::string("\n  #  outcome      width_mm  grasp    angle_rad  slip_mm  slip_deg  min_force_N  ") +
         (robust ? "robust (95% CI)    " : "") + "phase\n";
}

std::string TrialTableRow(const sim::TrialResult& r, const sim::GraspRobustness* gr) {
  char line[320], fraction[48] = "";
  if (gr != nullptr)
    std::snprintf(fraction, sizeof fraction, "%4.2f [%4.2f, %4.2f]  ", gr->fraction, gr->ci95_low, gr->ci95_high);
  std::snprintf(line, sizeof line, "  %-2d %-12s %8.1f  %-7s  %9.4f  %7.2f  %8.2f  %11.2f  %s%s\n", r.index,
                sim::ToString(r.outcome), r.grasp_O.width_m * 1000, sim::ToString(r.grasp_type), r.grasp_O.angle_rad,
                std::max(r.max_slip_m, r.max_slip_from_close_m) * 1000,
                std::max(r.max_slip_rad, r.max_slip_from_close_rad) * 180 / M_PI, r.min_normal_force_n, fraction,
                r.failed_phase == sim::Phase::kNone ? "-" : sim::ToString(r.failed_phase));
  std::string row = line;
  // a verdict near a tolerance says so, and the convergence gate's rerun what it found
  std::string note;
  if (!r.margins.note.empty()) note = "near: " + r.margins.note;
  if (r.push.valid) note = sim::PushSummary(r.push);
  if (r.convergence.checked) {
    note += std::string(note.empty() ? "" : "; ") + "at 1/" + std::to_string(r.convergence.refine_factor) + " step " +
            (r.convergence.converged ? "the same" : std::string("was ") + sim::ToString(r.convergence.coarse_outcome));
  }
  if (!note.empty()) row.insert(row.size() - 1, "  (" + note + ")");
  return row;
}

nlohmann::json SimulateBrief(const SimulateResult& sim, bool wall_time) {
  double sim_total = 0.0;
  for (const auto& r : sim.trials) sim_total += r.sim_seconds;
  return {{"trials", sim.trials.size()},
          {"outcomes", sim::OutcomeCounts(sim.trials)},
          {"best_held", sim.best_held >= 0 ? nlohmann::json(sim.best_held) : nlohmann::json(nullptr)},
          {"sim_seconds", sim_total},
          {"seconds", wall_time ? nlohmann::json(sim.wall_seconds) : nlohmann::json(nullptr)}};
}

std::string SimulateTableLine(const SimulateResult& sim) {
  std::string robust_note;
  if (sim.robustness) {
    int samples_held = 0;
    for (const auto& g : sim.robustness->grasps) samples_held += g.held;
    robust_note = "; robustness " + std::to_string(sim.robustness->params.samples) + " samples per grasp, " +
                  std::to_string(samples_held) + " of " +
                  std::to_string(sim.robustness->params.samples * sim.trials.size()) + " held" +
                  (sim.robustness->params.best_by_robustness ? ", best by robustness" : "");
  }
  return "  simulate  " + std::to_string(sim.trials.size()) + " trials, " + std::to_string(sim.held) + " held" +
         robust_note + "\n";
}

}  // namespace graspsim::pipeline
