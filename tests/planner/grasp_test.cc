#include "base/grasp.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "base/error.h"

namespace graspsim {
namespace {

Grasp SampleGrasp() {
  Grasp g;
  g.p = {-0.03, 0.001, 0.0};
  g.t = {0.03, 0.001, 0.0};
  g.normal_p = {-1, 0, 0};
  g.normal_t = {1, 0, 0};
  g.angle_rad = M_PI;
  g.width_m = 0.06;
  g.approach = {0, 0, 1};
  g.X_CG = GraspFrame(g.p, g.t, g.approach);
  g.score = 0.75;
  g.index_p = 3;
  g.index_t = 9;
  return g;
}

TEST(GraspFrame, AxesFollowTheConvention) {
  const Eigen::Isometry3d X = GraspFrame({0, 0, 0}, {0.1, 0, 0}, {0.3, 0, 1});
  EXPECT_TRUE(X.linear().col(0).isApprox(Eigen::Vector3d::UnitX()));
  EXPECT_TRUE(X.linear().col(2).isApprox(Eigen::Vector3d::UnitZ()));
  EXPECT_NEAR(X.linear().determinant(), 1.0, 1e-12);
  EXPECT_TRUE(X.translation().isApprox(Eigen::Vector3d(0.05, 0, 0)));
}

TEST(GraspSet, JsonRoundTrip) {
  GraspSet s;
  s.frame = "O";
  s.grasps = {SampleGrasp(), SampleGrasp()};
  s.graspable = true;
  s.resolution_m = 0.0025;
  s.mode = "ranked";
  const GraspSet back = GraspSetFromJson(nlohmann::json::parse(GraspSetToJson(s).dump()), "g.json");
  ASSERT_EQ(back.grasps.size(), 2u);
  EXPECT_EQ(back.frame, "O");
  EXPECT_TRUE(back.graspable);
  EXPECT_EQ(back.grasps[1].p, s.grasps[1].p);
  EXPECT_EQ(back.grasps[1].X_CG.matrix(), s.grasps[1].X_CG.matrix());
  EXPECT_EQ(back.grasps[0].index_t, 9);
}

TEST(GraspSet, RejectsFilesOfAnotherFormat) {
  EXPECT_THROW(GraspSetFromJson(nlohmann::json::array(), "g.json"), InputError);
  EXPECT_THROW(GraspSetFromJson(nlohmann::json{{"trials", 1}}, "g.json"), InputError);
  nlohmann::json j = GraspSetToJson(GraspSet{"O", {SampleGrasp()}, true, 0.0, 0.0, "", 0});
  j["grasps"][0]["normal_p"] = {2, 0, 0};
  EXPECT_THROW(GraspSetFromJson(j, "g.json"), InputError);
  j = GraspSetToJson(GraspSet{"O", {SampleGrasp()}, true, 0.0, 0.0, "", 0});
  j["grasps"][0].erase("X_CG");
  try {
    GraspSetFromJson(j, "g.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("g.json: grasps[0]: missing key 'X_CG'"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace graspsim

namespace graspsim {
namespace {

TEST(TransformGrasp, MapsEveryVectorAndPoseAndRoundTrips) {
  const Grasp g_A = SampleGrasp();
  Eigen::Isometry3d X_BA = Eigen::Isometry3d::Identity();
  X_BA.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, -1).normalized()).toRotationMatrix();
  X_BA.translation() = Eigen::Vector3d(0.3, -0.2, 1.1);
  const Grasp g_B = TransformGrasp(g_A, X_BA);
  EXPECT_LT((g_B.p - X_BA * g_A.p).norm(), 1e-15);
  EXPECT_LT((g_B.t - X_BA * g_A.t).norm(), 1e-15);
  EXPECT_LT((g_B.normal_p - X_BA.linear() * g_A.normal_p).norm(), 1e-15);
  EXPECT_LT((g_B.approach - X_BA.linear() * g_A.approach).norm(), 1e-15);
  EXPECT_LT((g_B.X_CG.matrix() - (X_BA * g_A.X_CG).matrix()).cwiseAbs().maxCoeff(), 1e-15);
  // widths and angles are frame-free
  EXPECT_EQ(g_B.width_m, g_A.width_m);
  EXPECT_NEAR((g_B.t - g_B.p).norm(), (g_A.t - g_A.p).norm(), 1e-12);
  const Grasp back = TransformGrasp(g_B, X_BA.inverse());
  EXPECT_LT((back.p - g_A.p).norm(), 1e-12);
  EXPECT_LT((back.X_CG.matrix() - g_A.X_CG.matrix()).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(GraspSet, DeclaredFramePoseRoundTripsAndValuesAreKeptAsWritten) {
  GraspSet s;
  s.frame = "S";
  Eigen::Isometry3d X_WS = Eigen::Isometry3d::Identity();
  X_WS.translation() = Eigen::Vector3d(0, -0.8, 1.1);
  s.X_WF = X_WS;
  Grasp g = SampleGrasp();
  g.normal_p = Eigen::Vector3d(1.0000001, 0, 0);  // unit within 1e-3: read as written
  s.grasps = {g};
  const nlohmann::json j = GraspSetToJson(s);
  EXPECT_TRUE(j.contains("X_WS"));
  const GraspSet r = GraspSetFromJson(j, "g.json");
  ASSERT_TRUE(r.X_WF.has_value());
  EXPECT_EQ(r.X_WF->matrix(), X_WS.matrix());
  EXPECT_EQ(r.grasps[0].normal_p, g.normal_p);
  EXPECT_FALSE(GraspSetFromJson(GraspSetToJson(GraspSet{}), "g.json").X_WF.has_value());
}

}  // namespace
}  // namespace graspsim
