// Robustness as a number (sim/robustness.h) with numbers, on the generated 5 x 3 x 12 cm bar
// (sim/prisms.h): a firm pinch at the middle of the bar holds under the default perturbations, a pinch
// 2 mm from the end of the bar does not; the samples are the same for any thread count and rerun;
// zero perturbation repeats the nominal trial exactly; the perturbed world copy scales mass, inertia
// and friction and keeps the compiled parts.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "base/error.h"
#include "base/stats.h"
#include "sim/mesh.h"
#include "sim/prisms.h"
#include "sim/robustness.h"
#include "sim/scene.h"
#include "sim/trial.h"
#include "sim/trial_report.h"
#include "sim/world_model.h"
#include "tests/prism_world.h"

namespace graspsim::sim {
namespace {

namespace fs = std::filesystem;

using testing::Bar;

// short phases keep the test fast (the CLI test runs the full defaults)
TrialParams Short() {
  TrialParams p = Bar().world->scene().trial;
  p.approach_s = 0.1;
  p.settle_s = 0.1;
  // the pads' grasp for the 3 cm pair too: its edge case below fails with the pads, while the
  // fingertip pinch (the default for pairs up to 35 mm) holds the bar even 2 mm from its end
  p.pinch = false;
  return p;
}

// the 3 cm pinch from the side at the middle of the bar (held with newtons on both sides)
base::Grasp Firm() { return Bar().pinches.at(0); }
// the same pinch moved 58 mm along the bar: the pair 2 mm from the end face, the fingers mostly off
// the bar (nominal: lost in disturb)
base::Grasp Edge() { return ShiftedGrasp(Bar().pinches.at(0), 0.058, 0.0); }

RobustnessParams Defaults(int samples) {
  RobustnessParams r;
  r.samples = samples;
  return r;
}

TEST(Robustness, DrawsAreSeededPerGraspAndSampleWithTheDocumentedSpread) {
  const RobustnessParams p = Defaults(1);
  const Perturbation a = DrawPerturbation(p, 7, 3, 5), b = DrawPerturbation(p, 7, 3, 5);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.offset_G, b.offset_G);
  EXPECT_EQ(a.angle_rad, b.angle_rad);
  EXPECT_EQ(a.mass_scale, b.mass_scale);
  EXPECT_NE(DrawPerturbation(p, 7, 3, 6).seed, a.seed);
  EXPECT_NE(DrawPerturbation(p, 7, 4, 5).seed, a.seed);
  EXPECT_NE(DrawPerturbation(p, 8, 3, 5).seed, a.seed);
  EXPECT_EQ(a.seed, RobustnessSampleSeed(7, 3, 5));
  // spread over many draws: per-axis sigma 2 mm, angle sigma 2 deg, scales uniform in [0.8, 1.2]
  const int n = 4000;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero(), sq = Eigen::Vector3d::Zero();
  double angle_sq = 0, fmin = 2, fmax = 0, mmin = 2, mmax = 0, fsum = 0, msum = 0;
  Eigen::Vector3d axis_sum = Eigen::Vector3d::Zero();
  for (int k = 0; k < n; ++k) {
    const Perturbation d = DrawPerturbation(p, 1, 0, k);
    sum += d.offset_G;
    sq += d.offset_G.cwiseAbs2();
    angle_sq += d.angle_rad * d.angle_rad;
    EXPECT_NEAR(d.axis_G.norm(), 1.0, 1e-12);
    axis_sum += d.axis_G;
    fmin = std::min(fmin, d.friction_scale), fmax = std::max(fmax, d.friction_scale), fsum += d.friction_scale;
    mmin = std::min(mmin, d.mass_scale), mmax = std::max(mmax, d.mass_scale), msum += d.mass_scale;
  }
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(sum[a] / n, 0.0, 1e-4);                // 3.2 standard errors of the mean
    EXPECT_NEAR(std::sqrt(sq[a] / n), 0.002, 0.0001);  // within 5 %
  }
  EXPECT_NEAR(std::sqrt(angle_sq / n) * 180 / M_PI, 2.0, 0.1);
  EXPECT_LT((axis_sum / n).norm(), 0.05);  // axes spread over the sphere
  EXPECT_GE(fmin, 0.8);
  EXPECT_LT(fmax, 1.2);
  EXPECT_LT(fmin, 0.81);
  EXPECT_GT(fmax, 1.19);
  EXPECT_NEAR(fsum / n, 1.0, 0.005);
  EXPECT_GE(mmin, 0.8);
  EXPECT_LT(mmax, 1.2);
  EXPECT_NEAR(msum / n, 1.0, 0.005);
  // zero spread: no perturbation at all
  RobustnessParams zero = Defaults(1);
  zero.position_sigma_m = zero.rotation_sigma_deg = zero.friction_range = zero.mass_range = 0;
  const Perturbation z = DrawPerturbation(zero, 1, 2, 3);
  EXPECT_TRUE(z.offset_G.isZero(0.0));
  EXPECT_EQ(z.angle_rad, 0.0);
  EXPECT_EQ(z.friction_scale, 1.0);
  EXPECT_EQ(z.mass_scale, 1.0);
}

