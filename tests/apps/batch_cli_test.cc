// `graspsim batch` and `graspsim merge` through the binary (docs/batch.md): a small manifest of the
// 6 cm box (two parts x two poses, one grasp each, plan+simulate) gives one table whatever the
// threads or shards, its items equal the single stage commands, a killed batch resumes to the same
// files, a bad part fails alone, and bad manifests are refused with exit 2 and nothing written.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "pipeline/batch.h"
#include "tests/fixture.h"

namespace graspsim {
namespace {

namespace fs = std::filesystem;
using graspsim::testing::ReadText;
using graspsim::testing::RunGraspsim;
using graspsim::testing::SourcePath;
using graspsim::testing::TempDir;
using graspsim::testing::WriteText;

nlohmann::json ReadJson(const std::string& path) { return nlohmann::json::parse(ReadText(path)); }

// a manifest next to a copy of nothing: every path absolute
std::string Manifest(const std::string& stages, const std::string& parts, const std::string& poses,
                     const std::string& extra = "") {
  return "scene: " + SourcePath("scenes/pinch_test.yaml") + "\nstages: " + stages + "\ntop: 1\n" + extra + "parts:\n" +
         parts + "poses:\n" + poses;
}

std::string Part(const std::string& name, const std::string& mesh, const std::string& more = "") {
  return "  - {name: " + name + ", mesh: " + mesh + more + "}\n";
}

const std::string kBox = SourcePath("models/box_6cm.stl");
const std::string kTwoParts = Part("box", kBox, ", mass: 0.2") + Part("small", kBox, ", scale: 0.8, density: 600");
const std::string kTwoPoses =
    "  - {xyz: [0.5, 0.0, 1.0], rpy_deg: [0, 0, 0]}\n  - {xyz: [0.5, 0.0, 1.0], rpy_deg: [0, 0, 40]}\n";

std::vector<std::string> Lines(const std::string& s) {
  std::vector<std::string> out;
  size_t start = 0;
  for (size_t i; (i = s.find('\n', start)) != std::string::npos; start = i + 1)
    out.push_back(s.substr(start, i - start));
  return out;
}

// the fields of one CSV line (RFC 4180: commas inside quotes do not count)
int CsvColumns(const std::string& line) {
  int n = 1;
  bool quoted = false;
  for (char c : line) {
    if (c == '"') quoted = !quoted;
    n += c == ',' && !quoted;
  }
  return n;
}

// every temporary left anywhere under `dir`
std::vector<std::string> Temporaries(const std::string& dir) {
  std::vector<std::string> found;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.path().filename().string().find(".tmp") != std::string::npos) found.push_back(e.path().string());
  return found;
}

// one batch of the small manifest on two threads, shared by the tests that compare against it
class SmallBatch : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    WriteText(dir_->file("m.yaml"), Manifest("plan+simulate", kTwoParts, kTwoPoses));
    result_ = new graspsim::testing::CommandResult(RunGraspsim(
        "batch " + dir_->file("m.yaml") + " --out " + dir_->file("one") + " --threads 2 --no-wall-time --quiet"));
  }
  static void TearDownTestSuite() {
    delete result_;
    delete dir_;
  }
  static std::string One(const std::string& f) { return dir_->file("one/" + f); }
  static TempDir* dir_;
  static graspsim::testing::CommandResult* result_;
};
TempDir* SmallBatch::dir_ = nullptr;
graspsim::testing::CommandResult* SmallBatch::result_ = nullptr;

