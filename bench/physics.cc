// bench physics: (1) the prism set (sim/prisms.h): held rate of exact antipodal pinches on generated
// bars, boxes and hexagonal prisms, the same with the pre-issue-13 hold (every closing joint pressing,
// the baseline of the same run), verdict stability under 1 mm / 1 deg shifts, and convergence (the
// verdict at a quarter of the time step with 4x the solver iterations); (2) throughput: a full
// default pinch trial on scenes/pinch_test.yaml, steps/s, trials/s, real-time factor on one thread and
// on two (the baseline is the single-thread run of the same invocation); (3) the convergence of
// planned grasps: on every bundled scene the model scanned and planned at the true pose (as a batch's
// plan+simulate), each grasp simulated at the world's step and at 4x refined (a quarter of the step,
// 4x the iterations); how often the verdicts agree, how far the deciding slips move, and the cost;
// (4) the sanity set: generated parts whose verdict is known without a simulator (a frictionless
// pinch, a 1000 kg part, a 1 g part, a struck approach, a cube across opposite edges), at the defaults
// (and without the carry rule) and refined.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <ctime>
#include <filesystem>
#include <iterator>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "base/clock.h"
#include "base/format.h"
#include "base/grasp.h"
#include "bench/bench.h"
#include "pipeline/plan.h"
#include "pipeline/scan.h"
#include "sim/bullet_hand.h"
#include "sim/coulomb.h"
#include "sim/mesh.h"
#include "sim/prisms.h"
#include "sim/robustness.h"
#include "sim/scene.h"
#include "sim/trial.h"
#include "sim/world_model.h"

