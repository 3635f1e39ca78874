// `graspsim run --scene-view F [--sensor-pose X_WS]` (issue 36): a recorded view of the scene
// instead of the rendered one. The view is recorded with the project's own sensor model
// (`graspsim view`), then saved by this test through PLY (binary, double x/y/z, the pixels without
// a return dropped) and PCD (ASCII, double fields, the organized frame with NaN): each run reaches
// the alignment of the rendered run.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "base/pose.h"
#include "planner/cloud.h"
#include "tests/fixture.h"

namespace graspsim {
namespace {

using graspsim::testing::ReadText;
using graspsim::testing::RunGraspsim;
using graspsim::testing::SourcePath;
using graspsim::testing::TempDir;

nlohmann::json ReadJson(const std::string& path) { return nlohmann::json::parse(ReadText(path)); }

// the finite points as a binary little-endian PLY of doubles
void WriteDoublePly(const std::string& path, const CloudFile& c) {
  size_t n = 0;
  for (const auto& p : c.points) n += p.allFinite();
  std::string s = "ply\nformat binary_little_endian 1.0\nelement vertex " + std::to_string(n) +
                  "\nproperty double x\nproperty double y\nproperty double z\nend_header\n";
  for (const auto& p : c.points)
    if (p.allFinite()) s.append(reinterpret_cast<const char*>(p.data()), 3 * sizeof(double));
  graspsim::testing::WriteText(path, s);
}

// the whole frame as an ASCII PCD of doubles, NaN where a pixel has no return
void WriteDoublePcd(const std::string& path, const CloudFile& c) {
  std::string s = "VERSION 0.7\nFIELDS x y z\nSIZE 8 8 8\nTYPE F F F\nCOUNT 1 1 1\nWIDTH " + std::to_string(c.width) +
                  "\nHEIGHT " + std::to_string(c.height) + "\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " +
                  std::to_string(c.points.size()) + "\nDATA ascii\n";
  char row[96];
  for (const auto& p : c.points) {
    if (p.allFinite())
      std::snprintf(row, sizeof row, "%.17g %.17g %.17g\n", p.x(), p.y(), p.z());
    else
      std::snprintf(row, sizeof row, "nan nan nan\n");
    s += row;
  }
  graspsim::testing::WriteText(path, s);
}

TEST(RecordedView, RunReachesTheRenderedViewsAlignmentFromPlyAndPcdOfDoubles) {
  TempDir tmp;
  const std::string scene = SourcePath("scenes/pinch_test.yaml");
  const std::string args = " --top 2 --width 160 --height 120 --no-report-page --quiet";
  const auto rendered = RunGraspsim("run " + scene + " --out " + tmp.file("r") + args);
  ASSERT_EQ(rendered.exit_code == 0 || rendered.exit_code == 3, true) << rendered.err;
  // the project's own sensor model, recorded: the same view run renders at this seed
  const auto view = RunGraspsim("view --scene " + scene + " --out " + tmp.file("view.pcd") + " --quiet");
  ASSERT_EQ(view.exit_code, 0) << view.err;
  const CloudFile recorded = ReadCloudFile(tmp.file("view.pcd"));
  ASSERT_GT(recorded.height, 1u);  // organized
  WriteDoublePly(tmp.file("view_double.ply"), recorded);
  WriteDoublePcd(tmp.file("view_double.pcd"), recorded);
  const Eigen::Isometry3d expected =
      base::PoseFromJson(ReadJson(tmp.file("r/alignment.json")).at("X_WO_estimated"), "rendered");
  for (const std::string file : {"view_double.ply", "view_double.pcd"}) {
    const std::string out = tmp.file("out_" + file);
    // the scene's work sensor pose given explicitly for the PCD (the pinch scene's default pose)
    const std::string pose = file == "view_double.pcd" ? " --sensor-pose=0,-0.8,1.1,-90,0,0" : "";
    const auto r = RunGraspsim("run " + scene + " --scene-view " + tmp.file(file) + pose + " --out " + out + args);
    ASSERT_EQ(r.exit_code, rendered.exit_code) << file << ": " << r.err;
    const auto a = ReadJson(out + "/alignment.json");
    const Eigen::Isometry3d got = base::PoseFromJson(a.at("X_WO_estimated"), file);
    EXPECT_LT((got.translation() - expected.translation()).norm(), 1e-6) << file;
    EXPECT_LT(base::RotationAngleBetween(got, expected), 1e-6) << file;
    EXPECT_TRUE(a.at("error").at("within_tolerance").get<bool>()) << file;
    const auto report = ReadJson(out + "/report.json");
    EXPECT_TRUE(report.at("stages").at("view").at("precision").is_null()) << file;  // no renderer's labels to score
  }
}

TEST(RecordedView, ABadViewOrAPoseWithoutAViewIsOneLineAndNothingWritten) {
  TempDir tmp;
  const std::string scene = SourcePath("scenes/pinch_test.yaml");
  graspsim::testing::WriteText(tmp.file("empty.ply"),
                               "ply\nformat ascii 1.0\nelement vertex 1\nproperty double x\nproperty double y\n"
                               "property double z\nend_header\nnan nan nan\n");
  const auto r = RunGraspsim("run " + scene + " --scene-view " + tmp.file("empty.ply") + " --out " + tmp.file("o"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "graspsim: " + tmp.file("empty.ply") + ": the recorded view has no finite point\n");
  EXPECT_FALSE(std::filesystem::exists(tmp.file("o")));
  const auto p = RunGraspsim("run " + scene + " --sensor-pose=0,0,1,0,0,0 --out " + tmp.file("p"));
  EXPECT_EQ(p.exit_code, 2);
  EXPECT_NE(p.err.find("--sensor-pose: is the pose of a recorded view: give --scene-view too"), std::string::npos)
      << p.err;
  EXPECT_FALSE(std::filesystem::exists(tmp.file("p")));
}

}  // namespace
}  // namespace graspsim
