#include "sim/robustness.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <mutex>
#include <nlohmann/json.hpp>
#include <random>
#include <thread>
#include <tuple>

#include "base/clock.h"
#include "base/error.h"
#include "base/format.h"
#include "base/stats.h"
#include "sim/trial_report.h"

namespace graspsim::sim {

namespace {

// uniform in [0, 1) from the top 53 bits (independent of the standard library's distributions)
double Uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// N(0, 1) by Box-Muller of two uniforms (the first mapped to (0, 1] so the log is finite)
double Normal(std::mt19937_64& rng) {
  const double u1 = 1.0 - Uniform(rng);
  const double u2 = Uniform(rng);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

using base::Clock;
using base::SecondsSince;

}  // namespace

uint64_t RobustnessGraspSeed(uint64_t run_seed, int grasp) {
  return base::StageSeed(run_seed, kRobustnessStream, static_cast<uint64_t>(grasp));
}

uint64_t RobustnessSampleSeed(uint64_t run_seed, int grasp, int sample) {
  return base::SplitMix64(RobustnessGraspSeed(run_seed, grasp) + static_cast<uint64_t>(sample));
}

Perturbation DrawPerturbation(const RobustnessParams& p, uint64_t run_seed, int grasp, int sample) {
  Perturbation d;
  d.grasp = grasp;
  d.sample = sample;
  d.seed = RobustnessSampleSeed(run_seed, grasp, sample);
  std::mt19937_64 rng(d.seed);
  // every draw is made, in this order, whatever the sigmas: the stream of sample k never shifts
  for (int a = 0; a < 3; ++a) d.offset_G[a] = p.position_sigma_m * Normal(rng);
  Eigen::Vector3d axis;
  for (int a = 0; a < 3; ++a) axis[a] = Normal(rng);
  d.axis_G = axis.norm() > 1e-12 ? Eigen::Vector3d(axis.normalized()) : Eigen::Vector3d::UnitZ();
  d.angle_rad = p.rotation_sigma_deg * (M_PI / 180.0) * Normal(rng);
  d.friction_scale = 1.0 + p.friction_range * (2.0 * Uniform(rng) - 1.0);
  d.mass_scale = 1.0 + p.mass_range * (2.0 * Uniform(rng) - 1.0);
  return d;
}

base::Grasp PerturbedGrasp(const base::Grasp& g, const Perturbation& d) {
  if (d.offset_G.isZero(0.0) && d.angle_rad == 0.0) return g;
  Eigen::Isometry3d delta = Eigen::Isometry3d::Identity();
  delta.translation() = d.offset_G;
  delta.linear() = Eigen::AngleAxisd(d.angle_rad, d.axis_G).toRotationMatrix();
  // the rigid motion of O that takes G to G' = G · delta
  const Eigen::Isometry3d motion_O = g.X_CG * delta * g.X_CG.inverse();
  return base::TransformGrasp(g, motion_O);
}

const GraspRobustness* RobustnessRun::Find(int index) const {
  for (const auto& g : grasps)
    if (g.index == index) return &g;
  return nullptr;
}

RobustnessRun RunRobustness(const WorldModel& world, const std::vector<base::Grasp>& grasps_O,
                            const TrialParams& trial_params, const RobustnessParams& params, uint64_t run_seed,
                            int threads, const RobustnessObserver& observer) {
  ValidateRobustnessParams(params, "robustness");
  if (params.samples < 1) throw base::InputError("robustness", "samples must be at least 1");
  trial_params.Validate();
  const auto t0 = Clock::now();
  RobustnessRun run;
  run.params = params;
  run.seed = run_seed;
  const size_t n = static_cast<size_t>(params.samples);
  const size_t total = grasps_O.size() * n;
  std::vector<RobustnessSample> samples(total);
  TrialParams tp = trial_params;
  tp.record_snapshots = false;
  tp.analytic = false;  // a sample reports its outcome and slip, not the analytic check

  std::atomic<size_t> next{0};
  std::mutex mutex;  // guards error, finished and the observer
  std::exception_ptr error;
  size_t finished = 0;
  bool observer_failed = false;
  const auto worker = [&] {
    for (size_t j = next++; j < total; j = next++) {
      const int i = static_cast<int>(j / n), k = static_cast<int>(j % n);
      RobustnessSample& s = samples[j];
      try {
        s.perturbation = DrawPerturbation(params, run_seed, i, k);
        const Perturbation& d = s.perturbation;
        std::shared_ptr<const WorldModel> copy;
        if (d.mass_scale != 1.0 || d.friction_scale != 1.0)
          copy = world.WithTargetScaled(d.mass_scale, d.friction_scale);
        const auto ts = Clock::now();
        const TrialResult r = RunTrial(copy ? *copy : world, PerturbedGrasp(grasps_O[i], d), tp);
        s.wall_seconds = SecondsSince(ts);
        s.outcome = r.outcome;
        s.failed_phase = r.failed_phase;
        s.max_slip_from_close_m = r.max_slip_from_close_m;
        s.max_slip_from_close_rad = r.max_slip_from_close_rad;
        s.min_normal_force_n = r.min_normal_force_n;
        s.steps = r.steps;
        s.sim_seconds = r.sim_seconds;
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!error) error = std::current_exception();
        continue;
      }
      std::lock_guard<std::mutex> lock(mutex);
      ++finished;
      if (observer && !observer_failed) {
        try {
          observer(finished, total, s);
        } catch (...) {
          observer_failed = true;
          if (!error) error = std::current_exception();
        }
      }
    }
  };
  const int workers = std::max(1, std::min<int>(threads, static_cast<int>(total)));
  std::vector<std::thread> pool;
  for (int w = 1; w < workers; ++w) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);

