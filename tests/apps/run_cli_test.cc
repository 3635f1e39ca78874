// End to end: `graspsim run` on the bundled default scene at a reduced size.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "base/grasp.h"
#include "planner/cloud.h"
#include "sim/render.h"
#include "tests/fixture.h"

namespace graspsim {
namespace {

using graspsim::testing::ReadText;
using graspsim::testing::RunGraspsim;
using graspsim::testing::SourcePath;
using graspsim::testing::TempDir;

nlohmann::json ReadJson(const std::string& path) { return nlohmann::json::parse(ReadText(path)); }

// pixels whose colour is near `rgb` (0..255), with a tolerance per channel
size_t CountColour(const sim::Image& img, int r, int g, int b, int tol) {
  size_t n = 0;
  for (int v = 0; v < img.height; ++v)
    for (int u = 0; u < img.width; ++u) {
      const uint8_t* p = img.at(u, v);
      n += std::abs(p[0] - r) <= tol && std::abs(p[1] - g) <= tol && std::abs(p[2] - b) <= tol;
    }
  return n;
}

// red dominant, green dominant
size_t CountDominant(const sim::Image& img, int channel) {
  size_t n = 0;
  for (int v = 0; v < img.height; ++v)
    for (int u = 0; u < img.width; ++u) {
      const uint8_t* p = img.at(u, v);
      const int c = p[channel], o1 = p[(channel + 1) % 3], o2 = p[(channel + 2) % 3];
      n += c > 90 && c > 2 * o1 && c > 2 * o2;
    }
  return n;
}

class RunDefaultScene : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    result_ = new graspsim::testing::CommandResult(
        RunGraspsim("run --out " + dir_->file("out") + " --top 3 --width 320 --height 240 --seed 3 --quiet"));
  }
  static void TearDownTestSuite() {
    delete result_;
    delete dir_;
  }
  static std::string Out(const std::string& f) { return dir_->file("out/" + f); }
  static TempDir* dir_;
  static graspsim::testing::CommandResult* result_;
};
TempDir* RunDefaultScene::dir_ = nullptr;
graspsim::testing::CommandResult* RunDefaultScene::result_ = nullptr;

TEST_F(RunDefaultScene, HoldsAGraspAndSaysSo) {
  ASSERT_EQ(result_->exit_code, 0) << result_->err << result_->out;
  EXPECT_NE(result_->out.find("verdict: held"), std::string::npos) << result_->out;
  const auto report = ReadJson(Out("report.json"));
  EXPECT_TRUE(report["verdict"]["held"].get<bool>());
  EXPECT_EQ(report["seed"], 3);
  const auto trials = ReadJson(Out("trials.json"));
  ASSERT_EQ(trials["trials"].size(), 3u);
  int held = 0;
  for (const auto& t : trials["trials"]) held += t["outcome"] == "held";
  EXPECT_GE(held, 1);
  EXPECT_EQ(report["stages"]["simulate"]["outcomes"]["held"], held);
}

TEST_F(RunDefaultScene, AlignmentWithinTolerance) {
  const auto a = ReadJson(Out("alignment.json"));
  EXPECT_TRUE(a["converged"].get<bool>());
  EXPECT_TRUE(a["error"]["within_tolerance"].get<bool>());
  // the ORU box is symmetric under a half turn: ADD-S is the fair error
  EXPECT_LT(a["error"]["add_s_m"].get<double>(), 0.004);
  EXPECT_LT(a["error"]["translation_m"].get<double>(), 0.01);
  EXPECT_EQ(a["transform"].size(), 4u);
}

TEST_F(RunDefaultScene, EveryOutputIsValid) {
  for (const char* f : {"model.pcd", "scene_view.pcd", "view.pcd"}) {
    const base::PointCloud c = LoadCloud(Out(f));
    EXPECT_GT(c.size(), 500u) << f;
  }
  EXPECT_TRUE(LoadCloud(Out("model.pcd")).has_normals());
  const base::GraspSet g = base::GraspSetFromJson(ReadJson(Out("grasps.json")), "grasps.json");
  EXPECT_EQ(g.frame, "O");
  EXPECT_TRUE(g.graspable);
  EXPECT_EQ(g.grasps.size(), 3u);
  for (const auto& gr : g.grasps) EXPECT_LE(gr.width_m, 0.1 + 1e-9);
  const auto report = ReadJson(Out("report.json"));
  for (const char* k : {"scan", "view", "align", "plan", "simulate", "snapshots"})
    EXPECT_TRUE(report["stages"].contains(k)) << k;
  for (const auto& [k, v] : report["outputs"].items())
    EXPECT_TRUE(std::filesystem::exists(Out(v.get<std::string>()))) << k;
  // no temporary files are left behind
  for (const auto& e : std::filesystem::directory_iterator(dir_->file("out")))
    EXPECT_NE(e.path().filename().string()[0], '.') << e.path();
}

