// Faults around outputs, through the binary: a full or read-only file system
// (a small tmpfs mounted by the test; CI runs as root, elsewhere the cases are
// skipped with a message), outputs that are FIFOs, devices or symbolic links,
// and run folders: files of an earlier run, a second run at the same time,
// runs killed at random moments. Every case ends in exit 2 and one line, or
// leaves only complete files of one run.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "base/io.h"
#include "planner/cloud.h"
#include "sim/render.h"
#include "tests/fixture.h"
#include "tests/tmpfs_fixture.h"

namespace graspsim {
namespace {

using graspsim::testing::CountLines;
using graspsim::testing::Entries;
using graspsim::testing::ReadText;
using graspsim::testing::RunGraspsim;
using graspsim::testing::SmallTmpfs;
using graspsim::testing::SourcePath;
using graspsim::testing::TempDir;
using graspsim::testing::WriteText;

std::string Quote(const std::string& s) { return "'" + s + "'"; }

// inputs made once: the 6 cm box's mesh, its model cloud and a partial view of it
class Faults : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    const auto scan = RunGraspsim("scan --mesh " + Quote(Mesh()) + " --out " + Quote(Model()) + " --quiet");
    ASSERT_EQ(scan.exit_code, 0) << scan.err;
    const auto view =
        RunGraspsim("view --mesh " + Quote(Mesh()) + " --pose 0,0,0.7,20,30,0 --out " + Quote(View()) + " --quiet");
    ASSERT_EQ(view.exit_code, 0) << view.err;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static std::string Mesh() { return SourcePath("models/box_6cm.stl"); }
  static std::string Model() { return dir_->file("model.pcd"); }
  static std::string View() { return dir_->file("view.pcd"); }
  static TempDir* dir_;

