// What a trial records of where everything was: trials.json's "states" (end of close, after the
// disturbance) and "timeline" (object and palm poses, joints and phase every timeline_dt_s), and the
// scene_hash of the trials document. The pinched 6 cm box of scenes/pinch_test.yaml.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "base/error.h"
#include "base/grasp.h"
#include "base/pose.h"
#include "sim/scene.h"
#include "sim/trial.h"
#include "sim/trial_report.h"
#include "sim/world_model.h"
#include "tests/fixture.h"

namespace graspsim::sim {
namespace {

struct Fixture {
  Scene scene = LoadScene(std::string(GRASPSIM_SOURCE_DIR) + "/scenes/pinch_test.yaml");
  std::shared_ptr<const WorldModel> world = WorldModel::Compile(scene);
};

const Fixture& F() {
  static const Fixture f;
  return f;
}

// pair on the faces x = -+half of the box, the palm coming down along -z of O
base::Grasp Pinch(double half_width) {
  base::Grasp g;
  g.p = Eigen::Vector3d(-half_width, 0, 0);
  g.t = Eigen::Vector3d(half_width, 0, 0);
  g.normal_p = -Eigen::Vector3d::UnitX();
  g.normal_t = Eigen::Vector3d::UnitX();
  g.angle_rad = M_PI;
  g.width_m = 2 * half_width;
  g.approach = Eigen::Vector3d::UnitZ();
  g.X_CG = base::GraspFrame(g.p, g.t, g.approach);
  return g;
}

TrialParams Short() {
  TrialParams p = F().scene.trial;
  p.approach_s = 0.1;
  p.settle_s = 0.1;
  p.pulse_s = 0.05;
  return p;
}

// x, y, z, qw, qx, qy, qz at row[first..first+6] as a pose
Eigen::Isometry3d PoseOfRow(const nlohmann::json& row, int first) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(row[first], row[first + 1], row[first + 2]);
  const Eigen::Quaterniond q(row[first + 3].get<double>(), row[first + 4].get<double>(), row[first + 5].get<double>(),
                             row[first + 6].get<double>());
  EXPECT_NEAR(q.norm(), 1.0, 1e-5);
  X.linear() = q.normalized().toRotationMatrix();
  return X;
}

double PoseDistance(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return std::max((a.translation() - b.translation()).norm(), (a.linear() - b.linear()).cwiseAbs().maxCoeff());
}

struct HeldTrial {
  TrialResult r = RunTrial(*F().world, Pinch(0.03), Short());
  nlohmann::json j = TrialToJson(r, false);
};

const HeldTrial& Held() {
  static const HeldTrial h;
  return h;
}

TEST(TrialRecord, StatesAreTheSnapshotsOfCloseAndDisturbance) {
  const TrialResult& r = Held().r;
  const nlohmann::json& j = Held().j;
  ASSERT_EQ(r.outcome, Outcome::kHeld) << r.detail;
  ASSERT_TRUE(j["states"].is_object());
  const nlohmann::json& closed = j["states"]["closed"];
  const nlohmann::json& disturbed = j["states"]["disturbed"];
  ASSERT_TRUE(closed.is_object());
  ASSERT_TRUE(disturbed.is_object());
  // the closed state is the close snapshot: palm, object and time
  EXPECT_LT(PoseDistance(base::PoseFromJson(closed["X_WH"], "X_WH"), r.after_close.X_WH), 1e-12);
  EXPECT_LT(PoseDistance(base::PoseFromJson(closed["X_WO"], "X_WO"), r.after_close.X_WO), 1e-12);
  EXPECT_DOUBLE_EQ(closed["t_s"].get<double>(), r.after_close.time_s);
  EXPECT_NEAR(closed["t_s"].get<double>(), Short().approach_s + r.close_seconds, 1e-9);
  EXPECT_LT(PoseDistance(base::PoseFromJson(disturbed["X_WO"], "X_WO"), r.after_disturb.X_WO), 1e-12);
  EXPECT_NEAR(disturbed["t_s"].get<double>(), r.sim_seconds, 1e-9);
  // the palm holds still from the close on: the closed palm is the grasp pose
  EXPECT_LT(PoseDistance(r.after_close.X_WH, r.X_WH_grasp), 1e-9);
  // every moving joint of the hand, closed fingers away from their open positions
  const UrdfModel& u = F().world->hand().urdf();
  size_t moving = 0;
  for (const auto& jt : u.joints) {
    if (!jt.Moves()) continue;
    ++moving;
    ASSERT_TRUE(closed["joints"].contains(jt.name)) << jt.name;
    EXPECT_TRUE(std::isfinite(closed["joints"][jt.name].get<double>()));
  }
  EXPECT_EQ(closed["joints"].size(), moving);
  double moved = 0.0;
  for (const auto& role : u.hand.roles)
    if (role.close) moved = std::max(moved, std::abs(closed["joints"][role.joint].get<double>() - role.open));
  EXPECT_GT(moved, 0.05);
  // the contacts: on hand links, pressing the box, at least thumb and a finger; the normal is a unit
  // vector and the hand's normal forces add up to the finger forces' order of magnitude
  ASSERT_GE(closed["contacts"].size(), 2u);
  double hand_force = 0.0;
  for (const auto& c : closed["contacts"]) {
    ASSERT_EQ(c["p_W"].size(), 3u);
    const Eigen::Vector3d n(c["n_W"][0], c["n_W"][1], c["n_W"][2]);
    EXPECT_NEAR(n.norm(), 1.0, 1e-6);
    if (!c["link"].is_null()) {
      EXPECT_EQ(c["body"], "hand link '" + c["link"].get<std::string>() + "'");
      EXPECT_GE(u.LinkIndex(c["link"]), 0);
      hand_force += c["normal_force_n"].get<double>();
    }
  }
  EXPECT_GT(hand_force, 0.5);
}

TEST(TrialRecord, TimelineSamplesTheWholeTrialEveryDt) {
  const TrialResult& r = Held().r;
  const nlohmann::json& tl = Held().j["timeline"];
  ASSERT_TRUE(tl.is_object());
  const double dt = tl["dt_s"];
  EXPECT_DOUBLE_EQ(dt, 0.02);  // the default
  const UrdfModel& u = F().world->hand().urdf();
  std::vector<std::string> names;
  for (const auto& jt : u.joints)
    if (jt.Moves()) names.push_back(jt.name);
  EXPECT_EQ(tl["joint_names"].get<std::vector<std::string>>(), names);
  EXPECT_EQ(tl["phases"], nlohmann::json({"approach", "close", "settle", "disturb"}));
  const nlohmann::json& s = tl["samples"];
  // t = 0, one every dt, and the last step
  const double n_expected = r.sim_seconds / dt;
  EXPECT_GE(static_cast<double>(s.size()), std::floor(n_expected + 1e-6) + 1);
  EXPECT_LE(static_cast<double>(s.size()), std::floor(n_expected + 1e-6) + 2);
  EXPECT_EQ(s[0][0].get<double>(), 0.0);
  EXPECT_NEAR(s.back()[0].get<double>(), r.sim_seconds, 1e-6);
  const std::vector<std::string> digits = F().world->hand().finger_names();
  EXPECT_EQ(tl["digit_names"].get<std::vector<std::string>>(), digits);
  const size_t forces_at = 1 + 7 + 7 + names.size(), phase_at = forces_at + digits.size(), width = phase_at + 1;
  int last_phase = 0;
  std::vector<int> per_phase(4, 0);
  std::vector<double> settle_thumb;  // the thumb's normal force over settle
  for (size_t i = 0; i < s.size(); ++i) {
    ASSERT_EQ(s[i].size(), width) << i;
    if (i > 0) {
      const double step = s[i][0].get<double>() - s[i - 1][0].get<double>();
      EXPECT_GT(step, 0.0) << i;
      EXPECT_LE(step, dt + 1e-6) << i;
      if (i + 1 < s.size()) {
        EXPECT_NEAR(step, dt, 1e-6) << i;  // only the last step may come sooner
      }
    }
    // numbers rounded to 1e-6
    for (size_t k = 0; k < width; ++k) {
      if (k == phase_at) continue;
      const double v = s[i][k].get<double>() * 1e6;
      ASSERT_NEAR(v, std::round(v), 1e-3) << i << "," << k;
    }
    ASSERT_TRUE(s[i][phase_at].is_number_integer());
    const int phase = s[i][phase_at];
    EXPECT_GE(phase, last_phase) << i;  // phases in order
    last_phase = phase;
    ++per_phase.at(phase);
    // the digits' forces: none before the close, and the thumb pressing through settle
    for (size_t d = 0; d < digits.size(); ++d) {
      EXPECT_GE(s[i][forces_at + d].get<double>(), 0.0) << i;
      if (phase == 0) {
        EXPECT_EQ(s[i][forces_at + d].get<double>(), 0.0) << i;
      }
    }
    if (phase == 2) settle_thumb.push_back(s[i][forces_at].get<double>());
  }
  for (int p = 0; p < 4; ++p) EXPECT_GT(per_phase[p], 3) << p;
  // the thumb's force in the timeline is the grip that r.finger_forces_n averages at the end of settle
  ASSERT_FALSE(settle_thumb.empty());
  EXPECT_GT(settle_thumb.back(), 1.0);
  EXPECT_NEAR(settle_thumb.back(), r.finger_forces_n[0].second, 0.25 * r.finger_forces_n[0].second);
  // approach samples: 0.1 s / dt
  EXPECT_NEAR(per_phase[0], Short().approach_s / dt, 1.01);

  // the first palm pose is the pre-grasp pose: the grasp pose backed off by backoff_m along +z of G
  const Eigen::Isometry3d X_WG = F().world->target().X_WO * Pinch(0.03).X_CG;
  Eigen::Isometry3d back = Eigen::Isometry3d::Identity();
  back.translation().z() = Short().backoff_m;
  const Eigen::Isometry3d X_WH_pre = X_WG * back * F().world->hand().X_GH();
  EXPECT_LT(PoseDistance(PoseOfRow(s[0], 8), X_WH_pre), 1e-5);
  EXPECT_NEAR((PoseOfRow(s[0], 8).translation() - r.X_WH_grasp.translation()).norm(), Short().backoff_m, 1e-5);
  // the first object pose is the scene's
  EXPECT_LT(PoseDistance(PoseOfRow(s[0], 1), F().world->target().X_WO), 1e-5);
  // the last object pose is the disturbed state's, the closed state's palm is in the timeline
  EXPECT_LT(PoseDistance(PoseOfRow(s.back(), 1), r.after_disturb.X_WO), 1e-5);
  EXPECT_LT(PoseDistance(PoseOfRow(s.back(), 8), r.after_disturb.X_WH), 1e-5);
  // the joints of the sample at the end of close (sampled at a multiple of dt within one step of it)
  for (const auto& row : s) {
    if (std::abs(row[0].get<double>() - r.after_close.time_s) > 1e-6) continue;
    for (size_t k = 0; k < names.size(); ++k)
      EXPECT_NEAR(row[15 + k].get<double>(), Held().j["states"]["closed"]["joints"][names[k]].get<double>(), 1e-6);
  }
  // the palm shakes in the disturbance: it moves away from the grasp pose there, and only there
  double shake = 0.0, before = 0.0;
  for (const auto& row : s) {
    const double d = (PoseOfRow(row, 8).translation() - r.X_WH_grasp.translation()).norm();
    if (row.back() == 3) shake = std::max(shake, d);
    if (row.back() == 1 || row.back() == 2) before = std::max(before, d);
  }
  EXPECT_GT(shake, 0.5 * Short().linear_accel * Short().pulse_s * Short().pulse_s);
  EXPECT_LT(before, 1e-5);
}

TEST(TrialRecord, TimelineDtAndSnapshotsSwitchTheRecordsOff) {
  TrialParams p = Short();
  p.timeline_dt_s = 0.0;
  nlohmann::json j = TrialToJson(RunTrial(*F().world, Pinch(0.03), p), false);
  EXPECT_TRUE(j["timeline"].is_null());
  EXPECT_TRUE(j["states"]["closed"].is_object());
  // the same trial otherwise: the records change nothing of the physics
  nlohmann::json held = Held().j;
  for (auto* doc : {&j, &held}) {
    doc->erase("timeline");
  }
  EXPECT_EQ(j.dump(), held.dump());

  p = Short();
  p.timeline_dt_s = 0.1;
  const TrialResult coarse_r = RunTrial(*F().world, Pinch(0.03), p);
  const nlohmann::json coarse = TrialToJson(coarse_r, false);
  // t = 0, every 0.1 s, and the last step: 5 times fewer samples than at the default 0.02 s
  const double n = std::floor(coarse_r.sim_seconds / 0.1 + 1e-6);
  EXPECT_GE(static_cast<double>(coarse["timeline"]["samples"].size()), n + 1);
  EXPECT_LE(static_cast<double>(coarse["timeline"]["samples"].size()), n + 2);
  EXPECT_EQ(coarse["timeline"]["dt_s"], 0.1);
  EXPECT_LT(static_cast<double>(coarse["timeline"]["samples"].size()),
            0.3 * static_cast<double>(Held().j["timeline"]["samples"].size()));

  p.record_snapshots = false;
  j = TrialToJson(RunTrial(*F().world, Pinch(0.03), p), false);
  EXPECT_TRUE(j["states"].is_null());
  EXPECT_TRUE(j["timeline"].is_null());

  p = Short();
  p.timeline_dt_s = -0.01;
  EXPECT_THROW(RunTrial(*F().world, Pinch(0.03), p), base::InputError);
}

TEST(TrialRecord, ATrialThatEndsBeforeTheDisturbanceHasNoDisturbedState) {
  // too wide for the hand: unreachable at the pre-grasp, nothing simulated
  const TrialResult wide = RunTrial(*F().world, Pinch(0.5), Short());
  ASSERT_EQ(wide.outcome, Outcome::kUnreachable);
  nlohmann::json j = TrialToJson(wide, false);
  EXPECT_TRUE(j["states"]["closed"].is_null());
  EXPECT_TRUE(j["states"]["disturbed"].is_null());
  EXPECT_TRUE(j["timeline"].is_null());
  // a pair beside the box: the close finds nothing
  base::Grasp beside = Pinch(0.03);
  for (auto* v : {&beside.p, &beside.t}) v->y() += 0.2;
  beside.X_CG = base::GraspFrame(beside.p, beside.t, beside.approach);
  const TrialResult miss = RunTrial(*F().world, beside, Short());
  ASSERT_EQ(miss.outcome, Outcome::kNoContact) << miss.detail;
  j = TrialToJson(miss, false);
  EXPECT_TRUE(j["states"]["closed"].is_object());
  EXPECT_TRUE(j["states"]["disturbed"].is_null());
  ASSERT_TRUE(j["timeline"].is_object());
  EXPECT_EQ(j["timeline"]["samples"].back().back(), 1);  // it ended in the close
  EXPECT_NEAR(j["timeline"]["samples"].back()[0].get<double>(), miss.sim_seconds, 1e-6);
}

TEST(TrialRecord, RecordsAreTheSameForAnyThreadCount) {
  const std::vector<base::Grasp> grasps = {Pinch(0.03), Pinch(0.5), Pinch(0.03), Pinch(0.03)};
  TrialParams p = Short();
  p.analytic = false;
  const auto one = RunTrials(*F().world, grasps, p, 1), two = RunTrials(*F().world, grasps, p, 2);
  const nlohmann::json a = TrialsDocument(*F().world, p, one, 1, false, 0.0);
  const nlohmann::json b = TrialsDocument(*F().world, p, two, 1, false, 0.0);
  EXPECT_EQ(a.dump(), b.dump());
  EXPECT_TRUE(a["trials"][0]["timeline"].is_object());
  EXPECT_EQ(a["trials"][0]["timeline"].dump(), a["trials"][2]["timeline"].dump());  // the same grasp twice
  EXPECT_EQ(a["params"]["timeline_dt_s"], 0.02);
}

TEST(TrialRecord, SceneHashIsTheHashOfTheSceneFilesBytes) {
  const nlohmann::json doc = TrialsDocument(*F().world, Short(), {}, 1, false, 0.0);
  const std::string hash = doc["scene_hash"];
  EXPECT_EQ(hash.size(), 32u);
  EXPECT_EQ(hash.find_first_not_of("0123456789abcdef"), std::string::npos);
  EXPECT_EQ(hash, FileContentHash(F().scene.path));
  // one more byte in a copy: another hash; the same bytes elsewhere: the same hash
  graspsim::testing::TempDir tmp;
  const std::string text = graspsim::testing::ReadText(F().scene.path);
  graspsim::testing::WriteText(tmp.file("same.yaml"), text);
  graspsim::testing::WriteText(tmp.file("other.yaml"), text + "\n");
  EXPECT_EQ(FileContentHash(tmp.file("same.yaml")), hash);
  EXPECT_NE(FileContentHash(tmp.file("other.yaml")), hash);
  EXPECT_EQ(FileContentHash(tmp.file("missing.yaml")), "");
}

TEST(TrialRecord, DexGraspBenchTimelineRunsOnOverTheDirections) {
  TrialParams p = Short();
  p.protocol = Protocol::kDexGraspBench;
  p.external_force_s = 0.1;
  p.analytic = false;
  const TrialResult r = RunTrial(*F().world, Pinch(0.03), p);
  const nlohmann::json j = TrialToJson(r, false);
  ASSERT_TRUE(j["timeline"].is_object());
  const nlohmann::json& s = j["timeline"]["samples"];
  // time runs on; each later direction's fresh grasp starts (t = 0 of its own) where the last ended
  size_t restarts = 0;
  for (size_t i = 1; i < s.size(); ++i) {
    ASSERT_GE(s[i][0].get<double>(), s[i - 1][0].get<double>()) << i;
    restarts += s[i][0] == s[i - 1][0];
  }
  EXPECT_EQ(restarts, r.directions.size() - 1);
  EXPECT_NEAR(s.back()[0].get<double>(), r.sim_seconds, 1e-6);
  if (r.outcome == Outcome::kHeld) {
    EXPECT_EQ(r.directions.size(), 6u);
    EXPECT_NEAR(static_cast<double>(s.size()), r.sim_seconds / 0.02, 6 * 2 + 1);
  }
  EXPECT_LT(PoseDistance(PoseOfRow(s.back(), 1), r.after_disturb.X_WO), 1e-5);
}

}  // namespace
}  // namespace graspsim::sim
