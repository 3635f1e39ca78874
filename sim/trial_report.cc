#include "sim/trial_report.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <sstream>

#include "base/content_cache.h"
#include "base/format.h"

namespace graspsim::sim {

const std::vector<Outcome>& TrialOutcomes() {
  static const std::vector<Outcome> k = {Outcome::kHeld,      Outcome::kSlipped,   Outcome::kLost,
                                         Outcome::kNoContact, Outcome::kCollision, Outcome::kUnreachable,
                                         Outcome::kUnstable,  Outcome::kPushed,    Outcome::kError};
  return k;
}

nlohmann::json OutcomeCounts(const std::vector<TrialResult>& trials) {
  nlohmann::json counts = nlohmann::json::object();
  for (const Outcome k : TrialOutcomes()) counts[ToString(k)] = 0;
  for (const auto& r : trials) counts[ToString(r.outcome)] = counts[ToString(r.outcome)].get<int>() + 1;
  return counts;
}

int BestHeldTrial(const std::vector<TrialResult>& trials) {
  for (const auto& r : trials)
    if (r.outcome == Outcome::kHeld) return r.index;
  return -1;
}

int BestHeldTrial(const std::vector<TrialResult>& trials, const RobustnessRun* robustness) {
  if (robustness != nullptr && robustness->params.best_by_robustness) return MostRobustHeldTrial(trials, *robustness);
  return BestHeldTrial(trials);
}

nlohmann::json TrialsDocument(const WorldModel& world, const TrialParams& params,
                              const std::vector<TrialResult>& trials, unsigned long long seed, bool wall_time,
                              double wall_seconds, const RobustnessRun* robustness) {
  const Scene& scene = world.scene();
  const HandModel& hand = world.hand();
  nlohmann::json j;
  j["scene"] = scene.path;
  const std::string scene_hash = FileContentHash(scene.path);
  j["scene_hash"] = scene_hash.empty() ? nlohmann::json(nullptr) : nlohmann::json(scene_hash);
  j["hand"] = scene.hand_urdf;
  j["frame"] = "O";
  j["seed"] = seed;
  j["max_opening_m"] = hand.max_opening_m();
  j["params"] = {{"time_step_s", scene.world.time_step_s},
                 {"solver_iterations", scene.world.solver_iterations},
                 {"warm_start", scene.world.warm_start},
                 {"gravity", {scene.world.gravity.x(), scene.world.gravity.y(), scene.world.gravity.z()}},
                 {"linear_accel", params.linear_accel},
                 {"angular_accel", params.angular_accel},
                 {"translation_tol_m", params.translation_tol_m},
                 {"rotation_tol_rad", params.rotation_tol_rad},
                 {"backoff_m", params.backoff_m},
                 {"approach_s", params.approach_s},
                 {"close_max_s", params.close_max_s},
                 {"settle_s", params.settle_s},
                 {"pulse_s", params.pulse_s},
                 {"carry_residual", params.carry_residual},
                 {"hold_fraction", params.hold_fraction},
                 {"min_hold_force_n", params.min_hold_force_n},
                 {"protocol", ToString(params.protocol)},
                 {"squeeze_all_joints", params.squeeze_all_joints},
                 {"timeline_dt_s", params.record_snapshots ? params.timeline_dt_s : 0.0},
                 {"convergence",
                  {{"verify", ToString(params.verify)},
                   {"near_band", params.near_band},
                   {"refine_factor", params.refine_factor}}}};
  if (robustness != nullptr) j["params"]["robustness"] = RobustnessParamsToJson(robustness->params);
  nlohmann::json arr = nlohmann::json::array();
  double sim_total = 0.0;
  for (const auto& r : trials) {
    nlohmann::json t = TrialToJson(r, wall_time);
    if (robustness != nullptr) {
      const GraspRobustness* g = robustness->Find(r.index);
      t["robustness"] = g ? GraspRobustnessToJson(*g, wall_time) : nlohmann::json(nullptr);
    }
    arr.push_back(std::move(t));
    sim_total += r.sim_seconds;
  }
  j["trials"] = arr;
  const int best = BestHeldTrial(trials, robustness);
  int near = 0, checked = 0, changed = 0;
  for (const auto& r : trials) {
    near += !r.margins.near.empty();
    checked += r.convergence.checked;
    changed += r.convergence.checked && !r.convergence.converged;
  }
  j["summary"] = {{"trials", trials.size()},
                  {"outcomes", OutcomeCounts(trials)},
                  {"best_held", best >= 0 ? nlohmann::json(best) : nlohmann::json(nullptr)},
                  {"sim_seconds", sim_total},
                  {"near_tolerance", near},
                  {"convergence", {{"checked", checked}, {"changed", changed}}}};
  if (robustness != nullptr) {
    int samples = 0, held = 0;
    double sim_seconds = 0.0;
    for (const auto& g : robustness->grasps) {
      samples += g.samples;
      held += g.held;
      sim_seconds += g.sim_seconds;
    }
    j["summary"]["best_by"] = robustness->params.best_by_robustness ? "robustness" : "first_held";
    j["summary"]["robustness"] = {
        {"samples", samples},
        {"held", held},
        {"sim_seconds", sim_seconds},
        {"wall_seconds", wall_time ? nlohmann::json(robustness->wall_seconds) : nlohmann::json(nullptr)}};
  }
  j["wall_seconds"] = wall_time ? nlohmann::json(wall_seconds) : nlohmann::json(nullptr);
  return j;
}

std::string FileContentHash(const std::string& path) {
  if (path.empty()) return "";
  std::ifstream in(path, std::ios::binary);
  if (!in) return "";
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) return "";
  base::ContentHasher h;
  h.Add(bytes.data(), bytes.size());
  return h.Finish().Hex();
}

