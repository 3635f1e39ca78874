// Real-file meshes become solids: tolerant welding closes float32 seams, open shells get a
// documented closed surrogate whose mass matches the closed part's, a scene's inertia overrides,
// and a bad inertia is refused with the file and line.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>

#include "base/diagnostics.h"
#include "base/error.h"
#include "sim/mass_properties.h"
#include "sim/mesh.h"
#include "sim/scene.h"
#include "sim/world_model.h"
#include "tests/fixture.h"

namespace graspsim::sim {
namespace {

using graspsim::testing::SourcePath;
using graspsim::testing::TempDir;
using graspsim::testing::WriteText;

// UV sphere (lat-long grid); `hemisphere` keeps z >= 0 only and leaves the equator open.
// Each ring repeats its first vertex at 2*pi (the seam), as exporters do.
TriangleMesh UvSphere(double r, int rings, int segments, bool hemisphere = false) {
  TriangleMesh m;
  const int first_ring = 0, last_ring = hemisphere ? rings / 2 : rings;
  auto vertex = [&](int i, int j) {
    const double theta = M_PI * i / rings, phi = 2.0 * M_PI * j / segments;  // j == segments: the seam copy
    return Eigen::Vector3d(r * std::sin(theta) * std::cos(phi), r * std::sin(theta) * std::sin(phi),
                           r * std::cos(theta));
  };
  for (int i = first_ring; i <= last_ring; ++i)
    for (int j = 0; j <= segments; ++j) m.vertices.push_back(vertex(i, j));
  auto idx = [&](int i, int j) { return (i - first_ring) * (segments + 1) + j; };
  for (int i = first_ring; i < last_ring; ++i)
    for (int j = 0; j < segments; ++j) {
      const int a = idx(i, j), b = idx(i + 1, j), c = idx(i + 1, j + 1), d = idx(i, j + 1);
      if (i != 0) m.triangles.emplace_back(a, b, d);
      if (i + 1 != rings) m.triangles.emplace_back(b, c, d);
    }
  return m;
}

// binary STL in float32: every triangle writes its own corners
void WriteStlFloat32(const std::string& path, const TriangleMesh& m) {
  std::string buf(80, '\0');
  auto put_u32 = [&](uint32_t v) { buf.append(reinterpret_cast<const char*>(&v), 4); };
  auto put_f = [&](float v) { buf.append(reinterpret_cast<const char*>(&v), 4); };
  put_u32(static_cast<uint32_t>(m.triangles.size()));
  for (const auto& t : m.triangles) {
    for (int k = 0; k < 3; ++k) put_f(0.0f);
    for (int k = 0; k < 3; ++k)
      for (int c = 0; c < 3; ++c) put_f(static_cast<float>(m.vertices[t[k]][c]));
    buf.append(2, '\0');
  }
  WriteText(path, buf);
}

double PolyhedronVolume(const TriangleMesh& m) {
  double v = 0;
  for (const auto& t : m.triangles) v += m.vertices[t[0]].dot(m.vertices[t[1]].cross(m.vertices[t[2]])) / 6.0;
  return std::abs(v);
}

TEST(Welding, Float32UvSphereWithSeamNoiseIsClosed) {
  TempDir tmp;
  TriangleMesh sphere = UvSphere(0.05, 24, 48);
  // seam copies differ from the first vertex of their ring by rounding (sin(2 pi) = -2.4e-16, not 0)
  ASSERT_NE(sphere.vertices[48 + 1 + 48].y(), sphere.vertices[48 + 1].y());
  WriteStlFloat32(tmp.file("uv.stl"), sphere);
  MeshLoadReport report;
  MeshLoadOptions o;
  o.report = &report;
  const TriangleMesh m = LoadMesh(tmp.file("uv.stl"), o);
  const MeshCheck c = CheckMesh(m);
  EXPECT_TRUE(c.closed) << c.boundary_edges << " boundary edges";
  EXPECT_TRUE(c.consistently_oriented);
  EXPECT_EQ(c.boundary_edges, 0u);
  EXPECT_GT(report.welded_vertices, 0u);
  EXPECT_NEAR(report.weld_tolerance_m, kWeldToleranceRelative * std::sqrt(3.0) * 0.1, 1e-9);
  // a closed sphere of 24x48: 2 poles + 23 rings of 48
  EXPECT_EQ(m.vertices.size(), 2u + 23u * 48u);
  const auto mp = ComputeMassProperties(m, 1000.0);
  ASSERT_TRUE(mp);
  const double polyhedron = PolyhedronVolume(UvSphere(0.05, 24, 48));
  EXPECT_NEAR(mp->volume_m3 / polyhedron, 1.0, 1e-3);
}

TEST(Welding, DistinctVerticesFartherThanTheToleranceStayApart) {
  TriangleMesh m = MakeBox({0.1, 0.1, 0.1});
  m.vertices.push_back(m.vertices[0] + Eigen::Vector3d(1e-4, 0, 0));  // 0.1 mm: far above 1e-5 * 0.17 m
  m.vertices.push_back(m.vertices[0] + Eigen::Vector3d(1e-7, 0, 0));  // 0.1 um: below it
  EXPECT_EQ(WeldVertices(m, kWeldToleranceRelative * Bounds(m).diagonal().norm()), 1u);
  EXPECT_EQ(m.vertices.size(), 9u);
}

TEST(Surrogate, ClosedMeshIsItsOwnSolid) {
  const auto s = SolidFromMesh(MakeBox({0.1, 0.2, 0.3}), 1000.0);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->surrogate, "none");
  EXPECT_TRUE(s->note.empty());
  EXPECT_NEAR(s->mass.volume_m3, 0.006, 1e-12);
  EXPECT_NEAR(s->hull_volume_m3, 0.006, 1e-12);
}

TEST(Surrogate, OpenHemisphereShellIsCappedToTheSolidHemisphere) {
  const TriangleMesh shell = UvSphere(0.05, 24, 48, /*hemisphere=*/true);
  TriangleMesh welded = shell;
  WeldVertices(welded, 1e-9);
  ASSERT_FALSE(CheckMesh(welded).closed);
  const auto s = SolidFromMesh(welded, 1000.0);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->surrogate, "capped");
  EXPECT_EQ(s->holes_capped, 1u);
  EXPECT_NE(s->note.find("not closed"), std::string::npos);
  EXPECT_NE(s->note.find("% of its convex hull"), std::string::npos);
  // the closed part: the same shell with its equator disk (the polyhedral hemisphere)
  // (the cones from the origin over the open shell: the disk through the origin adds none)
  const double closed = PolyhedronVolume(shell);
  EXPECT_NEAR(s->mass.volume_m3 / closed, 1.0, 1e-3);
  // solid hemisphere: centre of mass at 3r/8 on the axis (polyhedral: within 1%)
  EXPECT_NEAR(s->mass.com_O.z(), 3.0 * 0.05 / 8.0, 0.01 * 0.05);
  EXPECT_NEAR(s->mass.com_O.x(), 0.0, 1e-9);
}

