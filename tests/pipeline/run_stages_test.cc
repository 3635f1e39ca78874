// pipeline::Run's stage sequences (RunOptions::stages): scan then plan at the true pose, and the
// trials of given grasps, run by the same Run that `graspsim run` and every batch item call.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "base/diagnostics.h"
#include "base/error.h"
#include "base/io.h"
#include "pipeline/run.h"
#include "tests/fixture.h"

namespace graspsim {
namespace {

using graspsim::testing::SourcePath;
using graspsim::testing::TempDir;
using pipeline::RunOptions;
using pipeline::RunStages;

RunOptions Options(const std::string& out, RunStages stages) {
  RunOptions o;
  o.scene_path = SourcePath("scenes/pinch_test.yaml");
  o.out_dir = out;
  o.top = 2;
  o.stages = stages;
  o.snapshots = false;
  o.wall_time = false;
  return o;
}

TEST(RunStages, PlanAtTheTruePoseThenTheSameGraspsGivenRunTheSameTrials) {
  TempDir dir;
  base::Diagnostics quiet([](base::Diagnostics::Kind, const std::string&) {});
  // scan, plan on the model at the true pose, simulate: no view, no extraction, no alignment
  const pipeline::RunSummary planned = pipeline::Run(Options(dir.file("planned"), RunStages::kPlanSimulate), quiet);
  const nlohmann::json& stages = planned.report["stages"];
  EXPECT_TRUE(stages.contains("scan"));
  EXPECT_TRUE(stages.contains("plan"));
  EXPECT_TRUE(stages.contains("simulate"));
  EXPECT_FALSE(stages.contains("view"));
  EXPECT_FALSE(stages.contains("align"));
  EXPECT_FALSE(std::filesystem::exists(dir.file("planned/view.pcd")));
  EXPECT_TRUE(std::filesystem::exists(dir.file("planned/report.json")));
  ASSERT_EQ(stages["simulate"]["trials"].get<int>(), 2);
  // the pinch test's box is held at its true pose
  EXPECT_EQ(planned.verdict, pipeline::Verdict::kHeld);
  EXPECT_EQ(planned.exit_code, 0);
  // wall times measured although the files carry none
  ASSERT_EQ(planned.trial_wall_seconds.size(), 2u);
  for (const double s : planned.trial_wall_seconds) EXPECT_GT(s, 0.0);
  EXPECT_GT(planned.stage_seconds["simulate"].get<double>(), 0.0);
  EXPECT_TRUE(stages["simulate"]["seconds"].is_null());

  // the same grasps given: the same trials, number for number
  RunOptions given = Options(dir.file("given"), RunStages::kSimulate);
  given.grasps_path = dir.file("planned/grasps.json");
  const pipeline::RunSummary simulated = pipeline::Run(given, quiet);
  EXPECT_FALSE(simulated.report["stages"].contains("scan"));
  EXPECT_FALSE(simulated.report["stages"].contains("plan"));
  EXPECT_FALSE(std::filesystem::exists(dir.file("given/model.pcd")));
  const nlohmann::json a = base::ReadJsonFile(dir.file("planned/trials.json"));
  const nlohmann::json b = base::ReadJsonFile(dir.file("given/trials.json"));
  EXPECT_EQ(a["trials"], b["trials"]);
  EXPECT_EQ(a["summary"], b["summary"]);
  EXPECT_EQ(b["grasps_file"], given.grasps_path);
  EXPECT_EQ(simulated.verdict, planned.verdict);
  EXPECT_EQ(simulated.report["verdict"], planned.report["verdict"]);
}

TEST(RunStages, MissingGraspsFileIsRefusedBeforeTheFolderIsMade) {
  TempDir dir;
  base::Diagnostics quiet([](base::Diagnostics::Kind, const std::string&) {});
  RunOptions o = Options(dir.file("out"), RunStages::kSimulate);
  o.grasps_path = dir.file("no_such_grasps.json");
  try {
    pipeline::Run(o, quiet);
    FAIL() << "a missing grasps file must be refused";
  } catch (const base::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_grasps.json"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir.file("out")));
}

}  // namespace
}  // namespace graspsim