namespace graspsim::bench {
namespace {

base::Grasp BoxPinch() {
  base::Grasp g;
  g.p = Eigen::Vector3d(-0.03, 0, 0);
  g.t = Eigen::Vector3d(0.03, 0, 0);
  g.normal_p = -Eigen::Vector3d::UnitX();
  g.normal_t = Eigen::Vector3d::UnitX();
  g.angle_rad = M_PI;
  g.width_m = 0.06;
  g.approach = Eigen::Vector3d::UnitZ();
  g.X_CG = base::GraspFrame(g.p, g.t, g.approach);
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

bool Held(const sim::TrialResult& r) { return r.outcome == sim::Outcome::kHeld; }

// indices 0, step, 2 step, ... below n
std::vector<size_t> EveryNth(size_t n, size_t step) {
  std::vector<size_t> out;
  for (size_t i = 0; i < n; i += step) out.push_back(i);
  return out;
}

// the prism set: every prism as the only object of the pinch scene (no obstacle), in free space
nlohmann::json PrismSetBench(const sim::Scene& pinch_scene, const BenchContext& ctx) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("graspsim-bench-prisms-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::vector<sim::PrismSpec> prisms = sim::StandardPrismSet();
  if (ctx.quick) prisms.resize(2);
  const sim::TrialParams params = pinch_scene.trial;
  sim::TrialParams legacy = params;
  legacy.squeeze_all_joints = true;
  sim::TrialParams pads = params;  // the pinched grasps again with the pads at G (the type before the pinch)
  pads.pinch = false;
  int total = 0, held = 0, legacy_held = 0, variants = 0, stable = 0, conv_n = 0, conv_same = 0;
  int pinched = 0, pinched_held = 0, pinched_pads_held = 0;
  int analytic_agree = 0, analytic_resists = 0, analytic_valid = 0, dgb_n = 0, dgb_held = 0, dgb_agree = 0;
  sim::TrialParams dgb = params;
  dgb.protocol = sim::Protocol::kDexGraspBench;
  sim::TrialParams one_multibody = params;  // the unoptimised hand: one multibody (TrialParams::split_hand)
  one_multibody.split_hand = false;
  int one_same = 0;
  double wall_one = 0.0, one_slip_change_m = 0.0;
  nlohmann::json one_differences = nlohmann::json::array();
  std::vector<double> eps_held, eps_not_held;
  double wall_trials = 0.0;
  nlohmann::json per_prism = nlohmann::json::array(), failures = nlohmann::json::array();
  std::map<std::string, int> outcomes;
  for (const auto& prism : prisms) {
    const std::string stl = (dir / (prism.name + ".stl")).string();
    const sim::Scene scene = sim::PrismScene(pinch_scene, prism, stl);
    const auto world = sim::WorldModel::Compile(scene);
    const std::vector<base::Grasp> grasps = sim::PrismPinches(prism, world->hand().max_opening_m());
    if (ctx.diagnostics)
      ctx.diagnostics->Progress("bench physics", prism.name + ": " + std::to_string(grasps.size()) + " pinches");
    const auto t0 = base::Clock::now();
    const auto results = sim::RunTrials(*world, grasps, params, ctx.threads);
    wall_trials += base::SecondsSince(t0);
    const auto t1 = base::Clock::now();
    const auto one = sim::RunTrials(*world, grasps, one_multibody, ctx.threads);
    wall_one += base::SecondsSince(t1);
    for (size_t i = 0; i < grasps.size(); ++i) {
      one_same += one[i].outcome == results[i].outcome;
      one_slip_change_m = std::max(one_slip_change_m, std::abs(one[i].max_slip_m - results[i].max_slip_m));
      if (one[i].outcome != results[i].outcome)
        one_differences.push_back({{"prism", prism.name},
                                   {"grasp", i},
                                   {"outcome", sim::ToString(results[i].outcome)},
                                   {"one_multibody", sim::ToString(one[i].outcome)}});
    }
    const auto old = sim::RunTrials(*world, grasps, legacy, ctx.threads);
    std::vector<base::Grasp> pinch_grasps;
    for (size_t i = 0; i < grasps.size(); ++i) {
      if (results[i].grasp_type != sim::GraspType::kPinch) continue;
      pinch_grasps.push_back(grasps[i]);
      pinched_held += Held(results[i]);
    }
    const auto pads_results = sim::RunTrials(*world, pinch_grasps, pads, ctx.threads);
    pinched += static_cast<int>(pinch_grasps.size());
    for (const auto& r : pads_results) pinched_pads_held += Held(r);
    // stability: each grasp shifted +-1 mm along the prism axis and turned +-1 deg about its approach
    std::vector<base::Grasp> shifted;
    for (const auto& g : grasps)
      for (const auto& [d, a] : {std::pair{0.001, 0.0}, {-0.001, 0.0}, {0.0, M_PI / 180}, {0.0, -M_PI / 180}})
        shifted.push_back(sim::ShiftedGrasp(g, d, a));
    const auto shifted_results = sim::RunTrials(*world, shifted, params, ctx.threads);
    int prism_held = 0, prism_legacy = 0;
    for (size_t i = 0; i < grasps.size(); ++i) {
      prism_held += Held(results[i]);
      const sim::AnalyticCheck& an = results[i].analytic;
      analytic_valid += an.valid;
      analytic_resists += an.valid && an.resists;
      analytic_agree += (an.valid && an.resists) == Held(results[i]);
      if (an.valid) (Held(results[i]) ? eps_held : eps_not_held).push_back(an.epsilon);
      prism_legacy += Held(old[i]);
      ++outcomes[sim::ToString(results[i].outcome)];
      if (!Held(results[i])) {
        failures.push_back({{"prism", prism.name},
                            {"grasp", i},
                            {"width_m", grasps[i].width_m},
                            {"grasp_type", sim::ToString(results[i].grasp_type)},
                            {"outcome", sim::ToString(results[i].outcome)},
                            {"phase", sim::ToString(results[i].failed_phase)},
                            {"detail", results[i].detail}});
      }
      for (size_t v = 0; v < 4; ++v) {
        ++variants;
        stable += Held(shifted_results[4 * i + v]) == Held(results[i]);
      }
    }
    // convergence on every other grasp (every fourth with --quick): dt / 4 and 4x the iterations
    sim::Scene fine = scene;
    fine.world.time_step_s /= 4;
    fine.world.solver_iterations *= 4;
    const auto fine_world = sim::WorldModel::Compile(fine);
    const std::vector<size_t> sub_index = EveryNth(grasps.size(), ctx.quick ? 4 : 2);
    std::vector<base::Grasp> sub;
    for (size_t i : sub_index) sub.push_back(grasps[i]);
    const auto fine_results = sim::RunTrials(*fine_world, sub, params, ctx.threads);
    for (size_t k = 0; k < sub.size(); ++k) {
      ++conv_n;
      conv_same += Held(fine_results[k]) == Held(results[sub_index[k]]);
    }
    // the DexGraspBench protocol on every third grasp (every sixth with --quick)
    const std::vector<size_t> dgb_index = EveryNth(grasps.size(), ctx.quick ? 6 : 3);
    std::vector<base::Grasp> dgb_grasps;
    for (size_t i : dgb_index) dgb_grasps.push_back(grasps[i]);
    const auto dgb_results = sim::RunTrials(*world, dgb_grasps, dgb, ctx.threads);
    for (size_t k = 0; k < dgb_grasps.size(); ++k) {
      ++dgb_n;
      dgb_held += Held(dgb_results[k]);
      dgb_agree += Held(dgb_results[k]) == Held(results[dgb_index[k]]);
    }
    total += static_cast<int>(grasps.size());
    held += prism_held;
    legacy_held += prism_legacy;
    per_prism.push_back({{"prism", prism.name},
                         {"width_options", grasps.size()},
                         {"held", prism_held},
                         {"pinched", pinch_grasps.size()},
                         {"held_squeeze_all_joints", prism_legacy}});
  }
  std::error_code ec;
  fs::remove_all(dir, ec);
  const auto rate = [](int a, int b) { return b > 0 ? double(a) / b : 0.0; };
  const auto median = [](std::vector<double> v) {
    if (v.empty()) return nlohmann::json(nullptr);
    std::sort(v.begin(), v.end());
    return nlohmann::json(v[v.size() / 2]);
  };
  return {{"prisms", prisms.size()},
          {"trials", total},
          {"held", held},
          {"held_rate", rate(held, total)},
          {"outcomes", outcomes},
          {"baseline_squeeze_all_joints", {{"held", legacy_held}, {"held_rate", rate(legacy_held, total)}}},
          {"pinch",
           {{"trials", pinched},
            {"held", pinched_held},
            {"held_with_pads_only", pinched_pads_held},
            {"what",
             "the grasps ChooseGraspType pinches (pairs up to the hand's pinch width with room under the palm), "
             "held with the fingertip pinch and, as the baseline of the same run, with the pads at G"}}},
          {"stability",
           {{"variants", variants},
            {"same_verdict", stable},
            {"rate", rate(stable, variants)},
            {"what", "each grasp shifted +-1 mm along the prism axis and turned +-1 deg about its approach"}}},
          {"analytic",
           {{"agreement", analytic_agree},
            {"rate", rate(analytic_agree, total)},
            {"checked", analytic_valid},
            {"resists", analytic_resists},
            {"median_epsilon_held", median(eps_held)},
            {"median_epsilon_not_held", median(eps_not_held)},
            {"what",
             "analytic verdict (contacts at the end of settle resist all 12 disturbance wrenches within "
             "the joints' torque bounds; no check = not held) against the simulated one"}}},
          {"dexgraspbench",
           {{"trials", dgb_n},
            {"held", dgb_held},
            {"held_rate", rate(dgb_held, dgb_n)},
            {"same_verdict_as_graspsim", dgb_agree},
            {"what",
             "the DexGraspBench protocol (six world-axis forces of 10 m/s² x mass, 2 s each, 0.10 m / "
             "180 deg) on every third grasp, against the graspsim protocol's verdict"}}},
          {"convergence",
           {{"trials", conv_n},
            {"same_verdict", conv_same},
            {"rate", rate(conv_same, conv_n)},
            {"what", "verdict at time_step / 4 and solver_iterations x 4 against the default"}}},
          {"one_multibody",
           {{"same_outcome", one_same},
            {"rate", rate(one_same, total)},
            {"max_slip_change_m", one_slip_change_m},
            {"differences", one_differences},
            {"wall_seconds_per_trial", total > 0 ? wall_one / total : 0.0},
            {"cost_over_split", wall_trials > 0 ? wall_one / wall_trials : 0.0},
            {"what",
             "the same trials with the hand as one Bullet multibody (the unoptimised reference path) against "
             "the default, one multibody per branch of the kinematic palm"}}},
          {"wall_seconds_per_trial", total > 0 ? wall_trials / total : 0.0},
          {"threads", ctx.threads},
          {"per_prism", per_prism},
          {"failures", failures}};
}

// f(0), ..., f(n - 1) on `threads` threads (each index once)
template <class F>
void ParallelFor(size_t n, int threads, F&& f) {
  std::atomic<size_t> next{0};
  const auto worker = [&] {
    for (size_t i = next++; i < n; i = next++) f(i);
  };
  std::vector<std::thread> pool;
  for (int k = 1; k < std::min<int>(threads, static_cast<int>(n)); ++k) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

// the pinches of the Coulomb and robustness sections: (prism of StandardPrismSet, pinch index)
struct PinchRef {
  const char* prism;
  size_t pinch;
};

// the holding margin (sim::HoldingMargin, what `simulate --margin` finds) against the Coulomb model of
// the pinch (sim/coulomb.h) from each trial's recorded grip forces, at the scene's friction and at
// half of it (WorldModel::WithTargetScaled)
nlohmann::json CoulombBench(const sim::Scene& pinch_scene, const BenchContext& ctx) {
  namespace fs = std::filesystem;
  // side pinches (the palm facing a side face: the COM on the grip axis); the end pinches, 25 mm below the
  // end face, pivot about the grip axis long before friction gives (docs/physics.md)
  static const PinchRef kPinches[] = {
      {"bar_50x30x120", 0}, {"bar_50x30x120", 3}, {"bar_40x40x100", 0}, {"box_60", 0}, {"hex_r25_100", 0}};
  const size_t n_pinches = ctx.quick ? 2 : std::size(kPinches);
  const fs::path dir = fs::temp_directory_path() / ("graspsim-bench-coulomb-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  sim::TrialParams params = pinch_scene.trial;
  params.pinch = false;  // the Coulomb model is of the pads' two-face grasp
  // the worlds (one per prism) and the jobs: pinch x {mu, mu / 2}
  std::map<std::string, std::shared_ptr<const sim::WorldModel>> worlds;
  std::map<std::string, std::vector<base::Grasp>> pinches;
  struct Job {
    size_t pinch;
    double friction_scale;
    std::shared_ptr<const sim::WorldModel> world;
    base::Grasp grasp;
    sim::CoulombLimit limit;
    double margin = 0.0;
    sim::Outcome nominal = sim::Outcome::kNoContact;
  };
  std::vector<Job> jobs;
  for (size_t i = 0; i < n_pinches; ++i) {
    const PinchRef& ref = kPinches[i];
    auto& world = worlds[ref.prism];
    if (!world) {
      for (const auto& prism : sim::StandardPrismSet()) {
        if (prism.name != ref.prism) continue;
        world = sim::WorldModel::Compile(sim::PrismScene(pinch_scene, prism, (dir / (prism.name + ".stl")).string()));
        pinches[ref.prism] = sim::PrismPinches(prism, world->hand().max_opening_m());
      }
    }
    const std::vector<base::Grasp>& grasps = pinches[ref.prism];
    for (const double scale : {1.0, 0.5})
      jobs.push_back(Job{i,
                         scale,
                         scale == 1.0 ? world : world->WithTargetScaled(1.0, scale),
                         grasps[ref.pinch],
                         {},
                         0.0,
                         sim::Outcome::kNoContact});
  }
  if (ctx.diagnostics)
    ctx.diagnostics->Progress("bench physics",
                              "holding margins of " + std::to_string(n_pinches) + " pinches against the Coulomb limit");
  const auto t0 = base::Clock::now();
  ParallelFor(jobs.size(), ctx.threads, [&](size_t k) {
    Job& j = jobs[k];
    const sim::TrialResult r = sim::RunTrial(*j.world, j.grasp, params);
    j.nominal = r.outcome;
    j.limit = sim::CoulombLimitOf(*j.world, r, params);
    if (r.outcome == sim::Outcome::kHeld) j.margin = sim::HoldingMargin(*j.world, j.grasp, params);
  });
  const double wall = base::SecondsSince(t0);
  std::error_code ec;
  fs::remove_all(dir, ec);
  nlohmann::json rows = nlohmann::json::array();
  std::vector<double> ratios, ratios_tangential, halving;
  for (size_t k = 0; k < jobs.size(); ++k) {
    const Job& j = jobs[k];
    const sim::CoulombLimit& c = j.limit;
    const bool ok = j.nominal == sim::Outcome::kHeld && c.valid && c.predicted_m_s2 > 0;
    const double ratio = ok ? j.margin / c.predicted_m_s2 : 0.0;
    const double ratio_two_face = ok ? j.margin / c.tangential_m_s2 : 0.0;
    if (ok) {
      ratios.push_back(ratio);
      ratios_tangential.push_back(ratio_two_face);
    }
    nlohmann::json row = {{"prism", kPinches[j.pinch].prism},
                          {"pinch", kPinches[j.pinch].pinch},
                          {"width_m", j.grasp.width_m},
                          {"friction_scale", j.friction_scale},
                          {"mu", c.mu},
                          {"mass_kg", c.mass_kg},
                          {"nominal", sim::ToString(j.nominal)},
                          {"thumb_n", c.thumb_n},
                          {"fingers_n", c.fingers_n},
                          {"min_disturb_n", c.min_disturb_n},
                          {"coulomb_tangential_m_s2", c.tangential_m_s2},
                          {"one_face_m_s2", c.one_face_m_s2},
                          {"one_face_with_slip_m_s2", c.one_face_with_slip_m_s2},
                          {"grip_axis_m_s2", c.grip_axis_m_s2},
                          {"predicted_m_s2", c.predicted_m_s2},
                          {"binding", c.binding},
                          {"simulated_margin_m_s2", j.margin},
                          {"ratio_to_predicted", ok ? nlohmann::json(ratio) : nlohmann::json(nullptr)},
                          {"ratio_to_coulomb", ok ? nlohmann::json(ratio_two_face) : nlohmann::json(nullptr)}};
    if (j.friction_scale == 0.5 && k > 0 && jobs[k - 1].pinch == j.pinch && jobs[k - 1].margin > 0) {
      row["margin_over_full_mu_margin"] = j.margin / jobs[k - 1].margin;
      halving.push_back(j.margin / jobs[k - 1].margin);
    }
    rows.push_back(row);
  }
  return {{"what",
           "simulate --margin (sim::HoldingMargin: doubling from linear_accel, 4 bisections; the palm shaken "
           "along +-x, +-y, +-z of G together) against the Coulomb limit of the pinch from each nominal trial's "
           "end-of-settle grip forces F = min(thumb, fingers) (sim/coulomb.h): two faces 2 mu F / m "
           "(ratio_to_coulomb); predicted = min(one face mu F / m with the slip the verdict tolerates over one "
           "bang-bang pulse, grip axis (F - min_hold_force_n) / m) (ratio_to_predicted); at the scene's mu and "
           "at mu / 2"},
          {"pinches", rows},
          {"median_ratio_to_coulomb",
           ratios_tangential.empty() ? nlohmann::json(nullptr) : nlohmann::json(Median(ratios_tangential))},
          {"median_ratio_to_predicted", ratios.empty() ? nlohmann::json(nullptr) : nlohmann::json(Median(ratios))},
          {"min_ratio",
           ratios.empty() ? nlohmann::json(nullptr) : nlohmann::json(*std::min_element(ratios.begin(), ratios.end()))},
          {"max_ratio",
           ratios.empty() ? nlohmann::json(nullptr) : nlohmann::json(*std::max_element(ratios.begin(), ratios.end()))},
          {"median_margin_ratio_half_mu", halving.empty() ? nlohmann::json(nullptr) : nlohmann::json(Median(halving))},
          {"wall_seconds", wall},
          {"threads", ctx.threads}};
}

// robustness (sim/robustness.h) of a few pinches of the 5 x 3 x 12 cm bar: a firm 3 cm pinch (near 1),
// the 5 cm pinch from the end, and the 3 cm pinch moved 58 mm along the bar, 2 mm from its end (near 0)
nlohmann::json RobustnessBench(const sim::Scene& pinch_scene, const BenchContext& ctx) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("graspsim-bench-robust-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const sim::PrismSpec bar = sim::StandardPrismSet()[0];
  const auto world = sim::WorldModel::Compile(sim::PrismScene(pinch_scene, bar, (dir / (bar.name + ".stl")).string()));
  const std::vector<base::Grasp> pinches = sim::PrismPinches(bar, world->hand().max_opening_m());
  const std::vector<std::pair<std::string, base::Grasp>> grasps = {
      {"3 cm pair, palm from +x, middle of the bar", pinches[0]},
      {"5 cm pair, palm from the end", pinches[5]},
      {"3 cm pair, palm from +x, 2 mm from the end of the bar", sim::ShiftedGrasp(pinches[0], 0.058, 0.0)}};
  sim::RobustnessParams rp;
  rp.samples = ctx.quick ? 4 : 10;
  std::vector<base::Grasp> gs;
  for (const auto& g : grasps) gs.push_back(g.second);
  const auto t0 = base::Clock::now();
  sim::TrialParams params = pinch_scene.trial;
  params.pinch = false;  // the pads' grasp: its edge pinch fails (the fingertip pinch holds it)
  const sim::RobustnessRun run = sim::RunRobustness(*world, gs, params, rp, 1, ctx.threads);
  const double wall = base::SecondsSince(t0);
  std::error_code ec;
  fs::remove_all(dir, ec);
  nlohmann::json rows = nlohmann::json::array();
  for (size_t i = 0; i < grasps.size(); ++i) {
    rows.push_back({{"grasp", grasps[i].first},
                    {"samples", run.grasps[i].samples},
                    {"held", run.grasps[i].held},
                    {"fraction", run.grasps[i].fraction}});
  }
  return {{"what",
           "robustness (docs/robustness.md: grasp frame N(0, 2 mm) per axis and N(0, 2 deg), friction and mass "
           "x U(0.8, 1.2), seed 1) of three pinches of the 5 x 3 x 12 cm bar"},
          {"grasps", rows},
          {"samples_per_grasp", rp.samples},
          {"wall_seconds", wall},
          {"threads", ctx.threads}};
}

// `w` at the defaults before the converged ones (docs/physics.md, "Converged defaults"): 1 ms, 50
// iterations, the hand's rows cold
sim::WorldParams OldDefaults(sim::WorldParams w) {
  w.time_step_s = 0.001;
  w.solver_iterations = 50;
  w.warm_start = false;
  return w;
}

// the planned set: the bundled scenes' grasps planned on the scanned model at the true pose, each
// trial at the old defaults (1 ms, 50 iterations, cold), at the scene's settings (the converged
// defaults) and at the reference (0.25 ms, 200 iterations, cold: the old defaults 4x refined)
nlohmann::json PlannedConvergenceBench(const BenchContext& ctx) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(FindPinchScene()).parent_path();
  const int top = ctx.quick ? 2 : 10;
  const sim::WorldParams old_defaults = OldDefaults(sim::WorldParams{});
  sim::WorldParams reference;
  reference.time_step_s = 0.00025;
  reference.solver_iterations = 200;
  reference.warm_start = false;
  const char* kSettings[] = {"old_defaults", "defaults", "reference"};
  nlohmann::json scenes = nlohmann::json::array(), flips = nlohmann::json::array();
  int trials = 0, agree[2] = {0, 0}, identical[2] = {0, 0};
  double wall[3] = {0, 0, 0}, wall_one = 0.0, one_slip_change_m = 0.0, one_rot_change_deg = 0.0;
  int one_same = 0;
  nlohmann::json one_differences = nlohmann::json::array();
  std::vector<double> rot_change_deg[2];
  const auto rot = [](const sim::TrialResult& r) {
    return std::max(r.max_slip_rad, r.max_slip_from_close_rad) * 180 / M_PI;
  };
  nlohmann::json settings = nlohmann::json::object();
  for (const char* name :
       {"space_station", "canister_station", "paper_object_station", "t_handle_tool_station", "pinch_test"}) {
    if (ctx.quick && std::string(name) != "pinch_test" && std::string(name) != "space_station") continue;
    const sim::Scene scene = sim::LoadScene((dir / (std::string(name) + ".yaml")).string());
    const auto world = sim::WorldModel::Compile(scene, ctx.diagnostics);
    ctx.diagnostics->Progress("bench physics", std::string("planned set: ") + name);
    const sim::ScanResult scan =
        pipeline::Scan(world->target().mesh_O, pipeline::ScanParamsFromScene(scene, ctx.seed, ctx.threads));
    const pipeline::Placement at_true_pose = pipeline::PlacementAtTruePose(scene);
    const pipeline::PlanStageResult plan =
        pipeline::Plan(scan.model, at_true_pose, pipeline::PlanParamsForRun(*world, top, ctx.threads, ctx.seed));
    const std::vector<base::Grasp>& grasps = plan.grasps.grasps;
    sim::TrialParams p = scene.trial;
    p.record_snapshots = false;
    p.analytic = false;
    const std::shared_ptr<const sim::WorldModel> worlds[3] = {world->WithWorld(old_defaults), world,
                                                              world->WithWorld(reference)};
    std::vector<sim::TrialResult> results[3];
    {  // the defaults on the unoptimised hand (one multibody), against the defaults
      sim::TrialParams one = p;
      one.split_hand = false;
      const auto t0 = base::Clock::now();
      const auto one_results = sim::RunTrials(*world, grasps, one, ctx.threads);
      wall_one += base::SecondsSince(t0);
      const auto t1 = base::Clock::now();
      results[1] = sim::RunTrials(*world, grasps, p, ctx.threads);
      wall[1] += base::SecondsSince(t1);
      for (size_t i = 0; i < grasps.size(); ++i) {
        const sim::TrialResult &a = results[1][i], &b = one_results[i];
        one_same += a.outcome == b.outcome;
        one_slip_change_m = std::max(one_slip_change_m, std::abs(a.max_slip_m - b.max_slip_m));
        one_rot_change_deg = std::max(one_rot_change_deg, std::abs(rot(a) - rot(b)));
        if (a.outcome != b.outcome)
          one_differences.push_back({{"scene", name},
                                     {"grasp", i},
                                     {"outcome", sim::ToString(a.outcome)},
                                     {"one_multibody", sim::ToString(b.outcome)}});
      }
    }
    for (int k = 0; k < 3; ++k) {
      if (k != 1) {  // (the defaults: above)
        const auto t0 = base::Clock::now();
        results[k] = sim::RunTrials(*worlds[k], grasps, p, ctx.threads);
        wall[k] += base::SecondsSince(t0);
      }
      const sim::WorldParams& w = worlds[k]->scene().world;
      settings[kSettings[k]] = {
          {"time_step_s", w.time_step_s}, {"solver_iterations", w.solver_iterations}, {"warm_start", w.warm_start}};
    }
    nlohmann::json row = {{"scene", name}, {"trials", grasps.size()}};
    for (int k = 0; k < 2; ++k) {
      int scene_agree = 0;
      for (size_t i = 0; i < grasps.size(); ++i) {
        const sim::TrialResult &r = results[k][i], &ref = results[2][i];
        const bool same = Held(r) == Held(ref);
        scene_agree += same;
        identical[k] += r.outcome == ref.outcome;
        if (r.margins.valid && ref.margins.valid) rot_change_deg[k].push_back(std::abs(rot(r) - rot(ref)));
        if (!same)
          flips.push_back({{"scene", name},
                           {"grasp", i},
                           {"settings", kSettings[k]},
                           {"outcome", sim::ToString(r.outcome)},
                           {"reference", sim::ToString(ref.outcome)},
                           {"rotation_deg", rot(r)},
                           {"reference_rotation_deg", rot(ref)},
                           {"near_tolerance", !r.margins.near.empty()}});
      }
      agree[k] += scene_agree;
      row[std::string("agree_") + kSettings[k]] = scene_agree;
    }
    trials += static_cast<int>(grasps.size());
    scenes.push_back(row);
  }
  const auto per_trial = [&](int k) { return trials ? wall[k] / trials : 0.0; };
  nlohmann::json out = {{"trials", trials}, {"settings", settings}};
  for (int k = 0; k < 2; ++k) {
    out[kSettings[k]] = {{"held_agreement", trials ? static_cast<double>(agree[k]) / trials : 0.0},
                         {"identical_outcomes", identical[k]},
                         {"median_rotation_change_deg", rot_change_deg[k].empty() ? 0.0 : Median(rot_change_deg[k])},
                         {"wall_seconds_per_trial", per_trial(k)}};
  }
  out["reference"] = {{"wall_seconds_per_trial", per_trial(2)}};
  out["defaults_one_multibody"] = {
      {"same_outcome", one_same},
      {"rate", trials ? static_cast<double>(one_same) / trials : 0.0},
      {"max_slip_change_m", one_slip_change_m},
      {"max_rotation_change_deg", one_rot_change_deg},
      {"differences", one_differences},
      {"wall_seconds_per_trial", trials ? wall_one / trials : 0.0},
      {"cost_over_defaults", wall[1] > 0 ? wall_one / wall[1] : 0.0},
      {"what",
       "the defaults with the hand as one Bullet multibody (the unoptimised build's trial) against the defaults, "
       "one multibody per branch of the kinematic palm"}};
  out["defaults_over_old_defaults_cost"] = wall[0] > 0 ? wall[1] / wall[0] : 0.0;
  out["scenes"] = scenes;
  out["flips"] = flips;
  out["threads"] = ctx.threads;
  out["note"] =
      "a verdict agrees when it and the reference's are both held or both not; wall seconds of this run, "
      "all three settings on the same trials";
  return out;
}

// the sanity set: generated parts whose verdict is known without a simulator, each at the trial
// defaults (with the verdict that the rules without the carry rule give) and at the convergence
// gate's refined settings, on one thread
nlohmann::json SanitySetBench(const sim::Scene& pinch_scene, const BenchContext& ctx) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("graspsim-bench-sanity-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  struct Case {
    const char* name;
    const char* why;
    sim::PrismSpec part;
    double friction;
    const char* expected;  // the verdict a physical hand gives: "held", "not held" or "pushed"
    int grasp = 0;         // 0: the part's first exact pinch; 1: that pinch moved 2 cm along the pair (end
                           // pinch: a fingertip comes down on the end face); 2: across opposite edges
  };
  const sim::PrismSpec bar = sim::BoxPrism("bar_50x30x120", {0.05, 0.03, 0.12}, 0.2);
  sim::PrismSpec heavy = bar, light = bar;
  heavy.mass_kg = 1000.0;
  light.mass_kg = 0.001;
  const sim::PrismSpec cube = sim::BoxPrism("cube_60", {0.06, 0.06, 0.06}, 0.2);
  const std::vector<Case> cases = {
      {"bar, 0.2 kg, mu 0.5", "a firm pinch across the 3 cm faces carries it", bar, 0.5, "held"},
      {"bar, mu 0", "no friction: nothing holds it along the faces", bar, 0.0, "not held"},
      {"bar, 1000 kg", "mu times the grip (about 20 N) is far below m·a = 2000 N", heavy, 0.5, "not held"},
      {"bar, 1 g", "the same firm pinch carries a part 200 times lighter", light, 0.5, "held"},
      {"bar, struck on the approach", "the end pinch moved 2 cm along its pair: a fingertip comes down on the end face",
       bar, 0.5, "pushed", 1},
      {"6 cm cube, opposite edges", "Coulomb: mu x the grip (tens of N) is far above m·a = 0.4 N, as MuJoCo holds it",
       cube, 0.5, "held", 2}};
  sim::TrialParams now = pinch_scene.trial;
  now.record_snapshots = false;
  now.analytic = false;
  sim::TrialParams refined = now;  // the convergence gate's rerun: a quarter of the step, 4x the iterations
  refined.step_refinement = 4;
  // the verdict's rules without the carry rule (trial_phases.cc, Verdict): what held meant before it
  const auto held_without_carry_rule = [&](const sim::TrialResult& r) {
    if (r.outcome == sim::Outcome::kHeld) return true;
    return r.failed_phase == sim::Phase::kDisturb && r.detail.rfind("not carried", 0) == 0 &&
           r.min_normal_force_n >= now.min_hold_force_n && r.contact_links >= 2;
  };
  nlohmann::json rows = nlohmann::json::array();
  int right_default = 0, right_refined = 0, right_without_carry = 0;
  double wall_default = 0.0, wall_refined = 0.0;
  for (const Case& c : cases) {
    if (ctx.diagnostics) ctx.diagnostics->Progress("bench physics", std::string("sanity set: ") + c.name);
    sim::Scene scene = sim::PrismScene(pinch_scene, c.part, (dir / (c.part.name + ".stl")).string());
    for (auto& o : scene.objects)
      if (o.target) o.friction = c.friction;
    const auto world = sim::WorldModel::Compile(scene);
    base::Grasp g = sim::PrismPinches(c.part, world->hand().max_opening_m())[c.grasp == 1 ? 2 : 0];
    if (c.grasp == 1) {  // the end pinch, both points moved 2 cm along the pair
      const Eigen::Vector3d axis = (g.t - g.p).normalized();
      g.p += 0.02 * axis;
      g.t += 0.02 * axis;
      g.X_CG = base::GraspFrame(g.p, g.t, g.approach);
    } else if (c.grasp == 2) {  // across the edge (y, z) = (+h, +h) and the opposite one, the palm from +x
      const double h = 0.5 * 0.06;
      g.p = Eigen::Vector3d(0, h, h);
      g.t = Eigen::Vector3d(0, -h, -h);
      g.normal_p = Eigen::Vector3d(0, 1, 1).normalized();
      g.normal_t = -g.normal_p;
      g.width_m = (g.t - g.p).norm();
      g.angle_rad = M_PI;
      g.approach = Eigen::Vector3d::UnitX();
      g.X_CG = base::GraspFrame(g.p, g.t, g.approach);
    }
    nlohmann::json row = {{"case", c.name}, {"why", c.why}, {"expected", c.expected}};
    const std::string expected = c.expected;
    const auto right = [&](const sim::TrialResult& r) {
      return expected == "held"     ? Held(r)
             : expected == "pushed" ? r.outcome == sim::Outcome::kPushed
                                    : !Held(r) && r.outcome != sim::Outcome::kPushed;
    };
    for (const auto& [key, params] : {std::pair{"default", &now}, std::pair{"refined", &refined}}) {
      const auto t0 = base::Clock::now();
      const sim::TrialResult r = sim::RunTrial(*world, g, *params);
      const double wall = base::SecondsSince(t0);
      const bool is_default = std::string(key) == "default";
      (is_default ? wall_default : wall_refined) += wall;
      (is_default ? right_default : right_refined) += right(r);
      row[key] = {{"outcome", sim::ToString(r.outcome)},
                  {"right", right(r)},
                  {"slip_mm", 1000 * std::max(r.max_slip_m, r.max_slip_from_close_m)},
                  {"slip_deg", std::max(r.max_slip_rad, r.max_slip_from_close_rad) * 180 / M_PI},
                  {"force_residual", r.wrench.force_rel},
                  {"torque_residual", r.wrench.torque_rel},
                  {"detail", r.detail},
                  {"wall_seconds", wall}};
      if (is_default) {
        const bool held_before = held_without_carry_rule(r);
        row["default"]["held_without_the_carry_rule"] = held_before;
        right_without_carry += expected == "held" ? held_before : expected == "pushed" ? right(r) : !held_before;
      }
    }
    rows.push_back(row);
  }
  std::error_code ec;
  fs::remove_all(dir, ec);
  const double n = static_cast<double>(cases.size());
  return {{"cases", rows},
          {"right",
           {{"default", right_default},
            {"default_without_the_carry_rule", right_without_carry},
            {"refined", right_refined},
            {"of", cases.size()}}},
          {"wall_seconds_per_trial", {{"default", wall_default / n}, {"refined", wall_refined / n}}},
          {"refined_over_default_cost", wall_default > 0 ? wall_refined / wall_default : 0.0},
          {"threads", 1},
          {"default", "the trial defaults (pulse_s " + base::FormatG(now.pulse_s) + " s, carry_residual " +
                          base::FormatG(now.carry_residual) + ") at the world's step"},
          {"refined", "the same at the convergence gate's refined settings: a quarter of the step, 4x the iterations"}};
}

nlohmann::json RunPhysicsBench(const BenchContext& ctx) {
  const sim::Scene scene = sim::LoadScene(FindPinchScene());
  const nlohmann::json sanity = SanitySetBench(scene, ctx);
  const nlohmann::json planned = PlannedConvergenceBench(ctx);
  const nlohmann::json prism_set = PrismSetBench(scene, ctx);
  const nlohmann::json coulomb = CoulombBench(scene, ctx);
  const nlohmann::json robustness = RobustnessBench(scene, ctx);
  const auto world = sim::WorldModel::Compile(scene);
  const sim::TrialParams params = scene.trial;
  const int n = ctx.quick ? 2 : 6;
  const std::vector<base::Grasp> grasps(n, BoxPinch());
  nlohmann::json runs = nlohmann::json::array();
  double base_trials_per_s = 0.0;
  const auto old_world = world->WithWorld(OldDefaults(scene.world));
  // the converged defaults on 1 and 2 threads, then the old defaults (1 ms, 50, cold) and the defaults on
  // the unoptimised hand (one multibody) on one
  for (const auto& [threads, settings] : {std::pair{1, "defaults"}, std::pair{2, "defaults"},
                                          std::pair{1, "old_defaults"}, std::pair{1, "defaults_one_multibody"}}) {
    const bool old = std::string(settings) == "old_defaults";
    sim::TrialParams p = params;
    p.split_hand = std::string(settings) != "defaults_one_multibody";
    const auto t0 = base::Clock::now();
    const std::clock_t c0 = std::clock();
    const auto results = sim::RunTrials(old ? *old_world : *world, grasps, p, threads);
    const double cpu = double(std::clock() - c0) / CLOCKS_PER_SEC;  // all threads of the process
    const double wall = base::SecondsSince(t0);
    long steps = 0;
    double sim_s = 0.0;
    int held = 0;
    for (const auto& r : results) {
      steps += r.steps;
      sim_s += r.sim_seconds;
      held += r.outcome == sim::Outcome::kHeld;
    }
    const double tps = n / wall;
    if (threads == 1 && !old) base_trials_per_s = tps;
    runs.push_back({{"settings", settings},
                    {"threads", threads},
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
                    {"trials_per_second_over_defaults_1_thread", tps / base_trials_per_s}});
  }
  return {{"sanity_set", sanity},
          {"prism_set", prism_set},
          {"planned_convergence", planned},
          {"coulomb_margin", coulomb},
          {"robustness", robustness},
          {"scene", "scenes/pinch_test.yaml"},
          {"time_step_s", scene.world.time_step_s},
          {"solver_iterations", scene.world.solver_iterations},
          {"runs", runs},
          {"note", "wall figures depend on machine load; cpu figures are process CPU time (std::clock)"},
          {"reference",
           "a throw-away prototype hand measured on this kind of machine: 134 us/step, 0.37 s per 2.7 s trial (Bullet, "
           "1 core); MuJoCo 38 us/step"}};
}

const bool kPhysicsRegistered =
    RegisterBenchStage("physics",
                       "the sanity set (mu 0, 1000 kg, 1 g, a struck approach, cube edges: the verdict at the "
                       "defaults, without the carry rule, and refined), the prism set "
                       "(held rate, stability under 1 mm/1 deg shifts, convergence at dt/4), the "
                       "bundled scenes' planned grasps at the old defaults, the converged defaults and the 0.25 ms "
                       "reference (verdict agreement, rotation change, cost), the defaults on the unoptimised "
                       "one-multibody hand (same outcomes, cost) and full zero-g pinch trials: steps/s, "
                       "trials/s, real-time factor (1 and 2 threads)",
                       RunPhysicsBench);

}  // namespace
}  // namespace graspsim::bench