TEST(Surrogate, OpenBoxMissingOneFaceGetsTheClosedBoxsMassProperties) {
  const TriangleMesh box = MakeBox({0.1, 0.2, 0.3});
  TriangleMesh open = box;
  open.triangles.erase(open.triangles.begin(), open.triangles.begin() + 2);  // the -z face
  const auto s = SolidFromMesh(open, 500.0);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->surrogate, "capped");
  const auto closed = ComputeMassProperties(box, 500.0);
  ASSERT_TRUE(closed);
  EXPECT_NEAR(s->mass.mass_kg, closed->mass_kg, 1e-9 * closed->mass_kg);
  EXPECT_LT((s->mass.com_O - closed->com_O).norm(), 1e-9);
  EXPECT_LT((s->mass.inertia_com - closed->inertia_com).norm(), 1e-6 * closed->inertia_com.norm());
}

TEST(Surrogate, SphereWithAHoleIsCappedWithinOnePercent) {
  TriangleMesh sphere = MakeIcosphere(0.05, 3);
  const auto closed = ComputeMassProperties(sphere, 1000.0);
  ASSERT_TRUE(closed);
  // remove every triangle touching vertex 0: a hole of 5-6 triangles
  TriangleMesh holed = sphere;
  holed.triangles.erase(std::remove_if(holed.triangles.begin(), holed.triangles.end(),
                                       [](const Eigen::Vector3i& t) { return (t.array() == 0).any(); }),
                        holed.triangles.end());
  ASSERT_LT(holed.triangles.size(), sphere.triangles.size());
  const auto s = SolidFromMesh(holed, 1000.0);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->surrogate, "capped");
  EXPECT_NEAR(s->mass.mass_kg / closed->mass_kg, 1.0, 0.01);
  EXPECT_LT((s->mass.com_O - closed->com_O).norm(), 0.01 * 0.05);
}

