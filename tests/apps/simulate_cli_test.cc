// graspsim simulate end to end: outcomes, byte-identical reruns, thread independence, bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "tests/fixture.h"

namespace {

namespace fs = std::filesystem;

const std::string kScene = std::string(GRASPSIM_SOURCE_DIR) + "/scenes/pinch_test.yaml";

// one folder for the file's tests, removed at exit
fs::path Dir() {
  static const graspsim::testing::TempDir dir;
  return dir.path();
}

std::string last_err;  // stderr of the last RunSimulate

int RunSimulate(const std::string& args) {
  const auto r = graspsim::testing::RunGraspsim("simulate " + args + " --quiet");
  last_err = r.err;
  return r.exit_code;
}

std::string Slurp(const fs::path& p) { return graspsim::testing::ReadText(p.string()); }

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
  ASSERT_EQ(RunSimulate(common + " --out " + a.string() + " --threads 1 --forces " + csv.string()), 0) << last_err;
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
  EXPECT_NE(last_err.find("not a grasps file"), std::string::npos);
  std::ofstream(Dir() / "bad.yaml") << "objects:\n  - name: b\n    mesh: " << GRASPSIM_SOURCE_DIR
                                    << "/models/box_6cm.stl\n    mass: heavy\n";
  EXPECT_EQ(
      RunSimulate("--scene " + (Dir() / "bad.yaml").string() + " --grasps " + Grasps() + " --out " + out.string()), 2);
  const std::string err = last_err;
  EXPECT_NE(err.find("bad.yaml:4"), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  std::ofstream(Dir() / "frame.json") << R"({"frame": "S", "grasps": []})";
  EXPECT_EQ(
      RunSimulate("--scene " + kScene + " --grasps " + (Dir() / "frame.json").string() + " --out " + out.string()), 2);
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace

TEST(SimulateCli, VerifyAllRunsEveryTrialAgainAtTheRefinedStepAndSaysSo) {
  const std::string g = Grasps();
  const fs::path out = Dir() / "verified.json";
  ASSERT_EQ(RunSimulate("--scene " + kScene + " --grasps " + g + " --no-wall-time --verify all --out " + out.string()),
            0)
      << last_err;
  const nlohmann::json doc = nlohmann::json::parse(Slurp(out));
  EXPECT_EQ(doc["params"]["convergence"]["verify"], "all");
  ASSERT_EQ(doc["trials"].size(), 3u);
  for (const auto& t : doc["trials"]) {
    ASSERT_TRUE(t["convergence"].is_object()) << t.dump();
    EXPECT_EQ(t["convergence"]["refine_factor"], 4);
    EXPECT_EQ(t["convergence"]["converged"].get<bool>(), t["convergence"]["coarse"]["outcome"] == t["outcome"]);
  }
  // the held pinch reached its verdict: its margins; the pinch on air and the wide pair did not
  EXPECT_TRUE(doc["trials"][0]["tolerance_margins"].is_object());
  EXPECT_TRUE(doc["trials"][1]["tolerance_margins"].is_null());
  EXPECT_TRUE(doc["trials"][2]["tolerance_margins"].is_null());
  EXPECT_EQ(doc["summary"]["convergence"]["checked"], 3);
  // a gate that is not off, near or all: one line naming the option, nothing written
  const fs::path bad = Dir() / "bad_verify.json";
  EXPECT_EQ(RunSimulate("--scene " + kScene + " --grasps " + g + " --verify sometimes --out " + bad.string()), 2);
  EXPECT_NE(last_err.find("--verify"), std::string::npos) << last_err;
  EXPECT_FALSE(fs::exists(bad));
}