  run.grasps.resize(grasps_O.size());
  for (size_t i = 0; i < grasps_O.size(); ++i) {
    GraspRobustness& g = run.grasps[i];
    g.index = static_cast<int>(i);
    g.seed = RobustnessGraspSeed(run_seed, g.index);
    g.samples = params.samples;
    g.runs.assign(samples.begin() + static_cast<std::ptrdiff_t>(i * n),
                  samples.begin() + static_cast<std::ptrdiff_t>((i + 1) * n));
    for (const auto& s : g.runs) {
      g.held += s.outcome == Outcome::kHeld;
      g.sim_seconds += s.sim_seconds;
      g.wall_seconds += s.wall_seconds;
    }
    g.fraction = static_cast<double>(g.held) / static_cast<double>(g.samples);
    std::tie(g.ci95_low, g.ci95_high) = base::WilsonInterval(g.held, g.samples);
  }
  run.wall_seconds = SecondsSince(t0);
  return run;
}

int MostRobustHeldTrial(const std::vector<TrialResult>& trials, const RobustnessRun& run) {
  int best = -1;
  double best_low = -1.0;
  int best_held = -1, best_samples = 1;  // the best fraction as best_held / best_samples
  for (const auto& t : trials) {
    if (t.outcome != Outcome::kHeld) continue;
    const GraspRobustness* g = run.Find(t.index);
    const int held = g ? g->held : 0, samples = g && g->samples > 0 ? g->samples : 1;
    const double low = base::WilsonInterval(held, samples).first;
    // the lower bound first, then the exact fractions held / samples; ties keep the lower index
    const long long lhs = static_cast<long long>(held) * best_samples;
    const long long rhs = static_cast<long long>(best_held) * samples;
    if (best < 0 || low > best_low || (low == best_low && (lhs > rhs || (lhs == rhs && t.index < best)))) {
      best = t.index;
      best_low = low;
      best_held = held;
      best_samples = samples;
    }
  }
  return best;
}

nlohmann::json RobustnessParamsToJson(const RobustnessParams& p) {
  return {{"samples", p.samples},
          {"position_sigma_m", p.position_sigma_m},
          {"position_sigma_per_axis", true},
          {"rotation_sigma_deg", p.rotation_sigma_deg},
          {"friction_range", p.friction_range},
          {"mass_range", p.mass_range},
          {"best_by_robustness", p.best_by_robustness}};
}

nlohmann::json GraspRobustnessToJson(const GraspRobustness& g, bool wall_time) {
  nlohmann::json outcomes = nlohmann::json::object();
  for (const Outcome o : TrialOutcomes()) outcomes[ToString(o)] = 0;
  nlohmann::json runs = nlohmann::json::array();
  for (const auto& s : g.runs) {
    outcomes[ToString(s.outcome)] = outcomes[ToString(s.outcome)].get<int>() + 1;
    const Perturbation& d = s.perturbation;
    runs.push_back({{"sample", d.sample},
                    {"outcome", ToString(s.outcome)},
                    {"failed_phase", s.failed_phase == Phase::kNone ? nlohmann::json(nullptr)
                                                                    : nlohmann::json(ToString(s.failed_phase))},
                    {"offset_m", {d.offset_G.x(), d.offset_G.y(), d.offset_G.z()}},
                    {"axis", {d.axis_G.x(), d.axis_G.y(), d.axis_G.z()}},
                    {"angle_deg", d.angle_rad * 180.0 / M_PI},
                    {"friction_scale", d.friction_scale},
                    {"mass_scale", d.mass_scale},
                    {"max_slip_from_close_m", s.max_slip_from_close_m},
                    {"max_slip_from_close_rad", s.max_slip_from_close_rad},
                    {"min_normal_force_n", s.min_normal_force_n},
                    {"steps", s.steps}});
  }
  return {{"samples", g.samples},
          {"held", g.held},
          {"fraction", g.fraction},
          {"fraction_ci95", {g.ci95_low, g.ci95_high}},
          {"seed", g.seed},
          {"outcomes", outcomes},
          {"sim_seconds", g.sim_seconds},
          {"wall_seconds", wall_time ? nlohmann::json(g.wall_seconds) : nlohmann::json(nullptr)},
          {"runs", runs}};
}

}  // namespace graspsim::sim
