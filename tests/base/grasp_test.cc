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

base::Grasp Consistent(const Eigen::Vector3d& p, const Eigen::Vector3d& t, const Eigen::Vector3d& approach) {
  base::Grasp g;
  g.p = p;
  g.t = t;
  g.normal_p = (p - t).normalized();
  g.normal_t = (t - p).normalized();
  g.angle_rad = M_PI;
  g.width_m = (t - p).norm();
  g.approach = approach;
  g.X_CG = base::GraspFrame(p, t, approach);
  g.score = 0.5;
  g.index_p = 4;
  g.index_t = 17;
  return g;
}

base::GraspSet ThreeGrasps() {
  base::GraspSet s;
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
    base::GraspSetFromJson(j, "g.json");
  } catch (const base::InputError& e) {
    return e.what();
  }
  return "";
}

bool Has(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

TEST(GraspConsistency, FilesOfTheWriterPassAndRoundTripBitForBit) {
  graspsim::testing::TempDir tmp;
  const base::GraspSet s = ThreeGrasps();
  base::WriteJsonAtomic(tmp.file("grasps.json"), base::GraspSetToJson(s));
  const base::GraspSet r = base::GraspSetFromJson(base::ReadJsonFile(tmp.file("grasps.json")), tmp.file("grasps.json"));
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
    EXPECT_EQ(base::GraspInconsistency(r.grasps[i]), "");
  }
  // the output of `plan --no-wall-time` has "seconds": null
  nlohmann::json j = base::GraspSetToJson(s);
  j["seconds"] = nullptr;
  EXPECT_EQ(Refusal(j), "");
}

TEST(GraspConsistency, TransformedGraspsStayConsistent) {
  Eigen::Isometry3d X_BA = Eigen::Isometry3d::Identity();
  X_BA.linear() = Eigen::AngleAxisd(2.1, Eigen::Vector3d(0.3, -1, 0.5).normalized()).toRotationMatrix();
  X_BA.translation() = Eigen::Vector3d(0.4, -0.8, 1.1);
  base::GraspSet s = ThreeGrasps();
  s.frame = "W";
  for (auto& g : s.grasps) g = base::TransformGrasp(g, X_BA);
  EXPECT_EQ(Refusal(base::GraspSetToJson(s)), "");
}

TEST(GraspConsistency, PointsMovedByTenMetresAreRefusedWithTheIndex) {
  nlohmann::json j = base::GraspSetToJson(ThreeGrasps());
  // the attack's case: p and t moved together, width_m and X_CG left as they were
  j["grasps"][1]["p"][0] = j["grasps"][1]["p"][0].get<double>() + 10.0;
  j["grasps"][1]["t"][0] = j["grasps"][1]["t"][0].get<double>() + 10.0;
  const std::string e = Refusal(j);
  EXPECT_TRUE(Has(e, "g.json: grasps[1]: X_CG origin")) << e;
  EXPECT_TRUE(Has(e, "is 10 m from the midpoint")) << e;
  // t alone moved by 10 m: the width disagrees first
  j = base::GraspSetToJson(ThreeGrasps());
  j["grasps"][2]["t"][1] = 10.0;
  const std::string e2 = Refusal(j);
  EXPECT_TRUE(Has(e2, "g.json: grasps[2]: width_m 0.08 does not match |t - p| = 10.0")) << e2;
}

TEST(GraspConsistency, WidthThatDisagreesIsRefused) {
  nlohmann::json j = base::GraspSetToJson(ThreeGrasps());
  j["grasps"][0]["width_m"] = 0.05;
  EXPECT_EQ(Refusal(j), "g.json: grasps[0]: width_m 0.05 does not match |t - p| = 0.06 m");
  // within 1e-6 m + 1e-6 relative it is accepted, beyond it is not
  j["grasps"][0]["width_m"] = 0.06 + 0.9e-6;
  EXPECT_EQ(Refusal(j), "");
  j["grasps"][0]["width_m"] = 0.06 + 1.2e-6;
  EXPECT_TRUE(Has(Refusal(j), "grasps[0]: width_m")) << Refusal(j);
}