TEST_F(SmallBatch, OneRowPerTrialAndASummaryPerPart) {
  ASSERT_TRUE(result_->exit_code == 0 || result_->exit_code == 3) << result_->err;
  const auto lines = Lines(ReadText(One("results.csv")));
  ASSERT_EQ(lines.size(), 5u) << ReadText(One("results.csv"));  // header + 4 items x 1 grasp
  EXPECT_EQ(lines[0].rfind("item,part,pose,seed,", 0), 0u) << lines[0];
  EXPECT_NE(lines[0].find(",outcome,"), std::string::npos);
  EXPECT_NE(lines[0].find(",wall_seconds,"), std::string::npos);
  for (const auto& l : lines) EXPECT_EQ(CsvColumns(l), CsvColumns(lines[0])) << l;
  // rows in item order: part-major, then pose
  EXPECT_EQ(lines[1].rfind("00000_box_p0_s1,box,0,1,", 0), 0u) << lines[1];
  EXPECT_EQ(lines[2].rfind("00001_box_p1_s1,box,1,1,", 0), 0u) << lines[2];
  EXPECT_EQ(lines[3].rfind("00002_small_p0_s1,small,0,1,", 0), 0u) << lines[3];
  EXPECT_EQ(lines[4].rfind("00003_small_p1_s1,small,1,1,", 0), 0u) << lines[4];
  // items record no timeline unless the manifest asks (`timeline: DT`): bounded disk at scale
  const auto item_trials = ReadJson(One("items/00000_box_p0_s1/trials.json"));  // kept: the loop reads into it
  for (const auto& t : item_trials["trials"]) EXPECT_TRUE(t["timeline"].is_null()) << t["index"];
  const auto s = ReadJson(One("summary.json"));
  EXPECT_EQ(s["items_total"], 4);
  EXPECT_EQ(s["overall"]["items"], 4);
  EXPECT_EQ(s["overall"]["trials"], 4);
  EXPECT_TRUE(s["overall"]["wall_seconds_items"].is_null());
  ASSERT_EQ(s["parts"].size(), 2u);
  EXPECT_EQ(s["parts"][0]["part"], "box");
  EXPECT_EQ(s["parts"][1]["part"], "small");
  int held = 0;
  for (const auto& l : std::vector<std::string>(lines.begin() + 1, lines.end()))
    held += l.find(",held,") != std::string::npos;
  EXPECT_EQ(s["overall"]["held"], held);
  EXPECT_EQ(s["parts"][0]["held"].get<int>() + s["parts"][1]["held"].get<int>(), held);
  EXPECT_EQ(result_->exit_code, held == 4 ? 0 : 3);
  const auto [lo, hi] = pipeline::WilsonInterval(held, 4);
  EXPECT_DOUBLE_EQ(s["overall"]["held_rate_ci95"][0].get<double>(), lo);
  EXPECT_DOUBLE_EQ(s["overall"]["held_rate_ci95"][1].get<double>(), hi);
  EXPECT_TRUE(Temporaries(dir_->file("one")).empty());
}

// each item is the stage commands: its scene simulated by `graspsim simulate` on its grasps gives
// its trials.json byte for byte
// what the items wrote, against the estimate the batch states before it starts (docs/batch.md, "Disk")
double ItemBytes(const std::string& items_dir) {
  double bytes = 0.0;
  for (const auto& e : fs::recursive_directory_iterator(items_dir))
    if (e.is_regular_file()) bytes += static_cast<double>(e.file_size());
  return bytes;
}

TEST_F(SmallBatch, TheDiskEstimateIsWithinAThirdOfWhatTheItemsWrote) {
  ASSERT_TRUE(result_->exit_code == 0 || result_->exit_code == 3) << result_->err;
  const auto m = pipeline::LoadBatchManifest(dir_->file("m.yaml"), 1);
  const pipeline::BatchDiskEstimate e = pipeline::EstimateBatchDisk(m, 1, 4);
  const double wrote = ItemBytes(One("items"));
  EXPECT_GT(e.bytes, 0.67 * wrote) << e.per_item;
  EXPECT_LT(e.bytes, 1.5 * wrote) << e.per_item;
}

TEST(BatchCli, TheDiskEstimateOfATimelineIsWithinAThirdOfWhatTheItemWrote) {
  TempDir dir;
  WriteText(dir.file("m.yaml"), Manifest("plan+simulate", Part("box", kBox, ", mass: 0.2"),
                                         "  - {xyz: [0.5, 0.0, 1.0], rpy_deg: [0, 0, 0]}\n", "timeline: 0.02\n"));
  const auto r = RunGraspsim("batch " + dir.file("m.yaml") + " --out " + dir.file("out") + " --no-wall-time");
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 3) << r.err;
  const auto m = pipeline::LoadBatchManifest(dir.file("m.yaml"), 1);
  const pipeline::BatchDiskEstimate e = pipeline::EstimateBatchDisk(m, 1, 1);
  const double wrote = ItemBytes(dir.file("out/items"));
  EXPECT_GT(e.bytes, 0.67 * wrote) << e.per_item;
  EXPECT_LT(e.bytes, 1.5 * wrote) << e.per_item;
  EXPECT_NE(e.per_item.find("timeline every 0.02 s"), std::string::npos) << e.per_item;
}

