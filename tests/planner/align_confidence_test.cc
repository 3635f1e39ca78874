// AlignResult::confidence: low on an ambiguous, too-small or failed view, high
// on a clear one (the model's calibration is measured by `bench align`).
#include <gtest/gtest.h>

#include <random>

#include "planner/align.h"
#include "tests/planner/align_test.h"

namespace graspsim {
namespace {

using testing::AsymmetricPart;
using testing::MakeCase;
using testing::TestPose;

TEST(AlignConfidence, HighOnAClearAsymmetricView) {
  const auto c = MakeCase(AsymmetricPart(), TestPose(), 7);
  const AlignResult r = AlignModelToView(c.model_M, c.view_S, AlignParams{});
  ASSERT_TRUE(r.converged) << r.message;
  EXPECT_GT(r.confidence, 0.8) << "score " << r.score << " rival " << r.rival_score << " view/model "
                               << r.view_model_ratio;
  EXPECT_LE(r.confidence, 1.0);
}

TEST(AlignConfidence, LowOnATooSmallPatchOfAFlatFace) {
  // a 3.5 cm disc of the view around the middle of the block's face: any flat
  // place on the part fits it
  const auto c = MakeCase(AsymmetricPart(), TestPose(), 7);
  const Eigen::Vector3f centre = (c.X_SM * Eigen::Vector3d(-0.01, -0.01, 0.015)).cast<float>();
  Eigen::Vector3f seed = c.view_S.points[0];
  for (const auto& p : c.view_S.points)
    if ((p - centre).squaredNorm() < (seed - centre).squaredNorm()) seed = p;
  base::PointCloud patch;
  for (const auto& p : c.view_S.points)
    if ((p - seed).norm() < 0.035f) patch.points.push_back(p);
  ASSERT_GT(patch.size(), 150u);
  const AlignResult r = AlignModelToView(c.model_M, patch, AlignParams{});
  EXPECT_LT(r.confidence, 0.5) << "score " << r.score << " rival " << r.rival_score << " view/model "
                               << r.view_model_ratio << " " << r.message;
  AlignParams sac;
  sac.method = "sac-ia";
  const AlignResult s = AlignModelToView(c.model_M, patch, sac);
  EXPECT_LT(s.confidence, 0.5) << "score " << s.score << " view/model " << s.view_model_ratio;
}

TEST(AlignConfidence, MonotoneInScoreAndGapAndBounded) {
  for (const std::string m : {"default", "sac-ia"}) {
    double last = 0.0;
    for (double s = -0.5; s <= 1.0; s += 0.05) {
      const double c = AlignConfidence(m, s, 0.0, 0.35);
      EXPECT_GE(c, last) << m << " score " << s;
      EXPECT_GE(c, 0.0);
      EXPECT_LE(c, 1.0);
      last = c;
    }
  }
  // a rival scoring as well as the chosen pose lowers the default's confidence
  EXPECT_LT(AlignConfidence("default", 0.8, 0.8, 0.35), AlignConfidence("default", 0.8, 0.2, 0.35));
}

}  // namespace
}  // namespace graspsim
