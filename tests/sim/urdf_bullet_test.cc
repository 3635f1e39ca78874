// URDF -> plain model -> Bullet multibody: counts, forward kinematics, inertias, bad input.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <random>

#include "base/error.h"
#include "sim/bullet_hand.h"
#include "sim/urdf_model.h"

namespace graspsim::sim {
namespace {

const std::string kHand = std::string(GRASPSIM_SOURCE_DIR) + "/urdf/nuaa_hand.urdf";

std::string WriteTemp(const std::string& name, const std::string& text) {
  const auto p =
      std::filesystem::temp_directory_path() / ("graspsim_urdf_test_" + std::to_string(::getpid()) + "_" + name);
  std::ofstream(p) << text;
  return p.string();
}

TEST(UrdfModel, NuaaHandCounts) {
  const UrdfModel m = LoadUrdf(kHand);
  EXPECT_EQ(m.links.size(), 22u);  // palm, grasp and pinch frames, 4 x (knuckle + 3 phalanges), thumb x 3
  EXPECT_EQ(m.joints.size(), 21u);
  int moving = 0, mimic = 0;
  for (const auto& j : m.joints) {
    moving += j.Moves();
    mimic += j.mimic_joint >= 0;
  }
  EXPECT_EQ(moving, 19);
  EXPECT_EQ(mimic, 4);
  EXPECT_EQ(m.links[0].name, "palm");
  const HandModel h = HandModel::FromUrdf(m);
  EXPECT_EQ(h.bodies().size(), 20u);  // the grasp and pinch frames are not simulated
  EXPECT_NEAR(h.max_opening_m(), 0.100, 1e-9);
  // the palm sits 7 cm along +z of G (free space) and faces -z of G; x_H = x_G
  EXPECT_NEAR(h.X_GH().translation().z(), 0.070, 1e-12);
  EXPECT_NEAR(h.X_GH().linear().col(2).z(), -1.0, 1e-12);
  EXPECT_NEAR(h.X_GH().linear().col(0).x(), 1.0, 1e-12);
  EXPECT_EQ(h.finger_names().size(), 5u);
  EXPECT_EQ(h.FingerOfLink(m.LinkIndex("thumb_distal")), 0);
  EXPECT_EQ(h.FingerOfLink(m.LinkIndex("little_middle")), 4);
  EXPECT_EQ(h.FingerOfLink(0), -1);
  EXPECT_TRUE(h.warnings().empty());
  EXPECT_GT(h.total_mass_kg(), 0.3);
  EXPECT_LT(h.total_mass_kg(), 1.0);
}

TEST(UrdfBullet, ForwardKinematicsMatchesUrdfAtRandomJointAngles) {
  const HandModel h = HandModel::Load(kHand);
  const UrdfModel& m = h.urdf();
  std::mt19937_64 rng(7);
  Eigen::Isometry3d X_WH = Eigen::Isometry3d::Identity();
  X_WH.translation() = Eigen::Vector3d(0.3, -0.2, 1.1);
  X_WH.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<double> q(m.joints.size(), 0.0);
    for (size_t k = 0; k < q.size(); ++k) {
      const auto& j = m.joints[k];
      std::uniform_real_distribution<double> u(j.has_limits ? j.lower : -3.0, j.has_limits ? j.upper : 3.0);
      q[k] = u(rng);
    }
    const auto X_RL = UrdfLinkPoses(m, q);
    const auto X_WL = BulletLinkPoses(h, X_WH, q);
    for (size_t li = 0; li < m.links.size(); ++li) {
      const Eigen::Isometry3d expect = X_WH * X_RL[li];
      EXPECT_LT((X_WL[li].translation() - expect.translation()).norm(), 1e-6) << m.links[li].name;
      EXPECT_LT((X_WL[li].linear() - expect.linear()).norm(), 1e-6) << m.links[li].name;
    }
  }
}

TEST(UrdfBullet, ForwardKinematicsOfRotatedInertialFramesAndPrismatic) {
  // an inertial frame rotated and offset, a prismatic and a continuous joint, a fixed link
  const std::string urdf = R"(<robot name="t">
  <link name="base"><inertial><origin xyz="0.01 0.02 0" rpy="0.3 0.1 0.2"/><mass value="1"/>
    <inertia ixx="0.01" ixy="0.001" ixz="0" iyy="0.02" iyz="0.002" izz="0.03"/></inertial>
    <collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="a"><inertial><origin xyz="0 0 0.05" rpy="0 0.5 0"/><mass value="0.2"/>
    <inertia ixx="0.001" ixy="0.0002" ixz="0" iyy="0.002" iyz="0" izz="0.003"/></inertial>
    <collision><geometry><cylinder radius="0.01" length="0.1"/></geometry></collision></link>
  <link name="b"><inertial><origin xyz="0.02 0 0" rpy="0 0 0"/><mass value="0.1"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
    <collision><geometry><sphere radius="0.01"/></geometry></collision></link>
  <link name="c"><inertial><mass value="0.05"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial></link>
  <joint name="j1" type="continuous"><parent link="base"/><child link="a"/>
    <origin xyz="0.1 0 0.05" rpy="0.2 -0.4 1.0"/><axis xyz="0 1 1"/></joint>
  <joint name="j2" type="prismatic"><parent link="a"/><child link="b"/>
    <origin xyz="0 0 0.1" rpy="0 0 0.3"/><axis xyz="1 0 0"/><limit lower="-0.1" upper="0.1" effort="10" velocity="1"/></joint>
  <joint name="j3" type="fixed"><parent link="b"/><child link="c"/><origin xyz="0 0.03 0" rpy="0.5 0 0"/></joint>
</robot>)";
  const HandModel h = HandModel::Load(WriteTemp("generic.urdf", urdf));
  EXPECT_EQ(h.bodies().size(), 4u);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 10; ++trial) {
    const std::vector<double> q{2.0 * u(rng), 0.1 * u(rng), 0.0};
    const auto X_RL = UrdfLinkPoses(h.urdf(), q);
    const auto X_WL = BulletLinkPoses(h, Eigen::Isometry3d::Identity(), q);
    for (size_t li = 0; li < X_RL.size(); ++li) {
      EXPECT_LT((X_WL[li].translation() - X_RL[li].translation()).norm(), 1e-9);
      EXPECT_LT((X_WL[li].linear() - X_RL[li].linear()).norm(), 1e-9);
    }
  }
  // masses carried over; principal moments are the eigenvalues of the URDF tensor
  const auto in = BulletInertias(h);
  ASSERT_EQ(in.size(), 4u);
  EXPECT_DOUBLE_EQ(in[0].mass_kg, 1.0);
  EXPECT_DOUBLE_EQ(in[1].mass_kg, 0.2);
  Eigen::Matrix3d I;
  I << 0.01, 0.001, 0, 0.001, 0.02, 0.002, 0, 0.002, 0.03;
  const Eigen::Vector3d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(I).eigenvalues();
  EXPECT_NEAR((in[0].inertia - ev).norm(), 0.0, 1e-12);
  EXPECT_NEAR(in[0].inertia.sum(), 0.06, 1e-12);  // trace is invariant
}