TEST(GraspConsistency, NormalsAndApproachMustBeUnit) {
  nlohmann::json j = base::GraspSetToJson(ThreeGrasps());
  j["grasps"][2]["normal_t"] = {0, 0, 1.01};
  EXPECT_EQ(Refusal(j), "g.json: grasps[2]: 'normal_t' (0, 0, 1.01) is not a unit vector (length 1.01)");
  j = base::GraspSetToJson(ThreeGrasps());
  j["grasps"][1]["normal_p"] = {0, 0, 0};
  EXPECT_TRUE(Has(Refusal(j), "grasps[1]: 'normal_p' (0, 0, 0) is not a unit vector")) << Refusal(j);
  j = base::GraspSetToJson(ThreeGrasps());
  j["grasps"][0]["approach"] = {0, 0, 0.5};
  EXPECT_TRUE(Has(Refusal(j), "grasps[0]: 'approach' (0, 0, 0.5) is not a unit vector")) << Refusal(j);
  // within 1e-3 it is read as written
  j = base::GraspSetToJson(ThreeGrasps());
  j["grasps"][0]["normal_p"] = {-1.0009, 0, 0};
  EXPECT_EQ(Refusal(j), "");
}

TEST(GraspConsistency, FrameOffTheGraspIsRefused) {
  // origin 2 mm off the midpoint
  nlohmann::json j = base::GraspSetToJson(ThreeGrasps());
  j["grasps"][1]["X_CG"][0][3] = j["grasps"][1]["X_CG"][0][3].get<double>() + 0.002;
  std::string e = Refusal(j);
  EXPECT_TRUE(Has(e, "g.json: grasps[1]: X_CG origin")) << e;
  EXPECT_TRUE(Has(e, "is 0.002 m from the midpoint (0.015, 0.015, 0.02) of p and t")) << e;
  // x axis from t to p (frame turned 180 degrees about z)
  base::GraspSet s = ThreeGrasps();
  s.grasps[0].X_CG.linear() = Eigen::Vector3d(-1, -1, 1).asDiagonal();
  e = Refusal(base::GraspSetToJson(s));
  EXPECT_TRUE(Has(e, "grasps[0]: X_CG x axis (-1, 0, 0) does not point from p to t (1, 0, 0)")) << e;
  // z axis not the approach (frame turned 0.1 rad about x)
  s = ThreeGrasps();
  s.grasps[2].X_CG.linear() = s.grasps[2].X_CG.linear() * Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX());
  e = Refusal(base::GraspSetToJson(s));
  EXPECT_TRUE(Has(e, "grasps[2]: X_CG z axis")) << e;
  EXPECT_TRUE(Has(e, "is not the approach (0, 1, 0) (0.1 rad apart)")) << e;
  // approach along p->t
  s = ThreeGrasps();
  s.grasps[0].approach = {1, 0, 0};
  e = Refusal(base::GraspSetToJson(s));
  EXPECT_TRUE(Has(e, "grasps[0]: approach (1, 0, 0) is parallel to p->t")) << e;
  // a turn of 0.5 mrad about x is within the 1e-3 rad axis tolerance
  s = ThreeGrasps();
  s.grasps[2].X_CG.linear() = s.grasps[2].X_CG.linear() * Eigen::AngleAxisd(5e-4, Eigen::Vector3d::UnitX());
  EXPECT_EQ(Refusal(base::GraspSetToJson(s)), "");
}

