// graspsim simulate --protocol end to end: DexGraspBench's six-direction test on a firm pinch of the
// 6 cm box, recorded in trials.json; an unknown protocol on the command line or in the scene is one
// line, exit 2, nothing written.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace {

namespace fs = std::filesystem;

const std::string kScene = std::string(GRASPSIM_SOURCE_DIR) + "/scenes/pinch_test.yaml";

fs::path Dir() {
  const fs::path d = fs::temp_directory_path() / ("graspsim_protocol_cli_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

int RunSimulate(const std::string& args) {
  const std::string cmd =
      std::string(GRASPSIM_BIN) + " simulate " + args + " --quiet 2>" + (Dir() / "stderr.txt").string();
  return WEXITSTATUS(std::system(cmd.c_str()));
}

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string Grasps() {
  const fs::path p = Dir() / "grasps.json";
  std::ofstream(p) << R"({"frame": "O", "grasps": [
 {"p":[-0.03,0,0],"t":[0.03,0,0],"normal_p":[-1,0,0],"normal_t":[1,0,0],"angle_rad":3.14159,"width_m":0.06,
  "approach":[0,0,1],"X_CG":[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}]})";
  return p.string();
}

TEST(ProtocolCli, DexGraspBenchHoldsAFirmPinchInAllSixDirections) {
  const fs::path out = Dir() / "dgb.json";
  ASSERT_EQ(RunSimulate("--scene " + kScene + " --grasps " + Grasps() + " --protocol dexgraspbench --out " +
                        out.string()),
            0)
      << Slurp(Dir() / "stderr.txt");
  const auto j = nlohmann::json::parse(Slurp(out));
  EXPECT_EQ(j["params"]["protocol"], "dexgraspbench");
  const auto& t = j["trials"][0];
  EXPECT_EQ(t["outcome"], "held") << t["detail"];
  ASSERT_EQ(t["directions"].size(), 6u);
  for (const auto& d : t["directions"]) {
    EXPECT_TRUE(d["passed"].get<bool>()) << d;
    EXPECT_LT(d["slip_m"].get<double>(), 0.02) << d;  // 2 N on a 6 cm box: millimetres, the limit is 0.10 m
  }
  EXPECT_GT(t["sim_seconds"].get<double>(), 6 * 2.0);  // six fresh grasps, 2 s of force each
}

TEST(ProtocolCli, AnUnknownProtocolIsOneLineExitTwoNothingWritten) {
  const fs::path out = Dir() / "bad.json";
  EXPECT_EQ(RunSimulate("--scene " + kScene + " --grasps " + Grasps() + " --protocol dexnet --out " + out.string()),
            2);
  EXPECT_FALSE(fs::exists(out));
  EXPECT_NE(Slurp(Dir() / "stderr.txt").find("dexnet"), std::string::npos);

  const fs::path scene = Dir() / "scene.yaml";
  std::string text = Slurp(kScene);
  const auto pos = text.find("trial:\n");
  ASSERT_NE(pos, std::string::npos);
  text.insert(pos + 7, "  protocol: dexnet\n");
  // the scene's relative paths resolve against its folder: point them back at the checkout
  for (const std::string rel : {"../urdf/", "../models/"}) {
    for (size_t at = text.find(rel); at != std::string::npos; at = text.find(rel, at))
      text.replace(at, 3, std::string(GRASPSIM_SOURCE_DIR) + "/");
  }
  std::ofstream(scene) << text;
  EXPECT_EQ(RunSimulate("--scene " + scene.string() + " --grasps " + Grasps() + " --out " + out.string()), 2);
  EXPECT_FALSE(fs::exists(out));
  const std::string err = Slurp(Dir() / "stderr.txt");
  EXPECT_NE(err.find("scene.yaml:"), std::string::npos) << err;
  EXPECT_NE(err.find("trial.protocol"), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
}

}  // namespace
