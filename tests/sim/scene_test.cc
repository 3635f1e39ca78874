// Scene YAML: defaults, resolution of paths, and one-line errors with file:line.
#include <gtest/gtest.h>

#include <unistd.h>
#include <filesystem>
#include <fstream>

#include "base/error.h"
#include "sim/scene.h"

namespace graspsim::sim {
namespace {

const std::string kScenes = std::string(GRASPSIM_SOURCE_DIR) + "/scenes";

std::string WriteScene(const std::string& name, const std::string& text) {
  // next to the real scenes so that ../models paths resolve
  const auto dir = std::filesystem::temp_directory_path() /
                   ("graspsim_scene_test_" + std::to_string(::getpid()) + "_" +
                    ::testing::UnitTest::GetInstance()->current_test_info()->name()) /
                   "scenes";
  std::filesystem::create_directories(dir);
  std::filesystem::create_directories(dir.parent_path() / "models");
  std::filesystem::copy_file(std::string(GRASPSIM_SOURCE_DIR) + "/models/box_6cm.stl",
                             dir.parent_path() / "models/box_6cm.stl",
                             std::filesystem::copy_options::overwrite_existing);
  const auto p = dir / name;
  std::ofstream(p) << text;
  return p.string();
}

TEST(Scene, PinchTestSceneLoads) {
  const Scene s = LoadScene(kScenes + "/pinch_test.yaml");
  ASSERT_EQ(s.objects.size(), 1u);
  EXPECT_EQ(s.target().name, "box_6cm");
  EXPECT_TRUE(std::filesystem::exists(s.target().mesh));
  EXPECT_TRUE(std::filesystem::exists(s.hand_urdf));
  ASSERT_TRUE(s.target().mass_kg.has_value());
  EXPECT_DOUBLE_EQ(*s.target().mass_kg, 0.2);
  EXPECT_EQ(s.world.gravity, Eigen::Vector3d::Zero());
  EXPECT_DOUBLE_EQ(s.world.time_step_s, 0.0005);  // the converged defaults, stated in the scene
  EXPECT_EQ(s.world.solver_iterations, 100);
  EXPECT_TRUE(s.world.warm_start);
}

TEST(Scene, DefaultsAndPoses) {
  const std::string p = WriteScene("d.yaml",
                                   "objects:\n"
                                   "  - name: b\n"
                                   "    mesh: ../models/box_6cm.stl\n"
                                   "    scale: [1, 1, 2]\n"
                                   "    pose: {xyz: [1, 2, 3], rpy_deg: [0, 0, 90]}\n"
                                   "obstacles:\n"
                                   "  - name: wall\n"
                                   "    box: [2, 0.02, 2]\n"
                                   "  - cylinder: {radius: 0.1, length: 0.5}\n"
                                   "trial: {linear_accel: 3, tolerance: {rotation_deg: 5}}\n");
  const Scene s = LoadScene(p);
  // the converged defaults (docs/physics.md): 0.5 ms, 100 iterations, warm-started
  EXPECT_DOUBLE_EQ(s.world.time_step_s, 0.0005);
  EXPECT_EQ(s.world.solver_iterations, 100);
  EXPECT_TRUE(s.world.warm_start);
  EXPECT_TRUE(s.target().target);
  EXPECT_DOUBLE_EQ(*s.target().density_kg_m3, 1000.0);
  EXPECT_EQ(s.target().scale, Eigen::Vector3d(1, 1, 2));
  EXPECT_NEAR((s.target().X_WO.translation() - Eigen::Vector3d(1, 2, 3)).norm(), 0, 1e-12);
  EXPECT_NEAR((s.target().X_WO.linear() * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 0, 1e-12);
  ASSERT_EQ(s.obstacles.size(), 2u);
  EXPECT_EQ(s.obstacles[1].kind, SceneObstacle::kCylinder);
  EXPECT_DOUBLE_EQ(s.trial.linear_accel, 3.0);
  EXPECT_DOUBLE_EQ(s.trial.angular_accel, 20.0);
  EXPECT_DOUBLE_EQ(s.trial.rotation_tol_rad, 5.0 * M_PI / 180.0);
  EXPECT_DOUBLE_EQ(s.planner.min_width_m, 0.01);
  EXPECT_NEAR(s.work.X_WS.translation().y(), -0.8, 1e-12);
}

void ExpectSceneError(const std::string& name, const std::string& text, const std::string& needle) {
  const std::string p = WriteScene(name, text);
  try {
    LoadScene(p);
    ADD_FAILURE() << "no error for " << name;
  } catch (const base::InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(p + needle), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  }
}

TEST(Scene, ErrorsNameFileAndLine) {
  const std::string obj = "objects:\n  - name: b\n    mesh: ../models/box_6cm.stl\n";
  ExpectSceneError("unknown.yaml", obj + "    colour: red\n", ":4: unknown key 'colour' in objects[0]");
  ExpectSceneError("unknown_top.yaml", "wrld: {}\n" + obj, ":1: unknown key 'wrld'");
  ExpectSceneError("type.yaml", "world:\n  time_step: fast\n" + obj, ":2: world.time_step must be a number");
  ExpectSceneError("type_list.yaml", "world:\n  gravity: [0, 0]\n" + obj, ":2: world.gravity must be a list of 3");
  ExpectSceneError("mass.yaml", obj + "    mass: -1\n", ":4: objects[0].mass must be positive");
  ExpectSceneError("bool.yaml", obj + "    target: maybe\n", ":4: objects[0].target must be true or false");
  ExpectSceneError("mesh.yaml", "objects:\n  - name: b\n    mesh: nope.stl\n",
                   ":3: objects[0].mesh 'nope.stl' not found");
  ExpectSceneError("noobj.yaml", "world: {}\n", ":1: the scene has no 'objects'");
  ExpectSceneError("obstacle.yaml", obj + "obstacles:\n  - name: w\n    box: [1, 1, 1]\n    mesh: x.stl\n",
                   ":5: obstacles[0] needs exactly one of box, cylinder, mesh");
  ExpectSceneError("yaml.yaml", obj + "  - [unclosed\n", ":");
}

TEST(Scene, SensorNoiseModelsParseAndBadNamesNameFileAndLine) {
  const std::string obj = "objects:\n  - name: b\n    mesh: ../models/box_6cm.stl\n";
  const Scene d = LoadScene(WriteScene("noise_default.yaml", obj));
  EXPECT_EQ(d.rig.noise_model, NoiseModel::kGaussian);
  EXPECT_EQ(d.work.noise_model, NoiseModel::kGaussian);
  const Scene k = LoadScene(WriteScene("noise_kinect.yaml", obj + "sensors:\n  work: {noise_model: kinect_v2}\n"));
  EXPECT_EQ(k.work.noise_model, NoiseModel::kKinectV2);
  EXPECT_EQ(k.rig.noise_model, NoiseModel::kGaussian);
  ExpectSceneError("noise_bad.yaml", obj + "sensors:\n  rig:\n    noise_model: kinect\n",
                   ":6: sensors.rig.noise_model must be gaussian or kinect_v2, not 'kinect'");
}

TEST(Scene, HandFrictionDefaultsToOneAndBadValuesNameFileAndLine) {
  const std::string obj = "objects:\n  - name: b\n    mesh: ../models/box_6cm.stl\n";
  const Scene d = LoadScene(WriteScene("default.yaml", obj));
  EXPECT_EQ(d.hand_friction, 1.0);
  EXPECT_FALSE(d.planner.friction.has_value());  // derived by the compiled world
  const Scene s = LoadScene(WriteScene("given.yaml", "hand:\n  friction: 0.7\n" + obj + "planner: {friction: 0.4}\n"));
  EXPECT_EQ(s.hand_friction, 0.7);
  ASSERT_TRUE(s.planner.friction.has_value());
  EXPECT_EQ(*s.planner.friction, 0.4);
  EXPECT_EQ(LoadScene(WriteScene("zero.yaml", "hand: {friction: 0}\n" + obj)).hand_friction, 0.0);
  ExpectSceneError("negative.yaml", "hand:\n  friction: -0.1\n" + obj, ":2: hand.friction must be >= 0");
  ExpectSceneError("word.yaml", "hand:\n  friction: slippery\n" + obj,
                   ":2: hand.friction must be a number, got 'slippery'");
  ExpectSceneError("list.yaml", "hand:\n  friction: [1, 2]\n" + obj, ":2: hand.friction must be a number");
  ExpectSceneError("inf.yaml", "hand:\n  friction: .inf\n" + obj, ":2: hand.friction must be finite");
  ExpectSceneError("typo.yaml", "hand:\n  frction: 1\n" + obj, ":2: unknown key 'frction' in hand");
}

TEST(Scene, BoundsDuplicateKeysOverflowAndDirectoriesNameFileAndLine) {
  const std::string obj = "objects:\n  - name: b\n    mesh: ../models/box_6cm.stl\n";
  ExpectSceneError("iter.yaml", "world:\n  solver_iterations: 2000000000\n" + obj,
                   ":2: world.solver_iterations 2000000000 is above the limit of 1000");
  EXPECT_EQ(LoadScene(WriteScene("iter1000.yaml", "world: {solver_iterations: 1000}\n" + obj)).world.solver_iterations,
            1000);
  ExpectSceneError("dt.yaml", "world:\n  time_step: 1e-9\n" + obj,
                   ":2: world.time_step 1e-09 s is below the limit of 1e-05 s");
  EXPECT_EQ(LoadScene(WriteScene("dt5.yaml", "world: {time_step: 1e-5}\n" + obj)).world.time_step_s, 1e-5);
  // the DexGraspBench protocol simulates 20.1 s per trial: 2.01e6 steps at 1e-5 s
  EXPECT_NEAR(MaxTrialSeconds(TrialParams{}), 2.55, 1e-12);
  {
    TrialParams dex;
    dex.protocol = Protocol::kDexGraspBench;
    EXPECT_NEAR(MaxTrialSeconds(dex), 20.1, 1e-12);
  }
  ExpectSceneError("steps.yaml", "world:\n  time_step: 1e-5\n" + obj + "trial: {protocol: dexgraspbench}\n",
                   ":2: world.time_step 1e-05 s gives 2.01e+06 steps per trial");
  // a mesh key names a file that is a mesh: a file of no mesh format is refused at its line
  const std::string urdf = std::string(GRASPSIM_SOURCE_DIR) + "/urdf/nuaa_hand.urdf";
  ExpectSceneError("not_mesh.yaml", "objects:\n  - name: b\n    mesh: " + urdf + "\n",
                   ":3: objects[0].mesh '" + urdf + "': '.urdf' is not a mesh format graspsim reads");
  // at most 100 mesh obstacles (each decomposed, in every trial's world); boxes beyond them are fine
  {
    std::string obstacles = "obstacles:\n";
    for (int i = 0; i < 101; ++i)
      obstacles += "  - {mesh: ../models/box_6cm.stl, pose: {xyz: [2, " + std::to_string(i) + ", 0]}}\n";
    ExpectSceneError("mesh_obstacles.yaml", obj + obstacles,
                     ":105: obstacles[100] is mesh obstacle 101, above the limit of 100");
    std::string boxes = "obstacles:\n";
    for (int i = 0; i < 300; ++i)
      boxes += "  - {box: [0.1, 0.1, 0.1], pose: {xyz: [2, " + std::to_string(i) + ", 0]}}\n";
    EXPECT_EQ(LoadScene(WriteScene("boxes.yaml", obj + boxes)).obstacles.size(), 300u);
  }
  // the solver's work per trial, steps x iterations: 2.55e5 steps of 1e-5 s at 1000 iterations is
  // 2.55e8, above 1e8 (each alone is within its own bound, above); at 300 iterations, 7.65e7, taken
  ExpectSceneError("work.yaml", "world:\n  time_step: 1e-5\n  solver_iterations: 1000\n" + obj,
                   ":3: world.time_step 1e-05 s with world.solver_iterations 1000 gives 2.55e+08 step-iterations per "
                   "trial, above the limit of 1e+08");
  EXPECT_EQ(LoadScene(WriteScene("work300.yaml", "world: {time_step: 1e-5, solver_iterations: 300}\n" + obj))
                .world.solver_iterations,
            300);
  // with the convergence gate the refined reruns count: 4 x the steps at 4 x the iterations
  ExpectSceneError("work_gate.yaml",
                   "world:\n  time_step: 1e-4\n  solver_iterations: 500\n" + obj +
                       "trial: {convergence: {verify: near, refine_factor: 4}}\n",
                   ":3: world.time_step 0.0001 s with world.solver_iterations 500 (x4 refined by the convergence "
                   "gate) gives 2.04e+08 step-iterations");
  // the convergence gate: its values, and its refined step against the step limit (graspsim's 2.55 s at
  // 1e-5 s is 2.55e5 steps, at a 16 times smaller step 4.08e6)
  ExpectSceneError("band.yaml", obj + "trial:\n  convergence:\n    near_band: 0\n",
                   ":6: trial.convergence.near_band must be in (0, 1] (a fraction of each tolerance), got 0");
  ExpectSceneError(
      "factor.yaml", obj + "trial:\n  convergence: {refine_factor: 1}\n",
      ":5: trial.convergence.refine_factor must be from 2 to 16 (the refined step is the step over it), got 1");
  ExpectSceneError("verify.yaml", obj + "trial:\n  convergence: {verify: maybe}\n",
                   ":5: trial.convergence.verify must be off, near or all, not 'maybe'");
  ExpectSceneError("refined_steps.yaml",
                   "world:\n  time_step: 1e-5\n" + obj + "trial: {convergence: {verify: near, refine_factor: 16}}\n",
                   ":2: world.time_step 1e-05 s gives 4.08e+06 steps per trial");
  const Scene gated = LoadScene(
      WriteScene("gated.yaml", obj + "trial: {convergence: {verify: near, near_band: 0.5, refine_factor: 8}}\n"));
  EXPECT_EQ(gated.trial.verify, Verify::kNear);
  EXPECT_DOUBLE_EQ(gated.trial.near_band, 0.5);
  EXPECT_EQ(gated.trial.refine_factor, 8);
  // the disturbance: its pulse (positive, at least 10 steps, within the step limit), the carry rule's
  // residual, the solver's warm start
  ExpectSceneError("pulse0.yaml", obj + "trial:\n  pulse_s: 0\n", ":5: trial.pulse_s must be positive");
  ExpectSceneError("pulse_short.yaml", obj + "trial: {pulse_s: 0.004}\n",
                   ":4: trial.pulse_s 0.004 s is shorter than 10 steps of world.time_step 0.0005 s");
  ExpectSceneError("pulse_long.yaml", "world:\n  time_step: 1e-5\n" + obj + "trial: {pulse_s: 20}\n",
                   ":2: world.time_step 1e-05 s gives 4.8135e+07 steps per trial");
  ExpectSceneError("carry.yaml", obj + "trial: {carry_residual: 1.5}\n",
                   ":4: trial.carry_residual must be in (0, 1] (a fraction of m·a), got 1.5");
  ExpectSceneError("carry0.yaml", obj + "trial: {carry_residual: 0}\n",
                   ":4: trial.carry_residual must be in (0, 1] (a fraction of m·a), got 0");
  ExpectSceneError("warm.yaml", "world: {warm_start: maybe}\n" + obj, ":1: world.warm_start must be");
  const Scene pulsed = LoadScene(WriteScene(
      "pulsed.yaml", "world: {warm_start: true}\n" + obj + "trial: {pulse_s: 0.125, carry_residual: 0.25}\n"));
  EXPECT_DOUBLE_EQ(pulsed.trial.pulse_s, 0.125);
  EXPECT_DOUBLE_EQ(pulsed.trial.carry_residual, 0.25);
  EXPECT_TRUE(pulsed.world.warm_start);
  {
    TrialParams longer;
    longer.pulse_s = 0.125;
    EXPECT_NEAR(MaxTrialSeconds(longer), 4.35, 1e-12);  // 1.35 s of grasp, 6 x 4 x 0.125 s of pulses
  }
  std::string many = obj + "obstacles:\n";
  for (int i = 0; i < 1001; ++i) many += "  - {box: [1, 1, 1]}\n";
  ExpectSceneError("many.yaml", many, ":5: 1001 obstacles is above the limit of 1000");
  ExpectSceneError("minw.yaml", obj + "planner:\n  min_width: -0.01\n",
                   ":5: planner.min_width must be non-negative, got -0.01 m");
  ExpectSceneError("dup.yaml", "world:\n  gravity: [0, 0, 0]\n" + obj + "world:\n  gravity: [0, 0, -9.81]\n",
                   ":6: duplicate key 'world' (first at line 1)");
  ExpectSceneError("dup2.yaml", obj + "    mass: 1\n    mass: 2\n", ":5: duplicate key 'mass' (first at line 4)");
  ExpectSceneError("big.yaml", obj + "    mass: 1e999\n", ":4: objects[0].mass must be a number, got '1e999'");
  std::filesystem::create_directories(std::filesystem::path(WriteScene("d.yaml", "")).parent_path() / "dir.stl");
  ExpectSceneError("dir.yaml", "objects:\n  - name: b\n    mesh: dir.stl\n",
                   ":3: objects[0].mesh 'dir.stl' is a directory");
}

}  // namespace
}  // namespace graspsim::sim