  // the commands that write `target` (.ply, .pcd, .json or .png), each through a different writer
  static std::vector<std::string> Writers(const std::string& dir) {
    return {
        "scan --mesh " + Quote(Mesh()) + " --out " + Quote(dir + "/model.ply"),
        "scan --mesh " + Quote(Mesh()) + " --out " + Quote(dir + "/model.pcd"),
        "align --model " + Quote(Model()) + " --view " + Quote(View()) + " --out " + Quote(dir_->file("a.json")) +
            " --aligned " + Quote(dir + "/aligned.ply"),
        "inspect " + Quote(Mesh()) + " --out " + Quote(dir + "/inspect.json"),
        "snapshot --mesh " + Quote(Mesh()) + " --width 64 --height 48 --out " + Quote(dir + "/snapshot.png"),
    };
  }
  static std::vector<std::string> Targets(const std::string& dir) {
    return {dir + "/model.ply", dir + "/model.pcd", dir + "/aligned.ply", dir + "/inspect.json", dir + "/snapshot.png"};
  }
};
TempDir* Faults::dir_ = nullptr;

TEST_F(Faults, FullFileSystemIsExitTwoWithOneLineAndNothingLeft) {
  SmallTmpfs fs(64);
  if (!fs.mounted()) GTEST_SKIP() << "cannot mount a tmpfs here (" << fs.why() << "): full-disk cases not run";
  ASSERT_GT(fs.Fill(), 0u);
  const auto writers = Writers(fs.path());
  const auto targets = Targets(fs.path());
  for (size_t i = 0; i < writers.size(); ++i) {
    const auto r = RunGraspsim(writers[i] + " --quiet");
    EXPECT_EQ(r.exit_code, 2) << writers[i] << "\n" << r.err;
    EXPECT_EQ(r.err, "graspsim: " + targets[i] + ": cannot write: No space left on device\n") << writers[i];
    EXPECT_FALSE(std::filesystem::exists(targets[i])) << targets[i];
    EXPECT_EQ(Entries(fs.path()), (std::set<std::string>{"filler"})) << writers[i] << ": a temporary file was left";
  }
  // a run: the folder is made (a directory takes no blocks), its first file cannot be written
  const std::string out = fs.file("run");
  const auto r =
      RunGraspsim("run --model " + Quote(Model()) + " --out " + Quote(out) + " --top 1 --no-snapshots --quiet");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(CountLines(r.err), 1) << r.err;
  EXPECT_EQ(r.err.rfind("graspsim: " + out + "/", 0), 0u) << r.err;
  EXPECT_NE(r.err.find(": cannot write: No space left on device"), std::string::npos) << r.err;
  EXPECT_TRUE(Entries(out).empty());
}

TEST_F(Faults, ReadOnlyFileSystemIsRefusedBeforeAnyWork) {
  SmallTmpfs fs(64);
  if (!fs.mounted()) GTEST_SKIP() << "cannot mount a tmpfs here (" << fs.why() << "): read-only cases not run";
  ASSERT_TRUE(fs.RemountReadOnly()) << std::strerror(errno);
  const auto writers = Writers(fs.path());
  const auto targets = Targets(fs.path());
  for (size_t i = 0; i < writers.size(); ++i) {
    const auto r = RunGraspsim(writers[i] + " --quiet");
    EXPECT_EQ(r.exit_code, 2) << writers[i] << "\n" << r.err;
    EXPECT_EQ(r.err, "graspsim: " + targets[i] + ": cannot write: folder '" + fs.path() +
                         "' is not writable (Read-only file system)\n")
        << writers[i];
  }
  const auto r = RunGraspsim("run --out " + Quote(fs.file("run")) + " --quiet");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(r.err, "graspsim: " + fs.file("run") + ": cannot create the output folder: Read-only file system\n");
  EXPECT_TRUE(Entries(fs.path()).empty());
}

struct Node {
  mode_t type = 0;
  dev_t rdev = 0;
  ino_t ino = 0;
  std::string link;
};
Node NodeAt(const std::string& path) {
  struct stat st {};
  Node n;
  if (::lstat(path.c_str(), &st) != 0) return n;
  n.type = st.st_mode & S_IFMT;
  n.rdev = st.st_rdev;
  n.ino = st.st_ino;
  if (S_ISLNK(st.st_mode)) n.link = std::filesystem::read_symlink(path).string();
  return n;
}
bool Same(const Node& a, const Node& b) {
  return a.type != 0 && a.type == b.type && a.rdev == b.rdev && a.ino == b.ino && a.link == b.link;
}

TEST_F(Faults, OutputsThatAreNotRegularFilesAreRefusedAndKept) {
  TempDir tmp;
  const std::string tail = ", not a regular file; refusing to replace it\n";
  // outputs of every kind onto a FIFO (no reader: a write would hang), a symbolic link and a device
  const std::string target = tmp.file("target.txt");
  WriteText(target, "kept\n");
  std::vector<std::string> writers = Writers(tmp.path());
  std::vector<std::string> targets = Targets(tmp.path());
  std::vector<std::string> kinds;
  for (size_t i = 0; i < targets.size(); ++i) {
    const std::string& p = targets[i];
    if (i % 3 == 0) {
      ASSERT_EQ(::mkfifo(p.c_str(), 0600), 0);
      kinds.push_back("a FIFO");
    } else if (i % 3 == 1) {
      ASSERT_EQ(::symlink(target.c_str(), p.c_str()), 0);
      kinds.push_back("a symbolic link");
    } else if (::mknod(p.c_str(), S_IFCHR | 0666, makedev(1, 3)) == 0) {  // a /dev/null of our own (root)
      kinds.push_back("a character device");
    } else {
      ASSERT_EQ(::symlink("/dev/null", p.c_str()), 0);
      kinds.push_back("a symbolic link");
    }
  }
  // /dev/null itself, and a run folder whose report.json is a link
  writers.push_back("inspect " + Quote(Mesh()) + " --out /dev/null");
  targets.push_back("/dev/null");
  kinds.push_back("a character device");
  const std::string run_dir = tmp.file("run");
  std::filesystem::create_directory(run_dir);
  ASSERT_EQ(::symlink(target.c_str(), (run_dir + "/report.json").c_str()), 0);
  writers.push_back("run --out " + Quote(run_dir));
  targets.push_back(run_dir + "/report.json");
  kinds.push_back("a symbolic link");
  for (size_t i = 0; i < writers.size(); ++i) {
    const Node before = NodeAt(targets[i]);
    const auto r = RunGraspsim(writers[i] + " --quiet");
    EXPECT_EQ(r.exit_code, 2) << writers[i] << "\n" << r.err;
    EXPECT_EQ(r.err, "graspsim: " + targets[i] + ": is " + kinds[i] + tail) << writers[i];
    EXPECT_TRUE(Same(NodeAt(targets[i]), before)) << targets[i] << " changed";
  }
  EXPECT_TRUE(S_ISCHR(NodeAt("/dev/null").type));
  EXPECT_EQ(NodeAt("/dev/null").rdev, makedev(1, 3));
  EXPECT_EQ(ReadText(target), "kept\n");
  EXPECT_EQ(Entries(run_dir), (std::set<std::string>{"report.json"}));
  // no temporary file anywhere
  for (const auto& name : Entries(tmp.path())) EXPECT_NE(name[0], '.') << name;
}

// ---------------------------------------------------------------------------------------------
// run folders

// a started graspsim, stdout and stderr into files
struct Child {
  pid_t pid = -1;
  std::string out, err;
};

Child Start(const std::vector<std::string>& args, const std::string& io_prefix) {
  Child c;
  c.out = io_prefix + ".stdout";
  c.err = io_prefix + ".stderr";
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

// the arguments of a short run: two grasps, small pictures, one thread
std::vector<std::string> ShortRun(const std::string& out, int seed) {
  return {"run",
          "--out",
          out,
          "--top",
          "2",
          "--width",
          "64",
          "--height",
          "48",
          "--threads",
          "1",
          "--seed",
          std::to_string(seed),
          "--quiet"};
}

std::string Joined(const std::vector<std::string>& args) {
  std::string s;
  for (const auto& a : args) s += (s.empty() ? "" : " ") + Quote(a);
  return s;
}

// PNG signature, chunks up to an IEND at the very end, and libpng decodes it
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
    if (img.width != 64 || img.height != 48) return ::testing::AssertionFailure() << path << ": not 64x48";
  } catch (const std::exception& e) {
    return ::testing::AssertionFailure() << path << ": " << e.what();
  }
  return ::testing::AssertionSuccess();
}