TEST(Robustness, PerturbedGraspMovesTheWholeGraspRigidly) {
  const base::Grasp g = Firm();
  const Perturbation d = DrawPerturbation(Defaults(1), 3, 0, 0);
  const base::Grasp q = PerturbedGrasp(g, d);
  EXPECT_EQ(base::GraspInconsistency(q), "");
  EXPECT_NEAR(q.width_m, g.width_m, 1e-12);
  EXPECT_NEAR((q.t - q.p).norm(), g.width_m, 1e-12);
  Eigen::Isometry3d delta = Eigen::Isometry3d::Identity();
  delta.translation() = d.offset_G;
  delta.linear() = Eigen::AngleAxisd(d.angle_rad, d.axis_G).toRotationMatrix();
  EXPECT_LT((q.X_CG.matrix() - (g.X_CG * delta).matrix()).norm(), 1e-12);
  EXPECT_NEAR((q.X_CG.translation() - g.X_CG.translation()).norm(), d.offset_G.norm(), 1e-12);
  // no offset and no angle: the grasp itself, bit for bit
  Perturbation none;
  const base::Grasp same = PerturbedGrasp(g, none);
  EXPECT_EQ(same.X_CG.matrix(), g.X_CG.matrix());
  EXPECT_EQ(same.p, g.p);
}

TEST(Robustness, PerturbedWorldCopyScalesMassInertiaAndFrictionAndKeepsTheParts) {
  const WorldModel& w = *Bar().world;
  const auto copy = w.WithTargetScaled(1.1, 0.85);
  const BodyModel &a = w.target(), &b = copy->target();
  EXPECT_DOUBLE_EQ(b.mass_kg, 1.1 * a.mass_kg);
  EXPECT_DOUBLE_EQ(a.mass_kg, 0.2);  // the original is untouched
  for (int k = 0; k < 3; ++k) EXPECT_DOUBLE_EQ(b.inertia_B[k], 1.1 * a.inertia_B[k]);
  EXPECT_DOUBLE_EQ(b.friction, 0.85 * a.friction);
  EXPECT_EQ(b.X_OB.matrix(), a.X_OB.matrix());
  ASSERT_EQ(b.parts_B.size(), a.parts_B.size());
  for (size_t k = 0; k < a.parts_B.size(); ++k) EXPECT_EQ(b.parts_B[k], a.parts_B[k]);
  EXPECT_EQ(b.mesh_O.vertices.size(), a.mesh_O.vertices.size());
  EXPECT_EQ(copy->obstacles().size(), w.obstacles().size());
  EXPECT_EQ(copy->hand().urdf().source, w.hand().urdf().source);
  EXPECT_DOUBLE_EQ(copy->friction().hand, w.friction().hand);
  EXPECT_THROW(w.WithTargetScaled(0.0, 1.0), base::InputError);
  EXPECT_THROW(w.WithTargetScaled(1.0, -0.1), base::InputError);
}

TEST(Robustness, WorldCopyWithOtherSolverSettingsKeepsTheCompiledBodies) {
  // WorldModel::WithWorld: the bench's old-defaults and reference worlds on the same compiled parts
  const WorldModel& w = *Bar().world;
  WorldParams old;
  old.time_step_s = 0.001;
  old.solver_iterations = 50;
  old.warm_start = false;
  const auto copy = w.WithWorld(old);
  EXPECT_DOUBLE_EQ(copy->scene().world.time_step_s, 0.001);
  EXPECT_EQ(copy->scene().world.solver_iterations, 50);
  EXPECT_FALSE(copy->scene().world.warm_start);
  EXPECT_DOUBLE_EQ(w.scene().world.time_step_s, 0.0005);  // the original keeps the converged defaults
  EXPECT_TRUE(w.scene().world.warm_start);
  ASSERT_EQ(copy->target().parts_B.size(), w.target().parts_B.size());
  for (size_t k = 0; k < w.target().parts_B.size(); ++k) EXPECT_EQ(copy->target().parts_B[k], w.target().parts_B[k]);
  EXPECT_DOUBLE_EQ(copy->target().mass_kg, w.target().mass_kg);
  WorldParams bad = old;
  bad.time_step_s = 0.0;
  EXPECT_THROW(w.WithWorld(bad), base::InputError);
  bad = old;
  bad.time_step_s = 2 * kMaxTimeStepS;
  EXPECT_THROW(w.WithWorld(bad), base::InputError);
  bad = old;
  bad.solver_iterations = 0;
  EXPECT_THROW(w.WithWorld(bad), base::InputError);
  bad = old;
  bad.solver_iterations = kMaxSolverIterations + 1;
  EXPECT_THROW(w.WithWorld(bad), base::InputError);
}

