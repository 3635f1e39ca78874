// graspsim scan / view / snapshot from the command line: outputs, JSON, exit codes.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "base/pose.h"
#include "planner/cloud.h"
#include "sim/render.h"

namespace {

namespace fs = std::filesystem;

struct CliRun {
  int code = -1;
  std::string out;
  std::string err;
};

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class ScanCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("graspsim_scan_cli_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Path(const std::string& name) const { return (dir_ / name).string(); }

  CliRun Exec(const std::string& args) const {
    const std::string out = Path("stdout.txt"), err = Path("stderr.txt");
    const std::string cmd = std::string(GRASPSIM_BIN) + " " + args + " >" + out + " 2>" + err;
    const int status = std::system(cmd.c_str());
    CliRun r;
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = Slurp(out);
    r.err = Slurp(err);
    return r;
  }

  static std::string Model() { return std::string(GRASPSIM_SOURCE_DIR) + "/models/paper_object.stl"; }

  fs::path dir_;
};

TEST_F(ScanCli, ScanWritesModelViewsAndSummary) {
  const CliRun r = Exec("scan --mesh " + Model() + " --out " + Path("model.pcd") + " --views " + Path("views") +
                        " --resolution 0.004 --seed 5");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["seed"], 5);
  EXPECT_EQ(j["frame"], "O");
  EXPECT_DOUBLE_EQ(j["resolution_m"].get<double>(), 0.004);
  ASSERT_EQ(j["view_points"].size(), 6u);
  for (const auto& n : j["view_points"]) EXPECT_GT(n.get<int>(), 500);
  const Eigen::Isometry3d X_AB = graspsim::base::PoseFromJson(j["poses"]["X_AB"], "X_AB");
  Eigen::Matrix4d expected;
  expected << 1, 0, 0, 0, 0, 0, -1, 0.8, 0, 1, 0, 0.8, 0, 0, 0, 1;
  EXPECT_EQ(X_AB.matrix(), expected);
  EXPECT_EQ(j["views"].size(), 6u);
  EXPECT_NEAR(j["X_AO"][2][3].get<double>(), 0.8, 1e-15);
  const graspsim::base::PointCloud model = graspsim::LoadCloud(Path("model.pcd"));
  EXPECT_EQ(model.size(), j["points"].get<size_t>());
  EXPECT_TRUE(model.has_normals());
  for (char c : std::string("ABCDEF"))
    EXPECT_EQ(graspsim::LoadCloud(Path(std::string("views/view_") + c + ".pcd")).size(),
              j["views"][c - 'A']["points"].get<size_t>());
}

TEST_F(ScanCli, SameSeedGivesByteIdenticalModel) {
  const std::string common = "scan --mesh " + Model() + " --resolution 0.004 --seed 9 --out ";
  ASSERT_EQ(Exec(common + Path("a.pcd")).code, 0);
  ASSERT_EQ(Exec(common + Path("b.pcd") + " --threads 1").code, 0);
  EXPECT_EQ(Slurp(Path("a.pcd")), Slurp(Path("b.pcd")));
  ASSERT_EQ(Exec("scan --mesh " + Model() + " --resolution 0.004 --seed 10 --out " + Path("c.pcd")).code, 0);
  EXPECT_NE(Slurp(Path("a.pcd")), Slurp(Path("c.pcd")));
}

