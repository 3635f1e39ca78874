#include "planner/cloud.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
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

// ---- clouds of every common kind: the field types a file may store (issue 36) ----

// points with many significant digits, written by the test itself (never a file graspsim wrote)
std::vector<Eigen::Vector3d> TypedPoints() {
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < 40; ++i)
    p.emplace_back(0.0123456789012345 * std::sin(0.7 * i + 0.1), -0.0456789012345678 * std::cos(1.3 * i),
                   0.987654321098765 + 1e-9 * i);
  return p;
}

std::vector<Eigen::Vector3d> TypedNormals() {
  std::vector<Eigen::Vector3d> n;
  for (int i = 0; i < 40; ++i) n.push_back(Eigen::Vector3d(std::cos(0.3 * i), std::sin(0.3 * i), 0.25).normalized());
  return n;
}

template <typename T>
void AppendValue(std::string& out, double v, bool big_endian) {
  const T t = static_cast<T>(v);
  char bytes[sizeof(T)];
  std::memcpy(bytes, &t, sizeof(T));
  if (big_endian) std::reverse(bytes, bytes + sizeof(T));
  out.append(bytes, sizeof(T));
}

// A PLY of the points (and normals) stored as `type` ("double", "float", "short", ...), with an
// extra uchar property the reader must skip, in `format` (ascii, binary_little_endian, binary_big_endian).
template <typename T>
std::string TypedPly(const std::string& format, const std::string& type, const std::vector<Eigen::Vector3d>& p,
                     const std::vector<Eigen::Vector3d>& n) {
  std::string s = "ply\nformat " + format + " 1.0\ncomment written by cloud_io_test\nelement vertex " +
                  std::to_string(p.size()) + "\nproperty " + type + " x\nproperty " + type + " y\nproperty " + type +
                  " z\nproperty uchar intensity\n";
  if (!n.empty()) s += "property " + type + " nx\nproperty " + type + " ny\nproperty " + type + " nz\n";
  s += "end_header\n";
  const bool big = format == "binary_big_endian";
  for (size_t i = 0; i < p.size(); ++i) {
    std::vector<double> row = {p[i].x(), p[i].y(), p[i].z(), 200.0};
    if (!n.empty()) row.insert(row.end(), {n[i].x(), n[i].y(), n[i].z()});
    for (size_t k = 0; k < row.size(); ++k) {
      if (format == "ascii") {
        char buf[40];
        std::snprintf(buf, sizeof buf, k == 3 ? "%.0f " : "%.17g ", row[k]);
        s += buf;
      } else if (k == 3) {
        AppendValue<uint8_t>(s, row[k], big);
      } else {
        AppendValue<T>(s, row[k], big);
      }
    }
    if (format == "ascii") s += "\n";
  }
  return s;
}

// A PCD of the points stored with SIZE `size` and TYPE `type`, as DATA `data` (ascii or binary).
template <typename T>
std::string TypedPcd(const std::string& data, int size, char type, const std::vector<Eigen::Vector3d>& p,
                     uint32_t width, uint32_t height) {
  const std::string sz = std::to_string(size), ty(1, type);
  std::string s = "# .PCD v0.7 written by cloud_io_test\nVERSION 0.7\nFIELDS x y z\nSIZE " + sz + " " + sz + " " + sz +
                  "\nTYPE " + ty + " " + ty + " " + ty + "\nCOUNT 1 1 1\nWIDTH " + std::to_string(width) + "\nHEIGHT " +
                  std::to_string(height) + "\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + std::to_string(p.size()) + "\nDATA " +
                  data + "\n";
  for (const auto& q : p)
    for (int k = 0; k < 3; ++k) {
      if (data == "ascii") {
        char buf[40];
        std::snprintf(buf, sizeof buf, "%.17g%s", q[k], k == 2 ? "\n" : " ");
        s += buf;
      } else {
        AppendValue<T>(s, q[k], false);
      }
    }
  return s;
}

// each point of `file` within `tol` of `expected` (NaN where expected is NaN)
void ExpectPoints(const std::vector<Eigen::Vector3d>& expected, const std::vector<Eigen::Vector3d>& got, double tol,
                  const std::string& what) {
  ASSERT_EQ(got.size(), expected.size()) << what;
  for (size_t i = 0; i < expected.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      if (std::isnan(expected[i][k])) {
        EXPECT_TRUE(std::isnan(got[i][k])) << what << " point " << i;
      } else {
        EXPECT_NEAR(got[i][k], expected[i][k], tol) << what << " point " << i << " axis " << k;
      }
    }
}

std::vector<Eigen::Vector3d> AsDouble(const std::vector<Eigen::Vector3f>& v) {
  std::vector<Eigen::Vector3d> out;
  for (const auto& q : v) out.push_back(q.cast<double>());
  return out;
}