TEST_F(SmallBatch, ItemEqualsTheSimulateCommand) {
  const std::string id = "00001_box_p1_s1";
  const auto r = RunGraspsim("simulate --scene " + One("scenes/" + id + ".yaml") + " --grasps " +
                             One("items/" + id + "/grasps.json") + " --out " + dir_->file("sim.json") +
                             " --no-wall-time --timeline-dt 0 --quiet --threads 1");
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 3) << r.err;
  // grasps_file is --grasps as given: the batch names it "grasps.json", relative to the item, as run does
  auto by_hand = ReadJson(dir_->file("sim.json")), item = ReadJson(One("items/" + id + "/trials.json"));
  EXPECT_EQ(item["grasps_file"], "grasps.json");
  by_hand.erase("grasps_file");
  item.erase("grasps_file");
  EXPECT_EQ(by_hand.dump(1), item.dump(1));
}

TEST_F(SmallBatch, ThreeShardsMergeToTheSameFiles) {
  std::string dirs;
  for (int i = 0; i < 3; ++i) {
    const std::string d = dir_->file("shard" + std::to_string(i));
    const auto r = RunGraspsim("batch " + dir_->file("m.yaml") + " --out " + d + " --shard " + std::to_string(i) +
                               "/3 --threads 1 --no-wall-time --quiet");
    ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 3) << r.err;
    dirs += " " + d;
  }
  EXPECT_EQ(ReadJson(dir_->file("shard0/batch.json"))["items"].size(), 2u);  // items 0 and 3
  const auto m = RunGraspsim("merge" + dirs + " --out " + dir_->file("merged") + " --no-wall-time --quiet");
  ASSERT_EQ(m.exit_code, result_->exit_code) << m.err;
  EXPECT_EQ(ReadText(dir_->file("merged/results.csv")), ReadText(One("results.csv")));
  EXPECT_EQ(ReadText(dir_->file("merged/summary.json")), ReadText(One("summary.json")));
  // merge writes the index page too: every item linked, into its shard's folder, every link a file
  const std::string index = ReadText(dir_->file("merged/index.html"));
  size_t links = 0;
  for (size_t at = index.find("href=\""); at != std::string::npos; at = index.find("href=\"", at + 1)) {
    const size_t from = at + 6, to = index.find('"', from);
    const std::string href = index.substr(from, to - from);
    EXPECT_TRUE(fs::exists(dir_->file("merged/" + href))) << href;
    EXPECT_EQ(href.rfind("../shard", 0), 0u) << href;
    ++links;
  }
  const size_t items = ReadJson(One("summary.json"))["items_total"].get<size_t>();
  EXPECT_EQ(links, items);
  for (size_t i = 0; i < items; ++i) {
    const std::string id = ReadJson(One("batch.json"))["items"][i].get<std::string>();
    EXPECT_NE(index.find("/items/" + id + "/"), std::string::npos) << id;
  }
  EXPECT_NE(index.find("<table id=\"parts\""), std::string::npos);
  EXPECT_NE(index.find("held rate [95% interval]"), std::string::npos);

  // refused: a shard twice, a shard missing, shards of another manifest; nothing written
  const auto twice = RunGraspsim("merge " + dir_->file("shard0") + " " + dir_->file("shard0") + " " +
                                 dir_->file("shard1") + " --out " + dir_->file("bad1"));
  EXPECT_EQ(twice.exit_code, 2);
  EXPECT_NE(twice.err.find("shard0/batch.json"), std::string::npos) << twice.err;
  EXPECT_NE(twice.err.find("given twice"), std::string::npos) << twice.err;
  const auto missing =
      RunGraspsim("merge " + dir_->file("shard0") + " " + dir_->file("shard2") + " --out " + dir_->file("bad2"));
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("shards missing of 3: 1"), std::string::npos) << missing.err;
  // a shard of another manifest (another seed; shard 5 of 6 of four items: no item, no work)
  WriteText(dir_->file("m2.yaml"), ReadText(dir_->file("m.yaml")) + "seeds: [2]\n");
  ASSERT_EQ(RunGraspsim("batch " + dir_->file("m2.yaml") + " --out " + dir_->file("seed2") + " --shard 5/6 --quiet")
                .exit_code,
            0);
  const auto other =
      RunGraspsim("merge " + dir_->file("shard0") + " " + dir_->file("seed2") + " --out " + dir_->file("bad3"));
  EXPECT_EQ(other.exit_code, 2);
  EXPECT_NE(other.err.find("seed2/batch.json"), std::string::npos) << other.err;
  EXPECT_NE(other.err.find("another manifest"), std::string::npos) << other.err;
  for (const auto& e : {twice, missing, other}) EXPECT_EQ(Lines(e.err).size(), 1u) << e.err;
  for (const char* bad : {"bad1", "bad2", "bad3"}) EXPECT_FALSE(fs::exists(dir_->file(bad))) << bad;

  // batch folders are read as untrusted input (issue 36): the output is never a shard being read
  const std::string tables = ReadText(dir_->file("shard1/results.csv"));
  const auto into = RunGraspsim("merge" + dirs + " --out " + dir_->file("shard1"));
  EXPECT_EQ(into.exit_code, 2);
  EXPECT_NE(into.err.find("is a batch folder being merged"), std::string::npos) << into.err;
  EXPECT_EQ(ReadText(dir_->file("shard1/results.csv")), tables);
  // and a shard's batch.json and items are checked: each edit below is one line, exit 2, nothing written
  const std::string good = ReadText(dir_->file("shard0/batch.json"));
  struct Edit {
    std::string name, why;
    std::function<void(nlohmann::json&)> edit;
  };
  const std::vector<Edit> edits = {
      {"a path as an item id", "lists an item id that is not a folder name",
       [](nlohmann::json& b) { b["items"][0] = "../../shard1/items/00001_box_p1_s1"; }},
      {"no shard", "has no 'shard' object", [](nlohmann::json& b) { b.erase("shard"); }},
      {"an index of the wrong type", "has no integer 'index'", [](nlohmann::json& b) { b["shard"]["index"] = "0"; }},
      {"an index out of range", "'index' is 7, outside 0..2", [](nlohmann::json& b) { b["shard"]["index"] = 7; }},
      {"not an object", "not a JSON object", [](nlohmann::json& b) { b = nlohmann::json::array(); }},
      {"another shard's item claimed", "belongs to shard 1, not to shard 0", [&](nlohmann::json& b) {
         const std::string id = ReadJson(dir_->file("shard1/batch.json"))["items"][0];
         fs::copy(dir_->file("shard1/items/" + id), dir_->file("shard0/items/" + id), fs::copy_options::recursive);
         b["items"].push_back(id);
       }}};
  for (const Edit& e : edits) {
    nlohmann::json b = nlohmann::json::parse(good);
    e.edit(b);
    WriteText(dir_->file("shard0/batch.json"), b.dump());
    const auto r = RunGraspsim("merge" + dirs + " --out " + dir_->file("bad4"));
    EXPECT_EQ(r.exit_code, 2) << e.name << ": " << r.err;
    EXPECT_NE(r.err.find(e.why), std::string::npos) << e.name << ": " << r.err;
    EXPECT_EQ(Lines(r.err).size(), 1u) << e.name << ": " << r.err;
    EXPECT_FALSE(fs::exists(dir_->file("bad4"))) << e.name;
  }
  WriteText(dir_->file("shard0/batch.json"), good);

  // shards are checked against their manifest, read again: shard 0 of 3 edited into a whole batch
  // of its two items (count 1, items_total 2, its item 3 renumbered 1) agrees with itself, not
  // with the manifest's four items
  {
    nlohmann::json b = nlohmann::json::parse(good);
    b["shard"]["count"] = 1;
    b["items_total"] = 2;
    WriteText(dir_->file("shard0/batch.json"), b.dump());
    const std::string item3 = dir_->file("shard0/items/" + b["items"][1].get<std::string>() + "/item.json");
    const std::string item3_good = ReadText(item3);
    nlohmann::json j = nlohmann::json::parse(item3_good);
    j["index"] = 1;
    WriteText(item3, j.dump());
    const auto whole = RunGraspsim("merge " + dir_->file("shard0") + " --out " + dir_->file("bad5"));
    EXPECT_EQ(whole.exit_code, 2) << whole.err;
    EXPECT_NE(whole.err.find("shard0/batch.json: says the batch has 2 items, its manifest"), std::string::npos)
        << whole.err;
    // and without the manifest (merged elsewhere) the shards' own checks stand, with a warning
    fs::rename(dir_->file("m.yaml"), dir_->file("m.yaml.away"));
    const auto away = RunGraspsim("merge " + dir_->file("shard0") + " --out " + dir_->file("bad6"));
    fs::rename(dir_->file("m.yaml.away"), dir_->file("m.yaml"));
    EXPECT_TRUE(away.exit_code == 0 || away.exit_code == 3) << away.err;
    EXPECT_EQ(ReadJson(dir_->file("bad6/summary.json"))["items_total"], 2);
    EXPECT_NE(away.err.find("cannot be read here: the shards are checked against each other only"), std::string::npos)
        << away.err;
    WriteText(item3, item3_good);
    WriteText(dir_->file("shard0/batch.json"), good);
    EXPECT_FALSE(fs::exists(dir_->file("bad5")));
  }
  // a manifest changed since the shards ran is not theirs
  const std::string manifest = ReadText(dir_->file("m.yaml"));
  WriteText(dir_->file("m.yaml"), std::regex_replace(manifest, std::regex("top: 1"), "top: 2"));
  const auto changed = RunGraspsim("merge" + dirs + " --out " + dir_->file("bad7"));
  WriteText(dir_->file("m.yaml"), manifest);
  EXPECT_EQ(changed.exit_code, 2) << changed.err;
  EXPECT_NE(changed.err.find("has changed since the shards ran"), std::string::npos) << changed.err;
  EXPECT_FALSE(fs::exists(dir_->file("bad7")));
}

