// Virtual depth sensor: points on visible faces only, noise, range, determinism.
#include "sim/depth_sensor.h"

#include <gtest/gtest.h>

#include <cmath>

#include "base/error.h"
#include "base/pose.h"
#include "sim/mesh.h"

namespace graspsim::sim {
namespace {

// a small sensor keeps the tests fast; same focal length per pixel as Kinect V2 / 3
DepthSensorParams SmallSensor(double noise_mm) {
  DepthSensorParams p;
  p.width = 170;
  p.height = 141;
  p.fx = p.fy = 365.5 / 3.0;
  p.noise_mm = noise_mm;
  return p;
}

Eigen::Isometry3d Translation(double x, double y, double z) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(x, y, z);
  return X;
}

TEST(DepthSensor, DefaultsAreKinectV2) {
  const DepthSensorParams p;
  EXPECT_EQ(p.width, 512);
  EXPECT_EQ(p.height, 424);
  EXPECT_DOUBLE_EQ(p.fx, 365.5);
  EXPECT_DOUBLE_EQ(p.min_range_m, 0.5);
  EXPECT_DOUBLE_EQ(p.max_range_m, 4.5);
  EXPECT_DOUBLE_EQ(p.noise_mm, 1.5);
  const Camera c = p.CameraAt(Eigen::Isometry3d::Identity());
  EXPECT_DOUBLE_EQ(c.cx, 255.5);
  EXPECT_DOUBLE_EQ(c.cy, 211.5);
}

TEST(DepthSensor, BoxViewLiesOnVisibleFacesOnly) {
  const Eigen::Vector3d size(0.2, 0.15, 0.1);
  const Eigen::Isometry3d X_SO = base::PoseFromXyzRpy({0.03, -0.02, 1.1}, {0.6, -0.5, 0.4});
  Renderer r(8, 8);
  r.AddMesh(MakeBox(size), X_SO, {1, 1, 1}, 4);
  const DepthView view = CaptureDepthViewLabelled(r, Eigen::Isometry3d::Identity(), SmallSensor(0.0), 1);
  ASSERT_GT(view.cloud.size(), 300u);
  ASSERT_EQ(view.labels.size(), view.cloud.size());
  ASSERT_EQ(view.cloud.viewpoints.size(), view.cloud.size());

  // faces: +-x, +-y, +-z of the box in O; visible when the sensor is on their outer side
  const Eigen::Vector3d h = 0.5 * size;
  const Eigen::Vector3d sensor_O = X_SO.inverse() * Eigen::Vector3d::Zero();
  int points_on[6] = {0, 0, 0, 0, 0, 0};
  bool visible[6];
  for (int f = 0; f < 6; ++f) {
    const int axis = f / 2;
    const double sign = f % 2 == 0 ? 1.0 : -1.0;
    visible[f] = sign * sensor_O[axis] > h[axis];
  }
  double worst = 0;
  for (size_t i = 0; i < view.cloud.size(); ++i) {
    EXPECT_EQ(view.labels[i], 4);
    EXPECT_EQ(view.cloud.viewpoints[i], Eigen::Vector3f::Zero());
    const Eigen::Vector3d p_O = X_SO.inverse() * view.cloud.points[i].cast<double>();
    // the face the point is on: the axis where it is nearest the surface
    int best = -1;
    double best_d = 1e9;
    for (int axis = 0; axis < 3; ++axis) {
      const double d = std::abs(std::abs(p_O[axis]) - h[axis]);
      if (d < best_d) best_d = d, best = 2 * axis + (p_O[axis] > 0 ? 0 : 1);
    }
    // and it lies within the face's rectangle
    for (int axis = 0; axis < 3; ++axis) ASSERT_LE(std::abs(p_O[axis]), h[axis] + 5e-4);
    worst = std::max(worst, best_d);
    ++points_on[best];
  }
  EXPECT_LT(worst, 5e-4);
  int visible_faces = 0;
  for (int f = 0; f < 6; ++f) {
    if (visible[f]) {
      ++visible_faces;
      EXPECT_GT(points_on[f], 20) << "face " << f;
    } else {
      EXPECT_EQ(points_on[f], 0) << "back face " << f << " received points";
    }
  }
  EXPECT_EQ(visible_faces, 3);
}

TEST(DepthSensor, NoiseIsAxialGaussianWithTheGivenSigma) {
  Renderer r(8, 8);
  r.AddMesh(MakeBox({10, 10, 0.01}), Translation(0, 0, 1.505), {1, 1, 1});
  const DepthView exact = CaptureDepthViewLabelled(r, Eigen::Isometry3d::Identity(), SmallSensor(0.0), 3);
  const DepthView noisy = CaptureDepthViewLabelled(r, Eigen::Isometry3d::Identity(), SmallSensor(2.0), 3);
  ASSERT_EQ(exact.cloud.size(), noisy.cloud.size());
  double sum = 0, sum2 = 0, ray = 0;
  for (size_t i = 0; i < exact.cloud.size(); ++i) {
    EXPECT_NEAR(exact.cloud.points[i].z(), 1.5, 1e-4);
    const double dz = noisy.cloud.points[i].z() - exact.cloud.points[i].z();
    sum += dz;
    sum2 += dz * dz;
    // along the pixel ray: the direction from the origin is unchanged
    ray = std::max(
        ray, static_cast<double>((noisy.cloud.points[i].normalized() - exact.cloud.points[i].normalized()).norm()));
  }
  const double n = static_cast<double>(exact.cloud.size());
  EXPECT_NEAR(sum / n, 0.0, 2e-4);
  EXPECT_NEAR(std::sqrt(sum2 / n), 2e-3, 1e-4);
  EXPECT_LT(ray, 1e-6);
}

TEST(DepthSensor, SameSeedSameCloudOtherSeedOther) {
  Renderer r(8, 8);
  r.AddMesh(MakeIcosphere(0.1, 3), Translation(0, 0, 1), {1, 1, 1});
  const auto a = CaptureDepthView(r, Eigen::Isometry3d::Identity(), SmallSensor(1.5), 42);
  const auto b = CaptureDepthView(r, Eigen::Isometry3d::Identity(), SmallSensor(1.5), 42);
  const auto c = CaptureDepthView(r, Eigen::Isometry3d::Identity(), SmallSensor(1.5), 43);
  ASSERT_GT(a.size(), 100u);
  EXPECT_EQ(a.points, b.points);
  EXPECT_NE(a.points, c.points);
}

TEST(DepthSensor, OutOfRangeSurfacesGiveNoPoints) {
  Renderer r(8, 8);
  r.AddMesh(MakeBox({0.1, 0.1, 0.1}), Translation(0, 0, 0.3), {1, 1, 1});
  EXPECT_TRUE(CaptureDepthView(r, Eigen::Isometry3d::Identity(), SmallSensor(0), 1).empty());
  r.Clear();
  r.AddMesh(MakeBox({1, 1, 0.1}), Translation(0, 0, 5.0), {1, 1, 1});
  EXPECT_TRUE(CaptureDepthView(r, Eigen::Isometry3d::Identity(), SmallSensor(0), 1).empty());
  // a close object occludes what is behind it even though it gives no points
  r.AddMesh(MakeBox({2, 2, 0.01}), Translation(0, 0, 0.3), {1, 1, 1});
  r.AddMesh(MakeBox({0.5, 0.5, 0.1}), Translation(0, 0, 1.0), {1, 1, 1});
  EXPECT_TRUE(CaptureDepthView(r, Eigen::Isometry3d::Identity(), SmallSensor(0), 1).empty());
}

TEST(DepthSensor, SensorPoseMovesTheView) {
  // the same relative pose seen from a moved sensor gives the same points in S
  Renderer r(8, 8);
  const Eigen::Isometry3d X_SO = base::PoseFromXyzRpy({0.0, 0.05, 1.0}, {0.3, 0.2, 0.1});
  const Eigen::Isometry3d X_WS = base::PoseFromXyzRpy({1.0, -2.0, 0.5}, {-1.2, 0.4, 2.0});
  r.AddMesh(MakeBox({0.2, 0.1, 0.1}), X_SO, {1, 1, 1});
  const auto a = CaptureDepthView(r, Eigen::Isometry3d::Identity(), SmallSensor(0), 1);
  r.Clear();
  r.AddMesh(MakeBox({0.2, 0.1, 0.1}), X_WS * X_SO, {1, 1, 1});
  const auto b = CaptureDepthView(r, X_WS, SmallSensor(0), 1);
  ASSERT_GT(a.size(), 100u);
  // rasterisation of the moved scene may differ by a pixel at silhouettes
  EXPECT_NEAR(static_cast<double>(a.size()), static_cast<double>(b.size()), 0.02 * a.size());
  Eigen::Vector3f ca = Eigen::Vector3f::Zero(), cb = Eigen::Vector3f::Zero();
  for (const auto& p : a.points) ca += p;
  for (const auto& p : b.points) cb += p;
  EXPECT_LT((ca / a.size() - cb / b.size()).norm(), 1e-3);
}

TEST(DepthSensor, BadParamsThrow) {
  Renderer r(8, 8);
  DepthSensorParams p = SmallSensor(0);
  p.width = 0;
  EXPECT_THROW(CaptureDepthView(r, Eigen::Isometry3d::Identity(), p, 1), base::InputError);
  p = SmallSensor(-1);
  EXPECT_THROW(CaptureDepthView(r, Eigen::Isometry3d::Identity(), p, 1), base::InputError);
  p = SmallSensor(0);
  p.max_range_m = 0.4;
  EXPECT_THROW(CaptureDepthView(r, Eigen::Isometry3d::Identity(), p, 1), base::InputError);
}

}  // namespace
}  // namespace graspsim::sim