TEST(Surrogate, MisorientedTrianglesAreTurned) {
  TriangleMesh box = MakeBox({0.1, 0.1, 0.1});
  std::swap(box.triangles[3][1], box.triangles[3][2]);
  std::swap(box.triangles[7][1], box.triangles[7][2]);
  ASSERT_FALSE(CheckMesh(box).consistently_oriented);
  const auto s = SolidFromMesh(box, 1000.0);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->surrogate, "reoriented");
  EXPECT_EQ(s->flipped_triangles, 2u);
  EXPECT_NEAR(s->mass.volume_m3, 1e-3, 1e-12);
}

TEST(Surrogate, SeveralShellsEachTurnedOutward) {
  TriangleMesh two = MakeBox({0.1, 0.1, 0.1});
  TriangleMesh inward = TransformMesh(MakeBox({0.1, 0.1, 0.1}), Eigen::Isometry3d(Eigen::Translation3d(0.3, 0, 0)));
  for (auto& t : inward.triangles) std::swap(t[1], t[2]);
  AppendMesh(two, inward);
  const auto s = SolidFromMesh(two, 1000.0);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->shells, 2u);
  EXPECT_NEAR(s->mass.volume_m3, 2e-3, 1e-12);
  EXPECT_NEAR(s->mass.com_O.x(), 0.15, 1e-9);
}

TEST(Surrogate, FlatSheetHasNoSolidAndMobiusFallsBackToTheHull) {
  TriangleMesh sheet;
  sheet.vertices = {{0, 0, 0}, {0.1, 0, 0}, {0.1, 0.1, 0}, {0, 0.1, 0}};
  sheet.triangles = {{0, 1, 2}, {0, 2, 3}};
  EXPECT_FALSE(SolidFromMesh(sheet, 1000.0));

  // Möbius strip: no consistent orientation
  TriangleMesh strip;
  const int n = 24;
  for (int i = 0; i < n; ++i) {
    const double u = 2 * M_PI * i / n;
    for (double v : {-0.02, 0.02})
      strip.vertices.emplace_back((0.1 + v * std::cos(u / 2)) * std::cos(u), (0.1 + v * std::cos(u / 2)) * std::sin(u),
                                  v * std::sin(u / 2));
  }
  for (int i = 0; i < n; ++i) {
    const int a = 2 * i, b = 2 * i + 1;
    int c = 2 * ((i + 1) % n), d = c + 1;
    if (i == n - 1) std::swap(c, d);  // the half twist
    strip.triangles.emplace_back(a, c, b);
    strip.triangles.emplace_back(b, c, d);
  }
  EXPECT_FALSE(OrientConsistently(strip));
  const auto s = SolidFromMesh(strip, 1000.0);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->surrogate, "hull");
  EXPECT_NEAR(s->mass.volume_m3, s->hull_volume_m3, 1e-12);
  EXPECT_NE(s->note.find("convex hull"), std::string::npos);
}

TEST(ConvexHullMesh, IsClosedWithTheHullsVolume) {
  // exact: the hull's vertices are the input points, not Bullet's fixed-point copies of them
  const TriangleMesh hull = ConvexHullMesh(MakeCylinder(0.05, 0.2, 32).vertices);
  EXPECT_TRUE(CheckMesh(hull).closed);
  const auto mp = IntegrateMassProperties(hull, 1.0);
  ASSERT_TRUE(mp);
  const double polygon = 0.5 * 32 * 0.05 * 0.05 * std::sin(2 * M_PI / 32) * 0.2;
  EXPECT_NEAR(mp->volume_m3, polygon, 1e-12);
}

