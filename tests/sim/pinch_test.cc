// The fingertip pinch for narrow pairs (urdf/README.md "The pinch", docs/physics.md "Grasp types"):
// the NUAA hand's pinch table puts the tips where it says, narrow generated prisms are pinched and
// held where the pads' grasp fails, wide pairs keep the fingers' grasp, and a malformed <pinch> is
// refused with the file and line.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "base/error.h"
#include "base/grasp.h"
#include "sim/bullet_hand.h"
#include "sim/prisms.h"
#include "sim/trial.h"
#include "sim/urdf_model.h"
#include "tests/prism_world.h"

namespace graspsim::sim {
namespace {

const std::string kHand = std::string(GRASPSIM_SOURCE_DIR) + "/urdf/nuaa_hand.urdf";

const HandModel& Hand() {
  static const HandModel h = HandModel::Load(kHand);
  return h;
}

// the leading edge of a digit's distal end face (the edge nearer the pair) in the palm frame H at the
// pinch pose of `width`: the thumb's lower edge, the fingers' upper edge (urdf/README.md)
Eigen::Vector3d Tip(const HandModel& h, const std::string& digit, double width) {
  const UrdfModel& u = h.urdf();
  std::vector<double> q(u.joints.size(), 0.0);
  const auto qp = h.PinchPose(width);
  for (size_t j = 0; j < qp.size(); ++j) q[h.pinch_joints()[j]] = qp[j];
  const auto X_HL = UrdfLinkPoses(u, q);
  const int distal = u.LinkIndex(digit + "_distal");
  const bool thumb = digit == "thumb";
  const double length = thumb ? -0.035 : (digit == "middle" ? 0.021 : 0.020);
  return X_HL[distal] * Eigen::Vector3d(length, 0, thumb ? 0.008 : -0.008);
}

TEST(Pinch, TableMeetsTheTipsAtThePinchFrame) {
  const HandModel& h = Hand();
  ASSERT_TRUE(h.has_pinch());
  EXPECT_NEAR(h.pinch_max_width_m(), 0.035, 1e-12);
  const Eigen::Vector3d P_H = h.X_PH().inverse().translation();  // the pinch frame's origin in H
  EXPECT_NEAR(P_H.z(), 0.050, 1e-12);
  for (double w : {0.010, 0.0175, 0.025, 0.035, 0.050}) {
    const Eigen::Vector3d thumb = Tip(h, "thumb", w);
    EXPECT_NEAR(thumb.x(), -w / 2, 0.0015) << "width " << w;
    EXPECT_NEAR(thumb.z(), P_H.z(), 0.0015) << "width " << w;
    for (const char* f : {"index", "middle", "ring"}) {
      const Eigen::Vector3d tip = Tip(h, f, w);
      EXPECT_NEAR(tip.x(), w / 2, 0.0015) << f << " width " << w;
      EXPECT_NEAR(tip.z(), P_H.z(), 0.0015) << f << " width " << w;
    }
  }
}

TEST(Pinch, PoseInterpolatesAndClampsTheTable) {
  const HandModel& h = Hand();
  const HandPinch& p = h.urdf().hand.pinch;
  ASSERT_GE(p.widths_m.size(), 3u);
  const double mid = 0.5 * (p.widths_m[1] + p.widths_m[2]);
  const auto q = h.PinchPose(mid);
  for (size_t j = 0; j < q.size(); ++j) EXPECT_NEAR(q[j], 0.5 * (p.q[1][j] + p.q[2][j]), 1e-12);
  EXPECT_EQ(h.PinchPose(0.0), p.q.front());
  EXPECT_EQ(h.PinchPose(1.0), p.q.back());
}

TrialParams Short() {
  TrialParams p;
  p.approach_s = 0.1;
  p.settle_s = 0.1;
  return p;
}

// the first exact pinch of the prism (sim::PrismPinches) across its narrowest pair
const base::Grasp& Narrowest(const testing::PrismWorld& w) {
  const base::Grasp* best = &w.pinches.at(0);
  for (const auto& g : w.pinches)
    if (g.width_m < best->width_m - 1e-9) best = &g;
  return *best;
}

// narrow bars and a hexagonal rod (15-25 mm across), generated: pinched and held with firm forces on
// both sides, where the pads' grasp (pinch off) does not hold
TEST(Pinch, NarrowPrismsArePinchedAndHeld) {
  const testing::PrismWorld square(BoxPrism("rod_sq18_150", {0.018, 0.018, 0.15}, 0.1));
  const testing::PrismWorld flat(BoxPrism("bar_25x15x150", {0.025, 0.015, 0.15}, 0.1));
  const testing::PrismWorld hex(RegularPrism("hex_r12_150", 6, 0.012, 0.15, 0.1));  // 20.8 mm across flats
  int pads_held = 0;
  for (const auto* w : {&square, &flat, &hex}) {
    const base::Grasp& g = Narrowest(*w);
    ASSERT_LT(g.width_m, 0.026) << w->prism.name;
    const TrialResult r = RunTrial(*w->world, g, Short());
    EXPECT_EQ(r.grasp_type, GraspType::kPinch) << w->prism.name;
    EXPECT_EQ(r.outcome, Outcome::kHeld) << w->prism.name << ": " << r.detail;
    EXPECT_GE(r.contact_links, 2) << w->prism.name;
    double fingers = 0.0;
    for (size_t i = 1; i < r.finger_forces_n.size(); ++i) fingers += r.finger_forces_n[i].second;
    EXPECT_GT(r.finger_forces_n[0].second, 2.0) << w->prism.name;  // the thumb presses
    EXPECT_GT(fingers, 2.0) << w->prism.name;                      // and the fingers oppose it
    EXPECT_LT(r.max_slip_from_close_m, 0.005) << w->prism.name;

    TrialParams pads = Short();
    pads.pinch = false;
    const TrialResult rp = RunTrial(*w->world, g, pads);
    EXPECT_EQ(rp.grasp_type, GraspType::kFingers);
    pads_held += rp.outcome == Outcome::kHeld;
  }
  EXPECT_LE(pads_held, 1) << "the pads' grasp should mostly fail on 15-25 mm parts (else the pinch proves nothing)";
}

TEST(Pinch, WidePairsKeepTheFingersGrasp) {
  const auto& bar = testing::Bar();
  const TrialResult r = RunTrial(*bar.world, bar.pinches.at(3), Short());  // the 5 cm pair
  EXPECT_EQ(r.grasp_type, GraspType::kFingers);
  EXPECT_EQ(r.outcome, Outcome::kHeld) << r.detail;
}

TEST(Pinch, AWeakPinchSlips) {
  const testing::PrismWorld square(BoxPrism("rod_sq18_150", {0.018, 0.018, 0.15}, 0.1));
  TrialParams weak = Short();
  weak.torque_scale = 0.1;  // a tenth of every joint's torque
  weak.linear_accel = 20.0;
  const TrialResult r = RunTrial(*square.world, Narrowest(square), weak);
  EXPECT_EQ(r.grasp_type, GraspType::kPinch);
  EXPECT_NE(r.outcome, Outcome::kHeld) << r.detail;
}

// the pinch is chosen by width and by the room under the palm: the 20 mm plate reaches 45 mm toward
// the palm from its pair, further than the pinch frame's 37.5 mm above the palm's face, so it keeps
// the pads' grasp at G (57.5 mm of room); a narrow bar leaves room and is pinched
TEST(Pinch, ChosenByWidthAndTheRoomUnderThePalm) {
  const testing::PrismWorld plate(BoxPrism("plate_90x20x70", {0.09, 0.02, 0.07}, 0.15));
  const testing::PrismWorld square(BoxPrism("rod_sq18_150", {0.018, 0.018, 0.15}, 0.1));
  const HandModel& h = plate.world->hand();
  EXPECT_NEAR(h.palm_box_H().max().z(), 0.0125, 1e-12);  // the palm's face, 12.5 mm above H
  const TrialParams p;
  int plate_narrow = 0;
  for (const auto& g : plate.pinches) {
    if (g.width_m > 0.03) {
      EXPECT_EQ(ChooseGraspType(*plate.world, g, p), GraspType::kFingers);  // too wide to pinch
      continue;
    }
    ++plate_narrow;
    const double gap = PalmGap(plate.world->target().mesh_O, g.X_CG * h.X_PH(), h.palm_box_H());
    EXPECT_LT(gap, 0.0) << "the plate would cut into the palm";
    EXPECT_EQ(ChooseGraspType(*plate.world, g, p), GraspType::kFingers);
    EXPECT_GT(PalmGap(plate.world->target().mesh_O, g.X_CG * h.X_GH(), h.palm_box_H()), 0.005);
  }
  EXPECT_GT(plate_narrow, 0);
  const base::Grasp& side = Narrowest(square);
  // the bar's 18 mm section stands 9 mm toward the palm from the pair: 37.5 - 9 = 28.5 mm of room
  EXPECT_NEAR(PalmGap(square.world->target().mesh_O, side.X_CG * h.X_PH(), h.palm_box_H()), 0.0285, 1e-6);
  EXPECT_EQ(ChooseGraspType(*square.world, side, p), GraspType::kPinch);
  TrialParams off = p;
  off.pinch = false;
  EXPECT_EQ(ChooseGraspType(*square.world, side, off), GraspType::kFingers);
}

// a copy of the hand with its <pinch> element edited by `edit`, in a temporary folder
struct EditedHand {
  std::filesystem::path path;
  explicit EditedHand(const std::function<std::string(std::string)>& edit) {
    std::ifstream in(kHand);
    std::stringstream ss;
    ss << in.rdbuf();
    path = std::filesystem::temp_directory_path() / ("graspsim-pinch-" + std::to_string(::getpid()) + ".urdf");
    std::ofstream(path) << edit(ss.str());
  }
  ~EditedHand() { std::filesystem::remove(path); }
};

std::string LoadError(const std::function<std::string(std::string)>& edit) {
  const EditedHand h(edit);
  try {
    LoadUrdf(h.path.string());
  } catch (const base::InputError& e) {
    return e.what();
  }
  return "";
}

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

TEST(Pinch, MalformedPinchIsRefusedWithFileAndLine) {
  const std::string joints = "joints=\"thumb_mcp_flex thumb_ip_flex ";
  // no thumb joint: the thumb's two joints and the first two values of every row removed
  const std::string no_thumb = LoadError([&](std::string s) {
    s = Replace(s, joints, "joints=\"");
    return std::regex_replace(s, std::regex("q=\"[0-9.]+ [0-9.]+ "), "q=\"");
  });
  EXPECT_NE(no_thumb.find("graspsim-pinch-"), std::string::npos) << no_thumb;  // the file
  EXPECT_NE(no_thumb.find(".urdf:21"), std::string::npos) << no_thumb;         // the line of <pinch>
  EXPECT_NE(no_thumb.find("no joint of the thumb"), std::string::npos) << no_thumb;
  // only the thumb
  const std::string no_finger = LoadError([&](std::string s) {
    s = std::regex_replace(s, std::regex("joints=\"thumb_mcp_flex thumb_ip_flex [a-z_ ]+\""),
                           "joints=\"thumb_mcp_flex thumb_ip_flex\"");
    return std::regex_replace(s, std::regex("q=\"([0-9.]+ [0-9.]+) [0-9. ]+\""), "q=\"$1\"");
  });
  EXPECT_NE(no_finger.find("no joint of a finger"), std::string::npos) << no_finger;
  // a row with a missing value (the first row's first)
  const std::string short_row = LoadError([&](std::string s) {
    return std::regex_replace(s, std::regex("q=\"[0-9.]+ "), "q=\"", std::regex_constants::format_first_only);
  });
  EXPECT_NE(short_row.find("9 positions in 'q' for 10 pinch joints"), std::string::npos) << short_row;
  EXPECT_NE(short_row.find(".urdf:22"), std::string::npos) << short_row;
  // rows out of order, a missing frame, an unknown joint
  EXPECT_NE(LoadError([&](std::string s) {
              return Replace(s, "width_m=\"0.015\"", "width_m=\"0.005\"");
            }).find("widths must increase"),
            std::string::npos);
  EXPECT_NE(LoadError([&](std::string s) {
              return Replace(s, "grasp_frame=\"pinch_frame\"", "grasp_frame=\"nope\"");
            }).find("missing link 'nope'"),
            std::string::npos);
  EXPECT_NE(LoadError([&](std::string s) {
              return Replace(s, joints, "joints=\"thumb_opposition thumb_ip_flex ");
            }).find("'thumb_opposition' is not a <close> joint"),
            std::string::npos);
  EXPECT_EQ(LoadError([](std::string s) { return s; }), "");  // the unedited copy loads
}

}  // namespace
}  // namespace graspsim::sim
