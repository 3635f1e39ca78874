// Progress and partial results of long work: RunTrials tells its observer of each trial (in index
// order for the table), the scan and the trials report progress, `run`'s table grows line by line
// the same for any thread count, and a run killed during the trials leaves only complete files:
// the pictures that do not depend on the trials, the table so far, no temporary file.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "base/diagnostics.h"
#include "base/grasp.h"
#include "base/io.h"
#include "pipeline/run.h"
#include "pipeline/scan.h"
#include "pipeline/simulate.h"
#include "planner/cloud.h"
#include "sim/mesh.h"
#include "sim/render.h"
#include "sim/rig.h"
#include "sim/scene.h"
#include "sim/trial.h"
#include "sim/world_model.h"
#include "tests/fixture.h"
#include "tests/grasp_fixture.h"

namespace graspsim {
namespace {

using graspsim::testing::ReadText;
using graspsim::testing::SourcePath;
using graspsim::testing::TempDir;
using graspsim::testing::WriteText;
using graspsim::testing::PinchGrasp;


// the 6 cm box of pinch_test.yaml pinched across x from above: a whole trial (held)
base::Grasp BoxPinch() { return PinchGrasp({-0.03, 0, 0}, {0.03, 0, 0}, Eigen::Vector3d::UnitZ()); }
// wider than the hand opens: unreachable at once, before any physics
base::Grasp TooWide() { return PinchGrasp({-0.25, 0, 0}, {0.25, 0, 0}, Eigen::Vector3d::UnitZ()); }

sim::TrialParams ShortParams(const sim::Scene& scene) {
  sim::TrialParams p = scene.trial;
  p.approach_s = 0.1;
  p.settle_s = 0.1;
  return p;
}

std::string Json(const sim::TrialResult& r) { return sim::TrialToJson(r, false).dump(); }

// a pid that no process has: a child that has exited and been reaped
pid_t DeadPid() {
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  int status = 0;
  ::waitpid(child, &status, 0);
  return child;
}

// ---------------------------------------------------------------------------------------------
// RunTrials' observer

TEST(RunTrialsObserver, ReportsEveryTrialOnceAndTheTableInIndexOrder) {
  const sim::Scene scene = sim::LoadScene(SourcePath("scenes/pinch_test.yaml"));
  const auto world = sim::WorldModel::Compile(scene);
  const sim::TrialParams params = ShortParams(scene);
  // a whole trial before instant ones, so that on two threads the later trials finish first
  const std::vector<base::Grasp> grasps = {BoxPinch(), TooWide(), TooWide(), TooWide(), TooWide()};
  const auto plain = sim::RunTrials(*world, grasps, params, 1);
  for (int threads : {1, 2, 3}) {
    std::vector<size_t> finished_counts, finished_indices, in_order;
    std::set<size_t> finished_set;
    bool in_order_before_finished = false;
    sim::TrialObserver observer;
    observer.on_finished = [&](size_t finished, const sim::TrialResult& r) {
      finished_counts.push_back(finished);
      finished_indices.push_back(static_cast<size_t>(r.index));
      finished_set.insert(static_cast<size_t>(r.index));
    };
    observer.on_trial_done = [&](size_t index, const sim::TrialResult& r) {
      EXPECT_EQ(static_cast<size_t>(r.index), index);
      // trial k comes only when trials 0..k are all done
      for (size_t k = 0; k <= index; ++k) in_order_before_finished |= finished_set.count(k) == 0;
      in_order.push_back(index);
    };
    const auto observed = sim::RunTrials(*world, grasps, params, threads, observer);
    EXPECT_EQ(in_order, (std::vector<size_t>{0, 1, 2, 3, 4})) << threads << " threads";
    EXPECT_EQ(finished_counts, (std::vector<size_t>{1, 2, 3, 4, 5})) << threads << " threads";
    EXPECT_EQ(finished_set.size(), 5u) << threads << " threads";
    EXPECT_FALSE(in_order_before_finished) << threads << " threads";
    // observing changes nothing
    ASSERT_EQ(observed.size(), plain.size());
    for (size_t i = 0; i < plain.size(); ++i) EXPECT_EQ(Json(observed[i]), Json(plain[i])) << i;
  }
  EXPECT_EQ(plain[0].outcome, sim::Outcome::kHeld) << plain[0].detail;
  EXPECT_EQ(plain[1].outcome, sim::Outcome::kUnreachable) << plain[1].detail;
}

TEST(RunTrialsObserver, AnExceptionInTheObserverStopsItAndIsRethrown) {
  const sim::Scene scene = sim::LoadScene(SourcePath("scenes/pinch_test.yaml"));
  const auto world = sim::WorldModel::Compile(scene);
  const std::vector<base::Grasp> grasps(6, TooWide());
  std::vector<size_t> seen;
  sim::TrialObserver observer;
  observer.on_trial_done = [&](size_t index, const sim::TrialResult&) {
    seen.push_back(index);
    if (index == 2) throw std::runtime_error("stdout closed");
  };
  EXPECT_THROW(sim::RunTrials(*world, grasps, ShortParams(scene), 2, observer), std::runtime_error);
  EXPECT_EQ(seen, (std::vector<size_t>{0, 1, 2}));
}

// ---------------------------------------------------------------------------------------------
// progress lines (what StderrSink prints on a terminal)

// a sink that keeps the progress lines
base::Diagnostics::Sink KeepProgress(std::vector<std::string>& lines) {
  return [&lines](base::Diagnostics::Kind kind, const std::string& line) {
    if (kind == base::Diagnostics::Kind::kProgress) lines.push_back(line);
  };
}

TEST(Progress, ScanReportsTheFirstAndLastViewAndTheFusion) {
  std::vector<std::string> lines;
  base::Diagnostics diag(KeepProgress(lines));
  sim::ScanParams p;
  p.sensor.width = 128;
  p.sensor.height = 106;
  p.sensor.fx = p.sensor.fy = 365.5 / 4.0;
  p.resolution_m = 0.005;
  const sim::ScanResult quiet = pipeline::Scan(sim::MakeBox({0.1, 0.1, 0.1}), p);
  const sim::ScanResult r = pipeline::Scan(sim::MakeBox({0.1, 0.1, 0.1}), p, &diag);
  EXPECT_EQ(r.model.size(), quiet.model.size());
  ASSERT_GE(lines.size(), 3u);
  ASSERT_LE(lines.size(), 7u);  // six views at most, and the fusion
  EXPECT_EQ(lines.front().rfind("scan: view 1/6 (A) done: " + std::to_string(r.view_points[0]) + " points", 0), 0u)
      << lines.front();
  EXPECT_EQ(lines[lines.size() - 2].rfind("scan: view 6/6 (F) done: ", 0), 0u) << lines[lines.size() - 2];
  EXPECT_EQ(lines.back().rfind("scan: fusing the six views", 0), 0u) << lines.back();
}

TEST(Progress, SimulateReportsTrialsWithTheTimeLeftAndTheTableRowsInOrder) {
  const sim::Scene scene = sim::LoadScene(SourcePath("scenes/pinch_test.yaml"));
  const auto world = sim::WorldModel::Compile(scene);
  base::GraspSet set;
  set.frame = "O";
  set.grasps = {BoxPinch(), TooWide(), BoxPinch(), TooWide()};
  pipeline::SimulateParams p;
  p.threads = 2;
  std::vector<std::string> lines;
  base::Diagnostics diag(KeepProgress(lines));
  std::vector<size_t> rows;
  const pipeline::SimulateResult r =
      pipeline::Simulate(*world, set, p, "test", &diag, [&](size_t i, const sim::TrialResult&) { rows.push_back(i); });
  EXPECT_EQ(rows, (std::vector<size_t>{0, 1, 2, 3}));
  ASSERT_EQ(r.trials.size(), 4u);
  EXPECT_EQ(r.held, 2);
  // the start, then 4 trials at most (the first and the last always)
  ASSERT_GE(lines.size(), 3u);
  ASSERT_LE(lines.size(), 5u);
  EXPECT_EQ(lines.front(), "simulate: 4 trials on 2 threads");
  EXPECT_EQ(lines[1].rfind("simulate: 1/4 trials done: #", 0), 0u) << lines[1];
  EXPECT_NE(lines[1].find(" elapsed, about "), std::string::npos) << lines[1];
  EXPECT_NE(lines[1].find(" s left"), std::string::npos) << lines[1];
  EXPECT_EQ(lines.back().rfind("simulate: 4/4 trials done: #", 0), 0u) << lines.back();
  EXPECT_EQ(lines.back().find("left"), std::string::npos) << lines.back();
  for (const auto& line : lines) {
    if (line.find("unreachable") != std::string::npos) {
      EXPECT_NE(line.find("in pre_grasp"), std::string::npos) << line;
    }
  }
  // a held trial's line gives the slip of its table row (slip_mm, slip_deg: the larger of the two slips)
  for (const auto& t : r.trials) {
    if (t.outcome != sim::Outcome::kHeld) continue;
    char want[96];
    std::snprintf(want, sizeof want, "#%d held (slip %.2f mm, %.2f deg)", t.index,
                  std::max(t.max_slip_m, t.max_slip_from_close_m) * 1000,
                  std::max(t.max_slip_rad, t.max_slip_from_close_rad) * 180 / M_PI);
    const std::string row = pipeline::TrialTableRow(t, nullptr);
    char mm[32], deg[32];
    std::snprintf(mm, sizeof mm, "%.2f", std::max(t.max_slip_m, t.max_slip_from_close_m) * 1000);
    std::snprintf(deg, sizeof deg, "%.2f", std::max(t.max_slip_rad, t.max_slip_from_close_rad) * 180 / M_PI);
    EXPECT_NE(row.find(std::string(" ") + mm + " "), std::string::npos) << row;
    EXPECT_NE(row.find(std::string(" ") + deg + " "), std::string::npos) << row;
    // where this trial's line was printed (lines are throttled), it says the same
    for (const auto& line : lines) {
      if (line.find("#" + std::to_string(t.index) + " held") != std::string::npos) {
        EXPECT_NE(line.find(want), std::string::npos) << line << " against " << want;
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------
// stale temporaries

TEST(StaleTemporaries, RemovedOnlyForRunOutputsOfAProcessThatIsGone) {
  TempDir tmp;
  const std::string dead = std::to_string(DeadPid()), live = std::to_string(::getpid());
  const std::vector<std::string> stale = {".scene.png.tmp" + dead + "_0.png", ".model.pcd.tmp" + dead + "_12.pcd",
                                          ".trials.json.tmp" + dead + "_3.json"};
  const std::vector<std::string> kept = {".report.json.tmp" + live + "_1.json",  // a live process is writing it
                                         ".notes.txt.tmp" + dead + "_0.txt",     // not a file run writes
                                         ".scene.png.tmp" + dead + "_0.pcd",     // not the extension of its file
                                         ".scene.png.tmpabc_0.png",              // not a pid
                                         ".scene.png.tmp" + dead + ".png",       // no counter
                                         "scene.png",
                                         "model.pcd"};
  for (const auto& f : stale) WriteText(tmp.file(f), "half");
  for (const auto& f : kept) WriteText(tmp.file(f), "keep");
  std::vector<std::string> removed = pipeline::RemoveStaleTemporaries(tmp.path());
  std::sort(removed.begin(), removed.end());
  std::vector<std::string> expected = stale;
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(removed, expected);
  for (const auto& f : stale) EXPECT_FALSE(std::filesystem::exists(tmp.file(f))) << f;
  for (const auto& f : kept) EXPECT_TRUE(std::filesystem::exists(tmp.file(f))) << f;
  EXPECT_TRUE(pipeline::RemoveStaleTemporaries(tmp.path()).empty());
  EXPECT_TRUE(pipeline::RemoveStaleTemporaries(tmp.file("no_such_folder")).empty());
}

// every command that writes a file removes the temporaries of that file that a killed graspsim left
// (here inspect --out and plan --out), with a warning; a live writer's and other files' are kept
TEST(StaleTemporaries, EveryCommandRemovesThoseOfItsOutput) {
  TempDir tmp;
  const std::string dead = std::to_string(DeadPid()), live = std::to_string(::getpid());
  const std::string stale = ".inspect.json.tmp" + dead + "_0.json", kept_live = ".inspect.json.tmp" + live + "_0.json",
                    other = ".other.json.tmp" + dead + "_0.json";
  for (const auto& f : {stale, kept_live, other}) WriteText(tmp.file(f), "half");
  const auto r = graspsim::testing::RunGraspsim("inspect " + graspsim::testing::SourcePath("models/box_6cm.stl") +
                                                " --out " + tmp.file("inspect.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(std::filesystem::exists(tmp.file(stale)));
  EXPECT_TRUE(std::filesystem::exists(tmp.file(kept_live)));
  EXPECT_TRUE(std::filesystem::exists(tmp.file(other)));
  EXPECT_NE(r.err.find("warning: " + tmp.file(stale) + ": removed, a temporary file left by a killed graspsim"),
            std::string::npos)
      << r.err;
  const std::string stale_plan = ".grasps.json.tmp" + dead + "_4.json";
  WriteText(tmp.file(stale_plan), "half");
  const auto p = graspsim::testing::RunGraspsim("plan --cloud " + graspsim::testing::SourcePath("models/box_6cm.stl") +
                                                " --out " + tmp.file("grasps.json"));
  (void)p;  // (whatever plan says of a mesh given as a cloud: the output was checked, and cleaned, first)
  EXPECT_FALSE(std::filesystem::exists(tmp.file(stale_plan))) << p.err;
}

// ---------------------------------------------------------------------------------------------
// the binary: the table grows, and a killed run leaves complete files

// a started graspsim, stdout and stderr into files
struct Child {
  pid_t pid = -1;
  std::string out, err;
};

Child Start(const std::vector<std::string>& args, const TempDir& io) {
  Child c;
  c.out = io.file("stdout");
  c.err = io.file("stderr");
  std::vector<std::string> argv_s = {GRASPSIM_BIN};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  c.pid = ::fork();
  if (c.pid == 0) {
    if (!std::freopen(c.out.c_str(), "w", stdout) || !std::freopen(c.err.c_str(), "w", stderr) ||
        !std::freopen("/dev/null", "r", stdin))
      ::_exit(127);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  return c;
}

bool Exited(pid_t pid, int* status) { return ::waitpid(pid, status, WNOHANG) == pid; }

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  size_t at = 0;
  for (size_t nl; (nl = text.find('\n', at)) != std::string::npos; at = nl + 1)
    lines.push_back(text.substr(at, nl - at));
  return lines;
}

// a trial row of the table: "  <index> <outcome> ..."
bool IsRow(const std::string& line, int index) {
  const std::string head = "  " + std::to_string(index) + " ";
  return line.rfind(head, 0) == 0 && line.size() > 60;
}

// PNG signature, chunks well formed up to an IEND at the very end, and libpng decodes it
::testing::AssertionResult CompletePng(const std::string& path) {
  const std::string b = ReadText(path);
  static const std::string kSignature("\x89PNG\r\n\x1a\n", 8);
  if (b.compare(0, 8, kSignature) != 0) return ::testing::AssertionFailure() << path << ": no PNG signature";
  size_t at = 8;
  std::string type;
  while (at + 12 <= b.size()) {
    const auto* u = reinterpret_cast<const unsigned char*>(b.data() + at);
    const size_t length = (size_t{u[0]} << 24) | (size_t{u[1]} << 16) | (size_t{u[2]} << 8) | u[3];
    type = b.substr(at + 4, 4);
    at += 12 + length;
    if (type == "IEND") break;
  }
  if (type != "IEND" || at != b.size()) return ::testing::AssertionFailure() << path << ": no IEND chunk at the end";
  try {
    const sim::Image img = sim::LoadPng(path);
    if (img.width <= 0 || img.height <= 0) return ::testing::AssertionFailure() << path << ": empty image";
  } catch (const std::exception& e) {
    return ::testing::AssertionFailure() << path << ": " << e.what();
  }
  return ::testing::AssertionSuccess();
}

TEST(KilledRun, LeavesThePicturesAndTheTableSoFarAndOnlyCompleteFiles) {
  TempDir tmp;
  const std::string out = tmp.file("out");
  std::filesystem::create_directory(out);
  // what an earlier run killed in the middle of a write left, and another run's write in progress
  const std::string stale = ".scene.png.tmp" + std::to_string(DeadPid()) + "_4.png";
  const std::string live = ".report.json.tmp" + std::to_string(::getpid()) + "_0.json";
  WriteText(out + "/" + stale, "\x89PNG\r\n\x1a\n half");
  WriteText(out + "/" + live, "{\"half");
  // one thread, ten trials: the trials last seconds, the pictures are small
  const Child c = Start({"run", "--out", out, "--threads", "1", "--width", "160", "--height", "120", "--quiet"}, tmp);
  ASSERT_GT(c.pid, 0);
  const std::vector<std::string> pictures = {"alignment.png", "grasps.png", "scene.png"};
  const auto t0 = std::chrono::steady_clock::now();
  int status = 0;
  bool exited = false, ready = false;
  while (!ready && !(exited = Exited(c.pid, &status)) &&
         std::chrono::steady_clock::now() - t0 < std::chrono::minutes(3)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    ready = true;
    for (const auto& p : pictures) ready &= std::filesystem::exists(out + "/" + p);
    const auto lines = Lines(ReadText(c.out));
    ready &= std::any_of(lines.begin(), lines.end(), [](const std::string& l) { return IsRow(l, 0); });
  }
  if (!exited) {
    ::kill(c.pid, SIGKILL);
    ::waitpid(c.pid, &status, 0);
  }
  ASSERT_TRUE(ready) << "the run " << (exited ? "ended" : "timed out") << " before the pictures and a trial row "
                     << "appeared\n"
                     << ReadText(c.out) << ReadText(c.err);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "the run ended before it was killed";
  const bool trials_done = std::filesystem::exists(out + "/trials.json");
  ASSERT_FALSE(trials_done) << "the trials ended before the kill; nothing left to test";

  // the files: the pictures that do not depend on the trials, nothing the trials make
  std::set<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(out)) files.insert(e.path().filename().string());
  for (const auto& p : pictures) EXPECT_TRUE(files.count(p)) << p;
  for (const std::string f : {"model.pcd", "scene_view.pcd", "view.pcd", "alignment.json", "grasps.json"})
    EXPECT_TRUE(files.count(f)) << f;
  for (const std::string f : {"trials.json", "report.json", "hand_closed.png", "hand_disturbed.png"})
    EXPECT_FALSE(files.count(f)) << f;
  // each complete; no temporary but the live one planted above; the stale one removed
  EXPECT_FALSE(files.count(stale));
  EXPECT_TRUE(files.count(live));
  for (const auto& f : files) {
    const std::string path = out + "/" + f;
    const std::string ext = base::FileExtension(f);
    if (f == live) continue;
    EXPECT_NE(f[0], '.') << "left over: " << f;
    if (ext == "png") {
      EXPECT_TRUE(CompletePng(path));
    } else if (ext == "json") {
      EXPECT_NO_THROW(nlohmann::json::parse(ReadText(path))) << f;
    } else if (ext == "pcd") {
      EXPECT_GT(LoadCloud(path).size(), 0u) << f;
    } else {
      ADD_FAILURE() << "unexpected file " << f;
    }
  }
  const auto grasps = nlohmann::json::parse(ReadText(out + "/grasps.json"));
  EXPECT_EQ(grasps["grasps"].size(), 10u);

  // stdout: the stage lines and the rows of the trials done so far, each line whole, in grasp order
  const std::string text = ReadText(c.out);
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.back(), '\n') << text;
  const auto lines = Lines(text);
  ASSERT_GE(lines.size(), 8u) << text;
  EXPECT_EQ(lines[0].rfind("graspsim run ", 0), 0u) << text;
  const char* stages[] = {"  scan      ", "  view      ", "  align     ", "  plan      "};
  for (int i = 0; i < 4; ++i) EXPECT_EQ(lines[1 + i].rfind(stages[i], 0), 0u) << text;
  EXPECT_EQ(lines[5], "") << text;
  EXPECT_EQ(lines[6].rfind("  #  outcome", 0), 0u) << text;
  for (size_t i = 7; i < lines.size(); ++i) EXPECT_TRUE(IsRow(lines[i], static_cast<int>(i - 7))) << lines[i];
  EXPECT_LT(lines.size() - 7, 10u) << text;
  EXPECT_EQ(text.find("verdict"), std::string::npos) << text;
}

TEST(RunTable, GrowsToTheSameTableForAnyThreadCount) {
  TempDir tmp;
  std::string tables[2];
  for (int k = 0; k < 2; ++k) {
    const auto r = graspsim::testing::RunGraspsim("run --out " + tmp.file("out") + " --top 3 --threads " +
                                                  std::to_string(k + 1) + " --no-snapshots --quiet");
    ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
    tables[k] = r.out;
  }
  EXPECT_EQ(tables[0], tables[1]);
  const auto lines = Lines(tables[0]);
  ASSERT_EQ(lines.size(), 13u) << tables[0];
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(IsRow(lines[7 + i], i)) << lines[7 + i];
  EXPECT_EQ(lines[10].rfind("  simulate  3 trials, ", 0), 0u) << tables[0];
  EXPECT_EQ(lines[11], "");
  EXPECT_EQ(lines[12].rfind("verdict: ", 0), 0u);
  // the rows say what trials.json says
  const auto trials = nlohmann::json::parse(ReadText(tmp.file("out/trials.json")));
  for (int i = 0; i < 3; ++i)
    EXPECT_NE(lines[7 + i].find(" " + trials["trials"][i]["outcome"].get<std::string>() + " "), std::string::npos)
        << lines[7 + i];
}

}  // namespace
}  // namespace graspsim