TEST(GraspConsistency, ValuesOutOfRangeAndWrongTypesNameTheGraspAndKey) {
  nlohmann::json j = base::GraspSetToJson(ThreeGrasps());
  j["grasps"][0]["angle_rad"] = 4.0;
  EXPECT_EQ(Refusal(j), "g.json: grasps[0]: angle_rad 4 is not an angle in [0, pi]");
  j = base::GraspSetToJson(ThreeGrasps());
  j["grasps"][2]["p"] = {1e20, 0, 0};
  EXPECT_TRUE(Has(Refusal(j), "grasps[2]: p (1e+20, 0, 0) is beyond the 10000 m")) << Refusal(j);
  j = base::GraspSetToJson(ThreeGrasps());
  j["grasps"][1]["width_m"] = "wide";
  EXPECT_EQ(Refusal(j), "g.json: grasps[1]: missing or non-numeric key 'width_m'");
  j = base::GraspSetToJson(ThreeGrasps());
  j["grasps"][1]["index_p"] = 1e10;
  EXPECT_TRUE(Has(Refusal(j), "g.json: grasps[1]: 'index_p' must be a point index")) << Refusal(j);
  j = base::GraspSetToJson(ThreeGrasps());
  j["grasps"][1]["index_t"] = 5000000000ll;
  EXPECT_TRUE(Has(Refusal(j), "g.json: grasps[1]: 'index_t' must be a point index")) << Refusal(j);
  j = base::GraspSetToJson(ThreeGrasps());
  j["grasps"][0]["X_CG"] = "identity";
  EXPECT_TRUE(Has(Refusal(j), "g.json: grasps[0].X_CG: a pose must be a 4x4")) << Refusal(j);
  j = base::GraspSetToJson(ThreeGrasps());
  j["seed"] = -1;
  EXPECT_TRUE(Has(Refusal(j), "g.json: 'seed' must be a non-negative integer")) << Refusal(j);
  j = base::GraspSetToJson(ThreeGrasps());
  j["graspable"] = "yes";
  EXPECT_EQ(Refusal(j), "g.json: 'graspable' must be true or false");
  j = base::GraspSetToJson(ThreeGrasps());
  j["frame"] = 7;
  EXPECT_EQ(Refusal(j), "g.json: 'frame' must be a string");
  j = base::GraspSetToJson(ThreeGrasps());
  j["grasps"][2] = 3;
  EXPECT_EQ(Refusal(j), "g.json: grasps[2]: not an object");
}

TEST(GraspConsistency, ReadThroughTheFileNamesTheFile) {
  graspsim::testing::TempDir tmp;
  const std::string path = tmp.file("moved.json");
  nlohmann::json j = base::GraspSetToJson(ThreeGrasps());
  j["grasps"][0]["t"][0] = 10.03;
  base::WriteJsonAtomic(path, j);
  try {
    base::GraspSetFromJson(base::ReadJsonFile(path), path);
    FAIL();
  } catch (const base::InputError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": grasps[0]: width_m 0.06 does not match |t - p| = 10.06 m");
  }
}

base::Grasp SampleGrasp() {
  base::Grasp g;
  g.p = {-0.03, 0.001, 0.0};
  g.t = {0.03, 0.001, 0.0};
  g.normal_p = {-1, 0, 0};
  g.normal_t = {1, 0, 0};
  g.angle_rad = M_PI;
  g.width_m = 0.06;
  g.approach = {0, 0, 1};
  g.X_CG = base::GraspFrame(g.p, g.t, g.approach);
  g.score = 0.75;
  g.index_p = 3;
  g.index_t = 9;
  return g;
}

TEST(GraspFrame, AxesFollowTheConvention) {
  const Eigen::Isometry3d X = base::GraspFrame({0, 0, 0}, {0.1, 0, 0}, {0.3, 0, 1});
  EXPECT_TRUE(X.linear().col(0).isApprox(Eigen::Vector3d::UnitX()));
  EXPECT_TRUE(X.linear().col(2).isApprox(Eigen::Vector3d::UnitZ()));
  EXPECT_NEAR(X.linear().determinant(), 1.0, 1e-12);
  EXPECT_TRUE(X.translation().isApprox(Eigen::Vector3d(0.05, 0, 0)));
}

TEST(GraspSet, JsonRoundTrip) {
  base::GraspSet s;
  s.frame = "O";
  s.grasps = {SampleGrasp(), SampleGrasp()};
  s.graspable = true;
  s.resolution_m = 0.0025;
  s.mode = "ranked";
  const base::GraspSet back = base::GraspSetFromJson(nlohmann::json::parse(base::GraspSetToJson(s).dump()), "g.json");
  ASSERT_EQ(back.grasps.size(), 2u);
  EXPECT_EQ(back.frame, "O");
  EXPECT_TRUE(back.graspable);
  EXPECT_EQ(back.grasps[1].p, s.grasps[1].p);
  EXPECT_EQ(back.grasps[1].X_CG.matrix(), s.grasps[1].X_CG.matrix());
  EXPECT_EQ(back.grasps[0].index_t, 9);
}