TEST(CloudFieldTypes, DoublePlyOfEveryFormatRoundTripsTo1e12AndLoadsTo1e6) {
  // Open3D writes double x/y/z by default; PCL's conversion read them as zeros
  TempDir tmp;
  const auto p = TypedPoints(), n = TypedNormals();
  for (const std::string format : {"ascii", "binary_little_endian", "binary_big_endian"}) {
    const std::string path = tmp.file("d_" + format + ".ply");
    graspsim::testing::WriteText(path, TypedPly<double>(format, "double", p, n));
    const CloudFile file = ReadCloudFile(path);
    ExpectPoints(p, file.points, 1e-12, path);
    ExpectPoints(n, file.normals, 1e-12, path + " normals");
    const base::PointCloud c = LoadCloud(path);
    ExpectPoints(p, AsDouble(c.points), 1e-6, path + " loaded");
    ExpectPoints(n, AsDouble(c.normals), 1e-6, path + " loaded normals");
  }
}

TEST(CloudFieldTypes, FloatAndIntegerPlyPropertiesAreReadAsTheirType) {
  TempDir tmp;
  const auto p = TypedPoints();
  for (const std::string format : {"ascii", "binary_little_endian", "binary_big_endian"}) {
    const std::string path = tmp.file("f_" + format + ".ply");
    graspsim::testing::WriteText(path, TypedPly<float>(format, "float32", p, {}));
    ExpectPoints(p, ReadCloudFile(path).points, 1e-6, path);
    EXPECT_TRUE(ReadCloudFile(path).normals.empty());
  }
  // a depth sensor's integer millimetres: short x/y/z, values the type holds exactly
  std::vector<Eigen::Vector3d> mm = {{-1200, 35, 980}, {7, -8, 1501}, {32000, -32000, 0}};
  graspsim::testing::WriteText(tmp.file("s.ply"), TypedPly<int16_t>("binary_big_endian", "short", mm, {}));
  ExpectPoints(mm, ReadCloudFile(tmp.file("s.ply")).points, 0.0, "short PLY");
  ExpectPoints(mm, AsDouble(LoadCloud(tmp.file("s.ply")).points), 0.0, "short PLY loaded");
}

TEST(CloudFieldTypes, DoubleAndFloatPcdRoundTripIncludingAnOrganizedImageWithNaN) {
  TempDir tmp;
  auto p = TypedPoints();
  for (const std::string data : {"ascii", "binary"}) {
    const std::string d = tmp.file("d_" + data + ".pcd"), f = tmp.file("f_" + data + ".pcd");
    graspsim::testing::WriteText(d, TypedPcd<double>(data, 8, 'F', p, p.size(), 1));
    graspsim::testing::WriteText(f, TypedPcd<float>(data, 4, 'F', p, p.size(), 1));
    ExpectPoints(p, ReadCloudFile(d).points, 1e-12, d);
    ExpectPoints(p, AsDouble(LoadCloud(d).points), 1e-6, d + " loaded");
    ExpectPoints(p, ReadCloudFile(f).points, 1e-6, f);
  }
  // an 8 x 5 image of double points, pixels without a return NaN
  p[3].setConstant(std::numeric_limits<double>::quiet_NaN());
  p[17].setConstant(std::numeric_limits<double>::quiet_NaN());
  const std::string img = tmp.file("image.pcd");
  graspsim::testing::WriteText(img, TypedPcd<double>("binary", 8, 'F', p, 8, 5));
  const CloudFile file = ReadCloudFile(img);
  EXPECT_EQ(file.width, 8u);
  EXPECT_EQ(file.height, 5u);
  ExpectPoints(p, file.points, 1e-12, img);
  const base::PointCloud c = LoadCloud(img);
  EXPECT_TRUE(base::IsOrganized(c));
  ExpectPoints(p, AsDouble(c.points), 1e-6, img + " loaded");
}

TEST(CloudFieldTypes, FieldsTheReaderCannotReadAreRefusedNamingTheField) {
  TempDir tmp;
  graspsim::testing::WriteText(tmp.file("half.ply"),
                               "ply\nformat ascii 1.0\nelement vertex 1\nproperty float16 x\nproperty float16 y\n"
                               "property float16 z\nend_header\n0 0 0\n");
  EXPECT_NE(CloudError(tmp.file("half.ply")).find("property 'x' of element 'vertex' has the unknown type 'float16'"),
            std::string::npos)
      << CloudError(tmp.file("half.ply"));
  graspsim::testing::WriteText(tmp.file("wide.pcd"),
                               "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 2 1 1\nWIDTH 1\nHEIGHT 1\n"
                               "POINTS 1\nDATA ascii\n0 0 0 0\n");
  EXPECT_NE(CloudError(tmp.file("wide.pcd")).find("cloud field 'x' has 2 values per point, expected 1"),
            std::string::npos)
      << CloudError(tmp.file("wide.pcd"));
  // a double beyond float's range would become an infinity without a word
  graspsim::testing::WriteText(tmp.file("huge.ply"), TypedPly<double>("ascii", "double", {{1e300, 0, 0}}, {}));
  EXPECT_NE(CloudError(tmp.file("huge.ply")).find("cloud point 0 has a coordinate 1e+300 beyond single precision"),
            std::string::npos)
      << CloudError(tmp.file("huge.ply"));
  EXPECT_EQ(CloudError(tmp.file("huge.ply")).rfind(tmp.file("huge.ply"), 0), 0u);
}
}  // namespace
}  // namespace graspsim