TEST_F(ScanCli, ViewPrintsGroundTruthAndEmptyViewExits3) {
  CliRun r = Exec("view --mesh " + Model() + " --pose 0.05,0,1.0,20,30,40 --out " + Path("v.pcd") + " --noise-mm 0");
  ASSERT_EQ(r.code, 0) << r.err;
  auto j = nlohmann::json::parse(r.out);
  const Eigen::Isometry3d X_SO = graspsim::base::PoseFromJson(j["X_SO"], "X_SO");
  const Eigen::Isometry3d expected = graspsim::base::PoseFromCliString("0.05,0,1.0,20,30,40", "pose");
  EXPECT_LT((X_SO.matrix() - expected.matrix()).cwiseAbs().maxCoeff(), 1e-12);
  const graspsim::base::PointCloud v = graspsim::LoadCloud(Path("v.pcd"));
  EXPECT_EQ(v.size(), j["points"].get<size_t>());
  EXPECT_GT(v.size(), 1000u);
  // every point lies within the object's bounds in O
  for (const auto& p : v.points) {
    const Eigen::Vector3d p_O = X_SO.inverse() * p.cast<double>();
    ASSERT_LT(std::abs(p_O.x()), 0.0805);
    ASSERT_LT(std::abs(p_O.y()), 0.0505);
    ASSERT_TRUE(p_O.z() > -0.0405 && p_O.z() < 0.0905);
  }

  // with a sensor pose, --pose is X_WO and X_SO = X_WS^-1 X_WO
  r = Exec("view --mesh " + Model() + " --pose 1,2,3,0,0,0 --sensor-pose 1,2,1.8,0,0,0 --out " + Path("w.pcd"));
  ASSERT_EQ(r.code, 0) << r.err;
  j = nlohmann::json::parse(r.out);
  EXPECT_NEAR(j["X_SO"][2][3].get<double>(), 1.2, 1e-12);

  // behind the sensor: exit 3, a message, nothing written
  r = Exec("view --mesh " + Model() + " --pose 0,0,-1,0,0,0 --out " + Path("e.pcd"));
  EXPECT_EQ(r.code, 3);
  EXPECT_NE(r.err.find("not in the sensor's view"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(Path("e.pcd")));
}

TEST_F(ScanCli, SnapshotHasTheRequestedSizeAndShowsTheCloud) {
  ASSERT_EQ(Exec("view --mesh " + Model() + " --pose 0,0,1,0,0,0 --out " + Path("v.pcd")).code, 0);
  const CliRun r = Exec("snapshot --mesh " + Model() + " --pose 0,0,1,0,0,0 --cloud " + Path("v.pcd") + " --out " +
                        Path("pic.png") + " --width 200 --height 150");
  ASSERT_EQ(r.code, 0) << r.err;
  const graspsim::sim::Image img = graspsim::sim::LoadPng(Path("pic.png"));
  EXPECT_EQ(img.width, 200);
  EXPECT_EQ(img.height, 150);
  int red = 0;
  for (int v = 0; v < img.height; ++v)
    for (int u = 0; u < img.width; ++u) {
      const uint8_t* px = img.at(u, v);
      if (px[0] > 120 && px[1] < 60 && px[2] < 60) ++red;
    }
  EXPECT_GT(red, 200);  // the first cloud is drawn red
}

TEST_F(ScanCli, SnapshotPlacesAViewAtItsSensorPose) {
  // the view's cloud (frame S) drawn at X_WS lands where the object is in W
  ASSERT_EQ(Exec("view --mesh " + Model() + " --pose 0.3,0.1,1.5,0,0,0 --sensor-pose 0.3,0.1,0.5,0,0,0 --out " +
                 Path("v.pcd"))
                .code,
            0);
  const CliRun r =
      Exec("snapshot --cloud " + Path("v.pcd") + " --cloud-pose 0.3,0.1,0.5,0,0,0 --look-at 1,-1,2,0.3,0.1,1.5" +
           " --out " + Path("pic.png") + " --width 160 --height 120");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  graspsim::sim::Camera cam;
  cam.X_WC = graspsim::base::PoseFromJson(j["camera"]["X_WC"], "X_WC");
  cam.width = 160;
  cam.height = 120;
  cam.fx = j["camera"]["fx"];
  cam.fy = j["camera"]["fy"];
  cam.cx = j["camera"]["cx"];
  cam.cy = j["camera"]["cy"];
  // the sensor looks along +z at the body face z = -40 mm (in O): its centre in W
  const Eigen::Vector2d uv = graspsim::sim::ProjectToPixel(cam, Eigen::Vector3d(0.3, 0.1, 1.5 - 0.04));
  const graspsim::sim::Image img = graspsim::sim::LoadPng(Path("pic.png"));
  double su = 0, sv = 0;
  int n = 0;
  for (int v = 0; v < img.height; ++v)
    for (int u = 0; u < img.width; ++u)
      if (img.at(u, v)[0] > 120 && img.at(u, v)[1] < 80) su += u, sv += v, ++n;
  ASSERT_GT(n, 50);
  EXPECT_NEAR(su / n, uv.x(), 6.0);
  EXPECT_NEAR(sv / n, uv.y(), 6.0);
}

TEST_F(ScanCli, BadInputIsOneLineAndWritesNothing) {
  // a mesh without triangles
  { std::ofstream(Path("empty.stl")) << "solid empty\nendsolid empty\n"; }
  CliRun r = Exec("scan --mesh " + Path("empty.stl") + " --out " + Path("m.pcd"));
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(Path("m.pcd")));
  // an unwritable output
  r = Exec("scan --mesh " + Model() + " --out /nonexistent_graspsim_dir/m.pcd");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  r = Exec("view --mesh " + Model() + " --pose 0,0,1,0,0,0 --out /nonexistent_graspsim_dir/v.pcd");
  EXPECT_EQ(r.code, 2);
  // a zero-size image
  r = Exec("snapshot --mesh " + Model() + " --out " + Path("p.png") + " --width 0 --height 10");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(Path("p.png")));
  // a malformed pose
  r = Exec("view --mesh " + Model() + " --pose 0,0,1 --out " + Path("v.pcd"));
  EXPECT_EQ(r.code, 2);
  EXPECT_FALSE(fs::exists(Path("v.pcd")));
  // no leftovers of atomic writes
  for (const auto& e : fs::directory_iterator(dir_))
    EXPECT_EQ(e.path().filename().string().rfind(".", 0), std::string::npos) << e.path();
}

}  // namespace
