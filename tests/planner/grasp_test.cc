#include "planner/grasp.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "planner/error.h"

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
