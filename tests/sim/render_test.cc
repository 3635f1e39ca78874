// Off-screen renderer: exact depth, exact projection, colours, labels, PNG I/O.
#include "sim/render.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "base/error.h"
#include "base/pose.h"
#include "sim/mesh.h"

namespace graspsim::sim {
namespace {

constexpr int kW = 160;
constexpr int kH = 120;

Camera SmallCamera(const Eigen::Isometry3d& X_WC) {
  Camera c = MakeCamera(X_WC, kW, kH, 50.0);
  c.near_m = 0.1;
  c.far_m = 6.0;
  return c;
}

Eigen::Isometry3d Translation(double x, double y, double z) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(x, y, z);
  return X;
}

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("graspsim_render_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

TEST(Renderer, FrontoParallelPlaneDepthIsExact) {
  Renderer r(kW, kH);
  const Camera cam = SmallCamera(Eigen::Isometry3d::Identity());
  for (double d : {0.5, 1.0, 2.3, 4.5}) {
    r.Clear();
    // thin slab whose front face is the plane z = d
    r.AddMesh(MakeBox({20, 20, 0.01}), Translation(0, 0, d + 0.005), {1, 1, 1});
    const std::vector<float> depth = r.RenderDepth(cam);
    ASSERT_EQ(depth.size(), static_cast<size_t>(kW * kH));
    double worst = 0;
    for (float z : depth) {
      ASSERT_TRUE(std::isfinite(z));
      worst = std::max(worst, std::abs(z - d));
    }
    EXPECT_LT(worst, 1e-4) << "plane at " << d << " m";
  }
}

TEST(Renderer, TiltedPlaneBackProjectsOntoThePlane) {
  // pixel-centre exactness: a half-pixel error would move points off a tilted plane by millimetres
  Renderer r(kW, kH);
  const Camera cam = SmallCamera(Eigen::Isometry3d::Identity());
  const Eigen::Isometry3d X_WP = base::PoseFromXyzRpy({0.05, -0.02, 1.2}, {0.5, -0.6, 0.3});
  r.AddMesh(MakeBox({10, 10, 0.01}), X_WP * Translation(0, 0, 0.005), {1, 1, 1});
  const std::vector<float> depth = r.RenderDepth(cam);
  const Eigen::Vector3d n_W = X_WP.linear().col(2);
  const Eigen::Vector3d c_W = X_WP.translation();
  double worst = 0;
  size_t hits = 0;
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      const double z = depth[v * kW + u];
      if (!std::isfinite(z)) continue;
      ++hits;
      const Eigen::Vector3d p(z * (u - cam.cx) / cam.fx, z * (v - cam.cy) / cam.fy, z);
      worst = std::max(worst, std::abs(n_W.dot(p - c_W)));
    }
  EXPECT_GT(hits, static_cast<size_t>(kW * kH / 2));
  EXPECT_LT(worst, 1e-4);
}

TEST(Renderer, RedSphereLandsOnItsProjectedPixel) {
  Renderer r(64, 48);  // the renderer adapts to the camera's size
  const Eigen::Vector3d center_W(0.3, -0.2, 0.9);
  r.AddSphere(center_W, 0.04, {1, 0, 0});
  const Camera cam = SmallCamera(LookAt({1.5, 0.8, 1.4}, {0.2, -0.1, 0.8}));
  const Image img = r.RenderColor(cam);
  ASSERT_EQ(img.width, kW);
  ASSERT_EQ(img.height, kH);
  ASSERT_EQ(img.rgb.size(), static_cast<size_t>(3 * kW * kH));
  const Eigen::Vector2d uv = ProjectToPixel(cam, center_W);
  const int u = static_cast<int>(std::lround(uv.x())), v = static_cast<int>(std::lround(uv.y()));
  ASSERT_TRUE(u > 0 && u < kW && v > 0 && v < kH);
  const uint8_t* px = img.at(u, v);
  EXPECT_GT(px[0], 180);
  EXPECT_LT(px[1], 40);
  EXPECT_LT(px[2], 40);
  // the sphere is small: the corners show the white background
  const uint8_t* corner = img.at(0, 0);
  EXPECT_EQ(corner[0], 255);
  EXPECT_EQ(corner[1], 255);
  EXPECT_EQ(corner[2], 255);
  // and the sphere's pixels cluster around the projection
  double su = 0, sv = 0;
  int count = 0;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x)
      if (img.at(x, y)[1] < 100) su += x, sv += y, ++count;
  ASSERT_GT(count, 10);
  EXPECT_NEAR(su / count, uv.x(), 1.0);
  EXPECT_NEAR(sv / count, uv.y(), 1.0);
}

