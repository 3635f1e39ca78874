#include "sim/mesh.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <limits>

#include "base/diagnostics.h"
#include "base/error.h"
#include "base/pose.h"
#include "tests/fixture.h"

namespace graspsim::sim {
namespace {

using graspsim::testing::TempDir;

TEST(MassProperties, BoxIsExact) {
  const Eigen::Vector3d s(0.08, 0.06, 0.04);
  const double rho = 2700.0;
  const auto mp = ComputeMassProperties(MakeBox(s), rho);
  ASSERT_TRUE(mp.has_value());
  const double m = rho * s.prod();
  EXPECT_NEAR(mp->volume_m3, s.prod(), 1e-15);
  EXPECT_NEAR(mp->mass_kg, m, 1e-12);
  EXPECT_LT(mp->com_O.norm(), 1e-15);
  // analytic: Ixx = m (b^2 + c^2) / 12; products of inertia vanish
  EXPECT_NEAR(mp->inertia_com(0, 0), m * (s.y() * s.y() + s.z() * s.z()) / 12, 1e-15);
  EXPECT_NEAR(mp->inertia_com(1, 1), m * (s.x() * s.x() + s.z() * s.z()) / 12, 1e-15);
  EXPECT_NEAR(mp->inertia_com(2, 2), m * (s.x() * s.x() + s.y() * s.y()) / 12, 1e-15);
  EXPECT_NEAR(mp->inertia_com(0, 1), 0.0, 1e-17);
  EXPECT_NEAR(mp->inertia_com(1, 2), 0.0, 1e-17);
  EXPECT_FALSE(mp->inward_oriented);
}

TEST(MassProperties, MovedAndRotatedBoxTransformsCovariantly) {
  const Eigen::Vector3d s(0.1, 0.03, 0.05);
  const Eigen::Isometry3d X_WB = base::PoseFromXyzRpy({1.5, -2.0, 0.7}, {0.3, -0.8, 2.1});
  const auto local = ComputeMassProperties(MakeBox(s), 1000.0);
  const auto moved = ComputeMassProperties(TransformMesh(MakeBox(s), X_WB), 1000.0);
  ASSERT_TRUE(local && moved);
  EXPECT_LT((moved->com_O - X_WB.translation()).norm(), 1e-12);
  const Eigen::Matrix3d expected = X_WB.linear() * local->inertia_com * X_WB.linear().transpose();
  EXPECT_LT((moved->inertia_com - expected).cwiseAbs().maxCoeff(), 1e-12 * expected.norm());
}

TEST(MassProperties, TessellatedSphereApproachesAnalytic) {
  const double r = 0.04, rho = 1000.0;
  // 20480 triangles: the inscribed polyhedron loses ~0.05% of the volume
  const auto mp = ComputeMassProperties(MakeIcosphere(r, 5), rho);
  ASSERT_TRUE(mp.has_value());
  const double v = 4.0 / 3.0 * M_PI * r * r * r;
  const double m = rho * v;
  EXPECT_NEAR(mp->volume_m3 / v, 1.0, 1e-3);
  EXPECT_LT(mp->com_O.norm(), 1e-12);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(mp->inertia_com(k, k) / (0.4 * m * r * r), 1.0, 2e-3);
  EXPECT_LT(std::abs(mp->inertia_com(0, 1)), 1e-6 * mp->inertia_com(0, 0));
  // and a coarser sphere is further off: convergence, not luck
  const auto coarse = ComputeMassProperties(MakeIcosphere(r, 2), rho);
  EXPECT_GT(std::abs(coarse->volume_m3 / v - 1.0), std::abs(mp->volume_m3 / v - 1.0));
}

TEST(MassProperties, CylinderPrismIsExact) {
  const double r = 0.03, len = 0.12;
  const int n = 64;
  const auto mp = ComputeMassProperties(MakeCylinder(r, len, n), 1000.0);
  ASSERT_TRUE(mp.has_value());
  // a regular n-gon prism: area n/2 r^2 sin(2 pi / n)
  const double area = 0.5 * n * r * r * std::sin(2 * M_PI / n);
  EXPECT_NEAR(mp->volume_m3 / (area * len), 1.0, 1e-12);
  const double m = 1000.0 * area * len;
  // about the axis of a regular polygon prism: m r^2 (2 + cos(2 pi/n)) / 6
  EXPECT_NEAR(mp->inertia_com(2, 2) / (m * r * r * (2 + std::cos(2 * M_PI / n)) / 6), 1.0, 1e-9);
}

TEST(MassProperties, OpenOrInconsistentMeshHasNone) {
  TriangleMesh open = MakeBox({0.1, 0.1, 0.1});
  open.triangles.pop_back();
  EXPECT_FALSE(CheckMesh(open).closed);
  EXPECT_EQ(CheckMesh(open).boundary_edges, 3u);
  EXPECT_FALSE(ComputeMassProperties(open, 1000.0).has_value());

  TriangleMesh flipped_one = MakeBox({0.1, 0.1, 0.1});
  std::swap(flipped_one.triangles[0][1], flipped_one.triangles[0][2]);
  EXPECT_TRUE(CheckMesh(flipped_one).closed);
  EXPECT_FALSE(CheckMesh(flipped_one).consistently_oriented);
  EXPECT_FALSE(ComputeMassProperties(flipped_one, 1000.0).has_value());

  TriangleMesh inward = MakeBox({0.1, 0.2, 0.3});
  for (auto& t : inward.triangles) std::swap(t[1], t[2]);
  const auto mp = ComputeMassProperties(inward, 1000.0);
  ASSERT_TRUE(mp.has_value());
  EXPECT_TRUE(mp->inward_oriented);
  EXPECT_NEAR(mp->volume_m3, 0.006, 1e-15);
}

TEST(MeshLoad, BundledModelsAreClosedWithDocumentedSizes) {
  struct Expect {
    const char* file;
    Eigen::Vector3d size;
  };
  for (const auto& e : {Expect{"models/box.stl", {0.08, 0.06, 0.04}}, Expect{"models/cylinder.stl", {0.06, 0.06, 0.12}},
                        Expect{"models/sphere.stl", {0.08, 0.08, 0.08}}}) {
    const TriangleMesh m = LoadMesh(graspsim::testing::SourcePath(e.file));
    const MeshCheck c = CheckMesh(m);
    EXPECT_TRUE(c.closed && c.consistently_oriented) << e.file;
    EXPECT_LT((Bounds(m).sizes() - e.size).cwiseAbs().maxCoeff(), 1e-6) << e.file;
  }
}

TEST(MeshLoad, ScaleConvertsMillimetres) {
  TempDir tmp;
  SaveMeshStl(tmp.file("mm.stl"), MakeBox({80, 60, 40}));
  MeshLoadOptions o;
  o.scale = Eigen::Vector3d::Constant(0.001);
  const TriangleMesh m = LoadMesh(tmp.file("mm.stl"), o);
  EXPECT_NEAR(Bounds(m).sizes().x(), 0.08, 1e-9);
  EXPECT_NEAR(ComputeMassProperties(m, 1000.0)->mass_kg, 0.192, 1e-9);
}

TEST(MeshLoad, StlRoundTripWeldsVertices) {
  TempDir tmp;
  SaveMeshStl(tmp.file("s.stl"), MakeIcosphere(0.05, 2));
  const TriangleMesh m = LoadMesh(tmp.file("s.stl"));
  EXPECT_EQ(m.triangles.size(), 320u);
  EXPECT_EQ(m.vertices.size(), 162u);
  EXPECT_TRUE(CheckMesh(m).closed);
}

// A PLY tetrahedron whose x/y/z are stored as `type` (double, float) in `format`, with a uchar
// colour property between them and the face list: the mesh reader must read each as its type.
std::string TetrahedronPly(const std::string& format, const std::string& type, const Eigen::Vector3d v[4]) {
  std::string s = "ply\nformat " + format + " 1.0\nelement vertex 4\nproperty " + type + " x\nproperty " + type +
                  " y\nproperty " + type +
                  " z\nproperty uchar red\nelement face 4\n"
                  "property list uchar int vertex_indices\nend_header\n";
  const int faces[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  const bool big = format == "binary_big_endian";
  auto put = [&](const void* data, size_t n) {
    std::string b(static_cast<const char*>(data), n);
    if (big) std::reverse(b.begin(), b.end());
    s += b;
  };
  for (int i = 0; i < 4; ++i) {
    if (format == "ascii") {
      char buf[96];
      std::snprintf(buf, sizeof buf, "%.17g %.17g %.17g 7\n", v[i].x(), v[i].y(), v[i].z());
      s += buf;
      continue;
    }
    for (int k = 0; k < 3; ++k) {
      if (type == "double") {
        const double d = v[i][k];
        put(&d, 8);
      } else {
        const float f = static_cast<float>(v[i][k]);
        put(&f, 4);
      }
    }
    s += '\7';
  }
  for (const auto& f : faces) {
    if (format == "ascii") {
      s += "3 " + std::to_string(f[0]) + " " + std::to_string(f[1]) + " " + std::to_string(f[2]) + "\n";
      continue;
    }
    s += '\3';
    for (int k = 0; k < 3; ++k) {
      const int32_t idx = f[k];
      put(&idx, 4);
    }
  }
  return s;
}

TEST(MeshLoad, PlyVerticesOfDoubleOrFloatInEveryFormatAreReadAsTheirType) {
  // the class of fault of issue 36's double clouds (a type read as another), checked for meshes
  TempDir tmp;
  const Eigen::Vector3d v[4] = {{0.0123456789, -0.0234567891, 0.0011111111},
                                {0.0623456789, -0.0234567891, 0.0011111111},
                                {0.0123456789, 0.0265432109, 0.0011111111},
                                {0.0123456789, -0.0234567891, 0.0511111111}};
  for (const std::string type : {"double", "float"})
    for (const std::string format : {"ascii", "binary_little_endian", "binary_big_endian"}) {
      const std::string path = tmp.file("tet_" + type + "_" + format + ".ply");
      graspsim::testing::WriteText(path, TetrahedronPly(format, type, v));
      const TriangleMesh m = LoadMesh(path);
      ASSERT_EQ(m.vertices.size(), 4u) << path;
      ASSERT_EQ(m.triangles.size(), 4u) << path;
      for (const auto& expected : v) {
        double nearest = 1e9;
        for (const auto& got : m.vertices) nearest = std::min(nearest, (got - expected).norm());
        EXPECT_LT(nearest, 1e-8) << path;  // assimp keeps single precision
      }
      EXPECT_NEAR(ComputeMassProperties(m, 1000.0)->mass_kg, 1000.0 * 0.05 * 0.05 * 0.05 / 6.0, 1e-9) << path;
    }
}

TEST(MeshLoad, OriginKeepsTheFilesOrMovesItToTheBoxOrTheCentroid) {
  TempDir tmp;
  // an L of two boxes 5 mm apart (its centroid is not its box's centre), drawn 0.58 m from the file's origin
  const Eigen::Vector3d offset(0.45, -0.2, 0.3);
  TriangleMesh l = MakeBox({0.08, 0.02, 0.02});
  const TriangleMesh leg =
      TransformMesh(MakeBox({0.02, 0.06, 0.02}), Eigen::Isometry3d(Eigen::Translation3d(-0.03, 0.045, 0)));
  for (const auto& t : leg.triangles)
    l.triangles.push_back(t + Eigen::Vector3i::Constant(static_cast<int>(l.vertices.size())));
  l.vertices.insert(l.vertices.end(), leg.vertices.begin(), leg.vertices.end());
  SaveMeshStl(tmp.file("l.stl"), TransformMesh(l, Eigen::Isometry3d(Eigen::Translation3d(offset))));
  std::vector<std::string> warnings;
  base::Diagnostics diag([&](base::Diagnostics::Kind kind, const std::string& text) {
    if (kind == base::Diagnostics::Kind::kWarning) warnings.push_back(text);
  });
  MeshLoadOptions o;
  o.diagnostics = &diag;
  o.check_scale = true;
  MeshLoadReport report;
  o.report = &report;
  const TriangleMesh kept = LoadMesh(tmp.file("l.stl"), o);
  EXPECT_LT((Bounds(kept).center() - (offset + Bounds(l).center())).norm(), 1e-6);
  EXPECT_EQ(report.shift_m, Eigen::Vector3d::Zero());
  ASSERT_EQ(warnings.size(), 1u);  // the origin, and nothing about units
  EXPECT_NE(warnings[0].find("the mesh's origin lies 0.566 m"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[0].find("origin: bbox or centroid"), std::string::npos) << warnings[0];
  warnings.clear();
  o.origin = MeshOrigin::kBounds;
  const TriangleMesh boxed = LoadMesh(tmp.file("l.stl"), o);
  EXPECT_LT(Bounds(boxed).center().norm(), 1e-6);
  EXPECT_LT((report.shift_m + offset + Bounds(l).center()).norm(), 1e-6);
  EXPECT_TRUE(warnings.empty());
  o.origin = MeshOrigin::kCentroid;
  const TriangleMesh centred = LoadMesh(tmp.file("l.stl"), o);
  const auto mp = ComputeMassProperties(centred, 1000);
  ASSERT_TRUE(mp);
  EXPECT_LT(mp->com_O.norm(), 1e-9);
  EXPECT_GT(Bounds(centred).center().norm(), 0.005);  // the L's centroid is off its box's centre
  EXPECT_THROW(ParseMeshOrigin("middle", "origin"), base::InputError);
  EXPECT_EQ(ParseMeshOrigin(MeshOriginName(MeshOrigin::kCentroid), "origin"), MeshOrigin::kCentroid);
}

void ExpectMeshError(const std::string& path, const std::string& fragment, const MeshLoadOptions& o = {}) {
  try {
    LoadMesh(path, o);
    ADD_FAILURE() << "no error for " << path;
  } catch (const base::InputError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(path, 0), 0u) << what;
    EXPECT_NE(what.find(fragment), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  }
}

TEST(MeshBadInput, EachProblemIsNamed) {
  TempDir tmp;
  ExpectMeshError(tmp.file("missing.stl"), "cannot open");
  graspsim::testing::WriteText(tmp.file("empty.stl"), "");
  ExpectMeshError(tmp.file("empty.stl"), "empty");
  std::filesystem::create_directory(tmp.file("dir.obj"));
  ExpectMeshError(tmp.file("dir.obj"), "is a directory");
  TriangleMesh with_nan = MakeBox({0.1, 0.1, 0.1});
  with_nan.vertices[3].y() = std::numeric_limits<double>::quiet_NaN();
  SaveMeshStl(tmp.file("nan.stl"), with_nan);
  ExpectMeshError(tmp.file("nan.stl"), "finite");
  graspsim::testing::WriteText(tmp.file("flat.obj"), "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n");
  ExpectMeshError(tmp.file("flat.obj"), "zero area");
  graspsim::testing::WriteText(tmp.file("lines.obj"), "v 0 0 0\nv 1 0 0\nl 1 2\n");
  ExpectMeshError(tmp.file("lines.obj"), "no triangles");
  graspsim::testing::WriteText(tmp.file("huge.off"), "OFF\n35353523535 6 0\n0 0 0\n1 0 0\n");
  ExpectMeshError(tmp.file("huge.off"), "header declares");
  // truncated binary STL: header promises 12 triangles, half of them present
  SaveMeshStl(tmp.file("box.stl"), MakeBox({0.1, 0.1, 0.1}));
  const std::string bytes = graspsim::testing::ReadText(tmp.file("box.stl"));
  graspsim::testing::WriteText(tmp.file("cut.stl"), bytes.substr(0, 84 + 6 * 50));
  EXPECT_THROW(LoadMesh(tmp.file("cut.stl")), base::InputError);
  graspsim::testing::WriteText(tmp.file("garbage.ply"), "ply\nformat ascii 1.0\nelement vertex 3\nbogus\n");
  EXPECT_THROW(LoadMesh(tmp.file("garbage.ply")), base::InputError);
}

TEST(MeshBadInput, AFarVertexIsNamedNotEveryTriangleDegenerate) {
  // one vertex of a 6 cm box at 1e37 m made every other triangle "zero area" against the bounding box
  TempDir tmp;
  TriangleMesh far = MakeBox({0.06, 0.06, 0.06});
  far.vertices[3] = Eigen::Vector3d(0.03, 1e37, 0.03);
  SaveMeshStl(tmp.file("far.stl"), far);
  ExpectMeshError(tmp.file("far.stl"), "at 1e+37 m is beyond the 1000 m a mesh coordinate may be");
  // the bound is on metres: 0.06 m x 20000 = 1200 m is refused, and says the scale did it; 600 m loads
  SaveMeshStl(tmp.file("box.stl"), MakeBox({0.06, 0.06, 0.06}));
  MeshLoadOptions big;
  big.scale = Eigen::Vector3d::Constant(40000.0);
  ExpectMeshError(tmp.file("box.stl"), "at 1200 m is beyond the 1000 m a mesh coordinate may be (after the scale)",
                  big);
  // in millimetres: 1.2 km of a 2.4 m part in mm says which scale fits
  SaveMeshStl(tmp.file("mm.stl"), MakeBox({2400, 100, 100}));
  ExpectMeshError(tmp.file("mm.stl"),
                  "at 1200 m is beyond the 1000 m a mesh coordinate may be; if the mesh is in "
                  "millimetres, set the scale to 0.001");
  MeshLoadOptions fine;
  fine.scale = Eigen::Vector3d::Constant(20000.0);
  EXPECT_EQ(LoadMesh(tmp.file("box.stl"), fine).triangles.size(), 12u);
}

TEST(MeshBadInput, StructureOfPlyAndOffIsCheckedBeforeAssimp) {
  // assimp 5.2 crashes or asserts on each of these; they must be one-line errors
  TempDir tmp;
  const std::string ply_head =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n";
  graspsim::testing::WriteText(tmp.file("ok.ply"), ply_head + "3 0 1 2\n");
  EXPECT_EQ(LoadMesh(tmp.file("ok.ply")).triangles.size(), 1u);
  graspsim::testing::WriteText(tmp.file("index.ply"), ply_head + "3 0 1 7\n");
  ExpectMeshError(tmp.file("index.ply"), "refers to vertex 7");
  graspsim::testing::WriteText(tmp.file("empty_face.ply"), ply_head + "0\n");
  ExpectMeshError(tmp.file("empty_face.ply"), "fewer than 3");
  graspsim::testing::WriteText(tmp.file("cut.ply"), ply_head);
  ExpectMeshError(tmp.file("cut.ply"), "truncated");
  graspsim::testing::WriteText(tmp.file("nohead.ply"), "ply\nformat ascii 1.0\nelement vertex 3\nbogus\n");
  ExpectMeshError(tmp.file("nohead.ply"), "no end_header");
  const std::string off = "OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n";
  graspsim::testing::WriteText(tmp.file("cut.off"), off);
  ExpectMeshError(tmp.file("cut.off"), "truncated");
  graspsim::testing::WriteText(tmp.file("index.off"), off + "3 0 1 9\n");
  ExpectMeshError(tmp.file("index.off"), "missing vertex");
  graspsim::testing::WriteText(tmp.file("ok.off"), off + "3 0 2 3\n");
  EXPECT_EQ(LoadMesh(tmp.file("ok.off")).triangles.size(), 2u);
}

TEST(MeshBadInput, DegenerateTrianglesAreDroppedWithOneWarning) {
  TempDir tmp;
  graspsim::testing::WriteText(tmp.file("d.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nf 1 2 3\nf 1 2 4\n");
  EXPECT_EQ(LoadMesh(tmp.file("d.obj")).triangles.size(), 1u);  // no sink: dropped silently
  // with a sink: one warning naming the file and the count
  graspsim::base::Diagnostics diag;
  MeshLoadOptions o;
  o.diagnostics = &diag;
  MeshLoadReport report;
  o.report = &report;
  const TriangleMesh m = LoadMesh(tmp.file("d.obj"), o);
  EXPECT_EQ(m.triangles.size(), 1u);
  EXPECT_EQ(m.vertices.size(), 3u);  // the collinear vertex no triangle uses is gone
  EXPECT_EQ(report.dropped_triangles, 1u);
  ASSERT_EQ(diag.warnings().size(), 1u);
  EXPECT_EQ(diag.warnings()[0], tmp.file("d.obj") + ": dropped 1 of 2 triangles of zero area");
  // nothing left: an error naming the file
  graspsim::testing::WriteText(tmp.file("all.obj"), "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n");
  ExpectMeshError(tmp.file("all.obj"), "no triangle has a non-zero area");
}

TEST(MeshLoad, PlyCommentsAndObjInfoAnywhereInTheHeader) {
  TempDir tmp;
  // comment lines between an element's properties made assimp 5.2 refuse the file
  const std::string body = "0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
  graspsim::testing::WriteText(
      tmp.file("c.ply"),
      "ply\nformat ascii 1.0\ncomment Created by Blender 2.77 - www.blender.org\nCreated by Blender3D 247\n"
      "obj_info scanner: test\nelement vertex 4\ncomment Points\nproperty float x\n"
      "property float y\ncomment in between\nproperty float z\nelement face 4\n"
      "property list uchar int vertex_indices\nend_header\n" +
          body);
  const TriangleMesh m = LoadMesh(tmp.file("c.ply"));
  EXPECT_EQ(m.triangles.size(), 4u);
  EXPECT_EQ(m.vertices.size(), 4u);
  EXPECT_TRUE(CheckMesh(m).closed);
}

TEST(MeshBadInput, AssimpInvalidModelsNeverCrash) {
  const std::string dir = "/usr/share/assimp/models/invalid";
  if (!std::filesystem::exists(dir)) GTEST_SKIP() << "assimp-testmodels not installed";
  int errors = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().extension() == ".txt") continue;
    try {
      LoadMesh(e.path().string());
    } catch (const base::InputError&) {
      ++errors;
    }
  }
  // all but malformed2.obj (a valid cube with a missing material) are rejected
  EXPECT_GE(errors, 13);
}

TEST(SampleSurface, PointsLieOnTheSurfaceWithOutwardNormals) {
  const base::PointCloud c = SampleSurface(MakeIcosphere(0.05, 3), 2000, 11);
  ASSERT_EQ(c.size(), 2000u);
  for (size_t i = 0; i < c.size(); ++i) {
    EXPECT_NEAR(c.points[i].norm(), 0.05f, 0.0015f);
    EXPECT_GT(c.normals[i].dot(c.points[i].normalized()), 0.99f);
  }
  const base::PointCloud again = SampleSurface(MakeIcosphere(0.05, 3), 2000, 11);
  EXPECT_EQ(again.points, c.points);
}

}  // namespace
}  // namespace graspsim::sim