TEST(Inertia, ProblemsAreNamed) {
  EXPECT_EQ(InertiaProblem(Eigen::Vector3d(1, 2, 2.5).asDiagonal()), "");
  Eigen::Matrix3d asym = Eigen::Matrix3d::Identity();
  asym(0, 1) = 0.1;
  EXPECT_NE(InertiaProblem(asym).find("not symmetric"), std::string::npos);
  EXPECT_NE(InertiaProblem(Eigen::Vector3d(1, -1, 1).asDiagonal()).find("not positive definite"), std::string::npos);
  EXPECT_NE(InertiaProblem(Eigen::Vector3d(1, 1, 3).asDiagonal()).find("triangle inequality"), std::string::npos);
}

TEST(ScaleAdvice, MillimetresAndInchesAreSuggested) {
  const Eigen::AlignedBox3d mm(Eigen::Vector3d::Zero(), Eigen::Vector3d(150, 80, 40));
  EXPECT_NE(ScaleAdvice(mm).find("scale 0.001"), std::string::npos) << ScaleAdvice(mm);
  const Eigen::AlignedBox3d inch(Eigen::Vector3d::Zero(), Eigen::Vector3d(6, 3, 2));
  EXPECT_NE(ScaleAdvice(inch).find("scale 0.0254"), std::string::npos) << ScaleAdvice(inch);
  EXPECT_EQ(ScaleAdvice(Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.15, 0.08, 0.04))), "");
}

TEST(ScaleAdvice, MillimetrePartsOfAnySizeAreAdvisedMillimetresFirst) {
  auto advice = [](double x, double y, double z) {
    return ScaleAdvice(Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), Eigen::Vector3d(x, y, z)));
  };
  // a 6.35 mm nut drawn in millimetres (issue 36: the advice was "centimetres or inches")
  const std::string nut = advice(6.35, 6.35, 3.2);
  EXPECT_EQ(nut.find("in millimetres (scale 0.001: 0.00635 m)"), nut.find("if it is ") + 9) << nut;
  // a 300 mm bracket: millimetres only (3 m in centimetres, 7.6 m in inches are no parts)
  const std::string bracket = advice(300, 40, 20);
  EXPECT_NE(bracket.find("in millimetres (scale 0.001: 0.3 m)"), std::string::npos) << bracket;
  EXPECT_EQ(bracket.find("centimetres"), std::string::npos) << bracket;
  EXPECT_EQ(bracket.find("inches"), std::string::npos) << bracket;
  // the same nut in metres is a small part, not a unit problem; 0.3 mm is one
  EXPECT_EQ(advice(0.00635, 0.00635, 0.0032), "");
  EXPECT_NE(advice(0.0003, 0.0002, 0.0001).find("scale 1000"), std::string::npos);
}

std::string SceneWith(const std::string& mesh, const std::string& extra) {
  return "hand: {urdf: " + SourcePath("urdf/nuaa_hand.urdf") + "}\nobjects:\n  - name: part\n    mesh: " + mesh +
         "\n    pose: {xyz: [0, 0, 0]}\n" + extra;
}

