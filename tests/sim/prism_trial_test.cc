// The NUAA hand on generated flat-faced prisms (sim/prisms.h), with numbers: exact antipodal
// pinches on a 5 x 3 x 12 cm bar are held with a firm grip on both sides, stay held when shifted by
// 1 mm or turned by 1 deg, and the pre-issue-13 hold (every closing joint pressing) loses the bar.
#include <gtest/gtest.h>

#include "sim/mesh.h"
#include "sim/prisms.h"
#include "sim/scene.h"
#include "sim/trial.h"
#include "sim/world_model.h"
#include "tests/prism_world.h"

namespace graspsim::sim {
namespace {

TEST(Prisms, MeshIsClosedWithTheVolumeOfItsPolygonTimesItsLength) {
  const PrismSpec hex = RegularPrism("hex", 6, 0.025, 0.10, 0.15);
  const auto mp = IntegrateMassProperties(PrismMesh(hex), 1000.0);
  ASSERT_TRUE(mp.has_value());
  const double area = 1.5 * std::sqrt(3.0) * 0.025 * 0.025;  // regular hexagon of circumradius r
  EXPECT_NEAR(mp->volume_m3, area * 0.10, 1e-12);
  EXPECT_LT(mp->com_O.norm(), 1e-12);
}

TEST(Prisms, PinchesAreExactAntipodalPairsAcrossParallelFaces) {
  const PrismSpec bar = BoxPrism("bar", {0.05, 0.03, 0.12}, 0.2);
  const auto grasps = PrismPinches(bar, 0.1);
  ASSERT_EQ(grasps.size(), 6u);  // 2 face pairs x (2 side approaches + the end)
  int narrow = 0;
  for (const auto& g : grasps) {
    EXPECT_NEAR(g.normal_p.dot(g.normal_t), -1.0, 1e-12);
    EXPECT_NEAR(g.approach.dot(g.t - g.p), 0.0, 1e-12);
    narrow += std::abs(g.width_m - 0.03) < 1e-12;
    EXPECT_TRUE(std::abs(g.width_m - 0.03) < 1e-12 || std::abs(g.width_m - 0.05) < 1e-12) << g.width_m;
  }
  EXPECT_EQ(narrow, 3);
  EXPECT_TRUE(PrismPinches(bar, 0.04).size() == 3u);  // the 5 cm pairs exceed a 4 cm opening
}

using testing::Bar;

TEST(PrismTrials, EveryBarPinchIsHeldWithAFirmGripOnBothSides) {
  const TrialParams p = Bar().world->scene().trial;
  const auto grasps = Bar().pinches;
  const auto results = RunTrials(*Bar().world, grasps, p, 2);
  for (const auto& r : results) {
    EXPECT_EQ(r.outcome, Outcome::kHeld) << "grasp " << r.index << " width " << r.grasp_O.width_m << ": " << r.detail;
    if (r.outcome != Outcome::kHeld) continue;
    EXPECT_GE(r.min_normal_force_n, p.min_hold_force_n);
    EXPECT_GT(r.finger_forces_n[0].second, 1.0);  // the thumb presses with newtons, not a touch
    EXPECT_LE(r.max_slip_from_close_m, p.translation_tol_m);
    EXPECT_LE(r.max_slip_from_close_rad, p.rotation_tol_rad);
    EXPECT_GE(r.contact_links, 2);
  }
}

TEST(PrismTrials, VerdictSurvivesAMillimetreAndADegree) {
  const TrialParams p = Bar().world->scene().trial;
  const auto grasps = Bar().pinches;
  std::vector<base::Grasp> shifted;
  for (const auto& g : {grasps[0], grasps[3]}) {  // a 3 cm and a 5 cm pinch from the side
    for (const auto& [d, a] : {std::pair{0.001, 0.0}, {-0.001, 0.0}, {0.0, M_PI / 180}, {0.0, -M_PI / 180}})
      shifted.push_back(ShiftedGrasp(g, d, a));
  }
  for (const auto& r : RunTrials(*Bar().world, shifted, p, 2))
    EXPECT_EQ(r.outcome, Outcome::kHeld) << "variant " << r.index << ": " << r.detail;
}

TEST(PrismTrials, PressingWithEveryClosingJointCurlsTheFingersAndLosesTheBar) {
  // the cause of the lost free objects of earlier versions: a constant torque on the distal joints
  // curls the fingers past the object, which is squeezed out while settling
  TrialParams p = Bar().world->scene().trial;
  p.squeeze_all_joints = true;
  const auto grasps = Bar().pinches;
  const TrialResult r = RunTrial(*Bar().world, grasps[3], p);  // the 5 cm pinch from the side
  EXPECT_NE(r.outcome, Outcome::kHeld) << r.detail;
  EXPECT_GT(r.max_slip_from_close_m, p.translation_tol_m) << r.detail;
}

TEST(PrismTrials, AGripBelowTheRequiredForceIsNotHeldAndSaysWhy) {
  TrialParams p = Bar().world->scene().trial;
  p.min_hold_force_n = 1000.0;  // no grip of this hand reaches a kilonewton
  const auto grasps = Bar().pinches;
  const TrialResult r = RunTrial(*Bar().world, grasps[0], p);
  EXPECT_EQ(r.outcome, Outcome::kSlipped);
  EXPECT_NE(r.detail.find("no firm grip"), std::string::npos) << r.detail;
  EXPECT_LT(r.min_normal_force_n, 1000.0);
  EXPECT_GT(r.min_normal_force_n, 1.0);
}

}  // namespace
}  // namespace graspsim::sim