TEST(UrdfBullet, NuaaMassesAndInertiasCarriedOver) {
  const HandModel h = HandModel::Load(kHand);
  const auto in = BulletInertias(h);
  ASSERT_EQ(in.size(), h.bodies().size());
  for (size_t i = 0; i < in.size(); ++i) {
    const auto& l = h.urdf().links[h.bodies()[i].urdf_link];
    EXPECT_DOUBLE_EQ(in[i].mass_kg, l.mass_kg) << l.name;
    EXPECT_NEAR(in[i].inertia.sum(), l.inertia_I.trace(), 1e-15) << l.name;
  }
}

void ExpectUrdfError(const std::string& name, const std::string& text, const std::string& needle) {
  const std::string p = WriteTemp(name, text);
  try {
    LoadUrdf(p);
    ADD_FAILURE() << "no error for " << name;
  } catch (const base::InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(needle), std::string::npos) << what;
    EXPECT_NE(what.find(p), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  }
}

TEST(UrdfModel, BadInputIsOneLineErrors) {
  ExpectUrdfError("malformed.urdf", "<robot name='x'><link name='a'></robot>", "malformed XML");
  ExpectUrdfError("missing_link.urdf",
                  "<robot name='x'><link name='a'/>\n<joint name='j' type='fixed'>\n<parent link='a'/><child "
                  "link='zz'/></joint></robot>",
                  ":3: joint 'j' refers to a missing child link 'zz'");
  ExpectUrdfError("zero_mass.urdf",
                  "<robot name='x'><link name='a'><inertial>\n<mass value='0'/><inertia ixx='1' ixy='0' ixz='0' "
                  "iyy='1' iyz='0' izz='1'/></inertial></link></robot>",
                  ":2: link 'a' has mass 0 kg");
  ExpectUrdfError("neg_mass.urdf",
                  "<robot name='x'><link name='a'><inertial><mass value='-1'/><inertia ixx='1' ixy='0' ixz='0' iyy='1' "
                  "iyz='0' izz='1'/></inertial></link></robot>",
                  "must be positive");
  ExpectUrdfError("missing_mesh.urdf",
                  "<robot name='x'><link name='a'><collision><geometry><mesh "
                  "filename='package://p/nope.stl'/></geometry></collision></link></robot>",
                  "collision mesh 'package://p/nope.stl' not found");
  ExpectUrdfError("floating.urdf",
                  "<robot name='x'><link name='a'/><link name='b'/><joint name='j' type='floating'><parent "
                  "link='a'/><child link='b'/></joint></robot>",
                  "unsupported type 'floating'");
  EXPECT_THROW(LoadUrdf("/nonexistent/hand.urdf"), base::InputError);
}

