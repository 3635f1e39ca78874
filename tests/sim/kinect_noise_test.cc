// The Kinect V2 noise model of the virtual depth sensor: axial sigma by depth and incidence angle,
// missing returns on grazing surfaces, flying pixels at depth jumps.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "base/error.h"
#include "sim/depth_sensor.h"
#include "sim/mesh.h"

namespace graspsim::sim {
namespace {

DepthSensorParams Kinect(double noise_mm) {
  DepthSensorParams p;  // a third of the Kinect V2's pixels, the same field of view
  p.width = 170;
  p.height = 141;
  p.fx = p.fy = 365.5 / 3.0;
  p.noise_mm = noise_mm;
  p.noise_model = NoiseModel::kKinectV2;
  return p;
}

Eigen::Isometry3d At(double z, double tilt_rad = 0.0) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(tilt_rad, Eigen::Vector3d::UnitY()).toRotationMatrix();
  X.translation() = Eigen::Vector3d(0, 0, z);
  return X;
}

TEST(KinectNoise, AxialSigmaGrowsWithDepthAndIncidence) {
  EXPECT_NEAR(KinectV2AxialSigmaMm(1.0, 0.0), 1.3, 1e-12);
  EXPECT_NEAR(KinectV2AxialSigmaMm(2.0, 0.0), 1.7, 1e-12);
  EXPECT_NEAR(KinectV2AxialSigmaMm(4.0, 0.0), 4.3, 1e-12);
  EXPECT_NEAR(KinectV2AxialSigmaMm(1.0, M_PI / 3), 1.7, 1e-12);  // (pi/3)^2 / (pi/6)^2 = 4
  EXPECT_GT(KinectV2AxialSigmaMm(1.0, 1.5), 10.0);
  EXPECT_EQ(NoiseModelFromString("kinect_v2", "x"), NoiseModel::kKinectV2);
  EXPECT_THROW(NoiseModelFromString("kinect", "x"), base::InputError);
}

TEST(KinectNoise, PlaneNoiseFollowsTheModelPixelByPixel) {
  Renderer r(8, 8);
  r.AddMesh(MakeBox({10, 10, 0.01}), At(1.505), {1, 1, 1});
  const DepthView exact = CaptureDepthViewLabelled(r, Eigen::Isometry3d::Identity(), Kinect(0.0), 5);
  const DepthView noisy = CaptureDepthViewLabelled(r, Eigen::Isometry3d::Identity(), Kinect(1.5), 5);
  // facing the sensor: no grazing pixel, no jump, so every pixel returns
  ASSERT_EQ(exact.cloud.size(), 170u * 141u);
  ASSERT_EQ(exact.pixels, noisy.pixels);
  double sum2 = 0.0, sigma_min = 1e9, sigma_max = 0.0;
  for (size_t i = 0; i < exact.cloud.size(); ++i) {
    const Eigen::Vector3d p = exact.cloud.points[i].cast<double>();
    EXPECT_NEAR(p.z(), 1.5, 1e-4);
    const double theta = std::acos(p.z() / p.norm());  // the plane's normal is the optical axis
    const double sigma_m = 1e-3 * KinectV2AxialSigmaMm(p.z(), theta);
    sigma_min = std::min(sigma_min, sigma_m);
    sigma_max = std::max(sigma_max, sigma_m);
    const double e = (noisy.cloud.points[i].z() - p.z()) / sigma_m;
    sum2 += e * e;
  }
  EXPECT_NEAR(std::sqrt(sum2 / exact.cloud.size()), 1.0, 0.03);
  EXPECT_NEAR(sigma_min, 1.5e-3 - 0.75e-3 + 0.675e-3, 1e-5);  // the centre: 1.425 mm at 1.5 m
  EXPECT_GT(sigma_max, 1.08 * sigma_min);  // the corners are seen at about 40 deg
}

TEST(KinectNoise, GrazingSurfacesLoseTheirReturns) {
  std::map<int, size_t> kept;
  for (int deg : {0, 50, 76, 86}) {
    Renderer r(8, 8);
    r.AddMesh(MakeBox({0.3, 0.3, 0.002}), At(1.2, deg * M_PI / 180.0), {1, 1, 1});
    DepthSensorParams gauss = Kinect(1.5);
    gauss.noise_model = NoiseModel::kGaussian;
    const size_t all = CaptureDepthView(r, Eigen::Isometry3d::Identity(), gauss, 6).size();
    const size_t left = CaptureDepthView(r, Eigen::Isometry3d::Identity(), Kinect(1.5), 6).size();
    ASSERT_GT(all, 0u) << deg;
    kept[deg] = 100 * left / all;
  }
  EXPECT_GE(kept[0], 99u);
  EXPECT_GE(kept[50], 97u);
  EXPECT_GT(kept[76], 20u);  // between 70 and 85 deg: some returns are missing
  EXPECT_LT(kept[76], 85u);
  EXPECT_LT(kept[86], 15u);  // beyond 85 deg no return (the thin rim may be left)
}

TEST(KinectNoise, DepthJumpsGiveFlyingPixelsBetweenTheSurfaces) {
  Renderer r(8, 8);
  r.AddMesh(MakeBox({0.2, 0.2, 0.05}), At(1.025), {1, 1, 1});  // front face at 1.0 m
  r.AddMesh(MakeBox({10, 10, 0.01}), At(1.505), {1, 1, 1});   // a wall at 1.5 m
  DepthSensorParams gauss = Kinect(1.5);
  gauss.noise_model = NoiseModel::kGaussian;
  auto between = [](const base::PointCloud& c) {
    size_t n = 0;
    for (const auto& p : c.points) n += p.z() > 1.02f && p.z() < 1.48f;
    return n;
  };
  const DepthView exact = CaptureDepthViewLabelled(r, Eigen::Isometry3d::Identity(), Kinect(0.0), 7);
  EXPECT_EQ(between(CaptureDepthView(r, Eigen::Isometry3d::Identity(), gauss, 7)), 0u);
  // the box's rim: its pixels with a 4-neighbour on the wall
  std::vector<float> depth(170 * 141, 0.f);
  for (size_t i = 0; i < exact.pixels.size(); ++i) depth[exact.pixels[i]] = exact.cloud.points[i].z();
  size_t rim = 0;
  for (int v = 1; v < 140; ++v)
    for (int u = 1; u < 169; ++u) {
      const float z = depth[v * 170 + u];
      if (z > 1.1f || z <= 0.f) continue;
      rim += depth[v * 170 + u + 1] > 1.4f || depth[v * 170 + u - 1] > 1.4f || depth[(v + 1) * 170 + u] > 1.4f ||
             depth[(v - 1) * 170 + u] > 1.4f;
    }
  ASSERT_GT(rim, 50u);
  const size_t flying = between(exact.cloud);
  EXPECT_GT(flying, rim / 4);  // half of the rim on average, spread between the surfaces
  EXPECT_LT(flying, rim * 3 / 4);
}

}  // namespace
}  // namespace graspsim::sim
