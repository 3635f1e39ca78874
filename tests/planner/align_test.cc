#include "planner/align.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "base/error.h"
#include "planner/metrics.h"
#include "tests/planner/align_test.h"

namespace graspsim {
namespace {

using testing::AsymmetricPart;
using testing::MakeCase;
using testing::RotDeg;
using testing::TestPose;
using testing::TransM;

void ExpectPoseRecovered(const AlignResult& r, const Eigen::Isometry3d& X_SM) {
  EXPECT_TRUE(r.converged) << r.message;
  EXPECT_LT(RotDeg(r.X_SM, X_SM), 2.0) << r.message << " score " << r.score << " runner-up " << r.runner_up_score
                                       << " fitness " << r.fitness << " seen-through " << r.seen_through;
  EXPECT_LT(TransM(r.X_SM, X_SM), 0.003) << r.message;
  EXPECT_TRUE(base::IsRigid(r.X_SM));
}

TEST(AlignModelToView, RecoversKnownPoseWithNoise) {
  const auto c = MakeCase(AsymmetricPart(), TestPose(), 7);
  AlignParams p;
  const AlignResult r = AlignModelToView(c.model_M, c.view_S, p);
  ExpectPoseRecovered(r, c.X_SM);
  EXPECT_FALSE(r.ambiguous) << r.message;
  EXPECT_GT(r.fitness, 0.8);
  EXPECT_LT(r.rmse_m, 0.005);
  EXPECT_GE(r.runner_up_score, 0.0);
  EXPECT_LT(r.runner_up_score, r.score);
  EXPECT_GT(r.voxel_m, 0.0);
  EXPECT_NEAR(r.seconds, r.seconds_features + r.seconds_coarse + r.seconds_refine, 0.05);
}

// a known pose at 3 mm of Gaussian depth noise on a flat-faced part, a round
// one (symmetric: ADD-S only) and an organic one
TEST(AlignModelToView, RecoversKnownPoseAtThreeMillimetresOnSeveralKinds) {
  sim::TriangleMesh blob = sim::MakeIcosphere(1.0, 4);
  for (auto& v : blob.vertices) {
    const Eigen::Vector3d u = v.normalized();
    const double r = 1.0 + 0.12 * std::sin(3.0 * u.x() + 1.0) * std::sin(2.0 * u.y()) + 0.08 * std::cos(4.0 * u.z());
    v = Eigen::Vector3d(0.075 * u.x(), 0.055 * u.y(), 0.045 * u.z()) * r;
  }
  struct Kind {
    const char* name;
    sim::TriangleMesh mesh;
    bool symmetric;
  };
  const Kind kinds[] = {{"flat-faced", AsymmetricPart(), false},
                        {"round", sim::MakeCylinder(0.035, 0.14, 48), true},
                        {"organic", blob, false}};
  for (const auto& k : kinds) {
    const auto c = MakeCase(k.mesh, TestPose(), 21, 0.003);
    const AlignResult r = AlignModelToView(c.model_M, c.view_S, AlignParams{});
    EXPECT_TRUE(r.converged) << k.name << ": " << r.message;
    const double diameter = Diameter(c.model_M);
    EXPECT_LT(AddS(c.model_M, r.X_SM, c.X_SM), 0.02 * diameter) << k.name;
    if (!k.symmetric) {
      EXPECT_LT(RotDeg(r.X_SM, c.X_SM), 5.0) << k.name;
      EXPECT_LT(TransM(r.X_SM, c.X_SM), 0.01) << k.name;
    }
  }
}

TEST(AlignModelToView, ViewWithFewerPointsThanAFeatureNeedsIsBadInputThatSaysHowMany) {
  const auto c = MakeCase(AsymmetricPart(), TestPose(), 13);
  // a 1.5 cm disc of the view: a few voxels, fewer than one FPFH neighbourhood
  base::PointCloud small;
  for (const auto& p : c.view_S.points)
    if ((p - c.view_S.points[0]).norm() < 0.015f) small.points.push_back(p);
  ASSERT_GT(small.size(), 20u);
  EXPECT_EQ(MinViewPoints(AlignParams{}), 51u);
  try {
    AlignModelToView(c.model_M, small, AlignParams{});
    FAIL() << "expected InputError";
  } catch (const base::InputError& e) {
    EXPECT_EQ(e.source(), "view");
    EXPECT_NE(std::string(e.what()).find("at least 51"), std::string::npos) << e.what();
  }
}

TEST(AlignModelToView, RecoversPoseWithHalfTheViewCropped) {
  auto c = MakeCase(AsymmetricPart(), TestPose(), 8);
  // keep the half of the view left of its median x
  std::vector<float> xs;
  for (const auto& p : c.view_S.points) xs.push_back(p.x());
  std::nth_element(xs.begin(), xs.begin() + xs.size() / 2, xs.end());
  const float median = xs[xs.size() / 2];
  base::PointCloud half;
  for (const auto& p : c.view_S.points)
    if (p.x() < median) half.points.push_back(p);
  ASSERT_NEAR(static_cast<double>(half.size()) / c.view_S.size(), 0.5, 0.01);
  const AlignResult r = AlignModelToView(c.model_M, half, AlignParams{});
  ExpectPoseRecovered(r, c.X_SM);
}

TEST(AlignModelToView, RecoversPoseWithClutterFromAWall) {
  auto c = MakeCase(AsymmetricPart(), TestPose(), 9);
  // a wall patch beside and behind the object: 30% of the view's points
  const size_t object_points = c.view_S.size();
  const size_t wall_points = object_points * 3 / 7;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  std::normal_distribution<float> noise(0.f, 0.0015f);
  const Eigen::Vector3f centre = c.X_SM.translation().cast<float>();
  for (size_t i = 0; i < wall_points; ++i) {
    const Eigen::Vector3f p(centre.x() + 0.09f + 0.15f * u(rng), centre.y() - 0.1f + 0.2f * u(rng),
                            centre.z() + 0.05f + 0.1f * u(rng) + noise(rng));
    c.view_S.points.push_back(p);
  }
  const AlignResult r = AlignModelToView(c.model_M, c.view_S, AlignParams{});
  ExpectPoseRecovered(r, c.X_SM);
  EXPECT_LT(r.fitness, 0.85);  // the wall is not explained by the model
}

// Views of one or two faces of a flat-faced part fit a half or quarter turn of
// the true pose almost as well; the default must still find the true one in
// random poses (the flipped-pose hypotheses), not just in a chosen pose.
// Measured: 12/12 recovered; 10/12 with flip_hypotheses = 0 (two 90 deg turns).
TEST(AlignModelToView, FlatFacedAsymmetricPartsInRandomPoses) {
  // an L-bracket with unequal arms and a stepped block: no rotational symmetry
  sim::TriangleMesh bracket = testing::MovedBox({0.14, 0.05, 0.015}, {0.0, 0.0, -0.035});
  sim::AppendMesh(bracket, testing::MovedBox({0.015, 0.05, 0.07}, {-0.0625, 0.0, 0.0075}));
  sim::TriangleMesh step = testing::MovedBox({0.12, 0.07, 0.03}, {0, 0, -0.015});
  sim::AppendMesh(step, testing::MovedBox({0.06, 0.07, 0.03}, {0.03, 0, 0.015}));
  sim::AppendMesh(step, testing::MovedBox({0.03, 0.035, 0.025}, {-0.045, 0.0175, 0.0125}));
  std::mt19937_64 rng(2024);
  int cases = 0, recovered = 0;
  std::string failures;
  for (const auto* mesh : {&bracket, &step})
    for (int k = 0; k < 6; ++k) {
      const Eigen::Isometry3d X_SO = RandomObjectPose(rng);
      const auto c = MakeCase(*mesh, X_SO, 100 + cases);
      const AlignResult r = AlignModelToView(c.model_M, c.view_S, AlignParams{});
      const bool ok = r.converged && RotDeg(r.X_SM, X_SO) < 5.0 && TransM(r.X_SM, X_SO) < 0.01;
      ++cases;
      recovered += ok;
      if (!ok) failures += " case " + std::to_string(cases - 1) + ": " + std::to_string(RotDeg(r.X_SM, X_SO)) + " deg;";
    }
  EXPECT_GE(recovered, cases - 1) << failures;
}

TEST(AlignModelToView, SacIaAndDefaultAgreeOnAnEasyCase) {
  // low noise; SAC-IA itself misses this pose for some view seeds (20, 21)
  const auto c = MakeCase(AsymmetricPart(), TestPose(), 22, 0.0005);
  AlignParams p;
  const AlignResult d = AlignModelToView(c.model_M, c.view_S, p);
  p.method = "sac-ia";
  const AlignResult s = AlignModelToView(c.model_M, c.view_S, p);
  EXPECT_EQ(s.method, "sac-ia");
  ExpectPoseRecovered(d, c.X_SM);
  ExpectPoseRecovered(s, c.X_SM);
  EXPECT_LT(RotDeg(d.X_SM, s.X_SM), 1.0);
  EXPECT_LT(TransM(d.X_SM, s.X_SM), 0.002);
}

TEST(AlignModelToView, SameSeedSameTransformForAnyThreadCount) {
  const auto c = MakeCase(AsymmetricPart(), TestPose(), 11);
  AlignParams p;
  p.seed = 42;
  p.threads = 1;
  const AlignResult a = AlignModelToView(c.model_M, c.view_S, p);
  p.threads = 3;
  const AlignResult b = AlignModelToView(c.model_M, c.view_S, p);
  const AlignResult b2 = AlignModelToView(c.model_M, c.view_S, p);
  EXPECT_EQ(a.X_SM.matrix(), b.X_SM.matrix());
  EXPECT_EQ(b.X_SM.matrix(), b2.X_SM.matrix());
  EXPECT_EQ(a.score, b.score);
  EXPECT_EQ(a.runner_up_score, b.runner_up_score);
}

TEST(AlignModelToView, CylinderIsFlaggedAmbiguous) {
  const auto c = MakeCase(sim::MakeCylinder(0.035, 0.14, 48), TestPose(), 12);
  const AlignResult r = AlignModelToView(c.model_M, c.view_S, AlignParams{});
  EXPECT_TRUE(r.converged) << r.message;
  EXPECT_TRUE(r.ambiguous) << r.message;
  EXPECT_GT(r.runner_up_score, 0.9 * r.score);
  // whichever symmetric pose was chosen, the surface lies where it should
  EXPECT_LT(AddS(c.model_M, r.X_SM, c.X_SM), 0.003);
}

TEST(AlignModelToView, EmptyTinyAndNanCloudsAreBadInput) {
  const auto c = MakeCase(AsymmetricPart(), TestPose(), 13);
  base::PointCloud empty, tiny, nans;
  for (int i = 0; i < 5; ++i) tiny.points.push_back(c.view_S.points[i]);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  nans.points.assign(500, Eigen::Vector3f::Constant(nan));
  EXPECT_THROW(AlignModelToView(c.model_M, empty, AlignParams{}), base::InputError);
  EXPECT_THROW(AlignModelToView(empty, c.view_S, AlignParams{}), base::InputError);
  EXPECT_THROW(AlignModelToView(c.model_M, tiny, AlignParams{}), base::InputError);
  EXPECT_THROW(AlignModelToView(c.model_M, nans, AlignParams{}), base::InputError);
}

TEST(AlignModelToView, ViewAtADifferentScaleIsBadInputThatSaysSo) {
  auto c = MakeCase(AsymmetricPart(), TestPose(), 14);
  for (auto& p : c.view_S.points) p *= 1000.f;  // millimetres
  try {
    AlignModelToView(c.model_M, c.view_S, AlignParams{});
    FAIL() << "expected InputError";
  } catch (const base::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("scale"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("about 1000x"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("in mm"), std::string::npos) << e.what();
  }
  // the model in millimetres instead
  auto d = MakeCase(AsymmetricPart(), TestPose(), 14);
  for (auto& p : d.model_M.points) p *= 1000.f;
  try {
    AlignModelToView(d.model_M, d.view_S, AlignParams{});
    FAIL() << "expected InputError";
  } catch (const base::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("the model is probably in mm"), std::string::npos) << e.what();
  }
}

TEST(AlignModelToView, NanPointsAndNormalsAreIgnored) {
  auto c = MakeCase(AsymmetricPart(), TestPose(), 15);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (size_t i = 0; i < c.view_S.size(); i += 10) c.view_S.points[i] = Eigen::Vector3f::Constant(nan);
  for (size_t i = 0; i < c.model_M.size(); i += 7) c.model_M.normals[i] = Eigen::Vector3f::Constant(nan);
  const AlignResult r = AlignModelToView(c.model_M, c.view_S, AlignParams{});
  ExpectPoseRecovered(r, c.X_SM);
}

TEST(AlignModelToView, UnrelatedViewIsANegativeResultNotACrash) {
  const auto c = MakeCase(AsymmetricPart(), TestPose(), 16);
  // scattered points: no surface, no consistent correspondences
  base::PointCloud junk;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<float> u(-0.1f, 0.1f);
  for (int i = 0; i < 400; ++i) junk.points.emplace_back(u(rng), u(rng), 1.0f + u(rng));
  const AlignResult r = AlignModelToView(c.model_M, junk, AlignParams{});
  EXPECT_FALSE(r.converged);
  EXPECT_FALSE(r.message.empty());
  EXPECT_LT(r.confidence, 0.5);  // a failed alignment is not trusted
}

// RANSAC stops after a block once its best pose explains the view: on a clear
// view that is well before ransac_iterations, and the pose it finds is the
// one all the samples give; a threshold above 1 draws them all. (At the
// default 0.95 a clear view of this part stops after 2k-20k samples, seed by
// seed; at 0.8 within 4k on every seed tried.)
TEST(AlignModelToView, RansacStopsEarlyOnAClearViewWithTheSamePose) {
  const auto c = MakeCase(AsymmetricPart(), TestPose(), 5);
  AlignParams p;
  p.threads = 2;
  p.ransac_stop_votes = 0.8;
  const AlignResult early = AlignModelToView(c.model_M, c.view_S, p);
  ASSERT_TRUE(early.converged) << early.message;
  EXPECT_LT(early.ransac_samples, p.ransac_iterations);
  EXPECT_EQ(early.ransac_samples % p.ransac_block, 0);
  p.ransac_stop_votes = 2.0;  // never
  const AlignResult all = AlignModelToView(c.model_M, c.view_S, p);
  ASSERT_TRUE(all.converged) << all.message;
  EXPECT_EQ(all.ransac_samples, p.ransac_iterations);
  EXPECT_LT(RotDeg(early.X_SM, c.X_SM), 3.0);
  EXPECT_LT(TransM(early.X_SM, c.X_SM), 0.005);
  EXPECT_LT(RotDeg(early.X_SM, all.X_SM), 1.0);
  EXPECT_LT(TransM(early.X_SM, all.X_SM), 0.002);
  // where it stops does not depend on the thread count
  p.ransac_stop_votes = 0.8;
  p.threads = 1;
  EXPECT_EQ(AlignModelToView(c.model_M, c.view_S, p).ransac_samples, early.ransac_samples);
}

TEST(AlignParams, ValidateRejectsBadFields) {
  AlignParams p;
  EXPECT_NO_THROW(p.Validate());
  p.method = "icp-only";
  EXPECT_THROW(p.Validate(), base::InputError);
  p = AlignParams{};
  p.voxel_m = -1;
  EXPECT_THROW(p.Validate(), base::InputError);
  p = AlignParams{};
  p.threads = 0;
  EXPECT_THROW(p.Validate(), base::InputError);
  p = AlignParams{};
  p.feature_radius_factor = 1.0;  // below the normal radius
  EXPECT_THROW(p.Validate(), base::InputError);
  p = AlignParams{};
  p.ransac_block = 0;
  EXPECT_THROW(p.Validate(), base::InputError);
  p = AlignParams{};
  p.ransac_stop_votes = 0.0;
  EXPECT_THROW(p.Validate(), base::InputError);
}

TEST(AlignResultToJson, HasTheContractKeys) {
  AlignResult r;
  r.method = "default";
  r.X_SM.translation() = Eigen::Vector3d(1, 2, 3);
  const nlohmann::json j = AlignResultToJson(r);
  for (const char* k :
       {"transform", "method", "converged", "fitness", "rmse_m", "ambiguous", "runner_up_score", "rival_score",
        "confidence", "view_model_ratio", "seconds", "seconds_features", "seconds_coarse", "seconds_refine", "seed"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j["transform"][0][3].get<double>(), 1.0);
  EXPECT_EQ(j["transform"][2][3].get<double>(), 3.0);
  EXPECT_EQ(j["transform"][3][3].get<double>(), 1.0);
}

}  // namespace
}  // namespace graspsim
