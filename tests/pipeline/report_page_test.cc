// report.html stays small for a finely meshed part: its meshes are drawn lighter, physics keeps the full mesh.
#include <gtest/gtest.h>

#include <string>

#include "pipeline/report_html.h"
#include "sim/mesh.h"
#include "sim/scene.h"
#include "sim/world_model.h"
#include "tests/fixture.h"

namespace graspsim {
namespace {

using graspsim::testing::SourcePath;
using graspsim::testing::TempDir;

// a closed box of `size` whose every face is an n x n grid of squares (12 n^2 triangles, outward)
sim::TriangleMesh GridBox(const Eigen::Vector3d& size, int n) {
  sim::TriangleMesh m;
  for (int axis = 0; axis < 3; ++axis)
    for (const int side : {-1, 1}) {
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      const int base = static_cast<int>(m.vertices.size());
      for (int i = 0; i <= n; ++i)
        for (int j = 0; j <= n; ++j) {
          Eigen::Vector3d p;
          p[axis] = 0.5 * side * size[axis];
          p[u] = (static_cast<double>(i) / n - 0.5) * size[u];
          p[v] = (static_cast<double>(j) / n - 0.5) * size[v];
          m.vertices.push_back(p);
        }
      const auto at = [&](int i, int j) { return base + i * (n + 1) + j; };
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          // u x v is +axis: counter-clockwise from outside on the + side, reversed on the - side
          const Eigen::Vector3i a(at(i, j), at(i + 1, j), at(i + 1, j + 1)),
              b(at(i, j), at(i + 1, j + 1), at(i, j + 1));
          m.triangles.push_back(side > 0 ? a : Eigen::Vector3i(a[0], a[2], a[1]));
          m.triangles.push_back(side > 0 ? b : Eigen::Vector3i(b[0], b[2], b[1]));
        }
    }
  sim::WeldVertices(m, 1e-9);
  return m;
}

TEST(ReportPage, APartOf200kTrianglesMakesAPageUnder5MB) {
  TempDir tmp;
  const std::string stl = tmp.file("box.stl");
  sim::SaveMeshStl(stl, GridBox({0.05, 0.03, 0.04}, 130));  // 202800 triangles
  sim::Scene scene = sim::LoadScene(SourcePath("scenes/pinch_test.yaml"));
  for (auto& o : scene.objects)
    if (o.target) o.mesh = stl;
  const auto world = sim::WorldModel::Compile(scene);
  ASSERT_GT(world->target().mesh_O.triangles.size(), 200000u);  // physics has the full mesh
  pipeline::SnapshotInputs in;
  in.world = world.get();
  const nlohmann::json data = pipeline::ReportPageData(in, nlohmann::json::object());
  const size_t shown = data["target_triangles"]["shown"].get<size_t>();
  EXPECT_EQ(data["target_triangles"]["mesh"].get<size_t>(), world->target().mesh_O.triangles.size());
  EXPECT_LE(shown, pipeline::kReportMeshTriangles);
  EXPECT_EQ(data["scene_meshes"][scene.target_index]["f"].size(), 3 * shown);
  const std::string page = pipeline::ReportPageHtml(data, "null");
  EXPECT_LT(page.size(), 5u * 1000 * 1000) << page.size() << " bytes";
}

}  // namespace
}  // namespace graspsim