// the documented bounds of a hand (docs/limits.md), checked by LoadUrdf before any work: each value
// beyond them is one line naming the URDF and the link or joint
std::string Inertial(const std::string& mass) {
  return "<inertial><mass value='" + mass +
         "'/><inertia ixx='1e-6' ixy='0' ixz='0' iyy='1e-6' iyz='0' izz='1e-6'/>"
         "</inertial>";
}
std::string TwoLinks(const std::string& a_body, const std::string& joint_body, const std::string& type = "revolute") {
  return "<robot name='x'><link name='a'>" + a_body + "</link><link name='b'>" + Inertial("0.01") +
         "</link><joint name='j' type='" + type + "'><parent link='a'/><child link='b'/>" + joint_body +
         "</joint></robot>";
}
const std::string kLimit = "<limit lower='-1' upper='1' effort='1' velocity='1'/>";

TEST(UrdfModel, ValuesBeyondTheirBoundsAreRefused) {
  ExpectUrdfError("heavy.urdf", TwoLinks(Inertial("1e300"), "<axis xyz='0 0 1'/>" + kLimit),
                  "link 'a' has a mass of 1e+300 kg, outside 0 .. 1000 kg");
  ExpectUrdfError("huge_box.urdf",
                  TwoLinks(Inertial("0.1") + "<collision><geometry><box size='1e300 0.1 0.1'/></geometry></collision>",
                           "<axis xyz='0 0 1'/>" + kLimit),
                  "link 'a' has a collision shape larger than 10 m");
  ExpectUrdfError("far_joint.urdf", TwoLinks(Inertial("0.1"), "<origin xyz='0 0 50'/><axis xyz='0 0 1'/>" + kLimit),
                  "joint 'j' has an origin more than 10 m away");
  ExpectUrdfError(
      "effort.urdf",
      TwoLinks(Inertial("0.1"), "<axis xyz='0 0 1'/><limit lower='-1' upper='1' effort='1e300' velocity='1'/>"),
      "joint 'j' has a effort limit of 1e+300");
  // (a NaN axis urdfdom refuses itself)
  ExpectUrdfError("nan_axis.urdf", TwoLinks(Inertial("0.1"), "<axis xyz='nan 0 1'/>" + kLimit), "not a valid URDF");
  // a joint whose child is its own parent: urdfdom keeps it, the walk from the root would drop link b
  ExpectUrdfError("cycle.urdf",
                  "<robot name='x'><link name='a'>" + Inertial("0.1") + "</link><link name='b'>" + Inertial("0.1") +
                      "</link><joint name='j' type='fixed'><parent link='b'/><child link='b'/></joint></robot>",
                  "link 'b' is not connected to the root link 'a'");
  // more links than a hand has
  std::string many = "<robot name='x'><link name='l0'>" + Inertial("0.01") + "</link>";
  for (int i = 1; i <= kMaxUrdfLinks; ++i)
    many += "<link name='l" + std::to_string(i) + "'>" + Inertial("0.01") + "</link><joint name='j" +
            std::to_string(i) + "' type='fixed'><parent link='l" + std::to_string(i - 1) + "'/><child link='l" +
            std::to_string(i) + "'/></joint>";
  ExpectUrdfError("many.urdf", many + "</robot>", "has 257 links, more than 256");
  // every collision mesh is checked at once: not a mesh format
  ExpectUrdfError(
      "passwd.urdf",
      TwoLinks(Inertial("0.1") + "<collision><geometry><mesh filename='file:///etc/passwd'/></geometry></collision>",
               "<axis xyz='0 0 1'/>" + kLimit),
      "link 'a' collision mesh 'file:///etc/passwd': has no extension");
  // a fixed joint has no coordinate to couple
  ExpectUrdfError("mimic_fixed.urdf",
                  "<robot name='x'><link name='a'>" + Inertial("0.1") + "</link><link name='b'>" + Inertial("0.01") +
                      "</link><link name='c'>" + Inertial("0.01") +
                      "</link><joint name='j' type='revolute'><parent link='a'/><child link='b'/><axis xyz='0 0 1'/>" +
                      kLimit +
                      "</joint><joint name='k' type='fixed'><parent link='a'/><child link='c'/>"
                      "<mimic joint='j'/></joint></robot>",
                  "joint 'k' is fixed and cannot mimic 'j'");
}