TEST(WorldModelSolid, OpenMeshSimulatesWithOneWarningAndSceneInertiaOverrides) {
  TempDir tmp;
  TriangleMesh open = MakeBox({0.04, 0.06, 0.1});
  open.triangles.erase(open.triangles.begin(), open.triangles.begin() + 2);
  SaveMeshStl(tmp.file("open.stl"), open);
  WriteText(tmp.file("s.yaml"), SceneWith(tmp.file("open.stl"), "    density: 1000\n"));
  base::Diagnostics diag;
  const auto w = WorldModel::Compile(LoadScene(tmp.file("s.yaml")), &diag);
  EXPECT_EQ(w->target().surrogate, "capped");
  EXPECT_NEAR(w->target().mass_kg, 0.04 * 0.06 * 0.1 * 1000.0, 1e-6);  // float32 STL
  int surrogate_warnings = 0;
  for (const auto& line : diag.warnings())
    if (line.find("holes capped") != std::string::npos) ++surrogate_warnings;
  EXPECT_EQ(surrogate_warnings, 1);

  // the scene's inertia (about the COM, axes of O) and centre of mass win
  WriteText(
      tmp.file("i.yaml"),
      SceneWith(tmp.file("open.stl"),
                "    mass: 2.0\n    center_of_mass: [0.001, 0, 0]\n    inertia: [0.004, 0.003, 0.002, 0, 0, 0]\n"));
  const auto wi = WorldModel::Compile(LoadScene(tmp.file("i.yaml")));
  EXPECT_NEAR(wi->target().mass_kg, 2.0, 1e-12);
  EXPECT_TRUE(wi->target().inertia_overridden);
  Eigen::Vector3d moments = wi->target().inertia_B;
  std::sort(moments.data(), moments.data() + 3);
  EXPECT_NEAR(moments[0], 0.002, 1e-12);
  EXPECT_NEAR(moments[1], 0.003, 1e-12);
  EXPECT_NEAR(moments[2], 0.004, 1e-12);
  EXPECT_NEAR(wi->target().X_OB.translation().x(), 0.001, 1e-12);
}

TEST(WorldModelSolid, FlatMeshNeedsTheScenesMassProperties) {
  TempDir tmp;
  TriangleMesh sheet;
  sheet.vertices = {{0, 0, 0}, {0.1, 0, 0}, {0.1, 0.1, 0}, {0, 0.1, 0}};
  sheet.triangles = {{0, 1, 2}, {0, 2, 3}};
  SaveMeshStl(tmp.file("sheet.stl"), sheet);
  WriteText(tmp.file("s.yaml"), SceneWith(tmp.file("sheet.stl"), ""));
  try {
    WorldModel::Compile(LoadScene(tmp.file("s.yaml")));
    FAIL() << "a flat mesh compiled";
  } catch (const base::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("encloses no volume"), std::string::npos) << e.what();
  }
}

TEST(SceneInertia, BadInertiaIsRefusedWithFileAndLine) {
  TempDir tmp;
  const std::string mesh = SourcePath("models/oru_box.stl");
  struct Case {
    std::string inertia, expect;
  };
  for (const Case& c : {Case{"[0.001, 0.001, 0.003, 0, 0, 0]", "triangle inequality"},
                        Case{"[[0.001, 0.0002, 0], [0, 0.001, 0], [0, 0, 0.001]]", "not symmetric"},
                        Case{"[0.001, -0.001, 0.001, 0, 0, 0]", "not positive definite"}, Case{"[1, 2]", "3x3"}}) {
    WriteText(tmp.file("s.yaml"), SceneWith(mesh, "    mass: 1\n    inertia: " + c.inertia + "\n"));
    try {
      LoadScene(tmp.file("s.yaml"));
      FAIL() << c.inertia << " accepted";
    } catch (const base::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(c.expect), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("s.yaml:"), std::string::npos) << e.what();
    }
  }
  // an inertia without a mass is ambiguous
  WriteText(tmp.file("s.yaml"), SceneWith(mesh, "    inertia: [0.001, 0.001, 0.001, 0, 0, 0]\n"));
  EXPECT_THROW(LoadScene(tmp.file("s.yaml")), base::InputError);
}

TEST(RealMeshes, AssimpOpenMeshesGetASurrogate) {
  const std::string path = "/usr/share/assimp/models/STL/sphereWithHole.stl";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "assimp-testmodels not installed";
  const TriangleMesh m = LoadMesh(path);
  ASSERT_FALSE(CheckMesh(m).closed);
  const auto s = SolidFromMesh(m, 1000.0);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->surrogate, "capped");
  // nearly a ball: the capped solid is close to the ball of the same size, and inside its hull
  const double r = 0.5 * Bounds(m).sizes().maxCoeff();
  const double ball = 4.0 / 3.0 * M_PI * r * r * r;
  EXPECT_GT(s->mass.volume_m3 / ball, 0.8);
  EXPECT_LE(s->mass.volume_m3, s->hull_volume_m3 * 1.001);
}

}  // namespace
}  // namespace graspsim::sim
