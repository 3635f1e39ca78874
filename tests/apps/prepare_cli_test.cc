// graspsim prepare: what the simulator uses for a mesh (the world model's code), its picture, the
// decomposition cache across processes, and bad input as one line with exit 2.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "sim/collision_shapes.h"
#include "sim/mesh.h"
#include "sim/render.h"
#include "tests/fixture.h"

namespace graspsim {
namespace {

using testing::CountLines;
using testing::RunGraspsim;
using testing::TempDir;

// an L of 8 x 6 cm, 3 cm thick: concave (its hull bridges the notch)
sim::TriangleMesh LPart() {
  const std::vector<Eigen::Vector2d> outline = {{0, 0}, {0.08, 0}, {0.08, 0.02}, {0.02, 0.02}, {0.02, 0.06}, {0, 0.06}};
  return sim::MakeExtrusion(outline, {0.01, 0.01}, 0.03, 2, 2);
}

nlohmann::json Parse(const testing::CommandResult& r) { return nlohmann::json::parse(r.out); }

TEST(PrepareCli, ConcavePartIsDecomposedPicturedAndCachedAcrossProcesses) {
  TempDir tmp;
  sim::SaveMeshStl(tmp.file("l.stl"), LPart());
  const std::string args = "prepare " + tmp.file("l.stl") + " --cache " + tmp.file("cache") + " --density 2700";
  const auto first = RunGraspsim(args + " --out " + tmp.file("out"));
  ASSERT_EQ(first.exit_code, 0) << first.err;
  const auto j = Parse(first);
  EXPECT_EQ(j["solid"]["surrogate"], "none");
  const double volume = 0.08 * 0.06 * 0.03 - 0.06 * 0.04 * 0.03;
  EXPECT_NEAR(j["solid"]["volume_m3"].get<double>(), volume, 1e-9);
  EXPECT_NEAR(j["solid"]["mass_kg"].get<double>(), 2700 * volume, 1e-5);
  const auto& c = j["collision"];
  EXPECT_EQ(c["method"], "vhacd");
  EXPECT_FALSE(c["convex"].get<bool>());
  EXPECT_GE(c["parts"].get<int>(), 2);
  EXPECT_NEAR(c["hull_volume_ratio"].get<double>(), 1.5, 1e-3);  // the hull would fill half the notch
  EXPECT_LT(c["parts_volume_ratio"].get<double>(), 1.2);         // the parts do not
  EXPECT_LT(c["max_hulls_to_mesh_mm"].get<double>(), 5.0);
  EXPECT_FALSE(c["from_cache"].get<bool>());
  // the summary on disk is the one printed; the picture is 2x2 panels of 640x480
  EXPECT_EQ(nlohmann::json::parse(testing::ReadText(tmp.file("out/prepare.json")))["collision"]["parts"], c["parts"]);
  const sim::Image png = sim::LoadPng(tmp.file("out/parts.png"));
  EXPECT_EQ(png.width, 1280);
  EXPECT_EQ(png.height, 960);
  // top-left (the grey mesh) and bottom-left (coloured parts) both draw something
  int grey = 0, coloured = 0;
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u) {
      const uint8_t* top = png.at(u, v);
      const uint8_t* bottom = png.at(u, v + 480);
      if (top[0] < 250 && top[0] == top[1] && top[1] == top[2]) ++grey;
      if (bottom[0] < 250 && (bottom[0] != bottom[1] || bottom[1] != bottom[2])) ++coloured;
    }
  EXPECT_GT(grey, 5000);
  EXPECT_GT(coloured, 5000);

  // a second process reads the same decomposition from the cache
  const auto second = RunGraspsim(args);
  ASSERT_EQ(second.exit_code, 0) << second.err;
  const auto k = Parse(second);
  EXPECT_TRUE(k["collision"]["from_cache"].get<bool>());
  EXPECT_EQ(k["collision"]["parts"], c["parts"]);
  EXPECT_EQ(k["collision"]["max_hulls_to_mesh_mm"], c["max_hulls_to_mesh_mm"]);
  // --no-cache computes again
  const auto third = RunGraspsim("prepare " + tmp.file("l.stl") + " --no-cache");
  ASSERT_EQ(third.exit_code, 0) << third.err;
  EXPECT_FALSE(Parse(third)["collision"]["from_cache"].get<bool>());
  EXPECT_EQ(Parse(third)["collision"]["parts"], c["parts"]);
}

TEST(PrepareCli, OpenMeshGetsItsSurrogateWithOneWarning) {
  TempDir tmp;
  sim::TriangleMesh open = sim::MakeBox({0.05, 0.05, 0.05});
  open.triangles.pop_back();
  open.triangles.pop_back();
  sim::SaveMeshStl(tmp.file("open.stl"), open);
  const auto r = RunGraspsim("prepare " + tmp.file("open.stl") + " --no-cache");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = Parse(r);
  EXPECT_FALSE(j["mesh"]["closed"].get<bool>());
  EXPECT_EQ(j["solid"]["surrogate"], "capped");
  EXPECT_NEAR(j["solid"]["volume_m3"].get<double>(), 1.25e-4, 1e-9);
  EXPECT_EQ(j["collision"]["method"], "hull");  // a box: one hull
  EXPECT_EQ(CountLines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("holes capped"), std::string::npos) << r.err;
}

TEST(PrepareCli, BadInputIsOneLineAndExit2WithNothingWritten) {
  TempDir tmp;
  sim::SaveMeshStl(tmp.file("box.stl"), sim::MakeBox({0.05, 0.05, 0.05}));
  testing::WriteText(tmp.file("nan.obj"), "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  testing::WriteText(tmp.file("flat.obj"), "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nf 1 2 3\n");
  testing::WriteText(tmp.file("none.obj"), "v 0 0 0\nv 0.1 0 0\nv 0.2 0 0\nf 1 2 3\n");
  struct Case {
    std::string args, fragment;
  };
  for (const Case& c : {Case{"prepare " + tmp.file("box.stl") + " --scale 0", "scale"},
                        Case{"prepare " + tmp.file("box.stl") + " --scale nan", "scale"},
                        Case{"prepare " + tmp.file("nan.obj"), "nan.obj"},
                        Case{"prepare " + tmp.file("flat.obj"), "encloses no volume"},
                        Case{"prepare " + tmp.file("none.obj"), "no triangle has a non-zero area"},
                        Case{"prepare " + tmp.file("box.stl") + " --max-parts 0", "max_parts"}}) {
    const auto r = RunGraspsim(c.args + " --no-cache --out " + tmp.file("never"));
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.err;
    EXPECT_EQ(CountLines(r.err), 1) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find(c.fragment), std::string::npos) << c.args << "\n" << r.err;
    EXPECT_FALSE(std::filesystem::exists(tmp.file("never/prepare.json"))) << c.args;
  }
  // a cache folder that cannot be used: one warning, the answer still comes
  testing::WriteText(tmp.file("not_a_folder"), "x");
  const auto r = RunGraspsim("prepare " + tmp.file("box.stl") + " --cache " + tmp.file("not_a_folder") + "/sub");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(Parse(r)["solid"]["surrogate"], "none");
}

}  // namespace
}  // namespace graspsim
