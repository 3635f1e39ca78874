// graspsim plan: the command line, its JSON and its exit codes.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "base/grasp.h"
#include "planner/cloud.h"
#include "sim/mesh.h"

namespace graspsim {
namespace {

namespace fs = std::filesystem;

struct CliRun {
  int code = -1;
  std::string err;
};

class PlanCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("graspsim_plan_cli_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Path(const std::string& name) const { return (dir_ / name).string(); }

  CliRun Plan(const std::string& args) const {
    const std::string err = Path("stderr.txt");
    const std::string cmd = std::string(GRASPSIM_BIN) + " plan --quiet " + args + " 2>" + err;
    const int status = std::system(cmd.c_str());
    CliRun r;
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    std::ifstream in(err);
    std::stringstream ss;
    ss << in.rdbuf();
    r.err = ss.str();
    return r;
  }

  nlohmann::json ReadJson(const std::string& path) const {
    std::ifstream in(path);
    return nlohmann::json::parse(in);
  }

  fs::path dir_;
};

TEST_F(PlanCli, RankedBoxWritesGraspsTheSimulatorCanRead) {
  const std::string cloud = Path("box.pcd");
  SaveCloud(cloud, sim::SampleSurface(sim::MakeBox({0.06, 0.04, 0.03}), 3000, 1));
  const std::string out = Path("grasps.json");
  const CliRun r = Plan("--cloud " + cloud + " --out " + out + " --top 5 --threads 2");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = ReadJson(out);
  EXPECT_TRUE(j.at("graspable").get<bool>());
  EXPECT_EQ(j.at("mode"), "ranked");
  EXPECT_GT(j.at("resolution_m").get<double>(), 0.0);
  ASSERT_GE(j.at("grasps").size(), 1u);
  EXPECT_LE(j.at("grasps").size(), 5u);
  for (const auto& g : j.at("grasps")) {
    for (const char* key : {"p", "normal_p", "t", "normal_t", "angle_rad", "width_m", "approach", "X_CG", "score"})
      EXPECT_TRUE(g.contains(key)) << key;
    EXPECT_EQ(g.at("X_CG").size(), 4u);
  }
  // the contract reader accepts it
  const base::GraspSet s = base::GraspSetFromJson(j, out);
  EXPECT_EQ(s.grasps.size(), j.at("grasps").size());
  // widths are the box's sides that fit the default 0.10 m opening
  for (const auto& g : s.grasps) {
    const double w = g.width_m;
    EXPECT_TRUE(std::abs(w - 0.06) < 2e-3 || std::abs(w - 0.04) < 2e-3 || std::abs(w - 0.03) < 2e-3) << w;
  }
}

TEST_F(PlanCli, PaperModeGivesOneBestPairAndSameResultForAnyThreads) {
  const std::string cloud = Path("box.pcd");
  SaveCloud(cloud, sim::SampleSurface(sim::MakeBox({0.05, 0.05, 0.05}), 2000, 2));
  ASSERT_EQ(Plan("--cloud " + cloud + " --out " + Path("a.json") + " --mode paper --threads 1").code, 0);
  ASSERT_EQ(Plan("--cloud " + cloud + " --out " + Path("b.json") + " --mode paper --threads 3").code, 0);
  ASSERT_EQ(Plan("--cloud " + cloud + " --out " + Path("c.json") + " --mode paper --search reference").code, 0);
  nlohmann::json a = ReadJson(Path("a.json")), b = ReadJson(Path("b.json")), c = ReadJson(Path("c.json"));
  ASSERT_EQ(a.at("grasps").size(), 1u);
  EXPECT_GT(a.at("grasps")[0].at("angle_rad").get<double>(), 3.12);
  EXPECT_EQ(a.at("grasps"), b.at("grasps"));
  EXPECT_EQ(a.at("grasps"), c.at("grasps"));
}

TEST_F(PlanCli, PaperModeRefusesTheOptionsItDoesNotUse) {
  const std::string cloud = Path("box.pcd");
  SaveCloud(cloud, sim::SampleSurface(sim::MakeBox({0.05, 0.04, 0.03}), 2000, 2));
  const std::string out = Path("p.json");
  for (const std::string opt : {"--top 3", "--friction 0.4", "--min-width 0.005", "--max-width 0.2"}) {
    const CliRun r = Plan("--cloud " + cloud + " --out " + out + " --mode paper " + opt);
    EXPECT_EQ(r.code, 2) << opt;
    EXPECT_NE(r.err.find(opt.substr(0, opt.find(' ')) + " is not used by --mode paper"), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(out)) << opt;
  }
  // and ranked mode refuses the paper-only option
  const CliRun rk = Plan("--cloud " + cloud + " --out " + out + " --max-curvature 0.04");
  EXPECT_EQ(rk.code, 2);
  EXPECT_NE(rk.err.find("--mode paper only"), std::string::npos) << rk.err;
  EXPECT_FALSE(fs::exists(out));
  // what paper mode writes as its parameters is what it used
  ASSERT_EQ(Plan("--cloud " + cloud + " --out " + out + " --mode paper").code, 0);
  const nlohmann::json j = ReadJson(out);
  for (const char* unused : {"top", "friction", "min_width_m", "max_width_m", "nms_distance_m", "cone_half_angle_rad"})
    EXPECT_FALSE(j.at("params").contains(unused)) << unused;
  EXPECT_DOUBLE_EQ(j.at("params").at("min_angle_rad").get<double>(), 3.12);
  EXPECT_DOUBLE_EQ(j.at("params").at("max_curvature").get<double>(), 0.0);
  EXPECT_EQ(j.at("edge_points").get<int>(), 0);
}

TEST_F(PlanCli, TooWideObjectIsNotGraspableExit3) {
  const std::string cloud = Path("big_sphere.pcd");
  SaveCloud(cloud, sim::SampleSurface(sim::MakeIcosphere(0.15, 3), 3000, 3));
  const std::string out = Path("grasps.json");
  const CliRun r = Plan("--cloud " + cloud + " --out " + out);
  EXPECT_EQ(r.code, 3) << r.err;
  const nlohmann::json j = ReadJson(out);
  EXPECT_FALSE(j.at("graspable").get<bool>());
  EXPECT_TRUE(j.at("grasps").empty());
  EXPECT_FALSE(j.at("verdict").get<std::string>().empty());
}

TEST_F(PlanCli, BadInputIsOneLineExit2WithoutOutput) {
  const std::string out = Path("grasps.json");
  // missing file
  CliRun r = Plan("--cloud " + Path("nope.pcd") + " --out " + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  // too few points
  base::PointCloud tiny;
  for (int i = 0; i < 4; ++i) tiny.points.emplace_back(0.01f * i, 0.f, 0.f);
  SaveCloud(Path("tiny.pcd"), tiny);
  r = Plan("--cloud " + Path("tiny.pcd") + " --out " + out);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("tiny.pcd"), std::string::npos) << r.err;
  // a width limit of zero
  const std::string cloud = Path("box.pcd");
  SaveCloud(cloud, sim::SampleSurface(sim::MakeBox({0.05, 0.05, 0.05}), 500, 4));
  r = Plan("--cloud " + cloud + " --out " + out + " --max-width 0");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("max-width"), std::string::npos) << r.err;
  r = Plan("--cloud " + cloud + " --out " + out + " --min-width 0.2");
  EXPECT_EQ(r.code, 2);
  r = Plan("--cloud " + cloud + " --out " + out + " --friction -1");
  EXPECT_EQ(r.code, 2);
  r = Plan("--cloud " + cloud + " --out " + out + " --top 0");
  EXPECT_EQ(r.code, 2);
  // non-finite points: an error, or dropped on request
  base::PointCloud nan_cloud = sim::SampleSurface(sim::MakeBox({0.05, 0.05, 0.05}), 500, 5);
  nan_cloud.points[10].x() = std::numeric_limits<float>::quiet_NaN();
  SaveCloud(Path("nan.pcd"), nan_cloud);
  r = Plan("--cloud " + Path("nan.pcd") + " --out " + out);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("not finite"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  r = Plan("--cloud " + Path("nan.pcd") + " --out " + out + " --drop-nonfinite");
  EXPECT_EQ(r.code, 0) << r.err;
}

TEST_F(PlanCli, CloudWithoutNormalsGetsOutwardEstimatedNormals) {
  base::PointCloud c = sim::SampleSurface(sim::MakeCylinder(0.02, 0.06, 32), 3000, 6);
  c.normals.clear();
  SaveCloud(Path("cyl.pcd"), c);
  const std::string out = Path("grasps.json");
  const CliRun r = Plan("--cloud " + Path("cyl.pcd") + " --out " + out);
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = ReadJson(out);
  EXPECT_EQ(j.at("normals"), "mst");
  const base::GraspSet s = base::GraspSetFromJson(j, out);
  ASSERT_FALSE(s.grasps.empty());
  for (const auto& g : s.grasps) {
    // outward normals: each points away from the other contact
    EXPECT_LT(g.normal_p.dot(g.t - g.p), 0.0);
    EXPECT_LT(g.normal_t.dot(g.p - g.t), 0.0);
  }
}

}  // namespace
}  // namespace graspsim
