#include "pipeline/simulate.h"

#include <atomic>
#include <chrono>
#include <nlohmann/json.hpp>
#include <thread>

#include "base/error.h"
#include "sim/trial_report.h"

namespace graspsim::pipeline {

std::vector<Grasp> GraspsInTargetFrame(const GraspSet& set, const sim::WorldModel& world, const std::string& source) {
  if (set.frame == "O") return set.grasps;
  const Eigen::Isometry3d X_OW = world.scene().target().X_WO.inverse();
  Eigen::Isometry3d X_OF;
  if (set.frame == "W") {
    X_OF = X_OW;
  } else if (set.X_WF) {
    X_OF = X_OW * *set.X_WF;
  } else {
    throw InputError(source, "grasps are in frame '" + set.frame + "' but the file does not declare X_W" + set.frame +
                                 " (the pose of that frame in W); simulate takes frames O, W, or one with its pose");
  }
  std::vector<Grasp> out;
  out.reserve(set.grasps.size());
  for (const auto& g : set.grasps) out.push_back(TransformGrasp(g, X_OF));
  return out;
}

SimulateResult Simulate(const sim::WorldModel& world, const GraspSet& set, const SimulateParams& p,
                        const std::string& source) {
  SimulateResult r;
  r.seed = p.seed;
  r.grasps_O = GraspsInTargetFrame(set, world, source);
  if (p.top > 0 && static_cast<int>(r.grasps_O.size()) > p.top) r.grasps_O.resize(p.top);
  r.trial_params = sim::TrialParamsFromScene(world.scene());

  // trials, then margins of the held ones
  const auto t0 = std::chrono::steady_clock::now();
  r.trials = sim::RunTrials(world, r.grasps_O, r.trial_params, p.threads);
  if (p.margin) {
    std::vector<int> held;
    for (const auto& t : r.trials)
      if (t.outcome == sim::Outcome::kHeld) held.push_back(t.index);
    std::vector<double> margins(held.size(), 0.0);
    std::atomic<size_t> next{0};
    const auto worker = [&] {
      for (size_t i = next++; i < held.size(); i = next++)
        margins[i] = sim::HoldingMargin(world, r.grasps_O[held[i]], r.trial_params);
    };
    std::vector<std::thread> pool;
    for (int k = 1; k < std::min<int>(p.threads, static_cast<int>(held.size())); ++k) pool.emplace_back(worker);
    worker();
    for (auto& th : pool) th.join();
    for (size_t i = 0; i < held.size(); ++i) r.trials[held[i]].margin_m_s2 = margins[i];
  }
  r.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.best_held = sim::BestHeldTrial(r.trials);
  for (const auto& t : r.trials) r.held += t.outcome == sim::Outcome::kHeld;
  return r;
}

nlohmann::json SimulateToJson(const SimulateResult& r, const sim::WorldModel& world, const std::string& grasps_file,
                              bool wall_time) {
  nlohmann::json j = sim::TrialsDocument(world, r.trial_params, r.trials, r.seed, wall_time, r.wall_seconds);
  j["grasps_file"] = grasps_file;
  return j;
}

std::string SimulateForcesCsv(const SimulateResult& r) { return sim::ForcesCsv(r.trials); }

}  // namespace graspsim::pipeline
