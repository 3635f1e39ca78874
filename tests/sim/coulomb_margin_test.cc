// The simulated holding margin (sim::HoldingMargin, `simulate --margin`) against the Coulomb limit of a
// flat two-sided pinch computed from the trial's own record (sim/coulomb.h): the exact stick-slip
// solution of one disturbance pulse, and on the 5 x 3 x 12 cm bar's 3 cm side pinch (COM on the grip
// axis) the margin at mu = 0.5 and at mu / 2 against 2 mu F / m and against the one-face prediction.
// Measured (docs/physics.md, "Holding margin against the Coulomb limit"): F = 21.6 N, m = 0.2 kg:
// 2 mu F / m = 108 m/s², mu F / m = 54, simulated 54 (ratio 0.50); at mu / 2: 32 (0.59), ratio of the
// margins 0.59.
#include <gtest/gtest.h>

#include <thread>

#include "sim/coulomb.h"
#include "sim/prisms.h"
#include "sim/trial.h"
#include "sim/world_model.h"
#include "tests/prism_world.h"

namespace graspsim::sim {
namespace {

TEST(CoulombPulse, NoSlipUpToTheLimitAndThePalmsPathWithoutFriction) {
  EXPECT_EQ(CoulombPulseSlip(10.0, 10.0, 0.05), 0.0);
  EXPECT_EQ(CoulombPulseSlip(5.0, 10.0, 0.05), 0.0);
  // no friction: the object stays where it was, the palm's largest excursion is A tau^2 (at 2 tau)
  EXPECT_NEAR(CoulombPulseSlip(8.0, 0.0, 0.05), 8.0 * 0.05 * 0.05, 1e-12);
  // slip grows with the amplitude; the margin with a tolerance is above the limit and meets it
  EXPECT_LT(CoulombPulseSlip(30.0, 25.0, 0.05), CoulombPulseSlip(35.0, 25.0, 0.05));
  const double a = CoulombPulseMargin(25.0, 0.05, 0.01);
  EXPECT_NEAR(a, 27.72, 0.01);  // an independent 1e-5 s time-stepped integration gives 27.721
  EXPECT_NEAR(CoulombPulseSlip(a, 25.0, 0.05), 0.01, 1e-7);
  EXPECT_EQ(CoulombPulseMargin(25.0, 0.05, 0.0), 25.0);
}

using testing::Bar;

struct Measured {
  CoulombLimit limit;
  double margin = 0.0;
};

// the nominal trial (its record gives the limit) and the margin, from 16 m/s² (the same doubling and
// bisection points as from the default 2 m/s²: 16, 32, 64, then 4 halvings)
Measured Measure(const WorldModel& world, const base::Grasp& g) {
  TrialParams p = world.scene().trial;
  // the pads' two-face grasp, which the Coulomb model describes (the 3 cm pair would be pinched by
  // the fingertips by default; that grasp's margin barely depends on mu: 48 against 52 m/s² at mu / 2)
  p.pinch = false;
  Measured m;
  const TrialResult r = RunTrial(world, g, p);
  EXPECT_EQ(r.outcome, Outcome::kHeld) << r.detail;
  m.limit = CoulombLimitOf(world, r, p);
  TrialParams from16 = p;
  from16.linear_accel = 16.0;
  m.margin = HoldingMargin(world, g, from16);
  return m;
}

TEST(CoulombMargin, SidePinchHoldsHalfTheTwoFaceLimitAndHalvingMuRoughlyHalvesIt) {
  const auto& world = *Bar().world;
  const base::Grasp& g = Bar().pinches[0];  // the 3 cm pair, palm from +x, middle of the bar
  const auto half_mu = world.WithTargetScaled(1.0, 0.5);
  Measured full, half;
  std::thread t([&] { half = Measure(*half_mu, g); });
  full = Measure(world, g);
  t.join();

  // the record: mu as Bullet applied it, a firm and balanced grip
  EXPECT_NEAR(full.limit.mu, 0.5, 1e-12);
  EXPECT_NEAR(half.limit.mu, 0.25, 1e-12);
  ASSERT_TRUE(full.limit.valid && half.limit.valid);
  EXPECT_GT(full.limit.grip_n, 10.0);
  EXPECT_NEAR(full.limit.thumb_n, full.limit.fingers_n, 0.05 * full.limit.grip_n);
  EXPECT_DOUBLE_EQ(full.limit.tangential_m_s2, 2 * 0.5 * full.limit.grip_n / 0.2);
  EXPECT_EQ(full.limit.binding, "tangential");  // the grip axis holds (F - 0.1 N) / m, twice as much
  EXPECT_EQ(half.limit.binding, "tangential");

  // against the two-face Coulomb limit 2 mu F / m: about half to two-thirds (measured 0.62 and 0.67;
  // 0.50 and 0.59 at the old defaults), within
  // [0.40, 0.75]
  for (const Measured* m : {&full, &half}) {
    const double ratio = m->margin / m->limit.tangential_m_s2;
    EXPECT_GE(ratio, 0.40) << m->margin << " vs " << m->limit.tangential_m_s2;
    EXPECT_LE(ratio, 0.75) << m->margin << " vs " << m->limit.tangential_m_s2;
    // against the one-face prediction with the tolerated slip: at or somewhat above it (measured 1.18
    // and 1.22 at the converged defaults; 0.95 and 1.07 at the old 1 ms, 50 cold iterations), in [0.9, 1.4]
    const double to_one_face = m->margin / m->limit.predicted_m_s2;
    EXPECT_GE(to_one_face, 0.9) << m->margin << " vs " << m->limit.predicted_m_s2;
    EXPECT_LE(to_one_face, 1.4) << m->margin << " vs " << m->limit.predicted_m_s2;
  }
  // halving mu roughly halves the margin (measured 40 / 64 = 0.63; 32 / 54 = 0.59 at the old defaults)
  const double halving = half.margin / full.margin;
  EXPECT_GE(halving, 0.45) << half.margin << " / " << full.margin;
  EXPECT_LE(halving, 0.70) << half.margin << " / " << full.margin;
}

}  // namespace
}  // namespace graspsim::sim
