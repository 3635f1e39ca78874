// bench physics: a full default pinch trial on scenes/pinch_test.yaml — steps/s, trials/s, real-time
// factor, on one thread and on two (the baseline is the single-thread run of the same invocation).
#include <chrono>
#include <ctime>
#include <filesystem>
#include <string>

#include "apps/bench.h"
#include "base/grasp.h"
#include "sim/bullet_hand.h"
#include "sim/scene.h"
#include "sim/trial.h"
#include "sim/world_model.h"

namespace graspsim::app {
namespace {

Grasp BoxPinch() {
  Grasp g;
  g.p = Eigen::Vector3d(-0.03, 0, 0);
  g.t = Eigen::Vector3d(0.03, 0, 0);
  g.normal_p = -Eigen::Vector3d::UnitX();
  g.normal_t = Eigen::Vector3d::UnitX();
  g.angle_rad = M_PI;
  g.width_m = 0.06;
  g.approach = Eigen::Vector3d::UnitZ();
  g.X_CG = GraspFrame(g.p, g.t, g.approach);
  return g;
}

// the scene from the working directory (a checkout) or next to the build tree (build/<preset>/bin)
std::string FindPinchScene() {
  namespace fs = std::filesystem;
  const fs::path rel = "scenes/pinch_test.yaml";
  if (fs::exists(rel)) return rel.string();
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    for (fs::path d = exe.parent_path(); !d.empty() && d != d.root_path(); d = d.parent_path()) {
      if (fs::exists(d / rel)) return (d / rel).string();
    }
  }
  return rel.string();  // LoadScene reports it missing
}

nlohmann::json RunPhysicsBench(const BenchContext& ctx) {
  const sim::Scene scene = sim::LoadScene(FindPinchScene());
  const auto world = sim::WorldModel::Compile(scene);
  const sim::TrialParams params = sim::TrialParamsFromScene(scene);
  const int n = ctx.quick ? 2 : 6;
  const std::vector<Grasp> grasps(n, BoxPinch());
  nlohmann::json runs = nlohmann::json::array();
  double base_trials_per_s = 0.0;
  for (int threads : {1, 2}) {
    const auto t0 = std::chrono::steady_clock::now();
    const std::clock_t c0 = std::clock();
    const auto results = sim::RunTrials(*world, grasps, params, threads);
    const double cpu = double(std::clock() - c0) / CLOCKS_PER_SEC;  // all threads of the process
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    long steps = 0;
    double sim_s = 0.0;
    int held = 0;
    for (const auto& r : results) {
      steps += r.steps;
      sim_s += r.sim_seconds;
      held += r.outcome == sim::Outcome::kHeld;
    }
    const double tps = n / wall;
    if (threads == 1) base_trials_per_s = tps;
    runs.push_back({{"threads", threads},
                    {"trials", n},
                    {"held", held},
                    {"wall_seconds", wall},
                    {"sim_seconds_per_trial", sim_s / n},
                    {"wall_seconds_per_trial", wall / n},
                    {"steps_per_second", steps / wall},
                    {"cpu_us_per_step", 1e6 * cpu / steps},
                    {"cpu_seconds_per_trial", cpu / n},
                    {"real_time_factor_per_core_cpu", sim_s / cpu},
                    {"trials_per_second", tps},
                    {"real_time_factor", sim_s / wall},
                    {"speedup_vs_1_thread", tps / base_trials_per_s}});
  }
  return {{"scene", "scenes/pinch_test.yaml"},
          {"time_step_s", scene.world.time_step_s},
          {"solver_iterations", scene.world.solver_iterations},
          {"runs", runs},
          {"note", "wall figures depend on machine load; cpu figures are process CPU time (std::clock)"},
          {"reference",
           "notes/bullet.md prototype: 134 us/step, 0.37 s per 2.7 s trial (Bullet, 1 core); MuJoCo 38 us/step"}};
}

const bool kRegistered = RegisterBenchStage(
    "physics", "full zero-g pinch trials: steps/s, trials/s, real-time factor (1 and 2 threads)", RunPhysicsBench);

}  // namespace
}  // namespace graspsim::app