// killed (SIGKILL) as soon as its first item is in place, then run again: the same files as the
// uninterrupted batch, the finished items skipped, no temporary left
TEST_F(SmallBatch, KilledAndRerunGivesTheSameResults) {
  const std::string out = dir_->file("killed");
  const std::string manifest = dir_->file("m.yaml");
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const int devnull = ::open("/dev/null", O_WRONLY);
    ::dup2(devnull, 1);
    ::dup2(devnull, 2);
    std::vector<std::string> args = {GRASPSIM_BIN, "batch", manifest,         "--out",  out,
                                     "--threads",  "1",     "--no-wall-time", "--quiet"};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  const auto first = out + "/items/00000_box_p0_s1/done.json";
  const auto t0 = std::chrono::steady_clock::now();
  while (!fs::exists(first) && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(120))
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "the batch ended before it was killed";
  EXPECT_FALSE(fs::exists(out + "/results.csv"));
  EXPECT_FALSE(ReadJson(out + "/batch.json")["complete"].get<bool>());
  const auto r = RunGraspsim("batch " + manifest + " --out " + out + " --threads 2 --no-wall-time");
  ASSERT_EQ(r.exit_code, result_->exit_code) << r.err;
  EXPECT_NE(r.err.find(" skipped, 0 failed"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("(0 skipped"), std::string::npos) << r.err;
  EXPECT_EQ(ReadText(out + "/results.csv"), ReadText(One("results.csv")));
  EXPECT_EQ(ReadText(out + "/summary.json"), ReadText(One("summary.json")));
  EXPECT_EQ(Temporaries(out), std::vector<std::string>{});
  // a third run redoes nothing
  const auto again = RunGraspsim("batch " + manifest + " --out " + out + " --no-wall-time");
  EXPECT_NE(again.err.find("(4 skipped, 0 failed"), std::string::npos) << again.err;
}

// what a batch killed in the middle of an atomic write leaves (the write's
// temporary, of a process that is gone) is removed by the next run, in the
// output folder and in scenes/; a temporary of a live process is kept
TEST_F(SmallBatch, ARerunRemovesTheTemporariesOfAKilledOne) {
  const std::string out = dir_->file("stale");
  fs::create_directories(out + "/scenes");
  // a pid no process has: a child that has ended and been reaped
  const pid_t gone = ::fork();
  ASSERT_GE(gone, 0);
  if (gone == 0) ::_exit(0);
  ::waitpid(gone, nullptr, 0);
  const std::string dead = std::to_string(gone), live = std::to_string(::getpid());
  const std::vector<std::string> stale = {out + "/scenes/.00001_box_p1_s1.yaml.tmp" + dead + "_7.yaml",
                                          out + "/.summary.json.tmp" + dead + "_0.json",
                                          out + "/.results.csv.tmp" + dead + "_12.csv"};
  const std::string kept = out + "/scenes/.00001_box_p1_s1.yaml.tmp" + live + "_3.yaml";
  for (const auto& f : stale) WriteText(f, "half");
  WriteText(kept, "half");
  const auto r = RunGraspsim("batch " + dir_->file("m.yaml") + " --out " + out + " --threads 2 --no-wall-time --quiet");
  ASSERT_EQ(r.exit_code, result_->exit_code) << r.err;
  for (const auto& f : stale) EXPECT_FALSE(fs::exists(f)) << f;
  EXPECT_TRUE(fs::exists(kept));
  EXPECT_EQ(ReadText(out + "/results.csv"), ReadText(One("results.csv")));
  fs::remove(kept);
  EXPECT_EQ(Temporaries(out), std::vector<std::string>{});
}

// scripts/slurm/: a real single-node Slurm cluster started on this machine, the small batch as a
// job array of three shards and a dependent merge: the merged files equal the local run's. Skipped
// (with the reason) only when Slurm cannot start here (local_cluster.sh exit 77).
TEST_F(SmallBatch, SlurmJobArrayMergesToTheLocalRun) {
  const std::string state = dir_->file("slurm_state"), out = dir_->file("slurm_out");
  const std::string cluster = SourcePath("scripts/slurm/local_cluster.sh");
  const std::string log = dir_->file("slurm_start.log");
  const int start = std::system(("'" + cluster + "' start '" + state + "' >'" + log + "' 2>&1").c_str());
  struct Stop {
    std::string cmd;
    ~Stop() { (void)std::system(cmd.c_str()); }
  } stop{"'" + cluster + "' stop '" + state + "' >/dev/null 2>&1"};
  if (WIFEXITED(start) && WEXITSTATUS(start) == 77) GTEST_SKIP() << "Slurm cannot start here: " << ReadText(log);
  ASSERT_TRUE(WIFEXITED(start) && WEXITSTATUS(start) == 0) << ReadText(log);
  const std::string ids_file = dir_->file("slurm_ids");
  const int submit =
      std::system(("GRASPSIM='" + std::string(GRASPSIM_BIN) + "' '" + SourcePath("scripts/slurm/batch_array.sh") +
                   "' '" + dir_->file("m.yaml") + "' '" + out + "' 3 --no-wall-time >'" + ids_file + "' 2>&1")
                      .c_str());
  ASSERT_EQ(submit, 0) << ReadText(ids_file);
  const auto t0 = std::chrono::steady_clock::now();
  while (!fs::exists(out + "/merged.exit") && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(300))
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  ASSERT_TRUE(fs::exists(out + "/merged.exit"))
      << "the merge job did not run; jobs " << ReadText(ids_file) << ReadText(out + "/logs/shard_0.out");
  for (int i = 0; i < 3; ++i)
    EXPECT_EQ(ReadJson(out + "/shard_" + std::to_string(i) + "/batch.json")["shard"]["count"], 3);
  EXPECT_EQ(ReadText(out + "/merged/results.csv"), ReadText(One("results.csv")));
  EXPECT_EQ(ReadText(out + "/merged/summary.json"), ReadText(One("summary.json")));
}

// a part whose mesh is not a mesh fails its item, with its error; the others complete; exit 4
TEST(BatchCli, ABadPartFailsAloneAndIsReported) {
  TempDir dir;
  WriteText(dir.file("bad.stl"), "this is not a mesh\n");
  WriteText(dir.file("m.yaml"), Manifest("plan+simulate", Part("bad", dir.file("bad.stl")) + Part("box", kBox),
                                         "  - {rpy_deg: [0, 0, 0]}\n"));
  const auto r = RunGraspsim("batch " + dir.file("m.yaml") + " --out " + dir.file("out") + " --no-wall-time --quiet");
  EXPECT_EQ(r.exit_code, pipeline::kBatchItemFailed) << r.err;
  const auto lines = Lines(ReadText(dir.file("out/results.csv")));
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[1].rfind("00000_bad_p0_s1,bad,0,1,", 0), 0u) << lines[1];
  EXPECT_NE(lines[1].find(",failed,error,"), std::string::npos) << lines[1];
  EXPECT_NE(lines[1].find("bad.stl"), std::string::npos) << lines[1];
  EXPECT_NE(lines[2].find(",ok,"), std::string::npos) << lines[2];
  // the same columns in the error row and the trial row
  for (const auto& l : lines) EXPECT_EQ(CsvColumns(l), CsvColumns(lines[0])) << l;
  const auto s = ReadJson(dir.file("out/summary.json"));
  EXPECT_EQ(s["overall"]["items_failed"], 1);
  EXPECT_EQ(s["overall"]["items_ok"], 1);
  ASSERT_EQ(s["parts"][0]["errors"].size(), 1u);
  EXPECT_NE(s["parts"][0]["errors"][0].get<std::string>().find("bad.stl"), std::string::npos);
  EXPECT_EQ(s["parts"][1]["trials"], 1);
}

