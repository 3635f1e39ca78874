// Grasp trials with numbers: the pinched 6 cm, 0.2 kg box (scenes/pinch_test.yaml).
#include <gtest/gtest.h>

#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>

#include "base/error.h"
#include "base/grasp.h"
#include "sim/bullet_hand.h"
#include "sim/scene.h"
#include "sim/trial.h"
#include "sim/trial_report.h"
#include "sim/world_model.h"

namespace graspsim::sim {
namespace {

struct Fixture {
  Scene scene = LoadScene(std::string(GRASPSIM_SOURCE_DIR) + "/scenes/pinch_test.yaml");
  std::shared_ptr<const WorldModel> world = WorldModel::Compile(scene);
  const HandModel& hand = world->hand();
};

const Fixture& F() {
  static const Fixture f;
  return f;
}

// pair on opposite faces x = -+half of the box; approach axis +z of O (free space above: the palm
// comes down)
base::Grasp Pinch(double half_width, const Eigen::Vector3d& approach = Eigen::Vector3d::UnitZ(),
                  double offset_y = 0.0) {
  base::Grasp g;
  g.p = Eigen::Vector3d(-half_width, offset_y, 0);
  g.t = Eigen::Vector3d(half_width, offset_y, 0);
  g.normal_p = -Eigen::Vector3d::UnitX();
  g.normal_t = Eigen::Vector3d::UnitX();
  g.angle_rad = M_PI;
  g.width_m = 2 * half_width;
  g.approach = approach;
  g.X_CG = base::GraspFrame(g.p, g.t, approach);
  return g;
}

// short phases keep the test fast (the full defaults are exercised by the CLI test)
TrialParams Short() {
  TrialParams p = F().scene.trial;
  p.approach_s = 0.1;
  p.close_max_s = 1.0;
  p.settle_s = 0.1;
  p.pulse_s = 0.05;
  return p;
}

void Print(const TrialResult& r) { std::cout << TrialToJson(r).dump() << "\n"; }

TEST(Trial, PinchedBoxIsHeldAndContactForceMatchesMassTimesAcceleration) {
  const TrialResult r = RunTrial(*F().world, Pinch(0.03), Short());
  Print(r);
  EXPECT_EQ(r.outcome, Outcome::kHeld) << r.detail;
  EXPECT_LT(r.max_slip_m, 0.01);
  EXPECT_LT(r.max_slip_rad, 10 * M_PI / 180);
  EXPECT_GE(r.contact_links, 2);
  EXPECT_GT(r.finger_forces_n[0].second, 0.5);  // the thumb presses
  EXPECT_GT(r.min_normal_force_n, 0.0);
  EXPECT_LT(r.wrench.force_rel_median, 0.10);  // net contact force = m·a within 10 % (median of the 9 stretches)
  EXPECT_LT(r.wrench.force_rel, 0.35);         // and no stretch far off
  ASSERT_TRUE(r.after_close.valid);
  ASSERT_TRUE(r.after_disturb.valid);
  EXPECT_EQ(r.after_disturb.hand_shapes.size(), 16u);  // knuckles have no collision shape
}

TEST(Trial, WeakMotorsLoseTheBox) {
  TrialParams p = Short();
  p.hold_scale = 0.03;  // closes normally, then holds with 3 % of the holding torques
  const TrialResult r = RunTrial(*F().world, Pinch(0.03), p);
  Print(r);
  EXPECT_TRUE(r.outcome == Outcome::kSlipped || r.outcome == Outcome::kLost) << ToString(r.outcome) << " " << r.detail;
  EXPECT_EQ(r.failed_phase, Phase::kDisturb);
}

TEST(Trial, ClosingOnAirIsNoContact) {
  // the grasp frame 12 cm beside the box: the fingers close on nothing
  base::Grasp g = Pinch(0.03);
  g.X_CG.translation() += Eigen::Vector3d(0, 0.15, 0);
  const TrialResult r = RunTrial(*F().world, g, Short());
  Print(r);
  EXPECT_EQ(r.outcome, Outcome::kNoContact);
  EXPECT_EQ(r.failed_phase, Phase::kClose);
}

TEST(Trial, PreGraspInsideTheObjectIsCollision) {
  // approach from below: the pre-grasp palm sits 6 cm under the grasp frame... in the box's own volume
  TrialParams p = Short();
  p.backoff_m = -0.0;  // palm at the grasp pose right away
  base::Grasp g = Pinch(0.03);
  g.X_CG.translation() = Eigen::Vector3d(0, 0, -0.07);  // palm centre inside the box
  const TrialResult r = RunTrial(*F().world, g, p);
  Print(r);
  EXPECT_EQ(r.outcome, Outcome::kCollision);
  EXPECT_EQ(r.failed_phase, Phase::kPreGrasp);
}

TEST(Trial, PreGraspInsideAnObstacleIsCollisionNamingIt) {
  // from below (approach axis -z of O): backed off 13 cm, the palm sits in the plate under the box
  TrialParams p = Short();
  p.backoff_m = 0.13;
  const TrialResult r = RunTrial(*F().world, Pinch(0.03, -Eigen::Vector3d::UnitZ()), p);
  EXPECT_EQ(r.outcome, Outcome::kCollision);
  EXPECT_EQ(r.failed_phase, Phase::kPreGrasp);
  EXPECT_NE(r.detail.find("obstacle 'wall'"), std::string::npos) << r.detail;
}

TEST(Trial, HoldingMarginExceedsTheDefaultDisturbanceAndIsZeroForAWeakGrip) {
  TrialParams p = Short();
  p.approach_s = 0.05;
  const double strong = HoldingMargin(*F().world, Pinch(0.03), p, 8.0, 1);
  EXPECT_GE(strong, 4.0);  // held at 2 and 4 m/s² at least
  p.hold_scale = 0.03;
  EXPECT_EQ(HoldingMargin(*F().world, Pinch(0.03), p, 8.0, 1), 0.0);
}

TEST(Trial, PenetrationBeyondTheBoundIsUnstableNamingTheBodies) {
  // a 10 µm bound: the first squeeze exceeds it
  TrialParams p = Short();
  p.unstable_penetration_m = 1e-5;
  const TrialResult r = RunTrial(*F().world, Pinch(0.03), p);
  EXPECT_EQ(r.outcome, Outcome::kUnstable);
  EXPECT_EQ(r.failed_phase, Phase::kClose);
  EXPECT_NE(r.detail.find("penetration"), std::string::npos) << r.detail;
  EXPECT_NE(r.detail.find("object 'box_6cm'"), std::string::npos) << r.detail;
}

TEST(Trial, PairWiderThanTheHandIsUnreachable) {
  const TrialResult r = RunTrial(*F().world, Pinch(0.5 * (F().hand.max_opening_m() + 0.01)), Short());
  EXPECT_EQ(r.outcome, Outcome::kUnreachable);
  EXPECT_EQ(r.steps, 0);
}

TEST(Trial, OneFailingTrialNeverTakesTheOthersWithIt) {
  // the middle grasp cannot be run (its thumb point is not finite): it is an `error` result of its
  // own, and the trials before and after it run as they do alone, on any thread count
  base::Grasp broken = Pinch(0.03);
  broken.p.x() = std::numeric_limits<double>::quiet_NaN();
  const TrialParams p = Short();
  const auto alone = RunTrial(*F().world, Pinch(0.03), p);
  ASSERT_EQ(alone.outcome, Outcome::kHeld) << alone.detail;
  for (const int threads : {1, 2}) {
    int finished = 0;
    TrialObserver observer;
    observer.on_finished = [&](size_t, const TrialResult&) { ++finished; };
    const auto rs = RunTrials(*F().world, {Pinch(0.03), broken, Pinch(0.03)}, p, threads, observer);
    ASSERT_EQ(rs.size(), 3u);
    EXPECT_EQ(finished, 3);
    EXPECT_EQ(rs[1].outcome, Outcome::kError);
    EXPECT_EQ(rs[1].detail, "grasp: p is not finite");
    EXPECT_EQ(rs[1].index, 1);
    EXPECT_EQ(rs[1].steps, 0);
    const nlohmann::json j = TrialToJson(rs[1], false);
    EXPECT_EQ(j["outcome"], "error");
    EXPECT_TRUE(j["failed_phase"].is_null());
    for (const size_t i : {size_t{0}, size_t{2}}) {
      EXPECT_EQ(rs[i].outcome, Outcome::kHeld) << rs[i].detail;
      EXPECT_EQ(rs[i].steps, alone.steps);
      EXPECT_EQ(rs[i].max_slip_rad, alone.max_slip_rad);  // bit for bit: the same trial
    }
    EXPECT_EQ(OutcomeCounts(rs)["error"], 1);
  }
  // bad params are the caller's input: the whole call fails before any trial runs
  TrialParams bad = p;
  bad.carry_residual = 2.0;
  EXPECT_THROW(RunTrials(*F().world, {Pinch(0.03)}, bad, 1), base::InputError);
}

}  // namespace
}  // namespace graspsim::sim
