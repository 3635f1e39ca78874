// Limits instead of hangs, clouds PCL cannot handle, one error format (docs/limits.md): each case
// rebuilds the exact input, and asserts exit 2, one line on stderr "graspsim: ..." naming the
// file or flag and the bound, and no output written.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "../fixture.h"
#include "planner/cloud.h"
#include "sim/mesh.h"

namespace graspsim {
namespace {

namespace fs = std::filesystem;
using testing::CommandResult;
using testing::CountLines;
using testing::RunGraspsim;
using testing::SourcePath;
using testing::TempDir;
using testing::WriteText;

::testing::AssertionResult OneLineError(const CommandResult& r, const std::string& names, const std::string& bound) {
  if (r.exit_code != 2) return ::testing::AssertionFailure() << "exit " << r.exit_code << ": " << r.err;
  if (CountLines(r.err) != 1) return ::testing::AssertionFailure() << "not one line: " << r.err;
  if (r.err.rfind("graspsim: ", 0) != 0) return ::testing::AssertionFailure() << "no 'graspsim: ': " << r.err;
  if (r.err.find(names) == std::string::npos) return ::testing::AssertionFailure() << "no '" << names << "': " << r.err;
  if (r.err.find(bound) == std::string::npos) return ::testing::AssertionFailure() << "no '" << bound << "': " << r.err;
  return ::testing::AssertionSuccess();
}

// a small box cloud that plans in well under a second
std::string BoxCloud(const TempDir& tmp) {
  const std::string p = tmp.file("box.pcd");
  SaveCloud(p, sim::SampleSurface(sim::MakeBox({0.05, 0.05, 0.05}), 500, 4));
  return p;
}

// eleven points inside 1 cm and one at 1e20 m: PCL's octree aborted on it (`depth_arg <= maxDepth`)
std::string FarCloud(const TempDir& tmp) {
  base::PointCloud c;
  for (int i = 0; i < 11; ++i) c.points.emplace_back(0.0009f * i, 0.0005f * (i % 3), 0.0003f * (i % 5));
  c.points.emplace_back(1e20f, 0.f, 0.f);
  const std::string p = tmp.file("far.pcd");
  SaveCloud(p, c);
  return p;
}

TEST(Limits, ThreadsOutsideTheBoundAreUsageErrors) {
  TempDir tmp;
  const std::string cloud = BoxCloud(tmp), out = tmp.file("g.json");
  for (const std::string t : {"100000", "40000", "1025"}) {
    const CommandResult r = RunGraspsim("plan --cloud " + cloud + " --out " + out + " --threads " + t);
    EXPECT_TRUE(OneLineError(r, "plan: --threads", "above the limit of 1024")) << t;
    EXPECT_NE(r.err.find("see 'graspsim plan --help'"), std::string::npos) << r.err;
  }
  const CommandResult neg =
      RunGraspsim("scan --mesh " + SourcePath("models/box.stl") + " --out " + tmp.file("m.pcd") + " --threads -1");
  EXPECT_TRUE(OneLineError(neg, "scan: --threads", "-1 is negative")) << neg.err;
  EXPECT_LT(neg.err.size(), 200u) << neg.err;  // no 309-digit range
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(tmp.file("m.pcd")));
}

TEST(Limits, ThreadsAboveTheCoresAreClampedWithANote) {
  TempDir tmp;
  const std::string cloud = BoxCloud(tmp), out = tmp.file("g.json");
  const CommandResult r = RunGraspsim("plan --cloud " + cloud + " --out " + out + " --threads 1024");
  EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 3) << r.err;
  EXPECT_NE(r.err.find("--threads 1024 is more than this machine's"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::exists(out));
}

TEST(Limits, SeedsOutsideTheRangeAreErrors) {
  TempDir tmp;
  const std::string cloud = BoxCloud(tmp), out = tmp.file("g.json");
  CommandResult r = RunGraspsim("plan --cloud " + cloud + " --out " + out + " --seed -1");
  EXPECT_TRUE(OneLineError(r, "plan: --seed", "-1 is negative"));
  r = RunGraspsim("plan --cloud " + cloud + " --out " + out + " --seed 9223372036854775808");
  EXPECT_TRUE(OneLineError(r, "plan: --seed", "above the limit of 9223372036854775807"));
  r = RunGraspsim("plan --cloud " + cloud + " --out " + out + " --seed 18446744073709551615");
  EXPECT_TRUE(OneLineError(r, "plan: --seed", "above the limit"));
  EXPECT_FALSE(fs::exists(out));
  r = RunGraspsim("plan --quiet --cloud " + cloud + " --out " + out + " --seed 9223372036854775807");
  EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 3) << r.err;
  EXPECT_NE(testing::ReadText(out).find("9223372036854775807"), std::string::npos);
}