TEST(Robustness, ValuesOutOfRangeAreNamed) {
  EXPECT_EQ(RobustnessValueProblem(RobustnessKey::kSamples, 10), "");
  EXPECT_NE(RobustnessValueProblem(RobustnessKey::kSamples, 0), "");
  EXPECT_NE(RobustnessValueProblem(RobustnessKey::kSamples, kMaxRobustnessSamples + 1), "");
  EXPECT_NE(RobustnessValueProblem(RobustnessKey::kSamples, 2.5), "");
  EXPECT_NE(RobustnessValueProblem(RobustnessKey::kPositionSigma, -0.001), "");
  EXPECT_NE(RobustnessValueProblem(RobustnessKey::kRotationSigma, -1), "");
  EXPECT_NE(RobustnessValueProblem(RobustnessKey::kFrictionRange, 1.0), "");
  EXPECT_NE(RobustnessValueProblem(RobustnessKey::kMassRange, -0.1), "");
  EXPECT_NE(RobustnessValueProblem(RobustnessKey::kMassRange, NAN), "");
  EXPECT_EQ(RobustnessValueProblem(RobustnessKey::kFrictionRange, 0.0), "");
  RobustnessParams p = Defaults(0);
  EXPECT_THROW(RunRobustness(*Bar().world, {Firm()}, Short(), p, 1, 1), base::InputError);
  p.samples = 2;
  p.mass_range = 1.5;
  EXPECT_THROW(RunRobustness(*Bar().world, {Firm()}, Short(), p, 1, 1), base::InputError);
}

TEST(Robustness, SceneKeyIsParsedAndCheckedWithItsLine) {
  const fs::path dir = Bar().dir;
  const std::string scene_text = std::string("objects:\n  - name: bar\n    mesh: bar_50x30x120.stl\n    mass: 0.2\n") +
                                 "trial:\n  robustness:\n    samples: 12\n    position_sigma_m: 0.003\n";
  std::ofstream(dir / "ok.yaml") << scene_text << "    best_by_robustness: true\n";
  const Scene s = LoadScene((dir / "ok.yaml").string());
  EXPECT_EQ(s.robustness.samples, 12);
  EXPECT_DOUBLE_EQ(s.robustness.position_sigma_m, 0.003);
  EXPECT_DOUBLE_EQ(s.robustness.rotation_sigma_deg, 2.0);  // default
  EXPECT_TRUE(s.robustness.best_by_robustness);
  const auto error_of = [&](const std::string& text) -> std::string {
    std::ofstream(dir / "bad.yaml") << text;
    try {
      LoadScene((dir / "bad.yaml").string());
    } catch (const base::InputError& e) {
      return e.what();
    }
    return "";
  };
  const std::string bad = (dir / "bad.yaml").string();
  EXPECT_EQ(error_of(scene_text + "    friction_range: 1.0\n"),
            bad + ":9: trial.robustness.friction_range must be in [0, 1), got 1");
  EXPECT_EQ(error_of(scene_text + "    rotation_sigma_deg: -2\n"),
            bad + ":9: trial.robustness.rotation_sigma_deg must be >= 0, got -2");
  EXPECT_NE(error_of(std::string("objects:\n  - name: bar\n    mesh: bar_50x30x120.stl\n") +
                     "trial:\n  robustness:\n    samples: 0\n")
                .find(bad + ":6: trial.robustness.samples must be an integer between 1 and 1000"),
            std::string::npos);
  EXPECT_NE(error_of(std::string("objects:\n  - name: bar\n    mesh: bar_50x30x120.stl\n") +
                     "trial:\n  robustness:\n    position_sigma_m: 0.001\n")
                .find("trial.robustness needs samples"),
            std::string::npos);
  EXPECT_NE(error_of(scene_text + "    sigma: 1\n").find(bad + ":9: unknown key 'sigma' in trial.robustness"),
            std::string::npos);
}

