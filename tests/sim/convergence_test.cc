// Near a tolerance and the convergence gate (docs/physics.md): every trial that reached its verdict
// says how far its deciding figures lie from the tolerances; the gate runs a trial again at a step
// refine_factor times smaller (and that many times the solver iterations), and the refined verdict
// is the trial's. On the generated 5 x 3 x 12 cm bar (tests/prism_world.h).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "base/error.h"
#include "sim/trial.h"
#include "sim/world_model.h"
#include "tests/prism_world.h"

namespace graspsim::sim {
namespace {

using testing::Bar;

bool Near(const TrialResult& r, const std::string& figure) {
  return std::find(r.margins.near.begin(), r.margins.near.end(), figure) != r.margins.near.end();
}

TrialParams Quick() {
  TrialParams p = Bar().world->scene().trial;
  p.record_snapshots = false;
  p.analytic = false;
  return p;
}

TEST(ToleranceMargins, AreTheToleranceMinusTheDecidingSlipAndTheGripAboveItsFloor) {
  const TrialParams p = Quick();
  const TrialResult r = RunTrial(*Bar().world, Bar().pinches[0], p);
  ASSERT_EQ(r.outcome, Outcome::kHeld) << r.detail;
  ASSERT_TRUE(r.margins.valid);
  EXPECT_DOUBLE_EQ(r.margins.slip_m, p.translation_tol_m - std::max(r.max_slip_m, r.max_slip_from_close_m));
  EXPECT_DOUBLE_EQ(r.margins.slip_rad, p.rotation_tol_rad - std::max(r.max_slip_rad, r.max_slip_from_close_rad));
  ASSERT_TRUE(r.margins.force_n.has_value());
  EXPECT_DOUBLE_EQ(*r.margins.force_n, r.min_normal_force_n - p.min_hold_force_n);
  // a firm pinch of an exact pair: far inside every tolerance, nothing near, no rerun
  EXPECT_GT(r.margins.slip_m, 0.5 * p.translation_tol_m);
  EXPECT_GT(r.margins.slip_rad, 0.5 * p.rotation_tol_rad);
  EXPECT_TRUE(r.margins.near.empty());
  EXPECT_TRUE(r.margins.note.empty());
  EXPECT_FALSE(r.convergence.checked);
  const nlohmann::json j = TrialToJson(r, false);
  EXPECT_FALSE(j["near_tolerance"].get<bool>());
  EXPECT_NEAR(j["tolerance_margins"]["slip_deg"].get<double>(), r.margins.slip_rad * 180 / M_PI, 1e-12);
  EXPECT_TRUE(j["convergence"].is_null());
}

TEST(ToleranceMargins, ASlipWithinTheBandOfItsToleranceIsNearOnEitherSide) {
  TrialParams p = Quick();
  const TrialResult firm = RunTrial(*Bar().world, Bar().pinches[0], p);
  ASSERT_EQ(firm.outcome, Outcome::kHeld) << firm.detail;
  const double slip_m = std::max(firm.max_slip_m, firm.max_slip_from_close_m);
  const double slip_rad = std::max(firm.max_slip_rad, firm.max_slip_from_close_rad);
  // tolerances just above the measured slips (held, 10 % inside) and just below (slipped, 10 % beyond)
  for (const double f : {1.1, 0.9}) {
    p.translation_tol_m = slip_m * f;
    p.rotation_tol_rad = slip_rad * f;
    const TrialResult r = RunTrial(*Bar().world, Bar().pinches[0], p);
    EXPECT_EQ(r.outcome, f > 1 ? Outcome::kHeld : Outcome::kSlipped) << r.detail;
    ASSERT_TRUE(r.margins.valid);
    EXPECT_TRUE(Near(r, "translation")) << r.margins.note;
    EXPECT_TRUE(Near(r, "rotation")) << r.margins.note;
    EXPECT_FALSE(Near(r, "grip"));
    EXPECT_EQ(f > 1, r.margins.slip_m > 0) << r.margins.slip_m;
    EXPECT_NE(r.margins.note.find("rotation"), std::string::npos) << r.margins.note;
    EXPECT_TRUE(TrialToJson(r, false)["near_tolerance"].get<bool>());
  }
}

TEST(ToleranceMargins, ATrialThatEndedBeforeTheDisturbanceHasNone) {
  base::Grasp wide = Bar().pinches[0];
  wide.t = wide.p + (wide.t - wide.p).normalized() * 0.5;  // wider than the hand opens
  wide.width_m = 0.5;
  TrialParams p = Quick();
  p.verify = Verify::kNear;
  const TrialResult r = RunTrial(*Bar().world, wide, p);
  EXPECT_EQ(r.outcome, Outcome::kUnreachable);
  EXPECT_FALSE(r.margins.valid);
  EXPECT_FALSE(r.convergence.checked);  // nothing near: the gate leaves it
  EXPECT_TRUE(TrialToJson(r, false)["tolerance_margins"].is_null());
}

TEST(ConvergenceGate, RerunsAtARefinedStepAndTheRefinedRunIsTheResult) {
  TrialParams p = Quick();
  const TrialResult coarse = RunTrial(*Bar().world, Bar().pinches[3], p);
  p.verify = Verify::kAll;
  p.refine_factor = 2;
  const TrialResult gated = RunTrial(*Bar().world, Bar().pinches[3], p);
  ASSERT_TRUE(gated.convergence.checked);
  EXPECT_EQ(gated.convergence.refine_factor, 2);
  EXPECT_DOUBLE_EQ(gated.convergence.step_s, Bar().world->scene().world.time_step_s / 2);
  EXPECT_EQ(gated.convergence.coarse_outcome, coarse.outcome);
  EXPECT_DOUBLE_EQ(gated.convergence.coarse_slip_rad, std::max(coarse.max_slip_rad, coarse.max_slip_from_close_rad));
  EXPECT_EQ(gated.convergence.converged, gated.outcome == coarse.outcome);
  // the refined run takes twice the steps for about the same simulated time
  const double ratio = static_cast<double>(gated.steps) / coarse.steps;
  EXPECT_GT(ratio, 1.8) << gated.steps << " vs " << coarse.steps;
  EXPECT_LT(ratio, 2.2) << gated.steps << " vs " << coarse.steps;
  EXPECT_NEAR(gated.sim_seconds, coarse.sim_seconds, 0.05 * coarse.sim_seconds);
  // and it is exactly the trial at the refined step
  TrialParams direct = Quick();
  direct.step_refinement = 2;
  const TrialResult fine = RunTrial(*Bar().world, Bar().pinches[3], direct);
  EXPECT_EQ(fine.outcome, gated.outcome);
  EXPECT_EQ(fine.steps, gated.steps);
  EXPECT_DOUBLE_EQ(fine.max_slip_from_close_rad, gated.max_slip_from_close_rad);
  EXPECT_DOUBLE_EQ(fine.min_normal_force_n, gated.min_normal_force_n);
  const nlohmann::json j = TrialToJson(gated, false);
  EXPECT_EQ(j["convergence"]["refine_factor"].get<int>(), 2);
  EXPECT_EQ(j["convergence"]["coarse"]["outcome"].get<std::string>(), ToString(coarse.outcome));
}

TEST(ConvergenceGate, NearRerunsOnlyTheTrialsNearATolerance) {
  TrialParams p = Quick();
  p.verify = Verify::kNear;
  p.refine_factor = 2;
  const TrialResult far = RunTrial(*Bar().world, Bar().pinches[0], p);
  EXPECT_FALSE(far.convergence.checked);
  // a rotation tolerance at the measured rotation: near, so run again
  const double slip_rad = std::max(far.max_slip_rad, far.max_slip_from_close_rad);
  p.rotation_tol_rad = slip_rad * 1.05;
  const TrialResult close = RunTrial(*Bar().world, Bar().pinches[0], p);
  EXPECT_TRUE(close.convergence.checked);
}

TEST(ConvergenceGate, RefusesABandOrFactorOutOfRange) {
  for (const double band : {0.0, -0.1, 1.5, std::nan("")}) {
    TrialParams p = Quick();
    p.near_band = band;
    EXPECT_THROW(p.Validate(), base::InputError) << band;
  }
  for (const int factor : {1, 0, -4, 17}) {
    TrialParams p = Quick();
    p.refine_factor = factor;
    EXPECT_THROW(p.Validate(), base::InputError) << factor;
  }
  TrialParams p = Quick();
  p.refine_factor = 1;
  try {
    p.Validate();
  } catch (const base::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("refine_factor must be from 2 to 16, got 1"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace graspsim::sim