// the mtime every file of a finished check gets, so that a file the next run did not write shows
constexpr time_t kMarkedMtime = 1000000000;  // 2001-09-09

void MarkFiles(const std::string& dir) {
  for (const auto& name : Entries(dir)) {
    const timespec times[2] = {{kMarkedMtime, 0}, {kMarkedMtime, 0}};
    ASSERT_EQ(::utimensat(AT_FDCWD, (dir + "/" + name).c_str(), times, AT_SYMLINK_NOFOLLOW), 0) << name;
  }
}

// what a run folder holds: each file of a run checked complete (a PNG to its IEND, a cloud that
// loads, JSON that parses); `marked` counts those from before the last MarkFiles, `fresh` the
// others; `seeds` are the seeds the JSON files record; `temporaries` the files of half-done writes
struct Folder {
  int marked = 0, fresh = 0;
  std::set<int> seeds;
  std::set<std::string> run_ids;
  std::vector<std::string> temporaries, unknown;
};

Folder CheckFolder(const std::string& dir, const std::string& context) {
  static const std::set<std::string> kRunFiles = {
      "model.pcd",          "scene_view.pcd", "view.pcd",      "alignment.json", "grasps.json",
      "trials.json",        "report.json",    "alignment.png", "grasps.png",     "hand_closed.png",
      "hand_disturbed.png", "scene.png",      "report.html"};
  Folder f;
  for (const auto& name : Entries(dir)) {
    const std::string path = dir + "/" + name;
    SCOPED_TRACE(context + ": " + name);
    if (name[0] == '.') {
      f.temporaries.push_back(name);
      continue;
    }
    if (!kRunFiles.count(name)) {
      f.unknown.push_back(name);
      continue;
    }
    struct stat st {};
    EXPECT_EQ(::stat(path.c_str(), &st), 0);
    ++(st.st_mtime == kMarkedMtime ? f.marked : f.fresh);
    const std::string ext = base::FileExtension(name);
    if (ext == "png") {
      EXPECT_TRUE(CompletePng(path));
    } else if (ext == "pcd") {
      EXPECT_GT(LoadCloud(path).size(), 0u);
    } else if (ext == "html") {  // the report page: whole (its closing tag written)
      const std::string text = ReadText(path);
      EXPECT_NE(text.rfind("</html>"), std::string::npos);
    } else {
      nlohmann::json j;
      EXPECT_NO_THROW(j = nlohmann::json::parse(ReadText(path)));
      if (j.contains("seed")) f.seeds.insert(j["seed"].get<int>());
      if (name == "report.json") {
        f.run_ids.insert(j["run_id"].get<std::string>());
        for (const auto& [key, file] : j["outputs"].items())
          EXPECT_TRUE(std::filesystem::exists(dir + "/" + file.get<std::string>())) << key;
      }
    }
  }
  return f;
}

