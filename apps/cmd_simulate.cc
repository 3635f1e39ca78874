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
#include "sim/trial_report.h"
#include "sim/world_model.h"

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
    GraspSet set = GraspSetFromJson(ReadJsonFile(o->grasps), o->grasps);
    if (set.frame != "O") {
      throw InputError(o->grasps, "grasps are in frame '" + set.frame + "'; simulate needs grasps in the object frame O");
    }
    if (o->top > 0 && static_cast<int>(set.grasps.size()) > o->top) set.grasps.resize(o->top);
    // the world model: every mesh loaded and decomposed once, shared by all trials
    std::vector<std::string> warnings;
    const std::shared_ptr<const sim::WorldModel> world = sim::WorldModel::Compile(scene, &warnings);
    if (!o->common.quiet)
      for (const auto& w : warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
    const sim::TrialParams params = sim::TrialParamsFromScene(scene);

    // trials, then margins of the held ones
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<sim::TrialResult> trials = sim::RunTrials(*world, set.grasps, params, threads);
    if (o->margin) {
      std::vector<int> held;
      for (const auto& r : trials)
        if (r.outcome == sim::Outcome::kHeld) held.push_back(r.index);
      std::vector<double> margins(held.size(), 0.0);
      std::atomic<size_t> next{0};
      std::vector<std::thread> pool;
      const auto worker = [&] {
        for (size_t i = next++; i < held.size(); i = next++)
          margins[i] = sim::HoldingMargin(*world, set.grasps[held[i]], params);
      };
      for (int k = 1; k < std::min<int>(threads, static_cast<int>(held.size())); ++k) pool.emplace_back(worker);
      worker();
      for (auto& th : pool) th.join();
      for (size_t i = 0; i < held.size(); ++i) trials[held[i]].margin_m_s2 = margins[i];
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

    // output
    nlohmann::json j = sim::TrialsDocument(*world, params, trials, o->common.seed, !o->no_wall_time, wall);
    j["grasps_file"] = o->grasps;
    const int held = j["summary"]["outcomes"][sim::ToString(sim::Outcome::kHeld)].get<int>();
    if (!o->forces.empty()) WriteFileAtomic(o->forces, sim::ForcesCsv(trials));
    WriteJsonAtomic(o->out, j);
    if (!o->common.quiet) {
      std::fprintf(stderr, "simulate: %zu trials, %d held, %.2f s simulated in %.2f s\n", trials.size(), held,
                   j["summary"]["sim_seconds"].get<double>(), wall);
    }
    exit_code = held > 0 ? kDone : kNegative;
  });
}

}  // namespace graspsim::app
