// Grasps files are checked for consistency: p, t, width_m, the normals, approach
// and X_CG must agree, or the file is refused naming the grasp (issue 18).
#include "base/grasp.h"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "base/error.h"
#include "base/io.h"
#include "tests/fixture.h"

namespace graspsim {
namespace {

Grasp Consistent(const Eigen::Vector3d& p, const Eigen::Vector3d& t, const Eigen::Vector3d& approach) {
  Grasp g;
  g.p = p;
  g.t = t;
  g.normal_p = (p - t).normalized();
  g.normal_t = (t - p).normalized();
  g.angle_rad = M_PI;
  g.width_m = (t - p).norm();
  g.approach = approach;
  g.X_CG = GraspFrame(p, t, approach);
  g.score = 0.5;
  g.index_p = 4;
  g.index_t = 17;
  return g;
}

GraspSet ThreeGrasps() {
  GraspSet s;
  s.frame = "O";
  s.mode = "ranked";
  s.graspable = true;
  s.resolution_m = 0.0025;
  s.seconds = 0.125;
  s.seed = 42;
  s.grasps = {Consistent({-0.03, 0.001, 0.0}, {0.03, 0.001, 0.0}, {0, 0, 1}),
              Consistent({0.01, -0.02, 0.03}, {0.02, 0.05, 0.01}, Eigen::Vector3d(1, 0, 1).normalized()),
              Consistent({0.0, 0.0, -0.04}, {0.0, 0.0, 0.04}, {0, 1, 0})};
  return s;
}

// the message of the InputError GraspSetFromJson throws, or "" when it accepts
std::string Refusal(const nlohmann::json& j) {
  try {
    GraspSetFromJson(j, "g.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

bool Has(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

TEST(GraspConsistency, FilesOfTheWriterPassAndRoundTripBitForBit) {
  graspsim::testing::TempDir tmp;
  const GraspSet s = ThreeGrasps();
  WriteJsonAtomic(tmp.file("grasps.json"), GraspSetToJson(s));
  const GraspSet r = GraspSetFromJson(ReadJsonFile(tmp.file("grasps.json")), tmp.file("grasps.json"));
  ASSERT_EQ(r.grasps.size(), 3u);
  EXPECT_EQ(r.frame, "O");
  EXPECT_EQ(r.mode, "ranked");
  EXPECT_TRUE(r.graspable);
  EXPECT_EQ(r.resolution_m, 0.0025);
  EXPECT_EQ(r.seconds, 0.125);
  EXPECT_EQ(r.seed, 42u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(r.grasps[i].p, s.grasps[i].p);
    EXPECT_EQ(r.grasps[i].t, s.grasps[i].t);
    EXPECT_EQ(r.grasps[i].normal_p, s.grasps[i].normal_p);
    EXPECT_EQ(r.grasps[i].approach, s.grasps[i].approach);
    EXPECT_EQ(r.grasps[i].width_m, s.grasps[i].width_m);
    EXPECT_EQ(r.grasps[i].X_CG.matrix(), s.grasps[i].X_CG.matrix());
    EXPECT_EQ(r.grasps[i].index_t, s.grasps[i].index_t);
    EXPECT_EQ(GraspInconsistency(r.grasps[i]), "");
  }
  // the output of `plan --no-wall-time` has "seconds": null
  nlohmann::json j = GraspSetToJson(s);
  j["seconds"] = nullptr;
  EXPECT_EQ(Refusal(j), "");
}

TEST(GraspConsistency, TransformedGraspsStayConsistent) {
  Eigen::Isometry3d X_BA = Eigen::Isometry3d::Identity();
  X_BA.linear() = Eigen::AngleAxisd(2.1, Eigen::Vector3d(0.3, -1, 0.5).normalized()).toRotationMatrix();
  X_BA.translation() = Eigen::Vector3d(0.4, -0.8, 1.1);
  GraspSet s = ThreeGrasps();
  s.frame = "W";
  for (auto& g : s.grasps) g = TransformGrasp(g, X_BA);
  EXPECT_EQ(Refusal(GraspSetToJson(s)), "");
}

TEST(GraspConsistency, PointsMovedByTenMetresAreRefusedWithTheIndex) {
  nlohmann::json j = GraspSetToJson(ThreeGrasps());
  // the attack's case: p and t moved together, width_m and X_CG left as they were
  j["grasps"][1]["p"][0] = j["grasps"][1]["p"][0].get<double>() + 10.0;
  j["grasps"][1]["t"][0] = j["grasps"][1]["t"][0].get<double>() + 10.0;
  const std::string e = Refusal(j);
  EXPECT_TRUE(Has(e, "g.json: grasps[1]: X_CG origin")) << e;
  EXPECT_TRUE(Has(e, "is 10 m from the midpoint")) << e;
  // t alone moved by 10 m: the width disagrees first
  j = GraspSetToJson(ThreeGrasps());
  j["grasps"][2]["t"][1] = 10.0;
  const std::string e2 = Refusal(j);
  EXPECT_TRUE(Has(e2, "g.json: grasps[2]: width_m 0.08 does not match |t - p| = 10.0")) << e2;
}

TEST(GraspConsistency, WidthThatDisagreesIsRefused) {
  nlohmann::json j = GraspSetToJson(ThreeGrasps());
  j["grasps"][0]["width_m"] = 0.05;
  EXPECT_EQ(Refusal(j), "g.json: grasps[0]: width_m 0.05 does not match |t - p| = 0.06 m");
  // within 1e-6 m + 1e-6 relative it is accepted, beyond it is not
  j["grasps"][0]["width_m"] = 0.06 + 0.9e-6;
  EXPECT_EQ(Refusal(j), "");
  j["grasps"][0]["width_m"] = 0.06 + 1.2e-6;
  EXPECT_TRUE(Has(Refusal(j), "grasps[0]: width_m")) << Refusal(j);
}

TEST(GraspConsistency, NormalsAndApproachMustBeUnit) {
  nlohmann::json j = GraspSetToJson(ThreeGrasps());
  j["grasps"][2]["normal_t"] = {0, 0, 1.01};
  EXPECT_EQ(Refusal(j), "g.json: grasps[2]: 'normal_t' (0, 0, 1.01) is not a unit vector (length 1.01)");
  j = GraspSetToJson(ThreeGrasps());
  j["grasps"][1]["normal_p"] = {0, 0, 0};
  EXPECT_TRUE(Has(Refusal(j), "grasps[1]: 'normal_p' (0, 0, 0) is not a unit vector")) << Refusal(j);
  j = GraspSetToJson(ThreeGrasps());
  j["grasps"][0]["approach"] = {0, 0, 0.5};
  EXPECT_TRUE(Has(Refusal(j), "grasps[0]: 'approach' (0, 0, 0.5) is not a unit vector")) << Refusal(j);
  // within 1e-3 it is read as written
  j = GraspSetToJson(ThreeGrasps());
  j["grasps"][0]["normal_p"] = {-1.0009, 0, 0};
  EXPECT_EQ(Refusal(j), "");
}

TEST(GraspConsistency, FrameOffTheGraspIsRefused) {
  // origin 2 mm off the midpoint
  nlohmann::json j = GraspSetToJson(ThreeGrasps());
  j["grasps"][1]["X_CG"][0][3] = j["grasps"][1]["X_CG"][0][3].get<double>() + 0.002;
  std::string e = Refusal(j);
  EXPECT_TRUE(Has(e, "g.json: grasps[1]: X_CG origin")) << e;
  EXPECT_TRUE(Has(e, "is 0.002 m from the midpoint (0.015, 0.015, 0.02) of p and t")) << e;
  // x axis from t to p (frame turned 180 degrees about z)
  GraspSet s = ThreeGrasps();
  s.grasps[0].X_CG.linear() = Eigen::Vector3d(-1, -1, 1).asDiagonal();
  e = Refusal(GraspSetToJson(s));
  EXPECT_TRUE(Has(e, "grasps[0]: X_CG x axis (-1, 0, 0) does not point from p to t (1, 0, 0)")) << e;
  // z axis not the approach (frame turned 0.1 rad about x)
  s = ThreeGrasps();
  s.grasps[2].X_CG.linear() = s.grasps[2].X_CG.linear() * Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX());
  e = Refusal(GraspSetToJson(s));
  EXPECT_TRUE(Has(e, "grasps[2]: X_CG z axis")) << e;
  EXPECT_TRUE(Has(e, "is not the approach (0, 1, 0) (0.1 rad apart)")) << e;
  // approach along p->t
  s = ThreeGrasps();
  s.grasps[0].approach = {1, 0, 0};
  e = Refusal(GraspSetToJson(s));
  EXPECT_TRUE(Has(e, "grasps[0]: approach (1, 0, 0) is parallel to p->t")) << e;
  // a turn of 0.5 mrad about x is within the 1e-3 rad axis tolerance
  s = ThreeGrasps();
  s.grasps[2].X_CG.linear() = s.grasps[2].X_CG.linear() * Eigen::AngleAxisd(5e-4, Eigen::Vector3d::UnitX());
  EXPECT_EQ(Refusal(GraspSetToJson(s)), "");
}

TEST(GraspConsistency, ValuesOutOfRangeAndWrongTypesNameTheGraspAndKey) {
  nlohmann::json j = GraspSetToJson(ThreeGrasps());
  j["grasps"][0]["angle_rad"] = 4.0;
  EXPECT_EQ(Refusal(j), "g.json: grasps[0]: angle_rad 4 is not an angle in [0, pi]");
  j = GraspSetToJson(ThreeGrasps());
  j["grasps"][2]["p"] = {1e20, 0, 0};
  EXPECT_TRUE(Has(Refusal(j), "grasps[2]: p (1e+20, 0, 0) is beyond the 10000 m")) << Refusal(j);
  j = GraspSetToJson(ThreeGrasps());
  j["grasps"][1]["width_m"] = "wide";
  EXPECT_EQ(Refusal(j), "g.json: grasps[1]: missing or non-numeric key 'width_m'");
  j = GraspSetToJson(ThreeGrasps());
  j["grasps"][1]["index_p"] = 1e10;
  EXPECT_TRUE(Has(Refusal(j), "g.json: grasps[1]: 'index_p' must be a point index")) << Refusal(j);
  j = GraspSetToJson(ThreeGrasps());
  j["grasps"][1]["index_t"] = 5000000000ll;
  EXPECT_TRUE(Has(Refusal(j), "g.json: grasps[1]: 'index_t' must be a point index")) << Refusal(j);
  j = GraspSetToJson(ThreeGrasps());
  j["grasps"][0]["X_CG"] = "identity";
  EXPECT_TRUE(Has(Refusal(j), "g.json: grasps[0].X_CG: a pose must be a 4x4")) << Refusal(j);
  j = GraspSetToJson(ThreeGrasps());
  j["seed"] = -1;
  EXPECT_TRUE(Has(Refusal(j), "g.json: 'seed' must be a non-negative integer")) << Refusal(j);
  j = GraspSetToJson(ThreeGrasps());
  j["graspable"] = "yes";
  EXPECT_EQ(Refusal(j), "g.json: 'graspable' must be true or false");
  j = GraspSetToJson(ThreeGrasps());
  j["frame"] = 7;
  EXPECT_EQ(Refusal(j), "g.json: 'frame' must be a string");
  j = GraspSetToJson(ThreeGrasps());
  j["grasps"][2] = 3;
  EXPECT_EQ(Refusal(j), "g.json: grasps[2]: not an object");
}

TEST(GraspConsistency, ReadThroughTheFileNamesTheFile) {
  graspsim::testing::TempDir tmp;
  const std::string path = tmp.file("moved.json");
  nlohmann::json j = GraspSetToJson(ThreeGrasps());
  j["grasps"][0]["t"][0] = 10.03;
  WriteJsonAtomic(path, j);
  try {
    GraspSetFromJson(ReadJsonFile(path), path);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": grasps[0]: width_m 0.06 does not match |t - p| = 10.06 m");
  }
}

}  // namespace
}  // namespace graspsim