// one run for the firm and the edge pinch (10 samples each, 2 threads), reused by the tests below
const RobustnessRun& FirmAndEdge() {
  static const RobustnessRun run = RunRobustness(*Bar().world, {Firm(), Edge()}, Short(), Defaults(10), 1, 2);
  return run;
}

TEST(Robustness, FirmPinchIsRobustAndAnEdgePinchIsNot) {
  const RobustnessRun& run = FirmAndEdge();
  ASSERT_EQ(run.grasps.size(), 2u);
  const GraspRobustness &firm = run.grasps[0], &edge = run.grasps[1];
  std::cout << "firm " << firm.held << "/" << firm.samples << ", edge " << edge.held << "/" << edge.samples << "\n";
  EXPECT_EQ(firm.samples, 10);
  EXPECT_EQ(firm.runs.size(), 10u);
  EXPECT_GE(firm.fraction, 0.8);
  EXPECT_LE(edge.fraction, 0.3);
  EXPECT_DOUBLE_EQ(firm.fraction, firm.held / 10.0);
  EXPECT_EQ(firm.seed, RobustnessGraspSeed(1, 0));
  EXPECT_EQ(edge.seed, RobustnessGraspSeed(1, 1));
  for (int k = 0; k < 10; ++k) EXPECT_EQ(edge.runs[k].perturbation.sample, k);
}

TEST(Robustness, SamplesAreTheSameForOneThreadAndOnRerunAndAFewerSampleRunIsAPrefix) {
  // sample k of grasp i depends on (seed, i, k) only: 3 samples on 1 thread are the first 3 of 10 on 2
  const RobustnessRun few = RunRobustness(*Bar().world, {Firm(), Edge()}, Short(), Defaults(3), 1, 1);
  const RobustnessRun& many = FirmAndEdge();
  ASSERT_EQ(few.grasps.size(), 2u);
  for (int i = 0; i < 2; ++i) {
    for (int k = 0; k < 3; ++k) {
      const RobustnessSample &a = few.grasps[i].runs[k], &b = many.grasps[i].runs[k];
      EXPECT_EQ(a.perturbation.seed, b.perturbation.seed);
      EXPECT_EQ(a.outcome, b.outcome) << i << " " << k;
      EXPECT_EQ(a.steps, b.steps);
      EXPECT_EQ(a.max_slip_from_close_m, b.max_slip_from_close_m);  // bit for bit
      EXPECT_EQ(a.min_normal_force_n, b.min_normal_force_n);
    }
  }
  // the JSON (without wall time) is byte-identical across the two thread counts for the shared prefix
  RobustnessRun prefix = many;
  for (auto& g : prefix.grasps) {
    g.runs.resize(3);
    g.samples = 3;
  }
  nlohmann::json a = GraspRobustnessToJson(few.grasps[1], false)["runs"];
  nlohmann::json b = GraspRobustnessToJson(prefix.grasps[1], false)["runs"];
  EXPECT_EQ(a.dump(), b.dump());
}

TEST(Robustness, ZeroPerturbationRepeatsTheNominalVerdict) {
  RobustnessParams zero = Defaults(2);
  zero.position_sigma_m = zero.rotation_sigma_deg = zero.friction_range = zero.mass_range = 0;
  const auto nominal = RunTrials(*Bar().world, {Firm(), Edge()}, Short(), 2);
  const RobustnessRun run = RunRobustness(*Bar().world, {Firm(), Edge()}, Short(), zero, 1, 2);
  EXPECT_EQ(nominal[0].outcome, Outcome::kHeld);
  EXPECT_NE(nominal[1].outcome, Outcome::kHeld) << nominal[1].detail;
  EXPECT_EQ(run.grasps[0].fraction, 1.0);
  EXPECT_EQ(run.grasps[1].fraction, 0.0);
  for (int i = 0; i < 2; ++i) {
    for (const auto& s : run.grasps[i].runs) {
      EXPECT_EQ(s.outcome, nominal[i].outcome);
      EXPECT_EQ(s.steps, nominal[i].steps);
      EXPECT_EQ(s.max_slip_from_close_m, nominal[i].max_slip_from_close_m);  // the nominal trial, bit for bit
    }
  }
}