// every input of every item is checked before the first item runs: two bad ones among ten items
// (a misspelt mesh, a mesh of a format graspsim cannot read) are both named, with their lines, and
// nothing is run or written
TEST(BatchCli, BadInputsAreAllFoundBeforeAnyItemRuns) {
  TempDir dir;
  WriteText(dir.file("part.stlx"), ReadText(kBox));
  std::string parts;
  for (int i = 0; i < 5; ++i) {
    const std::string mesh = i == 1 ? dir.file("bxo_6cm.stl") : i == 3 ? dir.file("part.stlx") : kBox;
    parts += Part("p" + std::to_string(i), mesh);
  }
  WriteText(dir.file("m.yaml"), Manifest("plan+simulate", parts, kTwoPoses));
  const auto r = RunGraspsim("batch " + dir.file("m.yaml") + " --out " + dir.file("out") + " --quiet");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  // one line: the count, then each problem at its manifest line (the parts are lines 6.. of the
  // manifest: scene, stages, top and parts: come first)
  ASSERT_EQ(Lines(r.err).size(), 1u) << r.err;
  EXPECT_NE(r.err.find(dir.file("m.yaml") + ": 2 inputs fail their check, no item was run: "), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find(dir.file("m.yaml") + ":6: part 'p1': " + dir.file("bxo_6cm.stl") + ": cannot open"),
            std::string::npos)
      << r.err;
  EXPECT_NE(
      r.err.find(dir.file("m.yaml") + ":8: part 'p3': " + dir.file("part.stlx") + ": '.stlx' is not a mesh format"),
      std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(dir.file("out")));
  // one bad input: the usual single line, at its manifest line
  WriteText(dir.file("one.yaml"),
            Manifest("plan+simulate", Part("a", kBox) + Part("b", dir.file("gone.stl")), kTwoPoses));
  const auto one = RunGraspsim("batch " + dir.file("one.yaml") + " --out " + dir.file("out1") + " --quiet");
  EXPECT_EQ(one.exit_code, 2);
  ASSERT_EQ(Lines(one.err).size(), 1u) << one.err;
  EXPECT_NE(one.err.find(dir.file("one.yaml") + ":6: part 'b': " + dir.file("gone.stl")), std::string::npos) << one.err;
  EXPECT_FALSE(fs::exists(dir.file("out1")));
  // the hand is read whole before any item: a URDF beyond its bounds is named, with its line
  WriteText(dir.file("heavy.urdf"),
            "<robot name='x'><link name='palm'><inertial><mass value='1e300'/><inertia ixx='1' ixy='0' ixz='0' "
            "iyy='1' iyz='0' izz='1'/></inertial></link></robot>");
  WriteText(dir.file("hand.yaml"), Manifest("plan+simulate", Part("a", kBox), kTwoPoses, "hand: heavy.urdf\n"));
  const auto hand = RunGraspsim("batch " + dir.file("hand.yaml") + " --out " + dir.file("out2") + " --quiet");
  EXPECT_EQ(hand.exit_code, 2);
  ASSERT_EQ(Lines(hand.err).size(), 1u) << hand.err;
  EXPECT_NE(hand.err.find(dir.file("hand.yaml") + ":4: hand: " + dir.file("heavy.urdf") +
                          ": link 'palm' has a mass of 1e+300 kg"),
            std::string::npos)
      << hand.err;
  EXPECT_FALSE(fs::exists(dir.file("out2")));
}

