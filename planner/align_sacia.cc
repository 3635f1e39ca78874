// The paper's method (SAC-IA, then one ICP), apart from align.cc: PCL's
// registration templates are heavy, and Eigen's float Umeyama inside them
// trips a spurious -Warray-bounds in GCC 12.
#pragma GCC diagnostic ignored "-Warray-bounds"
#include <pcl/registration/ia_ransac.h>
#include <pcl/registration/icp.h>
#include <pcl/registration/sample_consensus_prerejective.h>

#include <cstdlib>

#include "base/seed.h"
#include "planner/align_internal.h"
#include "planner/pcl_bridge.h"

namespace graspsim::internal {

namespace {
pcl::PointCloud<pcl::FPFHSignature33>::Ptr ToPclFpfh(const std::vector<Fpfh>& f) {
  auto c = std::make_shared<pcl::PointCloud<pcl::FPFHSignature33>>();
  c->resize(f.size());
  for (size_t i = 0; i < f.size(); ++i) std::copy(f[i].begin(), f[i].end(), (*c)[i].histogram);
  return c;
}
}  // namespace

Eigen::Matrix4f SacIaCoarse(const FeatureCloud& model_M, const FeatureCloud& view_S, double voxel_m,
                            const AlignParams& params, std::string& note) {
  QuietPcl();
  // a fresh object per call: PCL halves min_sample_distance_ in place
  pcl::SampleConsensusInitialAlignment<pcl::PointXYZ, pcl::PointXYZ, pcl::FPFHSignature33> sac;
  sac.setInputSource(ToPclXyz(view_S.cloud));
  sac.setSourceFeatures(ToPclFpfh(view_S.fpfh));
  sac.setInputTarget(ToPclXyz(model_M.cloud));
  sac.setTargetFeatures(ToPclFpfh(model_M.fpfh));
  const double min_sample = params.sacia_min_sample_factor * voxel_m;
  sac.setMinSampleDistance(static_cast<float>(min_sample));
  // PCL compares this with squared distances: pass the square of the metres meant
  const double max_corr = params.sacia_max_correspondence_factor * voxel_m;
  sac.setMaxCorrespondenceDistance(max_corr * max_corr);
  sac.setMaximumIterations(params.sacia_iterations);
  sac.setNumberOfSamples(params.sacia_samples);
  sac.setCorrespondenceRandomness(params.sacia_k_correspondences);
  pcl::PointCloud<pcl::PointXYZ> aligned;
  // PCL draws with rand(): seed it right before, for a reproducible baseline
  std::srand(static_cast<unsigned>(base::StageSeed(params.seed, base::Stream::kAlign, 1)));
  sac.align(aligned);
  // hasConverged() is true after one iteration: the caller judges the pose itself
  if (sac.getMinSampleDistance() < 0.99 * min_sample)
    note = "sac-ia halved its minimum sample distance to " + std::to_string(sac.getMinSampleDistance()) + " m";
  return sac.getFinalTransformation();
}

Eigen::Matrix4f PrerejectiveCoarse(const FeatureCloud& model_M, const FeatureCloud& view_S, double voxel_m,
                                   const AlignParams& params) {
  QuietPcl();
  // PCL's "robust pose estimation of rigid objects" tutorial settings, in voxels
  pcl::SampleConsensusPrerejective<pcl::PointXYZ, pcl::PointXYZ, pcl::FPFHSignature33> pr;
  pr.setInputSource(ToPclXyz(view_S.cloud));
  pr.setSourceFeatures(ToPclFpfh(view_S.fpfh));
  pr.setInputTarget(ToPclXyz(model_M.cloud));
  pr.setTargetFeatures(ToPclFpfh(model_M.fpfh));
  pr.setMaximumIterations(params.prerejective_iterations);
  pr.setNumberOfSamples(3);
  pr.setCorrespondenceRandomness(5);
  pr.setSimilarityThreshold(static_cast<float>(params.edge_similarity));
  pr.setMaxCorrespondenceDistance(static_cast<float>(params.inlier_factor * voxel_m));
  pr.setInlierFraction(0.25f);
  pcl::PointCloud<pcl::PointXYZ> aligned;
  std::srand(static_cast<unsigned>(base::StageSeed(params.seed, base::Stream::kAlign, 2)));
  pr.align(aligned);
  return pr.getFinalTransformation();
}

Eigen::Matrix4f SacIaIcp(const FeatureCloud& model_M, const FeatureCloud& view_S, double voxel_m,
                         const AlignParams& params, const Eigen::Matrix4f& X_MS_guess) {
  QuietPcl();
  if (params.icp_iterations == 0) return X_MS_guess;
  pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
  icp.setInputSource(ToPclXyz(view_S.cloud));
  icp.setInputTarget(ToPclXyz(model_M.cloud));
  // metres (ICP squares it itself, unlike SAC-IA)
  icp.setMaxCorrespondenceDistance(params.sacia_icp_max_correspondence_factor * voxel_m);
  icp.setMaximumIterations(params.icp_iterations);
  // stop when a step moves less than sqrt(epsilon) m and turns by less than
  // acos(1 - epsilon), or when the MSE changes by less than this fraction
  icp.setTransformationEpsilon(params.sacia_icp_transformation_epsilon);
  icp.setEuclideanFitnessEpsilon(params.sacia_icp_fitness_epsilon);
  pcl::PointCloud<pcl::PointXYZ> aligned;
  icp.align(aligned, X_MS_guess);
  return icp.getFinalTransformation();
}

Eigen::Isometry3d RigidInverse(const Eigen::Matrix4f& X_MS) {
  Eigen::Isometry3d X_SM = Eigen::Isometry3d(X_MS.cast<double>()).inverse();
  X_SM.linear() = Eigen::Quaterniond(X_SM.linear()).normalized().toRotationMatrix();
  return X_SM;
}

}  // namespace graspsim::internal
