// graspsim simulate --protocol end to end: DexGraspBench's six-direction test on a firm pinch of the
// 6 cm box, recorded in trials.json; an unknown protocol on the command line or in the scene is one
// line, exit 2, nothing written; so is --margin under DexGraspBench's protocol.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "tests/fixture.h"

namespace graspsim::testing {
namespace {

const std::string kScene = SourcePath("scenes/pinch_test.yaml");

// a firm pinch of the 6 cm box across its x faces, the palm coming down along -z
std::string Grasps(const TempDir& dir) {
  const std::string p = dir.file("grasps.json");
  WriteText(p, R"({"frame": "O", "grasps": [
 {"p":[-0.03,0,0],"t":[0.03,0,0],"normal_p":[-1,0,0],"normal_t":[1,0,0],"angle_rad":3.14159,"width_m":0.06,
  "approach":[0,0,1],"X_CG":[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}]})");
  return p;
}

TEST(ProtocolCli, DexGraspBenchHoldsAFirmPinchInAllSixDirections) {
  const TempDir dir;
  const std::string out = dir.file("dgb.json");
  const CommandResult r = RunGraspsim("simulate --quiet --scene " + kScene + " --grasps " + Grasps(dir) +
                                      " --protocol dexgraspbench --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(ReadText(out));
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
  const TempDir dir;
  const std::string out = dir.file("bad.json");
  CommandResult r = RunGraspsim("simulate --quiet --scene " + kScene + " --grasps " + Grasps(dir) +
                                " --protocol dexnet --out " + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_FALSE(std::filesystem::exists(out));
  EXPECT_NE(r.err.find("dexnet"), std::string::npos) << r.err;

  // the same in the scene, its relative paths pointed back at the checkout
  std::string text = ReadText(kScene);
  const auto pos = text.find("trial:\n");
  ASSERT_NE(pos, std::string::npos);
  text.insert(pos + 7, "  protocol: dexnet\n");
  for (const std::string rel : {"../urdf/", "../models/"}) {
    for (size_t at = text.find(rel); at != std::string::npos; at = text.find(rel, at))
      text.replace(at, 3, std::string(GRASPSIM_SOURCE_DIR) + "/");
  }
  const std::string scene = dir.file("scene.yaml");
  WriteText(scene, text);
  r = RunGraspsim("simulate --quiet --scene " + scene + " --grasps " + Grasps(dir) + " --out " + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_FALSE(std::filesystem::exists(out));
  EXPECT_NE(r.err.find("scene.yaml:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("trial.protocol"), std::string::npos) << r.err;
  EXPECT_EQ(CountLines(r.err), 1) << r.err;
}

TEST(ProtocolCli, AMarginUnderDexGraspBenchIsRefused) {
  // the margin bisects the palm's acceleration, which that protocol does not use
  const TempDir dir;
  const std::string out = dir.file("m.json");
  CommandResult r = RunGraspsim("simulate --quiet --scene " + kScene + " --grasps " + Grasps(dir) +
                                " --protocol dexgraspbench --margin --out " + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_FALSE(std::filesystem::exists(out));
  EXPECT_NE(r.err.find("--margin"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("dexgraspbench"), std::string::npos) << r.err;
  EXPECT_EQ(CountLines(r.err), 1) << r.err;
  const std::string run_dir = dir.file("run");
  r = RunGraspsim("run --quiet " + kScene + " --protocol dexgraspbench --margin --out " + run_dir);
  EXPECT_NE(r.err.find("--margin"), std::string::npos) << r.err;
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_FALSE(std::filesystem::exists(run_dir));
  EXPECT_EQ(CountLines(r.err), 1) << r.err;
}

}  // namespace
}  // namespace graspsim::testing