// a `run` item is `graspsim run` of its scene: the same stage files byte for byte
TEST(BatchCli, RunItemEqualsGraspsimRun) {
  TempDir dir;
  WriteText(dir.file("m.yaml"), Manifest("run", Part("box", kBox), "  - {rpy_deg: [0, 0, 20]}\n", "seeds: [5]\n"));
  const auto b = RunGraspsim("batch " + dir.file("m.yaml") + " --out " + dir.file("b") + " --no-wall-time --quiet");
  ASSERT_TRUE(b.exit_code == 0 || b.exit_code == 3) << b.err;
  const std::string id = "00000_box_p0_s5";
  const auto r = RunGraspsim("run " + dir.file("b/scenes/" + id + ".yaml") + " --out " + dir.file("r") +
                             " --top 1 --seed 5 --no-snapshots --no-wall-time --timeline-dt 0 --quiet");
  ASSERT_EQ(r.exit_code, b.exit_code) << r.err;
  for (const char* f :
       {"model.pcd", "scene_view.pcd", "view.pcd", "alignment.json", "grasps.json", "trials.json", "report.html"}) {
    ASSERT_EQ(fs::exists(dir.file(std::string("r/") + f)), fs::exists(dir.file("b/items/" + id + "/" + f))) << f;
    if (fs::exists(dir.file(std::string("r/") + f))) {
      EXPECT_EQ(ReadText(dir.file(std::string("r/") + f)), ReadText(dir.file("b/items/" + id + "/" + f))) << f;
    }
  }
  const auto report = ReadJson(dir.file("r/report.json"));
  const auto item = ReadJson(dir.file("b/items/" + id + "/item.json"));
  EXPECT_EQ(item["verdict"], report["verdict"]["result"]);
  const auto lines = Lines(ReadText(dir.file("b/results.csv")));
  ASSERT_GE(lines.size(), 2u);
  // the alignment error is in the table (mm)
  char mm[32];
  std::snprintf(mm, sizeof mm, "%.6g", report["stages"]["align"]["error_translation_m"].get<double>() * 1000);
  EXPECT_NE(lines[1].find(std::string(",") + mm + ","), std::string::npos) << lines[1] << " vs " << mm;
  EXPECT_EQ(ReadJson(dir.file("b/summary.json"))["overall"]["alignment"]["items"], 1);
}