std::string TrialPictureLine(int index, const std::string& grasp_type, const std::string& outcome,
                             double slip_from_close_m, double slip_from_close_rad, const std::string& failed_phase,
                             const std::string& struck) {
  std::string line = "trial " + std::to_string(index) + "  " + grasp_type + "  " + outcome + "  " +
                     (struck.empty() ? "slip " + base::FormatFixed(slip_from_close_m * 1000, 2) + " mm / " +
                                           base::FormatFixed(slip_from_close_rad * 180 / M_PI, 2) + "\u00b0 from close"
                                     : struck);
  if (!failed_phase.empty()) line += "  (failed in " + failed_phase + ")";
  return line;
}

std::string PushSummary(const TrialResult::Push& push) {
  if (!push.valid) return "";
  return "struck by " + push.link + " at t " + base::FormatFixed(push.time_s, 3) + " s, moved " +
         base::FormatFixed(push.moved_m * 1000, 2) + " mm / " + base::FormatFixed(push.moved_rad * 180 / M_PI, 2) +
         " deg";
}

std::string ForcesCsv(const std::vector<TrialResult>& trials, const RobustnessRun* robustness) {
  std::ostringstream s;
  s.precision(9);
  s << "trial,outcome";
  if (!trials.empty())
    for (const auto& [name, f] : trials[0].finger_forces_n) s << "," << name << "_n";
  s << ",min_normal_force_n,max_slip_m,max_slip_rad" << (robustness ? ",robustness" : "") << "\n";
  for (const auto& r : trials) {
    s << r.index << "," << ToString(r.outcome);
    for (const auto& [name, f] : r.finger_forces_n) s << "," << f;
    s << "," << r.min_normal_force_n << "," << r.max_slip_m << "," << r.max_slip_rad;
    if (robustness) {
      s << ",";
      if (const GraspRobustness* g = robustness->Find(r.index)) s << g->fraction;
    }
    s << "\n";
  }
  return s.str();
}

nlohmann::json BodyModelJson(const BodyModel& b) {
  const ConvexDecomposition& c = b.collision;
  return {{"surrogate", b.surrogate},
          {"volume_m3", b.volume_m3},
          {"mass_kg", b.mass_kg},
          {"collision",
           {{"method", b.decomposition},
            {"convex", b.convex},
            {"parts", b.parts_B.size()},
            {"hull_volume_ratio", b.hull_volume_ratio},
            {"parts_volume_ratio", c.parts_volume_ratio},
            {"max_mesh_to_hulls_mm", 1e3 * c.max_mesh_to_hulls_m},
            {"max_hulls_to_mesh_mm", 1e3 * c.max_hulls_to_mesh_m}}}};
}

}  // namespace graspsim::sim
