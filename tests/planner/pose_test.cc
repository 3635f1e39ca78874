#include "base/pose.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <random>

#include "base/error.h"
#include "tests/fixture.h"

namespace graspsim {
namespace {

TEST(Pose, RpyComposesAsRzRyRx) {
  const double r = 0.3, p = -0.7, y = 1.9;
  const Eigen::Matrix3d R = RotationFromRpy(r, p, y);
  const Eigen::Matrix3d expected = Eigen::AngleAxisd(y, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
                                   Eigen::AngleAxisd(p, Eigen::Vector3d::UnitY()).toRotationMatrix() *
                                   Eigen::AngleAxisd(r, Eigen::Vector3d::UnitX()).toRotationMatrix();
  EXPECT_LT((R - expected).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(Pose, RpyRoundTripsAwayFromGimbalLock) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-3.0, 3.0), up(-1.5, 1.5);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d rpy(u(rng), up(rng), u(rng));
    const Eigen::Vector3d back = RpyFromRotation(RotationFromRpy(rpy.x(), rpy.y(), rpy.z()));
    EXPECT_LT((RotationFromRpy(back.x(), back.y(), back.z()) - RotationFromRpy(rpy.x(), rpy.y(), rpy.z()))
                  .cwiseAbs()
                  .maxCoeff(),
              1e-12);
  }
}

TEST(Pose, PaperEquationOneGivesEquationThree) {
  // paper eq. 3: sensor B at (0, 0.8, 0.8) in A, rotated +90 deg about x
  const Eigen::Isometry3d X_AB = PoseFromXyzRpy({0, 0.8, 0.8}, {M_PI / 2, 0, 0});
  Eigen::Matrix4d expected;
  expected << 1, 0, 0, 0, 0, 0, -1, 0.8, 0, 1, 0, 0.8, 0, 0, 0, 1;
  EXPECT_LT((X_AB.matrix() - expected).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(Pose, JsonRoundTripIsExact) {
  const Eigen::Isometry3d X = PoseFromXyzRpy({0.1, -2.5, 3.25}, {0.4, 0.2, -1.1});
  const nlohmann::json j = PoseToJson(X);
  ASSERT_EQ(j.size(), 4u);
  EXPECT_EQ(j[1][3].get<double>(), -2.5);
  EXPECT_EQ(j[3][3].get<double>(), 1.0);
  const Eigen::Isometry3d back = PoseFromJson(nlohmann::json::parse(j.dump()), "test");
  EXPECT_EQ(back.matrix(), X.matrix());
}

TEST(Pose, JsonRejectsNonRigidAndMalformed) {
  nlohmann::json j = PoseToJson(Eigen::Isometry3d::Identity());
  j[0][0] = 2.0;
  EXPECT_THROW(PoseFromJson(j, "f.json"), InputError);
  EXPECT_THROW(PoseFromJson(nlohmann::json::array({1, 2, 3}), "f.json"), InputError);
  nlohmann::json k = PoseToJson(Eigen::Isometry3d::Identity());
  k[2][1] = "x";
  EXPECT_THROW(PoseFromJson(k, "f.json"), InputError);
  try {
    PoseFromJson(j, "f.json");
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("f.json"), std::string::npos);
  }
}

TEST(Pose, CliStringInDegrees) {
  const Eigen::Isometry3d X = PoseFromCliString("0.1,0.2,0.3,90,0,0", "--pose");
  EXPECT_NEAR(X.translation().y(), 0.2, 1e-15);
  EXPECT_NEAR(X.linear()(2, 1), 1.0, 1e-15);
  EXPECT_THROW(PoseFromCliString("1,2,3", "--pose"), InputError);
  EXPECT_THROW(PoseFromCliString("1,2,3,a,5,6", "--pose"), InputError);
  EXPECT_THROW(PoseFromCliString("1,2,3,nan,5,6", "--pose"), InputError);
}

TEST(Pose, RotationAngleBetween) {
  const Eigen::Isometry3d A = PoseFromXyzRpy({0, 0, 0}, {0, 0, 0.25});
  const Eigen::Isometry3d B = PoseFromXyzRpy({1, 0, 0}, {0, 0, -0.5});
  EXPECT_NEAR(RotationAngleBetween(A, B), 0.75, 1e-12);
}

}  // namespace
}  // namespace graspsim
