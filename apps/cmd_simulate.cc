// graspsim simulate: execute planned grasps in the zero-gravity Bullet world (DESIGN.md §5).
#include <chrono>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <atomic>
#include <sstream>
#include <thread>

#include "apps/cli.h"
#include "planner/error.h"
#include "planner/grasp.h"
#include "planner/io.h"
#include "sim/bullet_hand.h"
#include "sim/scene.h"
#include "sim/trial.h"

namespace graspsim::app {

namespace {

struct SimulateOptions {
  std::string scene;
  std::string grasps;
  std::string out;
  std::string forces;
  int top = 0;
  bool margin = false;
  bool no_wall_time = false;
  CommonOptions common;
};

const char* kOutcomes[] = {"held", "slipped", "lost", "no_contact", "collision", "unreachable", "unstable"};

std::string ForcesCsv(const std::vector<sim::TrialResult>& trials) {
  std::ostringstream s;
  s.precision(9);
  s << "trial,outcome";
  if (!trials.empty())
    for (const auto& [name, f] : trials[0].finger_forces_n) s << "," << name << "_n";
  s << ",min_normal_force_n,max_slip_m,max_slip_rad\n";
  for (const auto& r : trials) {
    s << r.index << "," << r.outcome;
    for (const auto& [name, f] : r.finger_forces_n) s << "," << f;
    s << "," << r.min_normal_force_n << "," << r.max_slip_m << "," << r.max_slip_rad << "\n";
  }
  return s.str();
}

}  // namespace

void RegisterSimulate(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<SimulateOptions>();
  auto* sub = app.add_subcommand("simulate", "Execute grasps in the zero-gravity world");
  sub->footer(
      "Each grasp (thumb on p, the four fingers on t, palm moving along +z of the grasp frame G, all in the\n"
      "target object's frame O) is executed by the URDF hand in a fresh zero-gravity Bullet world:\n"
      "pre-grasp (collision check), approach, close (torque-limited motors until thumb and fingers press),\n"
      "settle, disturb "
      "(palm accelerated along +-x, +-y, +-z and rotated about its axes; magnitudes from the scene's trial\n"
      "section, defaults 2 m/s^2 and 20 rad/s^2), verdict: held, slipped, lost, no_contact, collision,\n"
      "unreachable or unstable. Results are identical for any --threads. Exit 3 when no grasp is held.\n"
      "See docs/physics.md.");
  sub->add_option("--scene", o->scene, "Scene file (YAML, DESIGN.md §7)")->required();
  sub->add_option("--grasps", o->grasps, "Grasps file written by `graspsim plan` (frame O)")->required();
  sub->add_option("--out", o->out, "Trials JSON (written atomically)")->required();
  sub->add_option("--top", o->top, "Simulate only the first K grasps (0: all)")->check(CLI::NonNegativeNumber)->capture_default_str();
  sub->add_option("--forces", o->forces, "Also write per-trial finger forces as CSV");
  sub->add_flag("--margin", o->margin, "Also find each held grasp's holding margin (largest linear acceleration held, by bisection)");
  sub->add_flag("--no-wall-time", o->no_wall_time, "Write wall_seconds as null (byte-identical reruns)");
  AddCommonOptions(sub, o->common);
  sub->callback([o, &exit_code] {
    const int threads = ApplyCommonOptions(o->common);
    CheckWritablePath(o->out);
    if (!o->forces.empty()) CheckWritablePath(o->forces);
    // inputs: all validated before any trial runs
    const sim::Scene scene = sim::LoadScene(o->scene);
    const sim::HandModel hand = sim::HandModel::Load(scene.hand_urdf);
    if (!hand.has_hand_description()) {
      throw InputError(scene.hand_urdf, "the URDF has no <graspsim> hand description (urdf/README.md)");
    }
    if (!o->common.quiet)
      for (const auto& w : hand.warnings()) std::fprintf(stderr, "warning: %s\n", w.c_str());
    GraspSet set = GraspSetFromJson(ReadJsonFile(o->grasps), o->grasps);
    if (set.frame != "O") {
      throw InputError(o->grasps, "grasps are in frame '" + set.frame + "'; simulate needs grasps in the object frame O");
    }
    if (o->top > 0 && static_cast<int>(set.grasps.size()) > o->top) set.grasps.resize(o->top);
    const sim::TargetBody target = sim::PrepareTarget(scene);
    const sim::TrialParams params = sim::TrialParamsFromScene(scene);

    // trials, then margins of the held ones
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<sim::TrialResult> trials = sim::RunTrials(scene, hand, target, set.grasps, params, threads);
    if (o->margin) {
      std::vector<int> held;
      for (const auto& r : trials)
        if (r.outcome == "held") held.push_back(r.index);
      std::vector<double> margins(held.size(), 0.0);
      std::atomic<size_t> next{0};
      std::vector<std::thread> pool;
      const auto worker = [&] {
        for (size_t i = next++; i < held.size(); i = next++)
          margins[i] = sim::HoldingMargin(scene, hand, target, set.grasps[held[i]], params);
      };
      for (int k = 1; k < std::min<int>(threads, static_cast<int>(held.size())); ++k) pool.emplace_back(worker);
      worker();
      for (auto& th : pool) th.join();
      for (size_t i = 0; i < held.size(); ++i) trials[held[i]].margin_m_s2 = margins[i];
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

    // output
    nlohmann::json j;
    j["scene"] = o->scene;
    j["grasps_file"] = o->grasps;
    j["hand"] = scene.hand_urdf;
    j["frame"] = "O";
    j["seed"] = o->common.seed;
    j["max_opening_m"] = hand.max_opening_m();
    j["params"] = {{"time_step_s", scene.world.time_step_s},
                   {"solver_iterations", scene.world.solver_iterations},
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
                   {"hold_fraction", params.hold_fraction}};
    nlohmann::json arr = nlohmann::json::array();
    std::map<std::string, int> counts;
    for (const char* k : kOutcomes) counts[k] = 0;
    nlohmann::json best = nullptr;
    double sim_total = 0.0;
    for (const auto& r : trials) {
      arr.push_back(sim::TrialToJson(r, !o->no_wall_time));
      ++counts[r.outcome];
      sim_total += r.sim_seconds;
      if (best.is_null() && r.outcome == "held") best = r.index;
    }
    j["trials"] = arr;
    j["summary"] = {{"trials", trials.size()}, {"outcomes", counts}, {"best_held", best}, {"sim_seconds", sim_total}};
    j["wall_seconds"] = o->no_wall_time ? nlohmann::json(nullptr) : nlohmann::json(wall);
    if (!o->forces.empty()) WriteFileAtomic(o->forces, ForcesCsv(trials));
    WriteJsonAtomic(o->out, j);
    if (!o->common.quiet) {
      std::fprintf(stderr, "simulate: %zu trials, %d held, %.2f s simulated in %.2f s\n", trials.size(), counts["held"],
                   sim_total, wall);
    }
    exit_code = counts["held"] > 0 ? kDone : kNegative;
  });
}

}  // namespace graspsim::app