namespace graspsim::sim {
namespace {

TEST(PrismTrials, TorqueLimitsCutTenfoldSlip) {
  TrialParams p = Bar().world->scene().trial;
  p.hold_scale = 0.1;     // the holding torques and the thumb's limit at a tenth of the URDF efforts
  p.linear_accel = 20.0;  // ten times the default disturbance: the full grip holds it, a tenth of it does not
  const auto grasps = Bar().pinches;
  TrialParams full = p;
  full.hold_scale = 1.0;
  const TrialResult strong = RunTrial(*Bar().world, grasps[0], full);
  const TrialResult weak = RunTrial(*Bar().world, grasps[0], p);
  EXPECT_EQ(strong.outcome, Outcome::kHeld) << strong.detail;
  EXPECT_NE(weak.outcome, Outcome::kHeld) << weak.detail;
  EXPECT_GT(weak.max_slip_from_close_m + weak.max_slip_from_close_rad * 0.05, 0.01) << weak.detail;
}

TEST(PrismTrials, AtAThousandTimesTheDisturbanceNothingHoldsAndTheAnalyticCheckAgrees) {
  TrialParams p = Bar().world->scene().trial;
  p.linear_accel *= 1000;  // 2000 m/s²: 400 N on a 0.2 kg bar
  p.angular_accel *= 1000;
  const auto grasps = Bar().pinches;
  for (const auto& r : RunTrials(*Bar().world, grasps, p, 2)) {
    EXPECT_NE(r.outcome, Outcome::kHeld) << "grasp " << r.index << ": " << r.detail;
    if (!r.analytic.valid) continue;
    EXPECT_FALSE(r.analytic.resists) << "grasp " << r.index;
    EXPECT_LT(r.analytic.min_scale, 1.0);
  }
}

TEST(PrismTrials, TheAnalyticCheckOfAFirmPinchResistsEveryDisturbanceWithForceClosure) {
  const TrialParams p = Bar().world->scene().trial;
  const auto grasps = Bar().pinches;
  const TrialResult r = RunTrial(*Bar().world, grasps[0], p);
  ASSERT_EQ(r.outcome, Outcome::kHeld) << r.detail;
  ASSERT_TRUE(r.analytic.valid);
  EXPECT_TRUE(r.analytic.resists);
  EXPECT_DOUBLE_EQ(r.analytic.min_scale, 1.0);
  EXPECT_GT(r.analytic.epsilon, 0.0);      // patches on both faces: force closure
  EXPECT_GE(r.analytic.contacts, 4);       // at least a patch per side
  EXPECT_GT(r.analytic.bound_sum_n, 2.0);  // newtons of grip available, against 0.4 N of load
  EXPECT_NEAR(r.analytic.rho_m, 0.5 * std::sqrt(0.05 * 0.05 + 0.03 * 0.03 + 0.12 * 0.12), 1e-3);
}

}  // namespace
}  // namespace graspsim::sim

namespace graspsim::sim {
namespace {

TEST(DexGraspBenchProtocol, AFirmBarPinchPassesAllSixDirectionsAndAWeakOneFailsNamingTheDirection) {
  TrialParams p = Bar().world->scene().trial;
  p.protocol = Protocol::kDexGraspBench;
  p.external_force_s = 0.5;  // DexGraspBench pushes for 2 s; half a second keeps the test short
  const auto grasps = Bar().pinches;
  const TrialResult firm = RunTrial(*Bar().world, grasps[0], p);
  EXPECT_EQ(firm.outcome, Outcome::kHeld) << firm.detail;
  ASSERT_EQ(firm.directions.size(), 6u);
  for (const auto& d : firm.directions) {
    EXPECT_TRUE(d.passed) << d.axis;
    EXPECT_LT(d.slip_m, 0.01) << d.axis;  // 2 N on a firm pinch moves the bar millimetres, not 10 cm
  }
  EXPECT_EQ(firm.directions[0].axis, "-x");
  EXPECT_EQ(firm.directions[5].axis, "+z");

  p.external_accel = 500.0;  // 100 N, five times the thumb's grip: no pinch of this hand resists it
  const TrialResult weak = RunTrial(*Bar().world, grasps[0], p);
  EXPECT_EQ(weak.outcome, Outcome::kLost) << weak.detail;
  ASSERT_EQ(weak.directions.size(), 1u);  // stops at the first failing direction
  EXPECT_FALSE(weak.directions[0].passed);
  EXPECT_GE(weak.directions[0].slip_m, p.external_translation_tol_m);
  EXPECT_NE(weak.detail.find("-x"), std::string::npos) << weak.detail;
  EXPECT_EQ(ProtocolFromString("dexgraspbench"), Protocol::kDexGraspBench);
  EXPECT_FALSE(ProtocolFromString("dexnet").has_value());
}

}  // namespace
}  // namespace graspsim::sim