TEST(Robustness, BestHeldByRobustnessTakesTheHighestFractionAndTheLowestIndexOnTies) {
  std::vector<TrialResult> trials(4);
  for (int i = 0; i < 4; ++i) {
    trials[i].index = i;
    trials[i].outcome = Outcome::kHeld;
  }
  trials[3].outcome = Outcome::kSlipped;
  RobustnessRun run;
  run.params.samples = 10;
  run.params.best_by_robustness = true;
  for (int i = 0; i < 4; ++i) {
    GraspRobustness g;
    g.index = i;
    g.samples = 10;
    g.held = std::vector<int>{4, 7, 7, 10}[i];  // #3 is the most robust but its nominal trial slipped
    g.fraction = g.held / 10.0;
    run.grasps.push_back(g);
  }
  EXPECT_EQ(MostRobustHeldTrial(trials, run), 1);
  EXPECT_EQ(BestHeldTrial(trials, &run), 1);
  run.params.best_by_robustness = false;
  EXPECT_EQ(BestHeldTrial(trials, &run), 0);  // the first held
  EXPECT_EQ(BestHeldTrial(trials, nullptr), 0);
  for (auto& t : trials) t.outcome = Outcome::kLost;
  EXPECT_EQ(MostRobustHeldTrial(trials, run), -1);
}

TEST(Robustness, BestHeldByRobustnessIsTheSurestByTheIntervalsLowerBound) {
  // 4 of 4 (interval [0.51, 1]) against 9 of 10 ([0.60, 0.98]): the higher fraction is less sure
  std::vector<TrialResult> trials(2);
  RobustnessRun run;
  run.params.best_by_robustness = true;
  for (int i = 0; i < 2; ++i) {
    trials[i].index = i;
    trials[i].outcome = Outcome::kHeld;
    GraspRobustness g;
    g.index = i;
    g.samples = i == 0 ? 4 : 10;
    g.held = i == 0 ? 4 : 9;
    g.fraction = static_cast<double>(g.held) / g.samples;
    run.grasps.push_back(g);
  }
  EXPECT_LT(base::WilsonInterval(4, 4).first, base::WilsonInterval(9, 10).first);
  EXPECT_EQ(MostRobustHeldTrial(trials, run), 1);
}

TEST(Robustness, TrialsDocumentCarriesTheRobustnessOfEveryTrial) {
  const RobustnessRun& run = FirmAndEdge();
  std::vector<TrialResult> trials(2);
  for (int i = 0; i < 2; ++i) trials[i].index = i;
  trials[0].outcome = Outcome::kHeld;
  const nlohmann::json j = TrialsDocument(*Bar().world, Short(), trials, 1, false, 0.0, &run);
  EXPECT_EQ(j["params"]["robustness"]["samples"], 10);
  EXPECT_EQ(j["params"]["robustness"]["position_sigma_m"], 0.002);
  const nlohmann::json& r = j["trials"][0]["robustness"];
  for (const char* k : {"samples", "held", "fraction", "seed", "outcomes", "sim_seconds", "wall_seconds", "runs"})
    EXPECT_TRUE(r.contains(k)) << k;
  EXPECT_EQ(r["samples"], 10);
  EXPECT_EQ(r["held"], run.grasps[0].held);
  // the Wilson 95 % interval of held of 10, around the fraction
  const auto [lo, hi] = base::WilsonInterval(run.grasps[0].held, 10);
  EXPECT_DOUBLE_EQ(r["fraction_ci95"][0].get<double>(), lo);
  EXPECT_DOUBLE_EQ(r["fraction_ci95"][1].get<double>(), hi);
  EXPECT_LE(lo, r["fraction"].get<double>());
  EXPECT_GE(hi, r["fraction"].get<double>());
  EXPECT_TRUE(r["wall_seconds"].is_null());
  EXPECT_EQ(r["runs"].size(), 10u);
  EXPECT_EQ(r["outcomes"]["held"], run.grasps[0].held);
  EXPECT_EQ(j["summary"]["best_by"], "first_held");
  EXPECT_EQ(j["summary"]["robustness"]["samples"], 20);
  // without robustness the document has none of the keys
  const nlohmann::json plain = TrialsDocument(*Bar().world, Short(), trials, 1, false, 0.0);
  EXPECT_FALSE(plain["params"].contains("robustness"));
  EXPECT_FALSE(plain["trials"][0].contains("robustness"));
  EXPECT_FALSE(plain["summary"].contains("best_by"));
  const std::string csv = ForcesCsv(trials, &run);
  EXPECT_NE(csv.find(",robustness\n"), std::string::npos) << csv;
}

}  // namespace
}  // namespace graspsim::sim