TEST(GraspSet, RejectsFilesOfAnotherFormat) {
  EXPECT_THROW(base::GraspSetFromJson(nlohmann::json::array(), "g.json"), base::InputError);
  EXPECT_THROW(base::GraspSetFromJson(nlohmann::json{{"trials", 1}}, "g.json"), base::InputError);
  nlohmann::json j = base::GraspSetToJson(base::GraspSet{"O", {SampleGrasp()}, true, 0.0, 0.0, "", 0});
  j["grasps"][0]["normal_p"] = {2, 0, 0};
  EXPECT_THROW(base::GraspSetFromJson(j, "g.json"), base::InputError);
  j = base::GraspSetToJson(base::GraspSet{"O", {SampleGrasp()}, true, 0.0, 0.0, "", 0});
  j["grasps"][0].erase("X_CG");
  try {
    base::GraspSetFromJson(j, "g.json");
    FAIL();
  } catch (const base::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("g.json: grasps[0]: missing key 'X_CG'"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace graspsim

namespace graspsim {
namespace {

TEST(TransformGrasp, MapsEveryVectorAndPoseAndRoundTrips) {
  const base::Grasp g_A = SampleGrasp();
  Eigen::Isometry3d X_BA = Eigen::Isometry3d::Identity();
  X_BA.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, -1).normalized()).toRotationMatrix();
  X_BA.translation() = Eigen::Vector3d(0.3, -0.2, 1.1);
  const base::Grasp g_B = base::TransformGrasp(g_A, X_BA);
  EXPECT_LT((g_B.p - X_BA * g_A.p).norm(), 1e-15);
  EXPECT_LT((g_B.t - X_BA * g_A.t).norm(), 1e-15);
  EXPECT_LT((g_B.normal_p - X_BA.linear() * g_A.normal_p).norm(), 1e-15);
  EXPECT_LT((g_B.approach - X_BA.linear() * g_A.approach).norm(), 1e-15);
  EXPECT_LT((g_B.X_CG.matrix() - (X_BA * g_A.X_CG).matrix()).cwiseAbs().maxCoeff(), 1e-15);
  // widths and angles are frame-free
  EXPECT_EQ(g_B.width_m, g_A.width_m);
  EXPECT_NEAR((g_B.t - g_B.p).norm(), (g_A.t - g_A.p).norm(), 1e-12);
  const base::Grasp back = base::TransformGrasp(g_B, X_BA.inverse());
  EXPECT_LT((back.p - g_A.p).norm(), 1e-12);
  EXPECT_LT((back.X_CG.matrix() - g_A.X_CG.matrix()).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(GraspSet, DeclaredFramePoseRoundTripsAndValuesAreKeptAsWritten) {
  base::GraspSet s;
  s.frame = "S";
  Eigen::Isometry3d X_WS = Eigen::Isometry3d::Identity();
  X_WS.translation() = Eigen::Vector3d(0, -0.8, 1.1);
  s.X_WF = X_WS;
  base::Grasp g = SampleGrasp();
  g.normal_p = Eigen::Vector3d(1.0000001, 0, 0);  // unit within 1e-3: read as written
  s.grasps = {g};
  const nlohmann::json j = base::GraspSetToJson(s);
  EXPECT_TRUE(j.contains("X_WS"));
  const base::GraspSet r = base::GraspSetFromJson(j, "g.json");
  ASSERT_TRUE(r.X_WF.has_value());
  EXPECT_EQ(r.X_WF->matrix(), X_WS.matrix());
  EXPECT_EQ(r.grasps[0].normal_p, g.normal_p);
  EXPECT_FALSE(base::GraspSetFromJson(base::GraspSetToJson(base::GraspSet{}), "g.json").X_WF.has_value());
}

}  // namespace
}  // namespace graspsim
