#include "planner/organized_normals.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "base/error.h"
#include "base/pose.h"
#include "planner/align_synth.h"
#include "planner/normals.h"
#include "sim/depth_sensor.h"
#include "sim/mesh.h"
#include "sim/render.h"

namespace graspsim {
namespace {

constexpr double kDeg = M_PI / 180.0;

struct SyntheticView {
  base::PointCloud cloud;                     // organized, frame S
  std::vector<Eigen::Vector3f> true_normals;  // per pixel, outward, NaN where no return
};

SyntheticView Render(const sim::TriangleMesh& mesh, const Eigen::Isometry3d& X_SO, double noise_m, uint64_t seed) {
  SyntheticView v;
  SyntheticCamera cam;
  cam.noise_sigma_m = noise_m;
  std::mt19937_64 rng(seed);
  v.cloud = RenderSyntheticOrganizedView(mesh.vertices, mesh.triangles, X_SO, cam, rng, &v.true_normals);
  return v;
}

double AngleDeg(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  return std::acos(std::clamp(static_cast<double>(a.normalized().dot(b.normalized())), -1.0, 1.0)) / kDeg;
}

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())))];
}

// pixels away from depth edges: every pixel within `margin` (Chebyshev) has a return and
// a true normal within 30 deg of this one's (no silhouette, no crease of the mesh nearby)
std::vector<size_t> Interior(const SyntheticView& v, int margin) {
  std::vector<size_t> out;
  const int w = static_cast<int>(v.cloud.width), h = static_cast<int>(v.cloud.height);
  for (int y = margin; y < h - margin; ++y)
    for (int x = margin; x < w - margin; ++x) {
      const size_t i = static_cast<size_t>(y) * w + x;
      if (!v.cloud.points[i].allFinite()) continue;
      bool ok = true;
      for (int dy = -margin; dy <= margin && ok; ++dy)
        for (int dx = -margin; dx <= margin && ok; ++dx) {
          const size_t j = static_cast<size_t>(y + dy) * w + (x + dx);
          ok = v.cloud.points[j].allFinite() && v.true_normals[j].dot(v.true_normals[i]) > std::cos(30 * kDeg);
        }
      if (ok) out.push_back(i);
    }
  return out;
}

struct Agreement {
  double median_deg = NAN, p95_deg = NAN;
  size_t compared = 0;
};

// angles between two normal fields at `pixels` where both are defined
Agreement Compare(const std::vector<Eigen::Vector3f>& a, const std::vector<Eigen::Vector3f>& b,
                  const std::vector<size_t>& pixels) {
  std::vector<double> angles;
  for (size_t i : pixels)
    if (a[i].allFinite() && b[i].allFinite()) angles.push_back(AngleDeg(a[i], b[i]));
  return {Percentile(angles, 0.5), Percentile(angles, 0.95), angles.size()};
}

struct Shape {
  const char* name;
  sim::TriangleMesh mesh;
  Eigen::Isometry3d X_SO;
};

std::vector<Shape> Shapes() {
  return {
      {"box", sim::MakeBox({0.2, 0.15, 0.12}),
       base::PoseFromXyzRpy({0.02, -0.01, 0.8}, {30 * kDeg, 25 * kDeg, 40 * kDeg})},
      {"sphere", sim::MakeIcosphere(0.06, 4), base::PoseFromXyzRpy({-0.03, 0.02, 0.8}, {0, 0, 0})},
      {"cylinder", sim::MakeCylinder(0.04, 0.16, 64),
       base::PoseFromXyzRpy({0.0, 0.0, 0.85}, {70 * kDeg, 0, 20 * kDeg})},
  };
}

