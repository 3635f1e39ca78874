// graspsim simulate --robustness end to end: byte-identical reruns and thread independence, the
// scene's trial.robustness, --best-by-robustness, and bad values (exit 2, one line, nothing written);
// graspsim run --robustness: the table's `robust` column, trials.json's robustness, and the same bad
// values (exit 2, one line, no output folder).
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "base/stats.h"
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

// a held pinch of the 6 cm box and a pair wider than the hand (unreachable: no steps)
std::string Grasps() {
  const fs::path p = Dir() / "grasps.json";
  std::ofstream(p) << R"({"frame": "O", "grasps": [
 {"p":[-0.03,0,0],"t":[0.03,0,0],"normal_p":[-1,0,0],"normal_t":[1,0,0],"angle_rad":3.14159,"width_m":0.06,
  "approach":[0,0,1],"X_CG":[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]},
 {"p":[-0.07,0,0],"t":[0.07,0,0],"normal_p":[-1,0,0],"normal_t":[1,0,0],"angle_rad":3.14159,"width_m":0.14,
  "approach":[0,0,1],"X_CG":[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}]})";
  return p.string();
}

TEST(RobustnessCli, FractionsAreByteIdenticalAcrossRerunsAndThreads) {
  const std::string g = Grasps();
  const fs::path a = Dir() / "a.json", b = Dir() / "b.json", c = Dir() / "c.json", csv = Dir() / "f.csv";
  const std::string base =
      " --scene " + kScene + " --grasps " + g + " --no-wall-time --robustness 3 --best-by-robustness";
  const std::string common = base + " --seed 5";
  ASSERT_EQ(RunSimulate(common + " --out " + a.string() + " --threads 1 --forces " + csv.string()), 0) << last_err;
  ASSERT_EQ(RunSimulate(common + " --out " + b.string() + " --threads 1"), 0);
  ASSERT_EQ(RunSimulate(common + " --out " + c.string() + " --threads 2"), 0);
  const std::string ja = Slurp(a);
  EXPECT_EQ(ja, Slurp(b));
  EXPECT_EQ(ja, Slurp(c));
  const auto j = nlohmann::json::parse(ja);
  ASSERT_EQ(j["trials"].size(), 2u);
  const auto& r0 = j["trials"][0]["robustness"];
  EXPECT_EQ(r0["samples"], 3);
  EXPECT_EQ(r0["runs"].size(), 3u);
  EXPECT_GE(r0["fraction"].get<double>(), 2.0 / 3.0);  // the firm pinch of the box
  EXPECT_EQ(r0["held"].get<int>(), r0["outcomes"]["held"].get<int>());
  EXPECT_DOUBLE_EQ(r0["fraction"].get<double>(), r0["held"].get<int>() / 3.0);
  EXPECT_TRUE(r0["wall_seconds"].is_null());
  const auto& r1 = j["trials"][1]["robustness"];
  EXPECT_EQ(r1["fraction"], 0.0);
  EXPECT_EQ(r1["outcomes"]["unreachable"], 3);
  EXPECT_EQ(j["params"]["robustness"]["samples"], 3);
  EXPECT_EQ(j["params"]["robustness"]["position_sigma_m"], 0.002);
  EXPECT_EQ(j["params"]["robustness"]["best_by_robustness"], true);
  EXPECT_EQ(j["summary"]["best_by"], "robustness");
  EXPECT_EQ(j["summary"]["best_held"], 0);
  EXPECT_EQ(j["summary"]["robustness"]["samples"], 6);
  EXPECT_NE(Slurp(csv).find(",robustness\n"), std::string::npos);
  // another seed draws other perturbations
  ASSERT_EQ(RunSimulate(base + " --out " + b.string() + " --seed 6 --top 1"), 0);
  const auto jb = nlohmann::json::parse(Slurp(b));
  EXPECT_NE(jb["trials"][0]["robustness"]["seed"], r0["seed"]);
  EXPECT_NE(jb["trials"][0]["robustness"]["runs"][0]["offset_m"], r0["runs"][0]["offset_m"]);

  // the same from the scene's trial.robustness (absolute paths: the scene lives in the temp folder)
  const fs::path scene = Dir() / "robust.yaml";
  std::ofstream(scene) << "hand:\n  urdf: " << GRASPSIM_SOURCE_DIR << "/urdf/nuaa_hand.urdf\n"
                       << "objects:\n  - name: box_6cm\n    mesh: " << GRASPSIM_SOURCE_DIR
                       << "/models/box_6cm.stl\n    pose: {xyz: [0.5, 0.0, 1.0]}\n    mass: 0.2\n"
                       << "obstacles:\n  - name: wall\n    box: [0.02, 1.0, 1.0]\n"
                       << "    pose: {xyz: [0.5, 0.0, 0.8], rpy_deg: [0, 90, 0]}\n"
                       << "trial:\n  robustness: {samples: 3, best_by_robustness: true}\n";
  ASSERT_EQ(RunSimulate("--scene " + scene.string() + " --grasps " + g + " --no-wall-time --seed 5 --out " +
                        c.string() + " --threads 2"),
            0)
      << last_err;
  const auto js = nlohmann::json::parse(Slurp(c));
  EXPECT_EQ(js["trials"][0]["robustness"].dump(), r0.dump());
  EXPECT_EQ(js["summary"]["best_by"], "robustness");
}

