// pipeline/batch.h without running any stage: the manifest's checks, the item list, the item
// scene, the Wilson interval, CSV quoting and --shard parsing (docs/batch.md).
#include "pipeline/batch.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "base/error.h"
#include "base/pose.h"
#include "sim/scene.h"
#include "tests/fixture.h"

namespace graspsim {
namespace {

using graspsim::testing::SourcePath;
using graspsim::testing::TempDir;
using graspsim::testing::WriteText;
using pipeline::BatchItems;
using pipeline::LoadBatchManifest;

std::string Head() { return "scene: " + SourcePath("scenes/pinch_test.yaml") + "\n"; }
std::string Box(const std::string& name) {
  return "  - {name: " + name + ", mesh: " + SourcePath("models/box_6cm.stl") + ", mass: 0.3}\n";
}

TEST(BatchWilson, KnownIntervals) {
  // Wilson score intervals, z = 1.959964 (e.g. Brown, Cai, DasGupta 2001)
  auto [lo, hi] = pipeline::WilsonInterval(5, 10);
  EXPECT_NEAR(lo, 0.236593, 1e-6);
  EXPECT_NEAR(hi, 0.763407, 1e-6);
  std::tie(lo, hi) = pipeline::WilsonInterval(0, 10);
  EXPECT_DOUBLE_EQ(lo, 0.0);
  EXPECT_NEAR(hi, 0.277533, 1e-6);
  std::tie(lo, hi) = pipeline::WilsonInterval(10, 10);
  EXPECT_NEAR(lo, 0.722467, 1e-6);
  EXPECT_DOUBLE_EQ(hi, 1.0);
}

TEST(BatchCsv, QuotesAsRfc4180) {
  EXPECT_EQ(pipeline::CsvField("plain"), "plain");
  EXPECT_EQ(pipeline::CsvField("a,b"), "\"a,b\"");
  EXPECT_EQ(pipeline::CsvField("say \"x\""), "\"say \"\"x\"\"\"");
  EXPECT_EQ(pipeline::CsvField("two\nlines"), "\"two\nlines\"");
}

TEST(BatchShard, ParsesAndRefuses) {
  EXPECT_EQ(pipeline::ParseShard("0/1"), std::make_pair(0, 1));
  EXPECT_EQ(pipeline::ParseShard("2/3"), std::make_pair(2, 3));
  for (const char* bad : {"3/3", "1", "-1/3", "a/b", "1/0", "0/99999"})
    EXPECT_THROW(pipeline::ParseShard(bad), base::InputError) << bad;
}

// the disk estimate grows with the trials and the timeline, and warns beyond the free space or 10 GB
TEST(BatchDisk, EstimateGrowsWithTrialsAndTimelineAndWarnsBeyondTheFreeSpaceOr10GB) {
  TempDir dir;
  const std::string m = dir.file("m.yaml");
  WriteText(m, Head() + "parts:\n" + Box("a") + "poses:\n  - {}\n");
  auto manifest = LoadBatchManifest(m, 1);
  const auto e1 = pipeline::EstimateBatchDisk(manifest, 1, 1), e10 = pipeline::EstimateBatchDisk(manifest, 10, 1);
  EXPECT_GT(e10.bytes_per_item, e1.bytes_per_item);
  EXPECT_NEAR(pipeline::EstimateBatchDisk(manifest, 10, 1000).bytes, 1000 * e10.bytes_per_item, 1e-6);
  manifest.simulate.timeline_dt_s = 0.02;
  const auto t10 = pipeline::EstimateBatchDisk(manifest, 10, 1);
  // 110 samples of 860 B per trial of the 2.2 s protocol
  EXPECT_NEAR(t10.bytes_per_item - e10.bytes_per_item, 10 * 110 * 860.0, 1.0);
  // 10^4 items of 10 trials with a timeline: about 12 GB, beyond 10 GB, and beyond 1 GB free
  const auto big = pipeline::EstimateBatchDisk(manifest, 10, 10000);
  EXPECT_GT(big.bytes, 1e10);
  const std::string full = pipeline::BatchDiskWarning(big, 10000, 1e9, "/out");
  EXPECT_NE(full.find("more than the 1.0 GB free on /out"), std::string::npos) << full;
  EXPECT_NE(full.find("10000 items x"), std::string::npos) << full;
  const std::string large = pipeline::BatchDiskWarning(big, 10000, 1e12, "/out");
  EXPECT_NE(large.find("timeline: 0"), std::string::npos) << large;
  // a tenth of it fits and is below 10 GB: no warning; unknown free space and small: none either
  EXPECT_EQ(pipeline::BatchDiskWarning(pipeline::EstimateBatchDisk(manifest, 10, 1000), 1000, 1e12, "/out"), "");
  EXPECT_EQ(pipeline::BatchDiskWarning(e1, 1, -1.0, "/out"), "");
}

TEST(BatchManifest, ItemsArePartPoseSeedInOrderWithStableHashes) {
  TempDir dir;
  const std::string m = dir.file("m.yaml");
  WriteText(m, Head() + "seeds: [3, 4]\nparts:\n" + Box("a") + Box("b") +
                   "poses:\n  - {rpy_deg: [0, 0, 0]}\n  - {xyz: [0.5, 0.1, 1.0], rpy_deg: [0, 0, 90]}\n  - {}\n");
  const auto manifest = LoadBatchManifest(m, 1);
  const auto items = BatchItems(manifest);
  ASSERT_EQ(items.size(), 12u);
  EXPECT_EQ(items[0].id, "00000_a_p0_s3");
  EXPECT_EQ(items[1].id, "00001_a_p0_s4");
  EXPECT_EQ(items[2].id, "00002_a_p1_s3");
  EXPECT_EQ(items[11].id, "00011_b_p2_s4");
  std::set<std::string> hashes;
  for (const auto& it : items) hashes.insert(it.input_hash);
  EXPECT_EQ(hashes.size(), 12u);
  // a pose without xyz is at the template target's position
  EXPECT_TRUE(manifest.poses[0].xyz_m.isApprox(Eigen::Vector3d(0.5, 0.0, 1.0)));
  // the same manifest, the same hashes; another seed list, another manifest hash
  EXPECT_EQ(LoadBatchManifest(m, 1).hash, manifest.hash);
  EXPECT_EQ(BatchItems(LoadBatchManifest(m, 1))[5].input_hash, items[5].input_hash);
  WriteText(m, Head() + "seeds: [3, 5]\nparts:\n" + Box("a") + Box("b") +
                   "poses:\n  - {rpy_deg: [0, 0, 0]}\n  - {xyz: [0.5, 0.1, 1.0], rpy_deg: [0, 0, 90]}\n  - {}\n");
  const auto other = LoadBatchManifest(m, 1);
  EXPECT_NE(other.hash, manifest.hash);
  EXPECT_EQ(BatchItems(other)[0].input_hash, items[0].input_hash);  // item 0 is the same item
}

// a hand description file as the batch's hand: editing the URDF it names changes every item's hash
// (so --resume reruns them), as editing the description does
TEST(BatchManifest, AHandDescriptionAndTheUrdfItNamesAreBothInTheItemsHash) {
  TempDir dir;
  std::ifstream in(SourcePath("urdf/nuaa_hand.urdf"));
  std::stringstream urdf;
  urdf << in.rdbuf();
  WriteText(dir.file("hand.urdf"), urdf.str());
  std::ifstream yin(SourcePath("urdf/nuaa_hand.graspsim.yaml"));
  std::stringstream yaml;
  yaml << yin.rdbuf();
  std::string description = yaml.str();
  description.replace(description.find("urdf: nuaa_hand.urdf"), 20, "urdf: hand.urdf");
  WriteText(dir.file("hand.graspsim.yaml"), description);
  const std::string m = dir.file("m.yaml");
  WriteText(m, Head() + "hand: hand.graspsim.yaml\nparts:\n" + Box("a") + "poses:\n  - {}\n");
  const auto before = BatchItems(LoadBatchManifest(m, 1))[0].input_hash;
  EXPECT_EQ(BatchItems(LoadBatchManifest(m, 1))[0].input_hash, before);
  WriteText(dir.file("hand.urdf"), urdf.str() + "<!-- edited -->\n");
  EXPECT_NE(BatchItems(LoadBatchManifest(m, 1))[0].input_hash, before);
}

TEST(BatchManifest, RandomPosesAreSeededRotations) {
  TempDir dir;
  const std::string m = dir.file("m.yaml");
  WriteText(m, Head() + "parts:\n" + Box("a") + "poses: {random: 50, seed: 7, position_jitter_m: 0.01}\n");
  const auto a = LoadBatchManifest(m, 1), b = LoadBatchManifest(m, 2);
  ASSERT_EQ(a.poses.size(), 50u);
  double mean_cos = 0;
  for (size_t i = 0; i < a.poses.size(); ++i) {
    EXPECT_EQ(a.poses[i].rpy_deg, b.poses[i].rpy_deg);  // the pose seed, not --seed
    EXPECT_LE((a.poses[i].xyz_m - Eigen::Vector3d(0.5, 0, 1.0)).cwiseAbs().maxCoeff(), 0.01);
    const Eigen::Matrix3d R = base::RotationFromRpy(
        a.poses[i].rpy_deg.x() * M_PI / 180, a.poses[i].rpy_deg.y() * M_PI / 180, a.poses[i].rpy_deg.z() * M_PI / 180);
    mean_cos += R(2, 2) / a.poses.size();
  }
  EXPECT_NEAR(mean_cos, 0.0, 0.25);  // uniform rotations: the z axis's z has mean 0
  WriteText(m, Head() + "parts:\n" + Box("a") + "poses: {random: 50, seed: 8}\n");
  EXPECT_NE(LoadBatchManifest(m, 1).poses[0].rpy_deg, a.poses[0].rpy_deg);
}

TEST(BatchManifest, ItemSceneIsTheTemplateWithThePartAtThePose) {
  TempDir dir;
  const std::string m = dir.file("m.yaml");
  WriteText(
      m, Head() + "parts:\n  - {name: p, mesh: " + SourcePath("models/box_6cm.stl") +
             ", scale: 0.5, density: 700, friction: 0.9}\nposes:\n  - {xyz: [0.4, 0.1, 1.2], rpy_deg: [10, 20, 30]}\n");
  const auto manifest = LoadBatchManifest(m, 1);
  WriteText(dir.file("item.yaml"), pipeline::BatchItemScene(manifest, BatchItems(manifest)[0]));
  const sim::Scene s = sim::LoadScene(dir.file("item.yaml"));
  const sim::Scene t = sim::LoadScene(SourcePath("scenes/pinch_test.yaml"));
  EXPECT_EQ(s.target().name, "p");
  EXPECT_TRUE(s.target().scale.isApprox(Eigen::Vector3d::Constant(0.5)));
  EXPECT_FALSE(s.target().mass_kg.has_value());
  EXPECT_DOUBLE_EQ(*s.target().density_kg_m3, 700);
  EXPECT_DOUBLE_EQ(s.target().friction, 0.9);
  const Eigen::Isometry3d X = base::PoseFromXyzRpy({0.4, 0.1, 1.2}, Eigen::Vector3d(10, 20, 30) * M_PI / 180);
  EXPECT_TRUE(s.target().X_WO.isApprox(X, 1e-12));
  EXPECT_EQ(s.hand_urdf, t.hand_urdf);
  ASSERT_EQ(s.obstacles.size(), t.obstacles.size());
  EXPECT_TRUE(s.obstacles[0].X_W.isApprox(t.obstacles[0].X_W));
}

TEST(BatchManifest, RefusesWithFileAndLine) {
  TempDir dir;
  const std::string m = dir.file("m.yaml");
  const auto problem = [&](const std::string& text) -> std::string {
    WriteText(m, text);
    try {
      LoadBatchManifest(m, 1);
    } catch (const base::InputError& e) {
      return e.what();
    }
    return "(accepted)";
  };
  const std::string poses = "poses:\n  - {}\n";
  EXPECT_NE(problem(Head() + "parts:\n" + Box("a") + poses + "extra: 1\n").find(m + ":6: unknown key 'extra'"),
            std::string::npos);
  EXPECT_NE(problem(Head() + poses).find("missing key 'parts'"), std::string::npos);
  EXPECT_NE(problem(Head() + "parts: []\n" + poses).find("parts is an empty list"), std::string::npos);
  EXPECT_NE(problem(Head() + "parts:\n" + Box("a")).find("missing key 'poses'"), std::string::npos);
  EXPECT_NE(problem(Head() + "parts:\n" + Box("a b") + poses).find("must be 1..64 of"), std::string::npos);
  EXPECT_NE(problem(Head() + "seeds: [1, 1]\nparts:\n" + Box("a") + poses).find("listed twice"), std::string::npos);
  EXPECT_NE(problem(Head() + "top: -1\nparts:\n" + Box("a") + poses).find(m + ":2: top must be"), std::string::npos);
  EXPECT_NE(problem("scene: nowhere.yaml\nparts:\n" + Box("a") + poses).find("nowhere.yaml"), std::string::npos);
  EXPECT_NE(problem(Head() + "parts:\n" + Box("a") + "poses: {random: 100001}\n").find("poses.random must be"),
            std::string::npos);
  EXPECT_NE(problem("parts: [\n").find("malformed YAML"), std::string::npos);
}

}  // namespace
}  // namespace graspsim
