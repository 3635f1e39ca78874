// Runs the built graspsim binary: exit codes, one-line errors, inspect JSON.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "planner/cloud.h"
#include "sim/mesh.h"
#include "tests/fixture.h"

namespace graspsim {
namespace {

using graspsim::testing::CountLines;
using graspsim::testing::RunGraspsim;
using graspsim::testing::SourcePath;
using graspsim::testing::TempDir;

TEST(Cli, HelpAndUsage) {
  auto r = RunGraspsim("--help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("inspect"), std::string::npos);
  r = RunGraspsim("inspect --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("--density"), std::string::npos);
  EXPECT_EQ(RunGraspsim("").exit_code, 2);
  EXPECT_EQ(RunGraspsim("no-such-command").exit_code, 2);
  EXPECT_EQ(RunGraspsim("inspect").exit_code, 2);
  EXPECT_EQ(RunGraspsim("inspect x.stl --density -1").exit_code, 2);
}

TEST(Cli, InspectBoxMesh) {
  const auto r = RunGraspsim("inspect '" + SourcePath("models/box.stl") + "' --density 500");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["kind"], "mesh");
  EXPECT_EQ(j["triangles"], 12);
  EXPECT_EQ(j["vertices"], 8);
  EXPECT_TRUE(j["closed"].get<bool>());
  EXPECT_NEAR(j["volume_m3"].get<double>(), 0.08 * 0.06 * 0.04, 1e-9);
  EXPECT_NEAR(j["mass_kg"].get<double>(), 500 * 0.08 * 0.06 * 0.04, 1e-6);
  EXPECT_NEAR(j["surface_area_m2"].get<double>(), 2 * (0.08 * 0.06 + 0.08 * 0.04 + 0.06 * 0.04), 1e-8);
  const double m = 500 * 0.08 * 0.06 * 0.04;
  EXPECT_NEAR(j["inertia_kg_m2"][0][0].get<double>(), m * (0.06 * 0.06 + 0.04 * 0.04) / 12, 1e-9);
}

TEST(Cli, InspectScaleAndOpenMesh) {
  TempDir tmp;
  sim::TriangleMesh open = sim::MakeBox({100, 100, 100});
  open.triangles.pop_back();
  sim::SaveMeshStl(tmp.file("open_mm.stl"), open);
  const auto r = RunGraspsim("inspect " + tmp.file("open_mm.stl") + " --scale 0.001");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_FALSE(j["closed"].get<bool>());
  EXPECT_TRUE(j["volume_m3"].is_null());
  EXPECT_TRUE(j["inertia_kg_m2"].is_null());
  EXPECT_NE(j["mass_properties_unavailable"].get<std::string>().find("not closed"), std::string::npos);
  EXPECT_NEAR(j["bounds"]["size"][0].get<double>(), 0.1, 1e-9);
  // what physics uses: the box with its missing triangle capped
  EXPECT_EQ(j["simulated"]["surrogate"], "capped");
  EXPECT_NEAR(j["simulated"]["volume_m3"].get<double>(), 1e-3, 1e-9);
  EXPECT_NEAR(j["simulated"]["volume_to_hull"].get<double>(), 1.0, 1e-6);
  EXPECT_EQ(j["weld"]["tolerance_relative"], 1e-5);
}

TEST(Cli, ZeroAreaTrianglesGiveTheSameOneWarningInEveryCommand) {
  TempDir tmp;
  // a 4 cm cube and one zero-area triangle
  graspsim::testing::WriteText(
      tmp.file("cube.obj"),
      "v 0 0 0\nv 0.04 0 0\nv 0.04 0.04 0\nv 0 0.04 0\nv 0 0 0.04\nv 0.04 0 0.04\nv 0.04 0.04 0.04\nv 0 0.04 0.04\n"
      "v 0.02 0 0\nf 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\n"
      "f 4 1 5\nf 4 5 8\nf 1 9 2\n");
  const std::string line = "warning: " + tmp.file("cube.obj") + ": dropped 1 of 13 triangles of zero area";
  for (const std::string& args :
       {"inspect " + tmp.file("cube.obj"),
        "view --mesh " + tmp.file("cube.obj") + " --pose 0,0,0.6,0,0,0 --out " + tmp.file("v.pcd")}) {
    const auto r = RunGraspsim(args);
    ASSERT_EQ(r.exit_code, 0) << args << "\n" << r.err;
    size_t count = 0;
    for (size_t at = r.err.find(line); at != std::string::npos; at = r.err.find(line, at + 1)) ++count;
    EXPECT_EQ(count, 1u) << args << "\n" << r.err;
  }
}

TEST(Cli, InspectCloud) {
  TempDir tmp;
  base::PointCloud c;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j) c.points.emplace_back(0.01f * i, 0.01f * j, 0.5f);
  SaveCloud(tmp.file("grid.pcd"), c);
  SaveCloud(tmp.file("grid.ply"), c);
  for (const char* f : {"grid.pcd", "grid.ply"}) {
    const auto r = RunGraspsim("inspect " + tmp.file(f));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["kind"], "cloud");
    EXPECT_EQ(j["points"], 100);
    EXPECT_EQ(j["nonfinite_points"], 0);
    EXPECT_FALSE(j["has_normals"].get<bool>());
    EXPECT_NEAR(j["mean_spacing_m"].get<double>(), 0.01, 1e-6);
    EXPECT_NEAR(j["bounds"]["max"][1].get<double>(), 0.09, 1e-6);
  }
}

TEST(Cli, BadInputIsOneLineAndExitTwo) {
  TempDir tmp;
  graspsim::testing::WriteText(tmp.file("empty.stl"), "");
  graspsim::testing::WriteText(tmp.file("bad.pcd"), "VERSION .7\nFIELDS x y z\nPOINTS 100\nDATA binary\nxx");
  graspsim::testing::WriteText(tmp.file("bad.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
  std::filesystem::create_directory(tmp.file("folder.stl"));
  for (const std::string f : {"missing.stl", "empty.stl", "bad.pcd", "bad.obj", "folder.stl"}) {
    const auto r = RunGraspsim("inspect " + tmp.file(f));
    EXPECT_EQ(r.exit_code, 2) << f;
    EXPECT_EQ(CountLines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(tmp.file(f)), std::string::npos) << r.err;
    EXPECT_TRUE(r.out.empty());
  }
}

TEST(Cli, UnwritableOutputFailsAndWritesNothing) {
  TempDir tmp;
  const auto r = RunGraspsim("inspect '" + SourcePath("models/box.stl") + "' --out " + tmp.file("no/dir/x.json"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(CountLines(r.err), 1) << r.err;
  const auto ok = RunGraspsim("inspect '" + SourcePath("models/box.stl") + "' --out " + tmp.file("x.json"));
  EXPECT_EQ(ok.exit_code, 0);
  EXPECT_EQ(nlohmann::json::parse(graspsim::testing::ReadText(tmp.file("x.json")))["triangles"], 12);
  // a failing run does not touch an existing output
  graspsim::testing::WriteText(tmp.file("keep.json"), "old");
  const auto bad = RunGraspsim("inspect " + tmp.file("missing.stl") + " --out " + tmp.file("keep.json"));
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_EQ(graspsim::testing::ReadText(tmp.file("keep.json")), "old");
}

}  // namespace
}  // namespace graspsim