TEST(Renderer, OpticalFrameConvention) {
  // +x right, +y down in the image
  Renderer r(kW, kH);
  r.AddSphere({0.2, 0.0, 1.0}, 0.03, {0, 0, 1}, 1);
  r.AddSphere({0.0, 0.2, 1.0}, 0.03, {0, 1, 0}, 2);
  const Camera cam = SmallCamera(Eigen::Isometry3d::Identity());
  const DepthFrame f = r.RenderDepthAndLabels(cam);
  auto label_at = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector2d uv = ProjectToPixel(cam, p);
    return f.labels[std::lround(uv.y()) * kW + std::lround(uv.x())];
  };
  EXPECT_EQ(label_at({0.2, 0.0, 1.0}), 1);
  EXPECT_EQ(label_at({0.0, 0.2, 1.0}), 2);
  EXPECT_GT(ProjectToPixel(cam, {0.2, 0.0, 1.0}).x(), cam.cx + 20);
  EXPECT_GT(ProjectToPixel(cam, {0.0, 0.2, 1.0}).y(), cam.cy + 20);
  EXPECT_EQ(f.labels[0], -1);
  EXPECT_TRUE(std::isinf(f.depth_m[0]));
  EXPECT_NEAR(f.depth_m[std::lround(cam.cy) * kW + std::lround(ProjectToPixel(cam, {0.2, 0.0, 1.0}).x())], 0.97, 0.002);
}

TEST(Renderer, LabelsShowTheNearerItem) {
  Renderer r(kW, kH);
  r.AddMesh(MakeBox({0.2, 0.2, 0.2}), Translation(0, 0, 1.5), {0, 1, 0}, 7);
  r.AddMesh(MakeBox({0.05, 0.05, 0.05}), Translation(0, 0, 1.0), {1, 0, 0}, 123456);
  const Camera cam = SmallCamera(Eigen::Isometry3d::Identity());
  const DepthFrame f = r.RenderDepthAndLabels(cam);
  const int centre = std::lround(cam.cy) * kW + std::lround(cam.cx);
  EXPECT_EQ(f.labels[centre], 123456);
  EXPECT_NEAR(f.depth_m[centre], 0.975, 1e-4);
  const Eigen::Vector2d uv = ProjectToPixel(cam, {0.07, 0.0, 1.4});
  EXPECT_EQ(f.labels[std::lround(uv.y()) * kW + std::lround(uv.x())], 7);
  EXPECT_NEAR(f.depth_m[std::lround(uv.y()) * kW + std::lround(uv.x())], 1.4, 1e-4);
}

TEST(Renderer, ReusedAcrossFramesAndDeterministic) {
  Renderer r(kW, kH);
  r.AddMesh(MakeIcosphere(0.1, 2), Translation(0, 0, 1), {0.2f, 0.5f, 0.9f});
  r.AddArrow({-0.2, 0, 0.9}, {0.2, 0.1, 0.9}, 0.01, {0, 0, 0});
  base::PointCloud cloud;
  cloud.points = {{0.1f, -0.1f, 0.8f}, {-0.1f, 0.1f, 0.8f}};
  r.AddPoints(cloud, Eigen::Isometry3d::Identity(), {0, 1, 0}, 4.0f);
  EXPECT_EQ(r.item_count(), 3u);
  const Camera cam = SmallCamera(Eigen::Isometry3d::Identity());
  const Image a = r.RenderColor(cam);
  const std::vector<float> d1 = r.RenderDepth(cam);
  const Image b = r.RenderColor(cam);
  const std::vector<float> d2 = r.RenderDepth(cam);
  EXPECT_EQ(a.rgb, b.rgb);
  EXPECT_EQ(d1, d2);
  // the point splat is green, the arrow's shaft black
  const Eigen::Vector2d uv = ProjectToPixel(cam, {0.1, -0.1, 0.8});
  const uint8_t* px = a.at(std::lround(uv.x()), std::lround(uv.y()));
  EXPECT_EQ(px[0], 0);
  EXPECT_EQ(px[1], 255);
  EXPECT_EQ(px[2], 0);
  const Eigen::Vector2d mid = ProjectToPixel(cam, {-0.1, 0.025, 0.9});
  const uint8_t* shaft = a.at(std::lround(mid.x()), std::lround(mid.y()));
  EXPECT_LT(shaft[0] + shaft[1] + shaft[2], 60);
  // after Clear nothing is drawn
  r.Clear();
  EXPECT_EQ(r.item_count(), 0u);
  EXPECT_TRUE(r.Bounds().isEmpty());
  for (float z : r.RenderDepth(cam)) ASSERT_TRUE(std::isinf(z));
}