// at 0.5 mm noise (at the sensors' 1.5 mm both methods are 4-5 deg from the truth in median, and
// 4.6 deg from each other: the noise of two different fits, not a difference of method)
TEST(OrganizedNormals, EqualTheRadiusMethodAndTheTrueNormalsAwayFromEdges) {
  for (const Shape& s : Shapes()) {
    SCOPED_TRACE(s.name);
    const SyntheticView v = Render(s.mesh, s.X_SO, 0.0005, 7);
    ASSERT_TRUE(base::IsOrganized(v.cloud));
    size_t returns = 0;
    for (const auto& p : v.cloud.points) returns += p.allFinite();
    ASSERT_GT(returns, 1500u);

    base::PointCloud organized = v.cloud;
    NormalParams np;  // kTowardsViewpoint, no per-point viewpoints: integral images
    const double radius = EstimateNormals(organized, np);
    base::PointCloud direct = v.cloud;
    EXPECT_EQ(EstimateNormalsOrganized(direct, OrganizedNormalParams{}), radius);
    // EstimateNormals delegated: bit for bit the same normals (NaN included)
    ASSERT_EQ(direct.normals.size(), organized.normals.size());
    EXPECT_EQ(
        std::memcmp(direct.normals.data(), organized.normals.data(), direct.normals.size() * sizeof(Eigen::Vector3f)),
        0);

    base::PointCloud by_radius = v.cloud;
    np.use_integral_image = false;
    const double r_radius = EstimateNormals(by_radius, np);
    // the same neighbourhood: 3 pixel pitches against 3 mean nearest-neighbour spacings
    EXPECT_NEAR(radius, r_radius, 0.5 * r_radius);

    const std::vector<size_t> interior = Interior(v, 4);
    ASSERT_GT(interior.size(), returns / 4);
    const Agreement methods = Compare(organized.normals, by_radius.normals, interior);
    const Agreement vs_true_organized = Compare(organized.normals, v.true_normals, interior);
    const Agreement vs_true_radius = Compare(by_radius.normals, v.true_normals, interior);
    std::printf(
        "%-8s %zu returns, %zu interior; radius %.4f / %.4f m; organized vs radius: median %.2f p95 %.2f deg; "
        "vs true: organized %.2f / %.2f, radius %.2f / %.2f deg\n",
        s.name, returns, interior.size(), radius, r_radius, methods.median_deg, methods.p95_deg,
        vs_true_organized.median_deg, vs_true_organized.p95_deg, vs_true_radius.median_deg, vs_true_radius.p95_deg);
    EXPECT_GT(methods.compared, interior.size() * 99 / 100);
    EXPECT_LT(methods.median_deg, 3.0);
    EXPECT_LT(methods.p95_deg, 10.0);
    EXPECT_LT(vs_true_organized.median_deg, 3.0);
    EXPECT_LT(vs_true_organized.p95_deg, 6.0);
    EXPECT_LT(vs_true_radius.median_deg, 3.0);
    EXPECT_LT(vs_true_radius.p95_deg, 6.0);

    // every normal is unit, faces the sensor, and sits on a return
    size_t with_normal = 0;
    for (size_t i = 0; i < organized.size(); ++i) {
      const Eigen::Vector3f& n = organized.normals[i];
      if (!organized.points[i].allFinite()) {
        ASSERT_FALSE(n.allFinite()) << i;
        continue;
      }
      if (!n.allFinite()) continue;
      ++with_normal;
      ASSERT_NEAR(n.norm(), 1.0f, 1e-4f);
      ASSERT_GT(n.dot(organized.sensor_origin - organized.points[i]), 0.f) << i;
      if (by_radius.normals[i].allFinite()) {
        ASSERT_GT(by_radius.normals[i].dot(organized.sensor_origin - organized.points[i]), 0.f) << i;
      }
    }
    // only a rim of 1-2 pixels along the silhouette and creases loses its normal
    EXPECT_GT(with_normal, returns * 75 / 100);
  }
}

TEST(OrganizedNormals, AnyFrameGivesTheRotatedNormalsTowardsTheSensor) {
  const Shape s = Shapes()[0];
  const SyntheticView v = Render(s.mesh, s.X_SO, 0.001, 3);
  base::PointCloud in_S = v.cloud;
  EstimateNormalsOrganized(in_S, OrganizedNormalParams{});
  // the view in a world frame W where the sensor is elsewhere and z is up
  const Eigen::Isometry3d X_WS = base::PoseFromXyzRpy({0.5, -0.8, 1.1}, {-90 * kDeg, 0, 30 * kDeg});
  base::PointCloud in_W = base::TransformCloud(v.cloud, X_WS.matrix());
  ASSERT_TRUE(base::IsOrganized(in_W));
  EstimateNormalsOrganized(in_W, OrganizedNormalParams{});
  size_t both = 0, only_one = 0;
  std::vector<double> angles;
  for (size_t i = 0; i < in_S.size(); ++i) {
    const bool a = in_S.normals[i].allFinite(), b = in_W.normals[i].allFinite();
    if (a != b) ++only_one;
    if (!a || !b) continue;
    ++both;
    const Eigen::Vector3f n_W = (X_WS.linear() * in_S.normals[i].cast<double>()).cast<float>();
    angles.push_back(AngleDeg(n_W, in_W.normals[i]));
    ASSERT_GT(in_W.normals[i].dot(in_W.sensor_origin - in_W.points[i]), 0.f);
  }
  ASSERT_GT(both, 1000u);
  std::printf("in S and in W: %zu with normals in both, %zu in one only; angle median %.3f p99 %.3f max %.3f deg\n",
              both, only_one, Percentile(angles, 0.5), Percentile(angles, 0.99), Percentile(angles, 1.0));
  EXPECT_LT(only_one, both / 100);
  EXPECT_LT(Percentile(angles, 0.5), 0.05);
  EXPECT_LT(Percentile(angles, 0.99), 1.0);
}

