// Held means carried (docs/physics.md, "Held means carried"): held needs the contact force to supply
// m·a on every steady stretch of the linear pulses, so an object that the grip does not accelerate is
// not held even though the palm's 5 mm travel lies inside the slip tolerance. On a
// generated 5 x 3 x 12 cm bar (sim/prisms.h) pinched across its 3 cm faces, in three versions: the
// 0.2 kg bar at μ = 0.5 (held), the same bar with no friction, a 1000 kg bar (neither held) and a
// 1 g bar (held).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <memory>
#include <string>

#include <unistd.h>
#include "sim/prisms.h"
#include "sim/scene.h"
#include "sim/trial.h"
#include "sim/world_model.h"

namespace graspsim::sim {
namespace {

// the bar as the only object of scenes/pinch_test.yaml with the given mass and friction
std::shared_ptr<const WorldModel> BarWorld(double mass_kg, double friction, const std::string& tag) {
  const Scene base = LoadScene(std::string(GRASPSIM_SOURCE_DIR) + "/scenes/pinch_test.yaml");
  const PrismSpec bar = BoxPrism("bar_" + tag, {0.05, 0.03, 0.12}, mass_kg);
  const std::filesystem::path stl =
      std::filesystem::temp_directory_path() / ("graspsim-carried-" + tag + "-" + std::to_string(::getpid()) + ".stl");
  Scene s = PrismScene(base, bar, stl.string());
  for (auto& o : s.objects)
    if (o.target) o.friction = friction;
  auto world = WorldModel::Compile(s);
  std::filesystem::remove(stl);
  return world;
}

TrialParams Params(const WorldModel& world) {
  TrialParams p = world.scene().trial;
  p.record_snapshots = false;
  p.analytic = false;
  return p;
}

// the 3 cm pair, the palm coming from +x (PrismPinches' first grasp of the bar)
base::Grasp Pinch(const WorldModel& world) {
  return PrismPinches(BoxPrism("bar", {0.05, 0.03, 0.12}, 0.2), world.hand().max_opening_m())[0];
}

TEST(HeldMeansCarried, AFirmPinchCarriesTheBarWithTheContactForceSupplyingMassTimesAcceleration) {
  const auto world = BarWorld(0.2, 0.5, "firm");
  const TrialResult r = RunTrial(*world, Pinch(*world), Params(*world));
  ASSERT_EQ(r.outcome, Outcome::kHeld) << r.detail;
  EXPECT_LT(r.wrench.force_rel, 0.25);
  ASSERT_TRUE(r.margins.carry.has_value());
  EXPECT_DOUBLE_EQ(*r.margins.carry, 0.5 - r.wrench.force_rel);
}

TEST(HeldMeansCarried, WithoutFrictionTheBarIsNotHeld) {
  const auto world = BarWorld(0.2, 0.0, "frictionless");
  const TrialParams p = Params(*world);
  const TrialResult r = RunTrial(*world, Pinch(*world), p);
  EXPECT_NE(r.outcome, Outcome::kHeld) << r.detail;
  // nothing holds the bar along the faces: the palm's pulses along them leave it behind, and the
  // contacts supply none of m·a there
  EXPECT_GT(r.wrench.force_rel, p.carry_residual) << r.detail;
}

TEST(HeldMeansCarried, AThousandKilogramBarThatTheGripCannotAccelerateIsNotHeld) {
  const auto world = BarWorld(1000.0, 0.5, "heavy");
  const TrialParams p = Params(*world);
  const TrialResult r = RunTrial(*world, Pinch(*world), p);
  EXPECT_NE(r.outcome, Outcome::kHeld) << r.detail;
  // Coulomb: the grip's friction (μ × the pads' normal forces, a few tens of N) against m·a = 2000 N
  double normal = 0.0;
  for (const auto& [finger, f] : r.finger_forces_n) normal += f;
  EXPECT_LT(0.5 * normal, 0.1 * 1000.0 * p.linear_accel);
  EXPECT_TRUE(r.wrench.force_rel > p.carry_residual ||
              std::max(r.max_slip_m, r.max_slip_from_close_m) > p.translation_tol_m)
      << r.detail;
}

TEST(HeldMeansCarried, AOneGramBarInTheSameFirmPinchIsHeld) {
  // 200 times lighter: the grip's 20 N pads squeeze a part whose m·a is 2 mN, and the solve must
  // balance the two sides to a part in 10^4. At the old 1 ms, 50 cold iterations it did not (the bar
  // was lost); the converged defaults (0.5 ms, 100 warm-started: docs/physics.md, "Converged
  // defaults") carry it with under a millimetre and a few degrees of slip (measured 0.25 mm, 1.1 deg)
  const auto world = BarWorld(0.001, 0.5, "light");
  const TrialParams p = Params(*world);
  const TrialResult r = RunTrial(*world, Pinch(*world), p);
  EXPECT_EQ(r.outcome, Outcome::kHeld) << r.detail;
  EXPECT_LT(std::max(r.max_slip_m, r.max_slip_from_close_m), 0.2 * p.translation_tol_m) << r.detail;
  EXPECT_LT(std::max(r.max_slip_rad, r.max_slip_from_close_rad), 0.5 * p.rotation_tol_rad) << r.detail;
  EXPECT_LT(r.wrench.force_rel, p.carry_residual) << r.detail;
}

}  // namespace
}  // namespace graspsim::sim
