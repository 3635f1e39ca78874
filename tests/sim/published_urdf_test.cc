// A hand URDF written the way published hands are (Allegro, LEAP): a massive fingertip link on a
// fixed joint after each distal link, a root without <inertial>, and a visual mesh whose file is
// missing. Made here from the NUAA hand's own URDF (so that the trial can be compared with it), on
// the generated 5 x 3 x 12 cm bar of tests/sim/carried_test.cc:
// - it loads, with one warning for the massless root and one for the dropped visual;
// - the last link in link order is a fixed tip with mass (the case that used to read as
//   "exploded (joint speed 8043)": the health check read a joint velocity the link does not have);
// - the firm pinch holds with it, as with the unmodified hand, within a millimetre and a degree;
// - a missing collision mesh stays an error;
// - package:// meshes are found through GRASPSIM_PACKAGE_PATH when they are not beside the URDF;
// - the hand as one multibody per branch of its kinematic palm (TrialParams::split_hand, the default)
//   gives the trial of the one-multibody reference path: the same outcome, steps, slips and finger
//   forces, for the pinch and the pads, with and without the fixed tips;
// - the pinch holds with a palm that has no collider.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include "base/error.h"
#include "sim/bullet_hand.h"
#include "sim/prisms.h"
#include "sim/scene.h"
#include "sim/trial.h"
#include "sim/urdf_model.h"
#include "sim/world_model.h"