// a visual mesh that cannot be read is dropped with a warning naming the file and the link: physics
// never reads visuals, and published hands' copies often lack them (the collisions stay errors)
TEST(UrdfModel, AnUnreadableVisualMeshIsDroppedWithAWarning) {
  const std::string p =
      WriteTemp("passwd_visual.urdf",
                TwoLinks(Inertial("0.1") + "<visual><geometry><mesh filename='file:///etc/passwd'/></geometry></visual>"
                                           "<visual><geometry><sphere radius='0.01'/></geometry></visual>",
                         "<axis xyz='0 0 1'/>" + kLimit));
  const UrdfModel m = LoadUrdf(p);
  ASSERT_EQ(m.links[0].visuals.size(), 1u);
  EXPECT_EQ(m.links[0].visuals[0].type, UrdfGeometry::kSphere);
  ASSERT_EQ(m.warnings.size(), 1u);
  EXPECT_NE(m.warnings[0].find(p + ": link 'a' visual mesh 'file:///etc/passwd': has no extension"), std::string::npos)
      << m.warnings[0];
  EXPECT_NE(m.warnings[0].find("dropped"), std::string::npos) << m.warnings[0];
  EXPECT_EQ(m.warnings[0].find('\n'), std::string::npos);
  // the hand model carries the URDF's warnings on
  EXPECT_EQ(HandModel::FromUrdf(m).warnings().front(), m.warnings[0]);
  std::filesystem::remove(p);
}

// an axis of huge components is a direction (scaled before it is normalised), not an overflow to zero
TEST(UrdfModel, HugeAxisComponentsGiveTheirDirection) {
  const UrdfModel m =
      LoadUrdf(WriteTemp("huge_axis.urdf", TwoLinks(Inertial("0.1"), "<axis xyz='1e300 1e300 0'/>" + kLimit)));
  ASSERT_EQ(m.joints.size(), 1u);
  EXPECT_NEAR(m.joints[0].axis_C.x(), std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(m.joints[0].axis_C.y(), std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(m.joints[0].axis_C.z(), 0.0, 1e-12);
  // and the bounds are inclusive: 1000 kg, a 10 m box are taken
  EXPECT_NO_THROW(LoadUrdf(WriteTemp(
      "edge.urdf", TwoLinks(Inertial("1000") + "<collision><geometry><box size='10 1 1'/></geometry></collision>",
                            "<axis xyz='0 0 1'/>" + kLimit))));
}

}  // namespace
}  // namespace graspsim::sim
