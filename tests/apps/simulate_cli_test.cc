// graspsim simulate end to end: outcomes, byte-identical reruns, thread independence, bad input.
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
  const fs::path d = fs::temp_directory_path() / ("graspsim_simulate_cli_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

int RunSimulate(const std::string& args) {
  const std::string cmd =
      std::string(GRASPSIM_BIN) + " simulate " + args + " --quiet 2>" + (Dir() / "stderr.txt").string();
  const int rc = std::system(cmd.c_str());
  return WEXITSTATUS(rc);
}

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// a held pinch, a pinch on air (12 cm beside the box) and a pair wider than the hand
std::string Grasps() {
  const fs::path p = Dir() / "grasps.json";
  std::ofstream(p) << R"({"frame": "O", "grasps": [
 {"p":[-0.03,0,0],"t":[0.03,0,0],"normal_p":[-1,0,0],"normal_t":[1,0,0],"angle_rad":3.14159,"width_m":0.06,
  "approach":[0,0,1],"X_CG":[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]},
 {"p":[-0.03,0.15,0],"t":[0.03,0.15,0],"normal_p":[-1,0,0],"normal_t":[1,0,0],"angle_rad":3.14159,"width_m":0.06,
  "approach":[0,0,1],"X_CG":[[1,0,0,0],[0,1,0,0.15],[0,0,1,0],[0,0,0,1]]},
 {"p":[-0.07,0,0],"t":[0.07,0,0],"normal_p":[-1,0,0],"normal_t":[1,0,0],"angle_rad":3.14159,"width_m":0.14,
  "approach":[0,0,1],"X_CG":[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}]})";
  return p.string();
}

TEST(SimulateCli, OutcomesAreByteIdenticalAcrossRerunsAndThreads) {
  const std::string g = Grasps();
  const fs::path a = Dir() / "a.json", b = Dir() / "b.json", c = Dir() / "c.json", csv = Dir() / "f.csv";
  const std::string common = " --scene " + kScene + " --grasps " + g + " --no-wall-time";
  ASSERT_EQ(RunSimulate(common + " --out " + a.string() + " --threads 1 --forces " + csv.string()), 0)
      << Slurp(Dir() / "stderr.txt");
  ASSERT_EQ(RunSimulate(common + " --out " + b.string() + " --threads 1"), 0);
  ASSERT_EQ(RunSimulate(common + " --out " + c.string() + " --threads 2"), 0);
  const std::string ja = Slurp(a);
  EXPECT_EQ(ja, Slurp(b));
  EXPECT_EQ(ja, Slurp(c));
  const auto j = nlohmann::json::parse(ja);
  ASSERT_EQ(j["trials"].size(), 3u);
  EXPECT_EQ(j["trials"][0]["outcome"], "held");
  EXPECT_TRUE(j["trials"][0]["failed_phase"].is_null());
  EXPECT_GT(j["trials"][0]["finger_forces_n"]["thumb"].get<double>(), 0.5);
  EXPECT_EQ(j["trials"][1]["outcome"], "no_contact");
  EXPECT_EQ(j["trials"][2]["outcome"], "unreachable");
  EXPECT_EQ(j["summary"]["outcomes"]["held"], 1);
  for (const char* k :
       {"max_slip_m", "max_slip_rad", "min_normal_force_n", "wrench_residual", "sim_seconds", "wall_seconds"}) {
    EXPECT_TRUE(j["trials"][0].contains(k)) << k;
  }
  EXPECT_NE(Slurp(csv).find("trial,outcome,thumb_n"), std::string::npos);
  // --top 1 keeps the first grasp only
  ASSERT_EQ(RunSimulate(common + " --out " + a.string() + " --top 1"), 0);
  EXPECT_EQ(nlohmann::json::parse(Slurp(a))["trials"].size(), 1u);
}

TEST(SimulateCli, NoHeldGraspExitsThree) {
  const std::string g = Grasps();
  const fs::path out = Dir() / "none.json";
  // only the wide pair: unreachable, a negative verdict
  auto j = nlohmann::json::parse(Slurp(g));
  j["grasps"].erase(0);
  j["grasps"].erase(0);
  std::ofstream(Dir() / "wide.json") << j.dump();
  EXPECT_EQ(RunSimulate("--scene " + kScene + " --grasps " + (Dir() / "wide.json").string() + " --out " + out.string()),
            3);
  EXPECT_TRUE(fs::exists(out));
}

TEST(SimulateCli, BadInputExitsTwoAndWritesNothing) {
  const fs::path out = Dir() / "bad.json";
  fs::remove(out);
  std::ofstream(Dir() / "notgrasps.json") << R"({"points": [1, 2, 3]})";
  EXPECT_EQ(
      RunSimulate("--scene " + kScene + " --grasps " + (Dir() / "notgrasps.json").string() + " --out " + out.string()),
      2);
  EXPECT_NE(Slurp(Dir() / "stderr.txt").find("not a grasps file"), std::string::npos);
  std::ofstream(Dir() / "bad.yaml") << "objects:\n  - name: b\n    mesh: " << GRASPSIM_SOURCE_DIR
                                    << "/models/box_6cm.stl\n    mass: heavy\n";
  EXPECT_EQ(
      RunSimulate("--scene " + (Dir() / "bad.yaml").string() + " --grasps " + Grasps() + " --out " + out.string()), 2);
  const std::string err = Slurp(Dir() / "stderr.txt");
  EXPECT_NE(err.find("bad.yaml:4"), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  std::ofstream(Dir() / "frame.json") << R"({"frame": "S", "grasps": []})";
  EXPECT_EQ(
      RunSimulate("--scene " + kScene + " --grasps " + (Dir() / "frame.json").string() + " --out " + out.string()), 2);
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
