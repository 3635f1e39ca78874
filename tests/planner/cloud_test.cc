#include "planner/cloud.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <random>

#include "base/error.h"
#include "tests/fixture.h"

namespace graspsim {
namespace {

using graspsim::testing::TempDir;

base::PointCloud RandomCloud(size_t n, bool normals, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> g(0.f, 0.1f);
  base::PointCloud c;
  for (size_t i = 0; i < n; ++i) {
    c.points.emplace_back(g(rng), g(rng), g(rng));
    if (normals) c.normals.push_back(Eigen::Vector3f(g(rng), g(rng), g(rng)).normalized());
  }
  return c;
}

void ExpectBitExact(const base::PointCloud& a, const base::PointCloud& b) {
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(a.has_normals(), b.has_normals());
  EXPECT_EQ(std::memcmp(a.points.data(), b.points.data(), a.size() * sizeof(Eigen::Vector3f)), 0);
  if (a.has_normals()) {
    EXPECT_EQ(std::memcmp(a.normals.data(), b.normals.data(), a.size() * sizeof(Eigen::Vector3f)), 0);
  }
}

class CloudRoundTrip : public ::testing::TestWithParam<std::tuple<std::string, bool>> {};

TEST_P(CloudRoundTrip, IsBitExact) {
  const auto [ext, normals] = GetParam();
  TempDir tmp;
  const base::PointCloud c = RandomCloud(1000, normals, 3);
  const std::string path = tmp.file("cloud." + ext);
  SaveCloud(path, c);
  ExpectBitExact(c, LoadCloud(path));
}

INSTANTIATE_TEST_SUITE_P(Formats, CloudRoundTrip,
                         ::testing::Combine(::testing::Values("pcd", "ply"), ::testing::Bool()));

TEST(Cloud, SensorOriginSurvivesPcd) {
  TempDir tmp;
  base::PointCloud c = RandomCloud(10, false, 1);
  c.sensor_origin = {0.5f, -1.0f, 2.0f};
  SaveCloud(tmp.file("c.pcd"), c);
  EXPECT_EQ(LoadCloud(tmp.file("c.pcd")).sensor_origin, c.sensor_origin);
}

TEST(Cloud, MeanSpacingOfAGrid) {
  base::PointCloud c;
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 20; ++j) c.points.emplace_back(0.005f * i, 0.005f * j, 0.f);
  EXPECT_NEAR(MeanNearestNeighbourSpacing(c), 0.005, 1e-6);
}

TEST(Cloud, StatsCountNonFinite) {
  base::PointCloud c = RandomCloud(100, true, 2);
  c.points[5].x() = std::numeric_limits<float>::quiet_NaN();
  c.normals[7].y() = std::numeric_limits<float>::infinity();
  const CloudStats s = ComputeCloudStats(c);
  EXPECT_EQ(s.points, 100u);
  EXPECT_EQ(s.nonfinite_points, 1u);
  EXPECT_EQ(s.nonfinite_normals, 1u);
  EXPECT_THROW(ValidateCloud(c, "c.pcd", 10), base::InputError);
  EXPECT_EQ(base::RemoveNonFinite(c), 2u);
  EXPECT_EQ(c.size(), 98u);
  EXPECT_NO_THROW(ValidateCloud(c, "c.pcd", 10));
  EXPECT_THROW(ValidateCloud(c, "c.pcd", 1000), base::InputError);
}

void ExpectLoadError(const std::string& path, const std::string& fragment) {
  try {
    LoadCloud(path);
    ADD_FAILURE() << "no error for " << path;
  } catch (const base::InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << what;
    EXPECT_NE(what.find(fragment), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  }
}

TEST(CloudBadInput, MissingEmptyDirectoryUnknown) {
  TempDir tmp;
  ExpectLoadError(tmp.file("nope.pcd"), "cannot open");
  graspsim::testing::WriteText(tmp.file("empty.pcd"), "");
  ExpectLoadError(tmp.file("empty.pcd"), "empty");
  std::filesystem::create_directory(tmp.file("dir.pcd"));
  ExpectLoadError(tmp.file("dir.pcd"), "directory");
  graspsim::testing::WriteText(tmp.file("c.xyz"), "1 2 3\n");
  ExpectLoadError(tmp.file("c.xyz"), "format");
}

TEST(CloudBadInput, TruncatedAndMalformedFiles) {
  TempDir tmp;
  const base::PointCloud c = RandomCloud(500, true, 4);
  for (const std::string ext : {"pcd", "ply"}) {
    const std::string good = tmp.file("good." + ext);
    SaveCloud(good, c);
    const std::string bytes = graspsim::testing::ReadText(good);
    const std::string cut = tmp.file("cut." + ext);
    graspsim::testing::WriteText(cut, bytes.substr(0, bytes.size() / 2));
    EXPECT_THROW(LoadCloud(cut), base::InputError) << ext;
    const std::string garbage = tmp.file("garbage." + ext);
    graspsim::testing::WriteText(garbage, "this is not a point cloud\n\x01\x02\x03");
    EXPECT_THROW(LoadCloud(garbage), base::InputError) << ext;
  }
  // ASCII PCD whose body has fewer points than declared
  graspsim::testing::WriteText(tmp.file("short.pcd"),
                               "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\nHEIGHT 1\n"
                               "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA ascii\n1 2 3\n");
  EXPECT_THROW(LoadCloud(tmp.file("short.pcd")), base::InputError);
  // ASCII PLY with a bad number
  graspsim::testing::WriteText(tmp.file("bad.ply"),
                               "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                               "property float z\nend_header\n0 0 0\n1 abc 2\n");
  ExpectLoadError(tmp.file("bad.ply"), "malformed number");
}

TEST(CloudBadInput, NanPointsAreLoadedAndCounted) {
  TempDir tmp;
  graspsim::testing::WriteText(tmp.file("nan.pcd"),
                               "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\nHEIGHT 1\n"
                               "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA ascii\n1 2 3\nnan nan nan\n4 5 6\n");
  const base::PointCloud c = LoadCloud(tmp.file("nan.pcd"));
  EXPECT_EQ(c.size(), 3u);
  EXPECT_EQ(ComputeCloudStats(c).nonfinite_points, 1u);
}

TEST(CloudBadInput, UnwritableOutputLeavesNothing) {
  TempDir tmp;
  const base::PointCloud c = RandomCloud(10, false, 5);
  EXPECT_THROW(SaveCloud(tmp.file("no/such/dir/c.pcd"), c), base::InputError);
  EXPECT_THROW(SaveCloud(tmp.path(), c), base::InputError);
  EXPECT_THROW(SaveCloud(tmp.file("c.txt"), c), base::InputError);
  if (::geteuid() != 0) {
    std::filesystem::create_directory(tmp.file("ro"));
    ::chmod(tmp.file("ro").c_str(), 0555);
    EXPECT_THROW(SaveCloud(tmp.file("ro/c.pcd"), c), base::InputError);
  }
  size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(tmp.path())) files += e.is_regular_file();
  EXPECT_EQ(files, 0u);
}

TEST(Cloud, TransformRotatesNormalsAndMovesPoints) {
  base::PointCloud c;
  c.points.emplace_back(1.f, 0.f, 0.f);
  c.normals.emplace_back(1.f, 0.f, 0.f);
  Eigen::Matrix4d X = Eigen::Matrix4d::Identity();
  X.topLeftCorner<3, 3>() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  X(0, 3) = 2.0;
  const base::PointCloud d = base::TransformCloud(c, X);
  EXPECT_NEAR(d.points[0].x(), 2.f, 1e-6f);
  EXPECT_NEAR(d.points[0].y(), 1.f, 1e-6f);
  EXPECT_NEAR(d.normals[0].y(), 1.f, 1e-6f);
}

}  // namespace
}  // namespace graspsim