TEST(RobustnessCli, BadValuesExitTwoWithOneLineAndWriteNothing) {
  const std::string g = Grasps();
  const fs::path out = Dir() / "bad.json";
  fs::remove(out);
  const std::string common = "--scene " + kScene + " --grasps " + g + " --out " + out.string() + " ";
  for (const auto& [args, expect] : std::vector<std::pair<std::string, std::string>>{
           {"--robustness 0", "--robustness: must be an integer between 1 and 1000, got 0"},
           {"--robustness 1001", "--robustness: must be an integer between 1 and 1000, got 1001"},
           {"--robustness 5 --robustness-position-sigma-m -0.001",
            "--robustness-position-sigma-m: must be >= 0, got -0.001"},
           {"--robustness 5 --robustness-rotation-sigma-deg -2", "--robustness-rotation-sigma-deg: must be >= 0"},
           {"--robustness 5 --robustness-friction-range 1", "--robustness-friction-range: must be in [0, 1), got 1"},
           {"--robustness 5 --robustness-mass-range -0.1", "--robustness-mass-range: must be in [0, 1)"},
           {"--best-by-robustness", "--best-by-robustness: needs --robustness N"},
           {"--robustness-mass-range 0.1", "needs --robustness N"}}) {
    EXPECT_EQ(RunSimulate(common + args), 2) << args;
    const std::string err = last_err;
    EXPECT_NE(err.find(expect), std::string::npos) << args << ": " << err;
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
    EXPECT_FALSE(fs::exists(out)) << args;
  }
  // the scene's key, with its file and line
  const fs::path scene = Dir() / "bad_robust.yaml";
  std::ofstream(scene) << "objects:\n  - name: b\n    mesh: " << GRASPSIM_SOURCE_DIR
                       << "/models/box_6cm.stl\n    mass: 0.2\ntrial:\n  robustness:\n    samples: 2000\n";
  EXPECT_EQ(RunSimulate("--scene " + scene.string() + " --grasps " + g + " --out " + out.string()), 2);
  const std::string err = last_err;
  EXPECT_NE(err.find("bad_robust.yaml:7: trial.robustness.samples must be an integer between 1 and 1000, got 2000"),
            std::string::npos)
      << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_FALSE(fs::exists(out));
}

// run --robustness on the default scene, one grasp, two samples: the `robust` column of the table and
// the robustness of trials.json, the pick by robustness
TEST(RobustnessRunCli, TableHasTheFractionAndTrialsJsonTheSamples) {
  const fs::path out = Dir() / "run_out";
  const auto r = graspsim::testing::RunGraspsim("run --out " + out.string() +
                                                " --top 1 --robustness 2 --best-by-robustness --no-snapshots "
                                                "--no-wall-time --seed 1 --threads 2 --quiet");
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 3) << r.err << r.out;
  const auto header = r.out.find("min_force_N  robust (95% CI)    phase\n");
  ASSERT_NE(header, std::string::npos) << r.out;
  const auto j = nlohmann::json::parse(Slurp(out / "trials.json"));
  ASSERT_EQ(j["trials"].size(), 1u);
  const auto& rob = j["trials"][0]["robustness"];
  EXPECT_EQ(rob["samples"], 2);
  EXPECT_EQ(rob["runs"].size(), 2u);
  EXPECT_EQ(j["params"]["robustness"]["samples"], 2);
  EXPECT_EQ(j["params"]["robustness"]["best_by_robustness"], true);
  EXPECT_EQ(j["summary"]["best_by"], "robustness");
  // the row of trial 0: "  0  <outcome> ... <fraction> [<low>, <high>]  <phase>", as trials.json has them
  const std::size_t row = r.out.find("\n  0  ", header);
  ASSERT_NE(row, std::string::npos) << r.out;
  const std::string line = r.out.substr(row + 1, r.out.find('\n', row + 1) - row - 1);
  char fraction[48];
  std::snprintf(fraction, sizeof fraction, "%4.2f [%4.2f, %4.2f]  ", rob["fraction"].get<double>(),
                rob["fraction_ci95"][0].get<double>(), rob["fraction_ci95"][1].get<double>());
  EXPECT_NE(line.find(fraction), std::string::npos) << line;
  // the interval of the counts: 2 samples leave it wide
  const auto [lo, hi] = graspsim::base::WilsonInterval(rob["held"].get<int>(), 2);
  EXPECT_DOUBLE_EQ(rob["fraction_ci95"][0].get<double>(), lo);
  EXPECT_DOUBLE_EQ(rob["fraction_ci95"][1].get<double>(), hi);
  EXPECT_GT(hi - lo, 0.5);
  EXPECT_NE(r.out.find("robustness 2 samples per grasp"), std::string::npos) << r.out;
  const auto report = nlohmann::json::parse(Slurp(out / "report.json"));
  EXPECT_EQ(report["verdict"]["best_trial"], j["summary"]["best_held"]);
}

TEST(RobustnessRunCli, BadValuesExitTwoWithOneLineAndMakeNoFolder) {
  const fs::path out = Dir() / "run_bad";
  for (const auto& [args, expect] : std::vector<std::pair<std::string, std::string>>{
           {"--robustness 0", "--robustness: must be an integer between 1 and 1000, got 0"},
           {"--robustness 1001", "--robustness: must be an integer between 1 and 1000, got 1001"},
           {"--robustness -3", "--robustness: must be an integer between 1 and 1000, got -3"},
           {"--best-by-robustness", "--best-by-robustness: needs --robustness N"}}) {
    fs::remove_all(out);
    const auto r = graspsim::testing::RunGraspsim("run --out " + out.string() + " " + args + " --no-snapshots");
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.err;
    EXPECT_NE(r.err.find(expect), std::string::npos) << args << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_FALSE(fs::exists(out)) << args;
  }
}

}  // namespace
