#include "planner/cloud.h"

#include <gtest/gtest.h>

#include <limits>
#include <nlohmann/json.hpp>

#include "base/error.h"
#include "base/ply_header.h"
#include "tests/fixture.h"

namespace graspsim {
namespace {

using graspsim::testing::TempDir;

// the message of the InputError that loading `path` as a cloud throws ("" when none)
std::string CloudError(const std::string& path) {
  try {
    LoadCloud(path);
  } catch (const base::InputError& e) {
    return e.what();
  }
  return "";
}

TEST(CloudHeaders, CountsWhoseProductOverflowsAreRefusedBeforeAnyArithmetic) {
  TempDir tmp;
  // 2^62 x 4 wraps a 64-bit product around to 0 (undefined behaviour under UBSan)
  graspsim::testing::WriteText(tmp.file("wrap.pcd"),
                               "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
                               "WIDTH 4611686018427387904\nHEIGHT 4\nPOINTS 0\nDATA binary\n");
  const std::string e = CloudError(tmp.file("wrap.pcd"));
  EXPECT_EQ(e.rfind(tmp.file("wrap.pcd"), 0), 0u) << e;
  EXPECT_NE(e.find("more than the 4294967296 a cloud may have"), std::string::npos) << e;
  // a huge count of 12-byte points in a binary body of 12 bytes
  graspsim::testing::WriteText(tmp.file("lie.pcd"),
                               "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
                               "WIDTH 4000000000\nHEIGHT 1\nPOINTS 4000000000\nDATA binary\n" +
                                   std::string(12, '\0'));
  EXPECT_NE(CloudError(tmp.file("lie.pcd")).find("truncated"), std::string::npos) << CloudError(tmp.file("lie.pcd"));
}

TEST(CloudHeaders, APlyElementOfRowsWithoutPropertiesIsRefused) {
  // 2^62 rows of nothing: nothing to read, so no size check stops a reader looping over them
  TempDir tmp;
  graspsim::testing::WriteText(tmp.file("empty_rows.ply"),
                               "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\n"
                               "property float y\nproperty float z\nelement junk 4611686018427387904\nend_header\n" +
                                   std::string(12, '\0'));
  try {
    base::ReadPlyHeader(tmp.file("empty_rows.ply"));
    ADD_FAILURE() << "accepted";
  } catch (const base::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("element 'junk' has 4611686018427387904 rows but no properties"),
              std::string::npos)
        << e.what();
  }
  EXPECT_NE(CloudError(tmp.file("empty_rows.ply")).find("no properties"), std::string::npos);
}

TEST(CloudHeaders, PointsThatAreNotWidthTimesHeightAreRefusedWithTheNumbers) {
  TempDir tmp;
  graspsim::testing::WriteText(tmp.file("bad.pcd"),
                               "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
                               "WIDTH 512\nHEIGHT 424\nPOINTS 1000\nDATA binary\n" +
                                   std::string(12 * 1000, '\0'));
  const std::string e = CloudError(tmp.file("bad.pcd"));
  EXPECT_EQ(e, tmp.file("bad.pcd") + ": PCD header: WIDTH 512 x HEIGHT 424 = 217088 but POINTS 1000");
}

// a 4 x 3 image of points with two pixels without a return
base::PointCloud SmallImage() {
  base::PointCloud c;
  c.width = 4;
  c.height = 3;
  for (int v = 0; v < 3; ++v)
    for (int u = 0; u < 4; ++u) c.points.emplace_back(0.01f * u, 0.01f * v, 1.0f + 0.001f * (u + 4 * v));
  c.points[5].setConstant(std::numeric_limits<float>::quiet_NaN());
  c.points[10].x() = std::numeric_limits<float>::quiet_NaN();
  c.sensor_origin = Eigen::Vector3f(0.1f, -0.2f, 0.3f);
  return c;
}

TEST(OrganizedClouds, PcdKeepsWidthHeightAndEveryPixelPlyIsAList) {
  TempDir tmp;
  const base::PointCloud c = SmallImage();
  ASSERT_TRUE(base::IsOrganized(c));
  SaveCloud(tmp.file("image.pcd"), c);
  const std::string text = graspsim::testing::ReadText(tmp.file("image.pcd"));
  EXPECT_NE(text.find("\nWIDTH 4\nHEIGHT 3\n"), std::string::npos) << text.substr(0, 300);
  EXPECT_NE(text.find("\nPOINTS 12\n"), std::string::npos);
  const base::PointCloud back = LoadCloud(tmp.file("image.pcd"));
  EXPECT_EQ(back.width, 4u);
  EXPECT_EQ(back.height, 3u);
  EXPECT_TRUE(base::IsOrganized(back));
  ASSERT_EQ(back.size(), 12u);
  EXPECT_EQ(back.sensor_origin, c.sensor_origin);
  for (size_t i = 0; i < 12; ++i) {
    EXPECT_EQ(back.points[i].allFinite(), c.points[i].allFinite()) << i;
    if (c.points[i].allFinite()) {
      EXPECT_EQ(back.points[i], c.points[i]) << i;
    }
  }
  // with normals too
  base::PointCloud n = c;
  n.normals.assign(n.size(), Eigen::Vector3f(0, 0, -1));
  SaveCloud(tmp.file("normals.pcd"), n);
  const base::PointCloud nb = LoadCloud(tmp.file("normals.pcd"));
  EXPECT_TRUE(base::IsOrganized(nb));
  EXPECT_TRUE(nb.has_normals());
  // a PLY is a list of the same points
  SaveCloud(tmp.file("image.ply"), c);
  const base::PointCloud ply = LoadCloud(tmp.file("image.ply"));
  EXPECT_EQ(ply.size(), 12u);
  EXPECT_FALSE(base::IsOrganized(ply));
  EXPECT_EQ(ply.height, 0u);
  // an unorganized cloud is written HEIGHT 1 and read back unorganized
  base::PointCloud list;
  list.points = {Eigen::Vector3f(0, 0, 1), Eigen::Vector3f(0, 0, 2)};
  SaveCloud(tmp.file("list.pcd"), list);
  EXPECT_NE(graspsim::testing::ReadText(tmp.file("list.pcd")).find("\nWIDTH 2\nHEIGHT 1\n"), std::string::npos);
  EXPECT_FALSE(base::IsOrganized(LoadCloud(tmp.file("list.pcd"))));
  // width x height that does not match the points: written as a list
  base::PointCloud stale = c;
  stale.points.pop_back();
  EXPECT_FALSE(base::IsOrganized(stale));
  SaveCloud(tmp.file("stale.pcd"), stale);
  EXPECT_NE(graspsim::testing::ReadText(tmp.file("stale.pcd")).find("\nWIDTH 11\nHEIGHT 1\n"), std::string::npos);
}

TEST(OrganizedClouds, TransformKeepsTheImageDroppingPointsLeavesAList) {
  const base::PointCloud c = SmallImage();
  Eigen::Matrix4d X = Eigen::Matrix4d::Identity();
  X(0, 3) = 1.0;
  const base::PointCloud moved = base::TransformCloud(c, X);
  EXPECT_TRUE(base::IsOrganized(moved));
  EXPECT_EQ(moved.width, 4u);
  base::PointCloud dense = c;
  dense.points[5] = Eigen::Vector3f(0, 0, 1);
  dense.points[10] = Eigen::Vector3f(0, 0, 1);
  EXPECT_EQ(base::RemoveNonFinite(dense), 0u);  // nothing dropped: still the image
  EXPECT_TRUE(base::IsOrganized(dense));
  base::PointCloud holes = c;
  EXPECT_EQ(base::RemoveNonFinite(holes), 2u);
  EXPECT_EQ(holes.size(), 10u);
  EXPECT_EQ(holes.width, 0u);
  EXPECT_EQ(holes.height, 0u);
  EXPECT_FALSE(base::IsOrganized(holes));
}
}  // namespace
}  // namespace graspsim