TEST(Limits, UsageErrorsAreOneLineNamingTheCommand) {
  CommandResult r = RunGraspsim("plan --cloud c.pcd --out g.json --bogus");
  EXPECT_TRUE(OneLineError(r, "graspsim: plan: ", "--bogus")) << r.err;
  EXPECT_NE(r.err.find("; see 'graspsim plan --help'"), std::string::npos) << r.err;
  r = RunGraspsim("plan --out x.json");
  EXPECT_TRUE(OneLineError(r, "graspsim: plan: ", "--cloud is required")) << r.err;
  r = RunGraspsim("nosuchcommand");
  EXPECT_TRUE(OneLineError(r, "graspsim: ", "unknown command 'nosuchcommand'")) << r.err;
  EXPECT_NE(r.err.find("see 'graspsim --help'"), std::string::npos) << r.err;
  r = RunGraspsim("plan --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("--drop-outliers"), std::string::npos);
  r = RunGraspsim("--version");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("graspsim"), std::string::npos);
}

TEST(Limits, FarOutlierIsRejectedBeforePclOrDropped) {
  TempDir tmp;
  const std::string cloud = FarCloud(tmp), out = tmp.file("g.json");
  CommandResult r = RunGraspsim("plan --cloud " + cloud + " --out " + out);
  EXPECT_TRUE(OneLineError(r, "graspsim: " + cloud + ": point 11 at 1e+20 m from the others", "10000 m")) << r.err;
  EXPECT_FALSE(fs::exists(out));
  r = RunGraspsim("align --model " + cloud + " --view " + BoxCloud(tmp) + " --out " + out);
  EXPECT_TRUE(OneLineError(r, cloud + ": point 11", "--drop-outliers")) << r.err;
  EXPECT_FALSE(fs::exists(out));
  // dropped with a warning: the eleven points are then planned on (no signal, no exit 1)
  r = RunGraspsim("plan --cloud " + cloud + " --out " + out + " --drop-outliers");
  EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 2 || r.exit_code == 3) << r.exit_code << ": " << r.err;
  EXPECT_NE(r.err.find("dropped 1 far outliers"), std::string::npos) << r.err;
}

// a scene next to the real models and hand (absolute paths), with `extra` appended
std::string Scene(const TempDir& tmp, const std::string& body) {
  const std::string p = tmp.file("scene.yaml");
  WriteText(p, body + "hand: {urdf: " + SourcePath("urdf/nuaa_hand.urdf") +
                   "}\nobjects:\n  - name: box\n    mesh: " + SourcePath("models/box_6cm.stl") + "\n    mass: 0.2\n");
  return p;
}

CommandResult RunScene(const TempDir& tmp, const std::string& scene) {
  return RunGraspsim("run " + scene + " --no-snapshots --quiet --out " + tmp.file("out"));
}