// bad input: one line naming the file and the problem, exit 2, nothing written
TEST(BatchCli, BadManifestsAreRefusedWithNothingWritten) {
  TempDir dir;
  const std::string pose = "  - {rpy_deg: [0, 0, 0]}\n";
  struct Case {
    std::string name, text, expect;
  };
  const std::vector<Case> cases = {
      {"unknown_key", Manifest("plan+simulate", Part("box", kBox), pose, "colour: red\n"), "unknown key 'colour'"},
      {"unknown_part_key", Manifest("plan+simulate", Part("box", kBox, ", colour: red"), pose), "unknown key 'colour'"},
      {"no_parts", "scene: " + SourcePath("scenes/pinch_test.yaml") + "\nposes:\n" + pose, "missing key 'parts'"},
      {"empty_parts", "scene: " + SourcePath("scenes/pinch_test.yaml") + "\nparts: []\nposes:\n" + pose,
       "parts is an empty list"},
      {"empty_poses", Manifest("plan+simulate", Part("box", kBox), "  []\n"), "poses is an empty list"},
      {"empty_seeds", Manifest("plan+simulate", Part("box", kBox), pose, "seeds: []\n"), "seeds is an empty list"},
      {"twice", Manifest("plan+simulate", Part("box", kBox) + Part("box", kBox), pose), "is used twice"},
      {"stages", Manifest("everything", Part("box", kBox), pose), "stages must be run, plan+simulate or simulate"},
      {"no_grasps", Manifest("simulate", Part("box", kBox), pose), "needs grasps"},
      {"pictures_not_run", Manifest("plan+simulate", Part("box", kBox), pose, "pictures: true\n"),
       "pictures needs stages: run"},
      {"pictures_word", Manifest("run", Part("box", kBox), pose, "pictures: yes\n"), "pictures must be true or false"},
      {"timeline_negative", Manifest("plan+simulate", Part("box", kBox), pose, "timeline: -0.5\n"),
       "timeline must be >= 0"},
  };
  for (const Case& c : cases) {
    const std::string m = dir.file(c.name + ".yaml"), out = dir.file("out_" + c.name);
    WriteText(m, c.text);
    const auto r = RunGraspsim("batch " + m + " --out " + out);
    EXPECT_EQ(r.exit_code, 2) << c.name << ": " << r.err;
    EXPECT_EQ(Lines(r.err).size(), 1u) << c.name << ": " << r.err;
    EXPECT_NE(r.err.find(m), std::string::npos) << c.name << ": " << r.err;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << c.name << ": " << r.err;
    EXPECT_FALSE(fs::exists(out)) << c.name;
  }
  // the line of an unknown key
  EXPECT_NE(
      RunGraspsim("batch " + dir.file("unknown_key.yaml") + " --out " + dir.file("x")).err.find("unknown_key.yaml:4:"),
      std::string::npos);
  // a shard out of range
  const auto shard =
      RunGraspsim("batch " + dir.file("unknown_part_key.yaml") + " --out " + dir.file("s") + " --shard 3/3");
  EXPECT_EQ(shard.exit_code, 2);
  EXPECT_NE(shard.err.find("--shard: index 3 is out of range for 3 shards (0..2)"), std::string::npos) << shard.err;
  EXPECT_FALSE(fs::exists(dir.file("s")));
  // --help names the exit codes and the manifest keys
  const auto help = RunGraspsim("batch --help");
  EXPECT_EQ(help.exit_code, 0);
  for (const char* s :
       {"--shard", "--threads", "--no-wall-time", "4 some item failed", "poses:", "results.csv", "pictures:"})
    EXPECT_NE(help.out.find(s), std::string::npos) << s;
}

}  // namespace
}  // namespace graspsim