// a temporary file's writer: ".<name>.tmp<pid>_<n>.<ext>"
long TemporaryPid(const std::string& name) {
  const auto at = name.find(".tmp");
  return at == std::string::npos ? -1 : std::atol(name.c_str() + at + 4);
}

TEST(RunFolder, FilesOfAnEarlierRunAreRemovedOthersKept) {
  TempDir tmp;
  const std::string out = tmp.file("out");
  std::filesystem::create_directory(out);
  // what a run with another seed and pictures left
  for (const char* f : {"hand_closed.png", "hand_disturbed.png", "alignment.png", "scene.png", "view.pcd"})
    WriteText(out + "/" + f, "old");
  WriteText(out + "/trials.json", "{\"seed\": 99, \"trials\": []}\n");
  WriteText(out + "/report.json", "{\"seed\": 99, \"run_id\": \"0123456789abcdef\", \"outputs\": {}}\n");
  WriteText(out + "/notes.txt", "mine\n");
  MarkFiles(out);
  const auto r = RunGraspsim("run --out " + Quote(out) + " --top 2 --no-snapshots --threads 1 --seed 7 --quiet");
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 3) << r.err;
  const std::set<std::string> files = Entries(out);
  for (const char* f : {"hand_closed.png", "hand_disturbed.png", "alignment.png", "scene.png"})
    EXPECT_FALSE(files.count(f)) << f << " of the earlier run is still there";
  const Folder folder = CheckFolder(out, "rerun");
  EXPECT_EQ(folder.marked, 0);
  EXPECT_GE(folder.fresh, 6);
  EXPECT_EQ(folder.seeds, (std::set<int>{7}));
  EXPECT_TRUE(folder.temporaries.empty());
  EXPECT_EQ(folder.unknown, (std::vector<std::string>{"notes.txt"}));
  EXPECT_EQ(ReadText(out + "/notes.txt"), "mine\n");
  ASSERT_EQ(folder.run_ids.size(), 1u);
  EXPECT_NE(*folder.run_ids.begin(), "0123456789abcdef");
  EXPECT_EQ(folder.run_ids.begin()->find_first_not_of("0123456789abcdef"), std::string::npos);
  EXPECT_EQ(nlohmann::json::parse(ReadText(out + "/trials.json"))["seed"], 7);
}