TEST(OrganizedNormals, RefusesAListAndEstimateNormalsKeepsTheRadiusMethodForIt) {
  base::PointCloud list;
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 20; ++j) list.points.emplace_back(0.005f * i, 0.005f * j, 1.0f);
  try {
    EstimateNormalsOrganized(list, OrganizedNormalParams{});
    ADD_FAILURE() << "accepted";
  } catch (const base::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("organized"), std::string::npos) << e.what();
  }
  // the same points as a 20 x 20 image: integral images; with per-point viewpoints or
  // away from the centroid: the radius method, as for a list
  base::PointCloud image = list;
  image.width = image.height = 20;
  base::PointCloud by_radius = list;
  NormalParams np;
  EstimateNormals(by_radius, np);
  base::PointCloud with_viewpoints = image;
  with_viewpoints.viewpoints.assign(image.size(), Eigen::Vector3f::Zero());
  EstimateNormals(with_viewpoints, np);
  for (size_t i = 0; i < image.size(); ++i) {
    ASSERT_TRUE(with_viewpoints.normals[i].allFinite());
    EXPECT_EQ(with_viewpoints.normals[i], by_radius.normals[i]);
  }
  base::PointCloud organized = image;
  EstimateNormals(organized, np);
  size_t finite = 0;
  for (const auto& n : organized.normals)
    if (n.allFinite()) {
      ++finite;
      EXPECT_LT(n.z(), -0.999f);
    }
  EXPECT_GT(finite, 300u);
  // a view without two adjacent returns: no normals, no error
  base::PointCloud sparse;
  sparse.width = sparse.height = 4;
  sparse.points.assign(16, Eigen::Vector3f::Constant(NAN));
  sparse.points[0] = Eigen::Vector3f(0, 0, 1);
  sparse.points[10] = Eigen::Vector3f(0.01f, 0.01f, 1);
  EXPECT_EQ(EstimateNormalsOrganized(sparse, OrganizedNormalParams{}), 0.0);
  ASSERT_EQ(sparse.normals.size(), 16u);
  for (const auto& n : sparse.normals) EXPECT_FALSE(n.allFinite());
}

TEST(OrganizedNormals, TheAverageGradientMethodAgreesOnAPlane) {
  // a plane tilted 30 deg, 1 m in front of the sensor
  const sim::TriangleMesh plane = sim::MakeBox({0.4, 0.4, 0.01});
  const SyntheticView v = Render(plane, base::PoseFromXyzRpy({0, 0, 1.0}, {30 * kDeg, 0, 0}), 0.0005, 5);
  for (OrganizedNormalMethod m :
       {OrganizedNormalMethod::kCovarianceMatrix, OrganizedNormalMethod::kAverage3dGradient}) {
    base::PointCloud c = v.cloud;
    OrganizedNormalParams p;
    p.method = m;
    p.radius_m = 0.01;
    EstimateNormalsOrganized(c, p);
    const Agreement a = Compare(c.normals, v.true_normals, Interior(v, 6));
    EXPECT_GT(a.compared, 10000u);
    EXPECT_LT(a.median_deg, 2.0);
    EXPECT_LT(a.p95_deg, 5.0);
  }
}

TEST(OrganizedNormals, ASensorsWholeFrameIsOrganized) {
  // the depth sensor's view and its whole frame (sim::OrganizedCloud)
  sim::Renderer renderer(128, 96);
  renderer.AddMesh(sim::MakeBox({0.2, 0.2, 0.2}), base::PoseFromXyzRpy({0, 0, 1.0}, {20 * kDeg, 30 * kDeg, 0}),
                   Eigen::Vector3f(0.7f, 0.7f, 0.7f), 0);
  sim::DepthSensorParams dp;
  dp.width = 128;
  dp.height = 96;
  dp.fx = dp.fy = 90.0;
  const sim::DepthView view = sim::CaptureDepthViewLabelled(renderer, Eigen::Isometry3d::Identity(), dp, 1);
  EXPECT_EQ(view.width, 128);
  EXPECT_EQ(view.height, 96);
  const base::PointCloud frame = sim::OrganizedCloud(view);
  ASSERT_TRUE(base::IsOrganized(frame));
  EXPECT_EQ(frame.width, 128u);
  EXPECT_EQ(frame.height, 96u);
  size_t finite = 0;
  for (const auto& p : frame.points) finite += p.allFinite();
  ASSERT_GT(view.cloud.size(), 500u);
  EXPECT_EQ(finite, view.cloud.size());
  for (size_t i = 0; i < view.cloud.size(); ++i)
    EXPECT_EQ(frame.points[static_cast<size_t>(view.pixels[i])], view.cloud.points[i]);
  // pixel (u, v) back-projects onto its own ray
  for (size_t i = 0; i < view.cloud.size(); i += 37) {
    const int u = view.pixels[i] % 128, vv = view.pixels[i] / 128;
    const Eigen::Vector3f& p = view.cloud.points[i];
    EXPECT_NEAR(p.x() / p.z(), (u - 63.5) / 90.0, 1e-5);
    EXPECT_NEAR(p.y() / p.z(), (vv - 47.5) / 90.0, 1e-5);
  }
}

}  // namespace
}  // namespace graspsim