TEST_F(RunDefaultScene, PicturesShowWhatTheySay) {
  for (const char* f : {"alignment.png", "grasps.png", "hand_closed.png", "hand_disturbed.png", "scene.png"}) {
    const sim::Image img = sim::LoadPng(Out(f));
    EXPECT_EQ(img.width, 320) << f;
    EXPECT_EQ(img.height, 240) << f;
  }
  // Fig. 5: red partial view and green aligned model on white
  const sim::Image align = sim::LoadPng(Out("alignment.png"));
  EXPECT_GT(CountDominant(align, 0), 200u);
  EXPECT_GT(CountDominant(align, 1), 50u);
  // Fig. 7: green model, red grasp spheres, black arrows
  const sim::Image grasps = sim::LoadPng(Out("grasps.png"));
  EXPECT_GT(CountDominant(grasps, 0), 20u);
  EXPECT_GT(CountDominant(grasps, 1), 200u);
  EXPECT_GT(CountColour(grasps, 13, 13, 13, 30), 10u);
  // the hand (grey) closed on the orange object
  const sim::Image hand = sim::LoadPng(Out("hand_closed.png"));
  size_t orange = 0, grey = 0;
  for (int v = 0; v < hand.height; ++v)
    for (int u = 0; u < hand.width; ++u) {
      const uint8_t* p = hand.at(u, v);
      orange += p[0] > 100 && p[0] > p[1] + 30 && p[1] > p[2] + 30;
      grey += p[0] > 90 && std::abs(p[0] - p[1]) < 15 && std::abs(p[1] - p[2]) < 20;
    }
  EXPECT_GT(orange, 1000u);
  EXPECT_GT(grey, 300u);
}

TEST(Run, SameSeedSameReportWhateverTheThreads) {
  TempDir tmp;
  const std::string common = " --top 2 --no-snapshots --no-wall-time --seed 5 --quiet";
  const auto a = RunGraspsim("run --out " + tmp.file("a") + " --threads 1" + common);
  const auto b = RunGraspsim("run --out " + tmp.file("b") + " --threads 2" + common);
  // a finished run: a grasp held (0) or none did (3); every output is written either way
  ASSERT_TRUE(a.exit_code == 0 || a.exit_code == 3) << a.exit_code << " " << a.err;
  EXPECT_EQ(a.exit_code, b.exit_code);
  for (const char* f : {"report.json", "alignment.json", "grasps.json", "trials.json", "model.pcd", "view.pcd"})
    EXPECT_EQ(ReadText(tmp.file(std::string("a/") + f)), ReadText(tmp.file(std::string("b/") + f))) << f;
}

TEST(Run, ObjectTooLargeForTheHandExitsThree) {
  TempDir tmp;
  const auto r = RunGraspsim("run '" + SourcePath("scenes/too_large_sphere.yaml") + "' --out " + tmp.file("o") +
                             " --no-snapshots --quiet");
  EXPECT_EQ(r.exit_code, 3) << r.err;
  const auto report = ReadJson(tmp.file("o/report.json"));
  EXPECT_EQ(report["verdict"]["result"], "not_graspable");
  EXPECT_FALSE(ReadJson(tmp.file("o/grasps.json"))["graspable"].get<bool>());
  // the negative verdict says why, in one line, in report.json and on the verdict line (issue 36)
  const std::string reason = report["verdict"]["reason"];
  EXPECT_EQ(reason, "no antipodal pair within the hand's opening [0.01, 0.1] m");
  EXPECT_NE(r.out.find("verdict: not_graspable: " + reason + "; outputs in "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("(not graspable: " + reason + ")"), std::string::npos) << r.out;
}

TEST(Run, BadSceneIsOneLineExitTwo) {
  TempDir tmp;
  graspsim::testing::WriteText(tmp.file("bad.yaml"), "world:\n  gravity: [0, 0, 0]\n  warp_drive: true\n");
  const auto r = RunGraspsim("run " + tmp.file("bad.yaml") + " --out " + tmp.file("o"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(graspsim::testing::CountLines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("bad.yaml:3"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(tmp.file("o/report.json")));
}

}  // namespace
}  // namespace graspsim