TEST(RunFolder, ASecondRunIntoTheFolderIsRefusedWhileTheFirstWrites) {
  TempDir tmp;
  const std::string out = tmp.file("out");
  const Child first = Start(ShortRun(out, 3), tmp.file("first"));
  ASSERT_GT(first.pid, 0);
  // the first run holds the lock from before its first file to its end
  const auto t0 = std::chrono::steady_clock::now();
  int status = 0;
  bool exited = false;
  while (!std::filesystem::exists(out + "/model.pcd") &&
         !(exited = ::waitpid(first.pid, &status, WNOHANG) == first.pid) &&
         std::chrono::steady_clock::now() - t0 < std::chrono::minutes(1))
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ASSERT_FALSE(exited) << ReadText(first.err);
  ASSERT_TRUE(std::filesystem::exists(out + "/model.pcd"));
  const std::set<std::string> before = Entries(out);
  const auto second = RunGraspsim(Joined(ShortRun(out, 4)));
  const bool first_still_running = ::waitpid(first.pid, &status, WNOHANG) == 0;
  EXPECT_EQ(second.exit_code, 2) << second.err;
  EXPECT_EQ(second.err, "graspsim: " + out + ": another graspsim run is writing this folder (pid " +
                            std::to_string(first.pid) + ")\n");
  EXPECT_TRUE(second.out.empty()) << second.out;
  ::kill(first.pid, SIGKILL);
  ::waitpid(first.pid, &status, 0);
  ASSERT_TRUE(first_still_running) << "the first run ended before the second was refused";
  // the refused run removed and wrote nothing
  for (const auto& f : before) EXPECT_TRUE(Entries(out).count(f) || f[0] == '.') << f;
  const Folder folder = CheckFolder(out, "after the refusal");
  EXPECT_EQ(folder.marked, 0);
  EXPECT_TRUE(folder.seeds.empty() || folder.seeds == std::set<int>{3});
  for (const auto& t : folder.temporaries) EXPECT_EQ(TemporaryPid(t), first.pid) << t;
  // (the lock goes with the killed process: RunsKilledAtRandomMoments runs into a folder after kills)
}

TEST(RunFolder, RunsKilledAtRandomMomentsLeaveCompleteFilesOfOneRun) {
  TempDir tmp;
  const std::string out = tmp.file("out");
  std::mt19937 rng(18);
  std::uniform_int_distribution<int> moment_ms(30, 2500);
  std::set<long> killed;
  int folder_seed = -1;  // the run whose files the folder holds
  for (int k = 0; k < 5; ++k) {
    const int seed = 11 + k;
    const int ms = moment_ms(rng);
    const Child c = Start(ShortRun(out, seed), tmp.file("run" + std::to_string(k)));
    ASSERT_GT(c.pid, 0);
    std::this_thread::sleep_for(std::chrono::milliseconds(ms));
    int status = 0;
    ::kill(c.pid, SIGKILL);
    ::waitpid(c.pid, &status, 0);
    if (WIFSIGNALED(status)) killed.insert(c.pid);
    const std::string context = "seed " + std::to_string(seed) + " killed after " + std::to_string(ms) + " ms";
    const Folder f = CheckFolder(out, context);
    // never files of two runs: either the killed run began removing and writing, or it had not yet
    EXPECT_TRUE(f.marked == 0 || f.fresh == 0)
        << context << ": " << f.marked << " files of the run before, " << f.fresh << " of this one";
    if (f.fresh > 0) folder_seed = seed;
    EXPECT_TRUE(f.seeds.empty() || f.seeds == std::set<int>{folder_seed}) << context;
    EXPECT_TRUE(f.unknown.empty()) << context;
    for (const auto& t : f.temporaries) EXPECT_TRUE(killed.count(TemporaryPid(t))) << context << ": " << t;
    MarkFiles(out);
  }
  EXPECT_GE(killed.size(), 4u) << "the runs ended before they were killed";
  // a whole run after them: only its files, no temporary left
  const auto r = RunGraspsim(Joined(ShortRun(out, 21)));
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 3) << r.err;
  const Folder f = CheckFolder(out, "whole run");
  EXPECT_EQ(f.marked, 0);
  EXPECT_EQ(f.seeds, (std::set<int>{21}));
  EXPECT_TRUE(f.temporaries.empty());
  EXPECT_EQ(f.run_ids.size(), 1u);
  for (const char* name : {"model.pcd", "alignment.json", "grasps.json", "trials.json", "scene.png", "report.json"})
    EXPECT_TRUE(std::filesystem::exists(out + "/" + name)) << name;
}

}  // namespace
}  // namespace graspsim