TEST(Renderer, BadInputThrows) {
  EXPECT_THROW(Renderer(0, 10), base::InputError);
  EXPECT_THROW(Renderer(10, -1), base::InputError);
  Renderer r(8, 8);
  EXPECT_THROW(r.AddMesh(TriangleMesh{}, Eigen::Isometry3d::Identity(), {1, 1, 1}), base::InputError);
  Camera cam = SmallCamera(Eigen::Isometry3d::Identity());
  cam.width = 0;
  EXPECT_THROW(r.RenderColor(cam), base::InputError);
  cam = SmallCamera(Eigen::Isometry3d::Identity());
  cam.near_m = 0;
  EXPECT_THROW(r.RenderDepth(cam), base::InputError);
  EXPECT_THROW(LookAt({1, 1, 1}, {1, 1, 1}), base::InputError);
  EXPECT_THROW(LookAt({0, 0, 0}, {0, 0, 1}, {0, 0, 1}), base::InputError);
  EXPECT_THROW(FramingCamera(Eigen::AlignedBox3d(), 10, 10), base::InputError);
}

TEST(Renderer, NoContextIsOneClearLine) {
  // an unusable driver: the renderer refuses with one line instead of crashing in Mesa
  const char* old = std::getenv("GALLIUM_DRIVER");
  const std::string saved = old != nullptr ? old : "";
  ::setenv("GALLIUM_DRIVER", "no_such_driver", 1);
  try {
    Renderer r(8, 8);
    ADD_FAILURE() << "expected RenderError";
  } catch (const RenderError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("no off-screen OpenGL context"), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos);
  }
  if (old != nullptr)
    ::setenv("GALLIUM_DRIVER", saved.c_str(), 1);
  else
    ::unsetenv("GALLIUM_DRIVER");
}

TEST(Renderer, FramingCameraSeesTheWholeBox) {
  Renderer r(kW, kH);
  r.AddMesh(MakeBox({0.3, 0.2, 0.1}), base::PoseFromXyzRpy({1, 2, 3}, {0.1, 0.2, 0.3}), {0.5f, 0.5f, 0.5f}, 1);
  const Camera cam = FramingCamera(r.Bounds(), kW, kH);
  const DepthFrame f = r.RenderDepthAndLabels(cam);
  int seen = 0;
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      if (f.labels[v * kW + u] != 1) continue;
      ++seen;
      ASSERT_TRUE(u > 0 && v > 0 && u < kW - 1 && v < kH - 1) << "object touches the border";
    }
  EXPECT_GT(seen, kW * kH / 20);
}

TEST(Png, RoundTripAndAtomicFailure) {
  Image img;
  img.width = 5;
  img.height = 3;
  img.rgb.resize(45);
  for (size_t i = 0; i < img.rgb.size(); ++i) img.rgb[i] = static_cast<uint8_t>(17 * i);
  const std::string path = TempPath("a.png");
  SavePng(path, img);
  const Image back = LoadPng(path);
  EXPECT_EQ(back.width, 5);
  EXPECT_EQ(back.height, 3);
  EXPECT_EQ(back.rgb, img.rgb);
  std::remove(path.c_str());

  EXPECT_THROW(SavePng("/nonexistent_dir_graspsim/x.png", img), base::InputError);
  Image empty;
  const std::string empty_path = TempPath("empty.png");
  EXPECT_THROW(SavePng(empty_path, empty), base::InputError);
  EXPECT_FALSE(std::filesystem::exists(empty_path));
  EXPECT_THROW(LoadPng(TempPath("missing.png")), base::InputError);
}

}  // namespace
}  // namespace graspsim::sim
