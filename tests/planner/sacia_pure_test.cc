// `--method sac-ia` is the paper's method and nothing else (issue 17): PCL's
// SampleConsensusInitialAlignment with the paper's parameters, then one PCL
// IterativeClosestPoint; one hypothesis, no turned variants, no ambiguity.
//
// Eigen's float Umeyama inside PCL's templates trips a spurious
// -Warray-bounds in GCC 12 (as in planner/align_sacia.cc); the warning is
// placed in Eigen's headers, which come before PCL's, hence here.
#pragma GCC diagnostic ignored "-Warray-bounds"
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <nlohmann/json.hpp>

#include "base/seed.h"
#include "planner/align.h"
#include "planner/features.h"
#include "planner/metrics.h"
#include "tests/planner/align_test.h"

// The direct PCL reference: PCL's headers and libraries are linked to this
// test alone (tests/CMakeLists.txt: graspsim_pcl).
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/ia_ransac.h>
#include <pcl/registration/icp.h>

namespace graspsim {
namespace {

using testing::AsymmetricPart;
using testing::MakeCase;
using testing::RotDeg;
using testing::TestPose;
using testing::TransM;

AlignParams SacIa(uint64_t seed) {
  AlignParams p;
  p.method = "sac-ia";
  p.seed = seed;
  return p;
}

TEST(SacIaPure, OneHypothesisOneRefinementNeverAmbiguous) {
  // a symmetric part: the default flags it ambiguous; the paper's method has
  // nothing to compare its one pose with
  const auto c = MakeCase(sim::MakeCylinder(0.035, 0.14, 48), TestPose(), 12);
  const AlignResult r = AlignModelToView(c.model_M, c.view_S, SacIa(5));
  EXPECT_EQ(r.method, "sac-ia");
  EXPECT_EQ(r.hypotheses_refined, 1);
  EXPECT_EQ(r.runner_up_score, 0.0);
  EXPECT_FALSE(r.ambiguous);
  // the score is the project's, so converged means what it means for the default
  EXPECT_EQ(r.converged, r.fitness >= AlignParams{}.min_fitness && r.score > 0.0) << r.message;
  EXPECT_NEAR(r.score, r.fitness - r.seen_through, 1e-12);
  EXPECT_TRUE(base::IsRigid(r.X_SM));
  EXPECT_TRUE(base::IsRigid(r.X_SM_coarse));
}

TEST(SacIaPure, SameSeedSameResultForAnyThreadCount) {
  const auto c = MakeCase(AsymmetricPart(), TestPose(), 22, 0.0005);
  AlignParams p = SacIa(9);
  const AlignResult a = AlignModelToView(c.model_M, c.view_S, p);
  p.threads = 2;
  const AlignResult b = AlignModelToView(c.model_M, c.view_S, p);
  EXPECT_EQ(a.X_SM_coarse.matrix(), b.X_SM_coarse.matrix());
  EXPECT_EQ(a.X_SM.matrix(), b.X_SM.matrix());
  EXPECT_EQ(a.score, b.score);
}

TEST(SacIaPure, RecoversAKnownPoseOnAnEasyCase) {
  // low noise, an asymmetric part seen from a side that shows its post and tab
  const auto c = MakeCase(AsymmetricPart(), TestPose(), 22, 0.0005);
  const AlignResult r = AlignModelToView(c.model_M, c.view_S, SacIa(1));
  EXPECT_TRUE(r.converged) << r.message;
  EXPECT_LT(RotDeg(r.X_SM, c.X_SM), 2.0) << r.message;
  EXPECT_LT(TransM(r.X_SM, c.X_SM), 0.003) << r.message;
  // the coarse pose is near, and the one ICP brings it closer
  EXPECT_LT(RotDeg(r.X_SM_coarse, c.X_SM), 15.0);
  EXPECT_LT(TransM(r.X_SM_coarse, c.X_SM), 0.02);
  EXPECT_LE(AddS(c.model_M, r.X_SM, c.X_SM), AddS(c.model_M, r.X_SM_coarse, c.X_SM) + 1e-4);
}

TEST(SacIaPure, CoarseTransformInTheJsonForBothMethods) {
  const auto c = MakeCase(AsymmetricPart(), TestPose(), 22, 0.0005);
  for (const char* method : {"default", "sac-ia"}) {
    AlignParams p;
    p.method = method;
    const AlignResult r = AlignModelToView(c.model_M, c.view_S, p);
    const nlohmann::json j = AlignResultToJson(r);
    ASSERT_TRUE(j.contains("coarse_transform")) << method;
    for (int i = 0; i < 4; ++i)
      for (int k = 0; k < 4; ++k) {
        EXPECT_EQ(j["coarse_transform"][i][k].get<double>(), r.X_SM_coarse.matrix()(i, k)) << method;
        EXPECT_EQ(j["transform"][i][k].get<double>(), r.X_SM.matrix()(i, k)) << method;
      }
    // the refinement moved the coarse pose, but not far on an easy case (a
    // three-point RANSAC pose can be a few tens of degrees off: the default's
    // screening refines several and keeps the best after ICP), to the truth
    EXPECT_NE(r.X_SM_coarse.matrix(), r.X_SM.matrix()) << method;
    EXPECT_LT(RotDeg(r.X_SM_coarse, r.X_SM), 30.0) << method;
    EXPECT_LT(RotDeg(r.X_SM, c.X_SM), 2.0) << method;
    EXPECT_LT(TransM(r.X_SM, c.X_SM), 0.003) << method;
  }
}

pcl::PointCloud<pcl::PointXYZ>::Ptr Xyz(const base::PointCloud& c) {
  auto out = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  for (const auto& p : c.points) out->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  return out;
}
pcl::PointCloud<pcl::FPFHSignature33>::Ptr Fpfhs(const std::vector<Fpfh>& f) {
  auto out = std::make_shared<pcl::PointCloud<pcl::FPFHSignature33>>();
  out->resize(f.size());
  for (size_t i = 0; i < f.size(); ++i) std::copy(f[i].begin(), f[i].end(), (*out)[i].histogram);
  return out;
}
// X_SM of PCL's float X_MS, plainly inverted
Eigen::Isometry3d InverseOf(const Eigen::Matrix4f& X_MS) { return Eigen::Isometry3d(X_MS.cast<double>()).inverse(); }
// ... and with its rotation re-orthonormalised, as documented for the result
// (PCL's ICP composes its steps in float: its rotation drifts by a few 1e-6
// from orthonormal over 30 iterations)
Eigen::Isometry3d RigidInverseOf(const Eigen::Matrix4f& X_MS) {
  Eigen::Isometry3d X = InverseOf(X_MS);
  X.linear() = Eigen::Quaterniond(X.linear()).normalized().toRotationMatrix();
  return X;
}
double MaxAbsDiff(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff();
}

// The reference: the same features, then PCL's classes run here directly with
// the paper's numbers written out, and rand() seeded as documented.
TEST(SacIaPure, EqualsPclSampleConsensusInitialAlignmentRunDirectly) {
  for (const uint64_t view_seed : {22, 23}) {
    const auto c = MakeCase(AsymmetricPart(), TestPose(), view_seed);
    const AlignParams p = SacIa(3 + view_seed);
    const AlignResult r = AlignModelToView(c.model_M, c.view_S, p);
    ASSERT_EQ(r.hypotheses_refined, 1);
    EXPECT_FALSE(r.ambiguous);
    EXPECT_EQ(r.runner_up_score, 0.0);

    // the paper's parameters are the defaults
    EXPECT_EQ(p.sacia_iterations, 500);
    EXPECT_EQ(p.sacia_samples, 3);
    EXPECT_EQ(p.sacia_k_correspondences, 5);
    EXPECT_EQ(p.sacia_min_sample_factor, 4.0);
    EXPECT_EQ(p.sacia_max_correspondence_factor, 2.0);

    // the same features at the resolution the alignment chose
    FeatureParams fp;
    fp.voxel_m = r.voxel_m;
    fp.normal_radius_factor = p.normal_radius_factor;
    fp.feature_radius_factor = p.feature_radius_factor;
    const FeatureCloud model = ComputeFeatures(c.model_M, FeatureRole::kModel, fp);
    const FeatureCloud view = ComputeFeatures(c.view_S, FeatureRole::kView, fp);
    ASSERT_EQ(model.cloud.size(), r.model_points);
    ASSERT_EQ(view.cloud.size(), r.view_points);
    const auto view_pcl = Xyz(view.cloud), model_pcl = Xyz(model.cloud);

    // SAC-IA: view samples matched into the model, as the paper
    pcl::SampleConsensusInitialAlignment<pcl::PointXYZ, pcl::PointXYZ, pcl::FPFHSignature33> sac;
    sac.setInputSource(view_pcl);
    sac.setSourceFeatures(Fpfhs(view.fpfh));
    sac.setInputTarget(model_pcl);
    sac.setTargetFeatures(Fpfhs(model.fpfh));
    sac.setMinSampleDistance(static_cast<float>(4.0 * r.voxel_m));
    sac.setMaxCorrespondenceDistance((2.0 * r.voxel_m) * (2.0 * r.voxel_m));  // compared with squared distances
    sac.setMaximumIterations(500);
    sac.setNumberOfSamples(3);
    sac.setCorrespondenceRandomness(5);
    pcl::PointCloud<pcl::PointXYZ> out;
    std::srand(static_cast<unsigned>(base::StageSeed(p.seed, base::Stream::kAlign, 1)));
    sac.align(out);
    const Eigen::Matrix4f X_MS_coarse = sac.getFinalTransformation();
    EXPECT_LT(MaxAbsDiff(r.X_SM_coarse, InverseOf(X_MS_coarse)), 1e-6) << "view seed " << view_seed << "\nours:\n"
                                                                       << r.X_SM_coarse.matrix() << "\nPCL:\n"
                                                                       << InverseOf(X_MS_coarse).matrix();
    EXPECT_LT(MaxAbsDiff(r.X_SM_coarse, RigidInverseOf(X_MS_coarse)), 1e-9);
    // a real pose, not identity (SAC-IA found samples)
    EXPECT_GT(MaxAbsDiff(r.X_SM_coarse, Eigen::Isometry3d::Identity()), 0.1);

    // one ICP from there, with the documented parameters
    pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
    icp.setInputSource(view_pcl);
    icp.setInputTarget(model_pcl);
    icp.setMaxCorrespondenceDistance(p.sacia_icp_max_correspondence_factor * r.voxel_m);
    icp.setMaximumIterations(p.icp_iterations);
    icp.setTransformationEpsilon(p.sacia_icp_transformation_epsilon);
    icp.setEuclideanFitnessEpsilon(p.sacia_icp_fitness_epsilon);
    icp.align(out, X_MS_coarse);
    EXPECT_LT(MaxAbsDiff(r.X_SM, RigidInverseOf(icp.getFinalTransformation())), 1e-9)
        << "view seed " << view_seed << "\nours:\n"
        << r.X_SM.matrix() << "\nPCL:\n"
        << RigidInverseOf(icp.getFinalTransformation()).matrix();
    // the re-orthonormalisation is all that differs from PCL's raw matrix
    EXPECT_LT(MaxAbsDiff(r.X_SM, InverseOf(icp.getFinalTransformation())), 1e-5);
    EXPECT_GT(MaxAbsDiff(r.X_SM, r.X_SM_coarse), 1e-6);  // the ICP did something
  }
}

}  // namespace
}  // namespace graspsim
