// A struck part is seen as struck (docs/physics.md, "Pushed"): on the approach the object floats, and
// a hand link that touches it and moves it beyond the push tolerances ends the trial as pushed, naming
// the link, the time and the displacement. On the generated 5 x 3 x 12 cm bar (tests/prism_world.h).
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "sim/trial.h"
#include "sim/world_model.h"
#include "tests/prism_world.h"

namespace graspsim::sim {
namespace {

using testing::Bar;

TrialParams Quick() {
  TrialParams p = Bar().world->scene().trial;
  p.analytic = false;
  p.timeline_dt_s = 0.0;
  return p;
}

// the end pinch of the 3 cm pair (palm from +z, the pair 25 mm below the end face) moved by `shift_m`
// along the pair: beyond half the bar's 3 cm plus the tip clearance, one fingertip comes down on the
// end face instead of beside it
base::Grasp EndPinchShifted(double shift_m) {
  base::Grasp g = Bar().pinches[2];
  const Eigen::Vector3d axis = (g.t - g.p).normalized();
  g.p += shift_m * axis;
  g.t += shift_m * axis;
  g.X_CG = base::GraspFrame(g.p, g.t, g.approach);
  return g;
}

TEST(Pushed, TheEndPinchClearsTheBarAndHoldsIt) {
  const TrialResult r = RunTrial(*Bar().world, EndPinchShifted(0.0), Quick());
  EXPECT_EQ(r.outcome, Outcome::kHeld) << r.detail;
  EXPECT_FALSE(r.push.valid);
  EXPECT_TRUE(TrialToJson(r, false)["push"].is_null());
}

TEST(Pushed, AFingertipComingDownOnTheEndFaceIsPushedNamingTheLinkTimeAndDisplacement) {
  const TrialParams p = Quick();
  const TrialResult r = RunTrial(*Bar().world, EndPinchShifted(0.02), p);
  ASSERT_EQ(r.outcome, Outcome::kPushed) << r.detail;
  EXPECT_EQ(r.failed_phase, Phase::kApproach);
  ASSERT_TRUE(r.push.valid);
  EXPECT_FALSE(r.push.link.empty());
  EXPECT_NE(r.detail.find(r.push.link), std::string::npos) << r.detail;
  EXPECT_NE(r.detail.find("struck the floating object"), std::string::npos) << r.detail;
  // the strike happens on the approach, and the object moved past a tolerance
  EXPECT_GT(r.push.time_s, 0.0);
  EXPECT_LE(r.push.time_s, p.approach_s);
  EXPECT_TRUE(r.push.moved_m > p.push_translation_tol_m || r.push.moved_rad > p.push_rotation_tol_rad);
  // the struck state is recorded; nothing after it
  EXPECT_TRUE(r.struck.valid);
  EXPECT_FALSE(r.after_close.valid);
  const nlohmann::json j = TrialToJson(r, false);
  EXPECT_EQ(j["outcome"], "pushed");
  EXPECT_EQ(j["push"]["link"], r.push.link);
  EXPECT_NEAR(j["push"]["moved_m"].get<double>(), r.push.moved_m, 1e-15);
  EXPECT_TRUE(j["states"]["struck"].is_object());
  EXPECT_TRUE(j["states"]["closed"].is_null());
}

TEST(Pushed, TheSameStrikeIsPushedAtTheConvergenceGatesRefinedStep) {
  // at a quarter of the step the strike moves the bar less on the approach itself; its momentum carries
  // the bar on in the close, before the grasp forms, and that is the same push
  TrialParams p = Quick();
  p.step_refinement = 4;
  const TrialResult r = RunTrial(*Bar().world, EndPinchShifted(0.02), p);
  ASSERT_EQ(r.outcome, Outcome::kPushed) << r.detail;
  EXPECT_EQ(r.failed_phase, Phase::kApproach);
  EXPECT_TRUE(r.push.moved_m > p.push_translation_tol_m || r.push.moved_rad > p.push_rotation_tol_rad);
}

TEST(Pushed, ALooserToleranceLetsTheSameStrikeGoOnToTheClose) {
  TrialParams p = Quick();
  const TrialResult strict = RunTrial(*Bar().world, EndPinchShifted(0.02), p);
  ASSERT_EQ(strict.outcome, Outcome::kPushed) << strict.detail;
  p.push_translation_tol_m = 1.0;
  p.push_rotation_tol_rad = M_PI;
  const TrialResult loose = RunTrial(*Bar().world, EndPinchShifted(0.02), p);
  EXPECT_NE(loose.outcome, Outcome::kPushed) << loose.detail;
  EXPECT_NE(loose.failed_phase, Phase::kApproach) << loose.detail;
}

}  // namespace
}  // namespace graspsim::sim