TEST(Limits, SceneBoundsAreCheckedAtLoadWithFileAndLine) {
  TempDir tmp;
  struct Case {
    std::string body, names, bound;
  };
  const Case cases[] = {
      {"world:\n  gravity: [0, 0, 0]\n  solver_iterations: 2000000000\n", "scene.yaml:3: world.solver_iterations",
       "2000000000 is above the limit of 1000"},
      {"world:\n  time_step: 1e-9\n", "scene.yaml:2: world.time_step", "1e-09 s is below the limit of 1e-05 s"},
      {"world:\n  time_step: 1e-5\ntrial:\n  protocol: dexgraspbench\n", "scene.yaml:2: world.time_step",
       "steps per trial"},
      {"world:\n  gravity: [0, 0, 0]\nworld:\n  gravity: [0, 0, -9.81]\n",
       "scene.yaml:3:", "duplicate key 'world' (first at line 1)"},
      {"world:\n  gravity: [0, 0, 1e999]\n", "scene.yaml:2: world.gravity", "1e999"},
      {"world:\n  solver_iterations: many\n", "scene.yaml:2: world.solver_iterations", "must be an integer"},
      {"planner:\n  min_width: -0.01\n", "scene.yaml:2: planner.min_width", "must be non-negative"},
  };
  for (const Case& c : cases) {
    const CommandResult r = RunScene(tmp, Scene(tmp, c.body));
    EXPECT_TRUE(OneLineError(r, c.names, c.bound)) << c.body;
    EXPECT_FALSE(fs::exists(tmp.file("out"))) << c.body;
  }
}

TEST(Limits, SixtyThousandObstaclesAreRefused) {
  TempDir tmp;
  std::string body = "obstacles:\n";
  for (int i = 0; i < 60000; ++i) body += "  - {box: [0.1, 0.1, 0.1], pose: {xyz: [0, 5, 0]}}\n";
  const CommandResult r = RunScene(tmp, Scene(tmp, body));
  EXPECT_TRUE(OneLineError(r, "scene.yaml:2:", "60000 obstacles is above the limit of 1000"));
  EXPECT_FALSE(fs::exists(tmp.file("out")));
}

TEST(Limits, ADirectoryAsAMeshIsADirectory) {
  TempDir tmp;
  fs::create_directories(tmp.file("meshdir.stl"));
  const std::string p = tmp.file("scene.yaml");
  WriteText(p, "objects:\n  - name: box\n    mesh: meshdir.stl\n");
  CommandResult r = RunScene(tmp, p);
  EXPECT_TRUE(OneLineError(r, "scene.yaml:3: objects[0].mesh 'meshdir.stl'", "is a directory"));
  r = RunGraspsim("scan --mesh " + tmp.file("meshdir.stl") + " --out " + tmp.file("m.pcd"));
  EXPECT_TRUE(OneLineError(r, tmp.file("meshdir.stl"), "is a directory"));
  EXPECT_FALSE(fs::exists(tmp.file("m.pcd")));
}

// input files beyond their caps (docs/limits.md) are refused before a byte is read: sparse files, so
// the test writes no data
TEST(Limits, InputFilesBeyondTheirCapAreRefused) {
  TempDir tmp;
  const auto sparse = [&](const std::string& name, unsigned long long bytes) {
    const std::string p = tmp.file(name);
    WriteText(p, "x\n");
    fs::resize_file(p, bytes);
    return p;
  };
  const std::string scene = sparse("scene.yaml", (16ull << 20) + 4096);
  CommandResult r =
      RunGraspsim("simulate --scene " + scene + " --grasps " + tmp.file("g.json") + " --out " + tmp.file("t.json"));
  EXPECT_TRUE(OneLineError(r, scene + ": ", "is larger than the 16 MiB a scene file may be")) << r.err;
  const std::string mesh = sparse("part.stl", (2ull << 30) + 4096);
  r = RunGraspsim("inspect " + mesh);
  EXPECT_TRUE(OneLineError(r, mesh + ": ", "is larger than the 2 GiB a mesh file may be")) << r.err;
  const std::string cloud = sparse("huge.pcd", (4ull << 30) + 4096);
  r = RunGraspsim("plan --cloud " + cloud + " --out " + tmp.file("g.json"));
  EXPECT_TRUE(OneLineError(r, cloud + ": ", "is larger than the 4 GiB a cloud file may be")) << r.err;
  EXPECT_FALSE(fs::exists(tmp.file("g.json")));
  EXPECT_FALSE(fs::exists(tmp.file("t.json")));
}

}  // namespace
}  // namespace graspsim
