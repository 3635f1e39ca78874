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
  const Eigen::Matrix3d R = base::RotationFromRpy(r, p, y);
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
    const Eigen::Vector3d back = base::RpyFromRotation(base::RotationFromRpy(rpy.x(), rpy.y(), rpy.z()));
    EXPECT_LT((base::RotationFromRpy(back.x(), back.y(), back.z()) - base::RotationFromRpy(rpy.x(), rpy.y(), rpy.z()))
                  .cwiseAbs()
                  .maxCoeff(),
              1e-12);
  }
}

TEST(Pose, PaperEquationOneGivesEquationThree) {
  // paper eq. 3: sensor B at (0, 0.8, 0.8) in A, rotated +90 deg about x
  const Eigen::Isometry3d X_AB = base::PoseFromXyzRpy({0, 0.8, 0.8}, {M_PI / 2, 0, 0});
  Eigen::Matrix4d expected;
  expected << 1, 0, 0, 0, 0, 0, -1, 0.8, 0, 1, 0, 0.8, 0, 0, 0, 1;
  EXPECT_LT((X_AB.matrix() - expected).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(Pose, JsonRoundTripIsExact) {
  const Eigen::Isometry3d X = base::PoseFromXyzRpy({0.1, -2.5, 3.25}, {0.4, 0.2, -1.1});
  const nlohmann::json j = base::PoseToJson(X);
  ASSERT_EQ(j.size(), 4u);
  EXPECT_EQ(j[1][3].get<double>(), -2.5);
  EXPECT_EQ(j[3][3].get<double>(), 1.0);
  const Eigen::Isometry3d back = base::PoseFromJson(nlohmann::json::parse(j.dump()), "test");
  EXPECT_EQ(back.matrix(), X.matrix());
}

TEST(Pose, JsonRejectsNonRigidAndMalformed) {
  nlohmann::json j = base::PoseToJson(Eigen::Isometry3d::Identity());
  j[0][0] = 2.0;
  EXPECT_THROW(base::PoseFromJson(j, "f.json"), base::InputError);
  EXPECT_THROW(base::PoseFromJson(nlohmann::json::array({1, 2, 3}), "f.json"), base::InputError);
  nlohmann::json k = base::PoseToJson(Eigen::Isometry3d::Identity());
  k[2][1] = "x";
  EXPECT_THROW(base::PoseFromJson(k, "f.json"), base::InputError);
  try {
    base::PoseFromJson(j, "f.json");
  } catch (const base::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("f.json"), std::string::npos);
  }
}

TEST(Pose, CliStringInDegrees) {
  const Eigen::Isometry3d X = base::PoseFromCliString("0.1,0.2,0.3,90,0,0", "--pose");
  EXPECT_NEAR(X.translation().y(), 0.2, 1e-15);
  EXPECT_NEAR(X.linear()(2, 1), 1.0, 1e-15);
  EXPECT_THROW(base::PoseFromCliString("1,2,3", "--pose"), base::InputError);
  EXPECT_THROW(base::PoseFromCliString("1,2,3,a,5,6", "--pose"), base::InputError);
  EXPECT_THROW(base::PoseFromCliString("1,2,3,nan,5,6", "--pose"), base::InputError);
}

TEST(Pose, RotationAngleBetween) {
  const Eigen::Isometry3d A = base::PoseFromXyzRpy({0, 0, 0}, {0, 0, 0.25});
  const Eigen::Isometry3d B = base::PoseFromXyzRpy({1, 0, 0}, {0, 0, -0.5});
  EXPECT_NEAR(base::RotationAngleBetween(A, B), 0.75, 1e-12);
}

}  // namespace
}  // namespace graspsim
