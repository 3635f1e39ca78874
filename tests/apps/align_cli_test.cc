// graspsim align on files: outputs, exit codes, bad input.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <tuple>

#include "base/io.h"
#include "planner/cloud.h"
#include "tests/planner/align_test.h"

namespace graspsim {
namespace {

namespace fs = std::filesystem;

int RunCli(const std::string& args) {
  const int rc = std::system((std::string(GRASPSIM_BIN) + " " + args + " --quiet 2>/dev/null").c_str());
  return WEXITSTATUS(rc);
}

// exit code and stderr of a graspsim command
std::pair<int, std::string> RunCliErr(const std::string& args, const std::string& err_file) {
  const int rc = std::system((std::string(GRASPSIM_BIN) + " " + args + " 2>" + err_file).c_str());
  std::ifstream in(err_file);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return {WEXITSTATUS(rc), text};
}

size_t Lines(const std::string& s) {
  size_t n = 0;
  for (char c : s) n += c == '\n';
  return n + (!s.empty() && s.back() != '\n');
}

class AlignCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("align_cli_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    const auto c = testing::MakeCase(testing::AsymmetricPart(), testing::TestPose(), 7);
    SaveCloud(P("model.pcd"), c.model_M);
    SaveCloud(P("view.pcd"), c.view_S);
    X_SM_ = c.X_SM;
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string P(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
  Eigen::Isometry3d X_SM_;
};

TEST_F(AlignCli, WritesTheAlignmentAndTheAlignedModel) {
  ASSERT_EQ(RunCli("align --model " + P("model.pcd") + " --view " + P("view.pcd") + " --out " + P("a.json") +
                   " --aligned " + P("aligned.pcd") + " --seed 3 --threads 2"),
            0);
  const nlohmann::json j = base::ReadJsonFile(P("a.json"));
  for (const char* k : {"transform", "method", "converged", "fitness", "rmse_m", "ambiguous", "runner_up_score",
                        "seconds", "seconds_features", "seconds_coarse", "seconds_refine", "seed"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j["method"], "default");
  EXPECT_EQ(j["seed"], 3);
  EXPECT_TRUE(j["converged"].get<bool>());
  Eigen::Matrix4d T;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) T(r, c) = j["transform"][r][c].get<double>();
  EXPECT_LT((T.block<3, 1>(0, 3) - X_SM_.translation()).norm(), 0.003);
  const base::PointCloud aligned = LoadCloud(P("aligned.pcd"));
  EXPECT_EQ(aligned.size(), LoadCloud(P("model.pcd")).size());
}

TEST_F(AlignCli, BadInputExitsTwoWithoutOutput) {
  { std::ofstream(P("empty.pcd")); }
  EXPECT_EQ(RunCli("align --model " + P("model.pcd") + " --view " + P("empty.pcd") + " --out " + P("b.json")), 2);
  EXPECT_FALSE(fs::exists(P("b.json")));
  EXPECT_EQ(RunCli("align --model " + P("model.pcd") + " --view " + P("view.pcd") + " --out " + P("b.json") +
                   " --method icp"),
            2);
  // a view in millimetres
  base::PointCloud mm = LoadCloud(P("view.pcd"));
  for (auto& p : mm.points) p *= 1000.f;
  SaveCloud(P("mm.pcd"), mm);
  EXPECT_EQ(RunCli("align --model " + P("model.pcd") + " --view " + P("mm.pcd") + " --out " + P("b.json")), 2);
  EXPECT_FALSE(fs::exists(P("b.json")));
}

TEST_F(AlignCli, TooSmallViewExitsTwoNamingTheFileAndThePointsNeeded) {
  // a 1.5 cm disc of the view: fewer points than one FPFH neighbourhood
  const base::PointCloud view = LoadCloud(P("view.pcd"));
  base::PointCloud small;
  for (const auto& p : view.points)
    if ((p - view.points[0]).norm() < 0.015f) small.points.push_back(p);
  SaveCloud(P("small.pcd"), small);
  const auto [rc, err] = RunCliErr(
      "align --model " + P("model.pcd") + " --view " + P("small.pcd") + " --out " + P("s.json"), P("err.txt"));
  EXPECT_EQ(rc, 2) << err;
  EXPECT_EQ(Lines(err), 1u) << err;
  EXPECT_NE(err.find(P("small.pcd")), std::string::npos) << err;
  EXPECT_NE(err.find("at least 51"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(P("s.json")));
}

TEST_F(AlignCli, UnitMismatchExitsTwoNamingTheLikelyScale) {
  base::PointCloud mm = LoadCloud(P("view.pcd"));
  for (auto& p : mm.points) p *= 1000.f;
  SaveCloud(P("mm.pcd"), mm);
  auto [rc, err] =
      RunCliErr("align --model " + P("model.pcd") + " --view " + P("mm.pcd") + " --out " + P("u.json"), P("e1.txt"));
  EXPECT_EQ(rc, 2) << err;
  EXPECT_EQ(Lines(err), 1u) << err;
  EXPECT_NE(err.find(P("mm.pcd")), std::string::npos) << err;
  EXPECT_NE(err.find("about 1000x"), std::string::npos) << err;
  EXPECT_NE(err.find("in mm"), std::string::npos) << err;
  // the model in mm, the view in m
  base::PointCloud model_mm = LoadCloud(P("model.pcd"));
  for (auto& p : model_mm.points) p *= 1000.f;
  SaveCloud(P("model_mm.pcd"), model_mm);
  std::tie(rc, err) = RunCliErr(
      "align --model " + P("model_mm.pcd") + " --view " + P("view.pcd") + " --out " + P("u.json"), P("e2.txt"));
  EXPECT_EQ(rc, 2) << err;
  EXPECT_NE(err.find("the model is probably in mm"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(P("u.json")));
}

TEST_F(AlignCli, WritesAConfidence) {
  ASSERT_EQ(RunCli("align --model " + P("model.pcd") + " --view " + P("view.pcd") + " --out " + P("k.json")), 0);
  const nlohmann::json j = base::ReadJsonFile(P("k.json"));
  ASSERT_TRUE(j.contains("confidence"));
  EXPECT_GT(j["confidence"].get<double>(), 0.8);
  EXPECT_LE(j["confidence"].get<double>(), 1.0);
}

TEST_F(AlignCli, NoPoseFoundExitsThreeWithConvergedFalse) {
  base::PointCloud junk;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<float> u(-0.1f, 0.1f);
  for (int i = 0; i < 400; ++i) junk.points.emplace_back(u(rng), u(rng), 1.0f + u(rng));
  SaveCloud(P("junk.pcd"), junk);
  EXPECT_EQ(RunCli("align --model " + P("model.pcd") + " --view " + P("junk.pcd") + " --out " + P("c.json")), 3);
  const nlohmann::json j = base::ReadJsonFile(P("c.json"));
  EXPECT_FALSE(j["converged"].get<bool>());
}

}  // namespace
}  // namespace graspsim