namespace graspsim::sim {
namespace {

namespace fs = std::filesystem;

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void Replace(std::string& text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
}

struct PublishedStyleHand {
  fs::path dir;
  std::string urdf;
  PublishedStyleHand() {
    dir = fs::temp_directory_path() / ("graspsim-published-urdf-" + std::to_string(::getpid()));
    fs::create_directories(dir);
    std::string text = ReadText(std::string(GRASPSIM_SOURCE_DIR) + "/urdf/nuaa_hand.urdf");
    // the root without <inertial> (LEAP's base)
    const auto palm = text.find("<link name=\"palm\">");
    const auto in0 = text.find("<inertial>", palm), in1 = text.find("</inertial>", palm);
    text.erase(in0, in1 + std::string("</inertial>").size() - in0);
    // a visual mesh whose file is not there (a copy that lacks its visual meshes)
    Replace(text, "<link name=\"index_knuckle\">",
            "<link name=\"index_knuckle\"><visual><geometry><mesh filename=\"package://hand/meshes/knuckle.stl\"/>"
            "</geometry></visual>");
    // a 10 g tip on a fixed joint at the end of each distal link (Allegro's link_*_tip)
    std::string tips;
    for (const char* f : {"thumb", "index", "middle", "ring", "little"}) {
      const std::string n(f);
      tips += "<link name=\"" + n +
              "_tip\"><inertial><origin xyz=\"0 0 0\"/><mass value=\"0.01\"/>"
              "<inertia ixx=\"4e-07\" ixy=\"0\" ixz=\"0\" iyy=\"4e-07\" iyz=\"0\" izz=\"4e-07\"/></inertial></link>"
              "<joint name=\"" +
              n + "_tip_fixed\" type=\"fixed\"><parent link=\"" + n + "_distal\"/><child link=\"" + n +
              "_tip\"/><origin xyz=\"0.012 0 0\" rpy=\"0 0 0\"/></joint>\n";
    }
    Replace(text, "</robot>", tips + "</robot>");
    urdf = (dir / "hand.urdf").string();
    std::ofstream(urdf) << text;
  }
  ~PublishedStyleHand() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

const PublishedStyleHand& Hand() {
  static const PublishedStyleHand hand;
  return hand;
}

std::shared_ptr<const WorldModel> BarWorld(const std::string& hand_urdf, const std::string& tag) {
  const Scene base = LoadScene(std::string(GRASPSIM_SOURCE_DIR) + "/scenes/pinch_test.yaml");
  const PrismSpec bar = BoxPrism("bar_" + tag, {0.05, 0.03, 0.12}, 0.2);
  const fs::path stl =
      fs::temp_directory_path() / ("graspsim-published-" + tag + "-" + std::to_string(::getpid()) + ".stl");
  Scene s = PrismScene(base, bar, stl.string());
  if (!hand_urdf.empty()) s.hand_urdf = hand_urdf;
  auto world = WorldModel::Compile(s);
  fs::remove(stl);
  return world;
}

TEST(PublishedUrdf, LoadsWithAWarningForTheMasslessRootAndOneForTheMissingVisual) {
  const HandModel hand = HandModel::Load(Hand().urdf);
  const UrdfModel& u = hand.urdf();
  // the case of the Allegro failure: the last link is a fixed tip with mass
  const UrdfLink& last = u.links.back();
  EXPECT_EQ(u.joints[last.parent_joint].type, UrdfJoint::kFixed);
  EXPECT_TRUE(last.has_inertial);
  EXPECT_NE(last.name.find("_tip"), std::string::npos) << last.name;
  // the visual with the missing file is dropped, the knuckle's own sphere stays
  const UrdfLink& knuckle = u.links[u.LinkIndex("index_knuckle")];
  ASSERT_EQ(knuckle.visuals.size(), 1u);
  EXPECT_EQ(knuckle.visuals[0].type, UrdfGeometry::kSphere);
  int massless = 0, visual = 0;
  for (const auto& w : hand.warnings()) {
    if (w.find("'palm' has no mass") != std::string::npos) ++massless;
    if (w.find("index_knuckle") != std::string::npos && w.find("visual") != std::string::npos &&
        w.find("knuckle.stl") != std::string::npos)
      ++visual;
  }
  EXPECT_EQ(massless, 1);
  EXPECT_EQ(visual, 1);
}

TEST(PublishedUrdf, TheFirmPinchHoldsWithFixedTipsAsWithTheHandWithout) {
  const auto nuaa = BarWorld("", "nuaa");
  const auto tipped = BarWorld(Hand().urdf, "tipped");
  const base::Grasp g = PrismPinches(BoxPrism("bar", {0.05, 0.03, 0.12}, 0.2), nuaa->hand().max_opening_m())[0];
  TrialParams p = nuaa->scene().trial;
  p.record_snapshots = false;
  p.analytic = false;
  const TrialResult a = RunTrial(*nuaa, g, p);
  const TrialResult b = RunTrial(*tipped, g, p);
  ASSERT_EQ(a.outcome, Outcome::kHeld) << a.detail;
  ASSERT_EQ(b.outcome, Outcome::kHeld) << b.detail;
  EXPECT_LT(b.max_slip_m, 1e-3);
  EXPECT_LT(b.max_slip_rad, 1.0 * M_PI / 180);
  EXPECT_NEAR(b.max_slip_m, a.max_slip_m, 1e-3);
}

TEST(PublishedUrdf, AMissingCollisionMeshStaysAnError) {
  std::string text = ReadText(Hand().urdf);
  Replace(text, "<visual><geometry><mesh filename=\"package://hand/meshes/knuckle.stl\"/></geometry></visual>",
          "<collision><geometry><mesh filename=\"package://hand/meshes/knuckle.stl\"/></geometry></collision>");
  const std::string path = (Hand().dir / "broken.urdf").string();
  std::ofstream(path) << text;
  try {
    LoadUrdf(path);
    FAIL() << "loaded";
  } catch (const base::InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("broken.urdf"), std::string::npos) << m;
    EXPECT_NE(m.find("collision mesh"), std::string::npos) << m;
    EXPECT_NE(m.find("not found"), std::string::npos) << m;
  }
}

TEST(PublishedUrdf, PackageMeshesAreFoundThroughTheSearchPath) {
  // the package lives elsewhere: <root>/my_hand/meshes/pad.stl, the URDF in <dir>/urdf/
  const fs::path root = Hand().dir / "ros_ws", urdf_dir = Hand().dir / "urdf";
  fs::create_directories(root / "my_hand" / "meshes");
  fs::create_directories(urdf_dir);
  fs::copy_file(std::string(GRASPSIM_SOURCE_DIR) + "/models/box_6cm.stl", root / "my_hand" / "meshes" / "pad.stl",
                fs::copy_options::overwrite_existing);
  const std::string path = (urdf_dir / "hand.urdf").string();
  std::ofstream(path) << "<robot name='x'><link name='a'><inertial><mass value='0.1'/><inertia ixx='1e-4' ixy='0' "
                         "ixz='0' iyy='1e-4' iyz='0' izz='1e-4'/></inertial><collision><geometry><mesh "
                         "filename='package://my_hand/meshes/pad.stl' scale='0.1 0.1 0.1'/></geometry></collision>"
                         "</link></robot>";
  ::unsetenv("GRASPSIM_PACKAGE_PATH");
  ::unsetenv("ROS_PACKAGE_PATH");
  try {
    LoadUrdf(path);
    ADD_FAILURE() << "loaded without the search path";
  } catch (const base::InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("collision mesh 'package://my_hand/meshes/pad.stl' not found"), std::string::npos) << m;
    EXPECT_NE(m.find("GRASPSIM_PACKAGE_PATH"), std::string::npos) << m;
  }
  ::setenv("GRASPSIM_PACKAGE_PATH", ("/nonexistent:" + root.string()).c_str(), 1);
  const UrdfModel m = LoadUrdf(path);
  ::unsetenv("GRASPSIM_PACKAGE_PATH");
  ASSERT_EQ(m.links[0].collisions.size(), 1u);
  EXPECT_EQ(fs::path(m.links[0].collisions[0].mesh_path), root / "my_hand" / "meshes" / "pad.stl");
  // ROS's own variable is read too
  ::setenv("ROS_PACKAGE_PATH", root.string().c_str(), 1);
  EXPECT_EQ(fs::path(LoadUrdf(path).links[0].collisions[0].mesh_path), root / "my_hand" / "meshes" / "pad.stl");
  ::unsetenv("ROS_PACKAGE_PATH");
}

// the branches do not interact through the kinematic palm, so the split hand's solve is the one
// multibody's with shorter rows: equal within rounding (it is bit for bit on this machine)
void ExpectSameTrial(const WorldModel& world, const base::Grasp& g, TrialParams p, const std::string& what) {
  p.record_snapshots = false;
  p.analytic = false;
  p.split_hand = false;
  const TrialResult one = RunTrial(world, g, p);
  p.split_hand = true;
  const TrialResult split = RunTrial(world, g, p);
  ASSERT_EQ(one.outcome, Outcome::kHeld) << what << ": " << one.detail;
  EXPECT_EQ(split.outcome, one.outcome) << what << ": " << split.detail;
  EXPECT_EQ(split.steps, one.steps) << what;
  EXPECT_NEAR(split.max_slip_m, one.max_slip_m, 1e-6) << what;
  EXPECT_NEAR(split.max_slip_rad, one.max_slip_rad, 1e-5) << what;
  EXPECT_NEAR(split.max_slip_from_close_m, one.max_slip_from_close_m, 1e-6) << what;
  ASSERT_EQ(split.finger_forces_n.size(), one.finger_forces_n.size());
  for (size_t i = 0; i < one.finger_forces_n.size(); ++i)
    EXPECT_NEAR(split.finger_forces_n[i].second, one.finger_forces_n[i].second, 1e-4)
        << what << " " << one.finger_forces_n[i].first;
}

TEST(SplitHand, GivesTheTrialOfTheOneMultibodyReference) {
  const auto nuaa = BarWorld("", "split-nuaa");
  const auto tipped = BarWorld(Hand().urdf, "split-tipped");
  const base::Grasp g = PrismPinches(BoxPrism("bar", {0.05, 0.03, 0.12}, 0.2), nuaa->hand().max_opening_m())[0];
  TrialParams pads = nuaa->scene().trial;
  pads.pinch = false;
  ExpectSameTrial(*nuaa, g, pads, "NUAA hand, pads");
  ExpectSameTrial(*tipped, g, tipped->scene().trial, "fixed tips, pinch");
}

TEST(SplitHand, ThePinchHoldsWithAPalmWithoutCollider) {
  // the published-style hand (its palm without <inertial>: 1 g) whose palm has no collision element
  // either: the palm is kinematic all the same (sim/collision_shapes_test.cc, SplitHand.*)
  std::string text = ReadText(Hand().urdf);
  const auto palm = text.find("<link name=\"palm\">");
  while (true) {
    const auto c = text.find("<collision>", palm);
    if (c > text.find("</link>", palm)) break;
    text.erase(c, text.find("</collision>", c) + std::string("</collision>").size() - c);
  }
  const std::string path = (Hand().dir / "palm_without_collision.urdf").string();
  std::ofstream(path) << text;
  const auto world = BarWorld(path, "no-palm-collision");
  ASSERT_TRUE(world->hand().urdf().links[0].collisions.empty());
  const base::Grasp g = PrismPinches(BoxPrism("bar", {0.05, 0.03, 0.12}, 0.2), world->hand().max_opening_m())[0];
  TrialParams p = world->scene().trial;
  p.record_snapshots = false;
  p.analytic = false;
  const TrialResult r = RunTrial(*world, g, p);
  ASSERT_EQ(r.outcome, Outcome::kHeld) << r.detail;
  EXPECT_LT(r.max_slip_m, 1e-3);
  EXPECT_LT(r.max_slip_rad, 1.0 * M_PI / 180);
}

}  // namespace
}  // namespace graspsim::sim
