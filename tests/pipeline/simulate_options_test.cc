// pipeline::ResolveSimulation: the simulate stage's options over a scene's trial section, every
// rule in one place, errors naming the field (docs/pipeline.md, "The simulation's options").
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "base/error.h"
#include "pipeline/simulate.h"
#include "sim/scene.h"
#include "sim/world_model.h"
#include "tests/fixture.h"

namespace graspsim {
namespace {

using graspsim::testing::TempDir;

// the bundled pinch scene with `trial` as its trial section
sim::Scene SceneWithTrial(const TempDir& tmp, const std::string& trial, const std::string& world = "") {
  const std::string path = tmp.file("scene.yaml");
  graspsim::testing::WriteText(
      path, world + "hand: {urdf: " + graspsim::testing::SourcePath("urdf/nuaa_hand.urdf") +
                "}\nobjects:\n  - name: box\n    mesh: " + graspsim::testing::SourcePath("models/box_6cm.stl") +
                "\n    pose: {xyz: [0.5, 0, 1], rpy_deg: [0, 0, 0]}\n    mass: 0.2\n" + trial);
  return sim::LoadScene(path);
}

// the field and the problem ResolveSimulation throws, "" when it accepts
std::string Refusal(const sim::Scene& scene, const pipeline::SimulateOptions& o) {
  try {
    pipeline::ResolveSimulation(scene, o);
  } catch (const base::InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ResolveSimulation, OptionsOverlayTheScenesTrialSectionFieldByField) {
  TempDir tmp;
  const sim::Scene scene = SceneWithTrial(
      tmp,
      "trial:\n  linear_accel: 3\n  tolerance: {rotation_deg: 5}\n  robustness: {samples: 4, friction_range: 0.3}\n");
  // nothing set: the scene's values, and the defaults under them
  pipeline::SimulateOptions none;
  const pipeline::SimulateSettings s0 = pipeline::ResolveSimulation(scene, none);
  EXPECT_EQ(s0.trial.protocol, sim::Protocol::kGraspsim);
  EXPECT_DOUBLE_EQ(s0.trial.linear_accel, 3.0);
  EXPECT_DOUBLE_EQ(s0.trial.rotation_tol_rad, 5.0 * M_PI / 180.0);
  EXPECT_DOUBLE_EQ(s0.trial.angular_accel, sim::TrialParams{}.angular_accel);
  EXPECT_EQ(s0.robustness.samples, 4);
  EXPECT_DOUBLE_EQ(s0.robustness.friction_range, 0.3);
  EXPECT_DOUBLE_EQ(s0.robustness.mass_range, sim::RobustnessParams{}.mass_range);
  EXPECT_FALSE(s0.margin);
  // each option given replaces its field only
  pipeline::SimulateOptions o;
  o.protocol = sim::Protocol::kDexGraspBench;
  o.samples = 9;
  o.mass_range = 0.1;
  o.timeline_dt_s = 0.0;
  const pipeline::SimulateSettings s1 = pipeline::ResolveSimulation(scene, o);
  EXPECT_EQ(s1.trial.protocol, sim::Protocol::kDexGraspBench);
  EXPECT_DOUBLE_EQ(s1.trial.linear_accel, 3.0);
  EXPECT_DOUBLE_EQ(s1.trial.timeline_dt_s, 0.0);
  EXPECT_EQ(s1.robustness.samples, 9);
  EXPECT_DOUBLE_EQ(s1.robustness.friction_range, 0.3);
  EXPECT_DOUBLE_EQ(s1.robustness.mass_range, 0.1);
}

TEST(ResolveSimulation, EachRuleRefusesNamingTheField) {
  TempDir tmp;
  const sim::Scene plain = SceneWithTrial(tmp, "");
  pipeline::SimulateOptions o;
  o.friction_range = 1.0;
  EXPECT_EQ(Refusal(plain, o), "trial.robustness.friction_range: must be in [0, 1), got 1");
  o = {};
  o.samples = 0;
  EXPECT_EQ(Refusal(plain, o), "trial.robustness.samples: must be an integer between 1 and 1000, got 0");
  o = {};
  o.best_by_robustness = true;
  EXPECT_EQ(Refusal(plain, o), "trial.robustness.best_by_robustness: needs trial.robustness.samples N");
  o = {};
  o.rotation_sigma_deg = 1.0;
  EXPECT_EQ(Refusal(plain, o), "trial.robustness.rotation_sigma_deg: needs trial.robustness.samples N");
  o.samples = 2;
  EXPECT_EQ(Refusal(plain, o), "");
  o = {};
  o.timeline_dt_s = -0.5;
  EXPECT_EQ(Refusal(plain, o), "simulate.timeline_dt: must be >= 0 (0: no timeline), got -0.5");
  // margins only under the graspsim protocol, whichever door set the protocol
  o = {};
  o.margin = true;
  EXPECT_EQ(Refusal(plain, o), "");
  o.protocol = sim::Protocol::kDexGraspBench;
  EXPECT_NE(Refusal(plain, o).find("simulate.margin: bisects the palm's disturbance acceleration"), std::string::npos);
  EXPECT_NE(Refusal(plain, o).find("; use trial.protocol graspsim"), std::string::npos);
  const sim::Scene dex = SceneWithTrial(tmp, "trial:\n  protocol: dexgraspbench\n");
  o = {};
  o.margin = true;
  EXPECT_NE(Refusal(dex, o).find("simulate.margin: "), std::string::npos);
  o.protocol = sim::Protocol::kGraspsim;
  EXPECT_EQ(Refusal(dex, o), "");
  // the protocol's longest trial against the scene's time step: 2.55 s of graspsim fits 1e-5 s steps,
  // DexGraspBench's 20.1 s does not
  const sim::Scene fine = SceneWithTrial(tmp, "", "world: {time_step: 1.0e-5}\n");
  o = {};
  EXPECT_EQ(Refusal(fine, o), "");
  o.protocol = sim::Protocol::kDexGraspBench;
  EXPECT_EQ(Refusal(fine, o).rfind("trial.protocol: dexgraspbench with the scene's world.time_step 1e-05 s gives", 0),
            0u)
      << Refusal(fine, o);
}

// a command's trials (grasps x (1 + robustness samples)) are bounded before the first runs: 101
// grasps at 1000 samples is 101101 trials, refused at once; a few of the same grasps run
TEST(Simulate, TheCommandsTrialsAreBoundedBeforeAnyRuns) {
  TempDir tmp;
  const sim::Scene scene = SceneWithTrial(tmp, "");
  const auto world = sim::WorldModel::Compile(scene);
  base::Grasp g;  // the face-middle pinch across the box's 6 cm
  g.p = {-0.03, 0, 0};
  g.normal_p = {-1, 0, 0};
  g.t = {0.03, 0, 0};
  g.normal_t = {1, 0, 0};
  g.width_m = 0.06;
  g.angle_rad = M_PI;
  base::GraspSet set;
  set.grasps.assign(101, g);
  pipeline::SimulateParams p;
  p.options.samples = 1000;
  try {
    pipeline::Simulate(*world, set, p, "grasps");
    ADD_FAILURE() << "101 x 1001 trials were run";
  } catch (const base::InputError& e) {
    EXPECT_EQ(e.source(), "simulate");
    EXPECT_NE(std::string(e.problem())
                  .find("101 grasps x (1 + 1000 robustness samples) is 101101 trials, more "
                        "than 100000 in one command"),
              std::string::npos)
        << e.what();
  }
  // the same grasps with top 1 and one robustness sample: 2 trials, run
  p.top = 1;
  p.options.samples = 1;
  EXPECT_EQ(pipeline::Simulate(*world, set, p, "grasps").trials.size(), 1u);
}

}  // namespace
}  // namespace graspsim
