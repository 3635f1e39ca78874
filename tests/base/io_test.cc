// JSON inputs give one clear line naming the file: overflowing numbers, syntax
// errors, directories, FIFOs, devices and oversize files. The one writer
// (WriteFileAtomic): whole files or nothing, on a full or read-only file system
// one line with the reason and no temporary left, and outputs that are not
// regular files (FIFOs, devices, sockets, symbolic links) refused, never replaced.
#include "base/io.h"

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <thread>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "base/error.h"
#include "tests/fixture.h"
#include "tests/tmpfs_fixture.h"

namespace graspsim {
namespace {

using graspsim::testing::Entries;
using graspsim::testing::SmallTmpfs;
using graspsim::testing::TempDir;

std::string Refusal(const std::string& path) {
  try {
    base::ReadJsonFile(path);
  } catch (const base::InputError& e) {
    return e.what();
  }
  return "";
}

bool Has(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// a sparse file of `bytes` (no disk blocks written)
void Sparse(const std::string& path, off_t bytes) {
  graspsim::testing::WriteText(path, "solid x\n");
  ASSERT_EQ(::truncate(path.c_str(), bytes), 0);
}

TEST(CheckReadableFile, FilesBeyondTheirCapAreRefusedBeforeReading) {
  graspsim::testing::TempDir tmp;
  const std::string path = tmp.file("big.yaml");
  Sparse(path, (16 << 20) + 1);
  try {
    base::CheckReadableFile(path, base::kMaxSceneInputBytes, "a scene file");
    FAIL() << "a 16 MiB + 1 byte scene was accepted";
  } catch (const base::InputError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": 16777217 bytes is larger than the 16 MiB a scene file may be");
  }
  Sparse(path, 40 << 20);
  try {
    base::CheckReadableFile(path, base::kMaxSceneInputBytes, "a scene file");
    FAIL() << "a 40 MiB scene was accepted";
  } catch (const base::InputError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": 40 MiB is larger than the 16 MiB a scene file may be");
  }
  // at the cap, and with no cap, the file passes
  Sparse(path, 16 << 20);
  EXPECT_NO_THROW(base::CheckReadableFile(path, base::kMaxSceneInputBytes, "a scene file"));
  Sparse(path, 40 << 20);
  EXPECT_NO_THROW(base::CheckReadableFile(path));
}

TEST(ReadJsonFile, NumberThatOverflowsNamesFileAndLine) {
  graspsim::testing::TempDir tmp;
  const std::string path = tmp.file("g.json");
  graspsim::testing::WriteText(path, "{\"grasps\": [\n  {\"width_m\": 1e999}\n]}\n");
  EXPECT_EQ(Refusal(path), path + ": number 1e999 at line 2, column 15 is out of range (not a finite double)");
  graspsim::testing::WriteText(path, "[-1e400]");
  EXPECT_EQ(Refusal(path), path + ": number -1e400 at line 1, column 2 is out of range (not a finite double)");
}

TEST(ReadJsonFile, SyntaxErrorsAndNonFiniteLiteralsNameFileAndLine) {
  graspsim::testing::TempDir tmp;
  const std::string path = tmp.file("bad.json");
  graspsim::testing::WriteText(path, "{\"a\": [1, 2,");
  std::string e = Refusal(path);
  EXPECT_TRUE(Has(e, path + ": not valid JSON at line 1")) << e;
  EXPECT_FALSE(Has(e, "[json.exception")) << e;
  for (const char* text : {"{\"a\": NaN}", "{\"a\": Infinity}", "{\"a\": -inf}"}) {
    graspsim::testing::WriteText(path, text);
    e = Refusal(path);
    EXPECT_TRUE(Has(e, path + ": not valid JSON at line 1, column ")) << e;
  }
  graspsim::testing::WriteText(path, "{}\n{}");
  EXPECT_TRUE(Has(Refusal(path), path + ": not valid JSON at line 2")) << Refusal(path);
  graspsim::testing::WriteText(path, std::string(20000, '[') + std::string(20000, ']'));
  EXPECT_EQ(Refusal(path), path + ": not a usable JSON file: nested deeper than 10000 levels");
  graspsim::testing::WriteText(path, "{\"k\": [1.5, 2]}");
  EXPECT_EQ(base::ReadJsonFile(path)["k"][0].get<double>(), 1.5);
}

TEST(ReadJsonFile, DirectoryFifoAndDeviceAreRefusedWithoutBlocking) {
  graspsim::testing::TempDir tmp;
  EXPECT_EQ(Refusal(tmp.path()), tmp.path() + ": is a directory, not a file");
  const std::string fifo = tmp.file("grasps.json");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  // no writer ever opens the FIFO: a blocking open or read would hang here
  EXPECT_EQ(Refusal(fifo), fifo + ": is not a regular file (a FIFO)");
  EXPECT_EQ(Refusal("/dev/urandom"), "/dev/urandom: is not a regular file (a character device)");
  EXPECT_EQ(Refusal(tmp.file("missing.json")), tmp.file("missing.json") + ": cannot open: No such file or directory");
  graspsim::testing::WriteText(tmp.file("empty.json"), "");
  EXPECT_EQ(Refusal(tmp.file("empty.json")), tmp.file("empty.json") + ": file is empty");
}

TEST(ReadJsonFile, OversizeFileIsRefusedBeforeReading) {
  graspsim::testing::TempDir tmp;
  const std::string path = tmp.file("huge.json");
  graspsim::testing::WriteText(path, "{}");
  // sparse: no 2.2 GB are written or read
  ASSERT_EQ(::truncate(path.c_str(), 2362232013ll), 0);
  EXPECT_EQ(Refusal(path), path + ": 2.2 GiB is larger than the 256 MiB a JSON input may be");
  ASSERT_EQ(::truncate(path.c_str(), static_cast<off_t>(base::kMaxJsonInputBytes) + 1), 0);
  EXPECT_EQ(Refusal(path), path + ": 268435457 bytes is larger than the 256 MiB a JSON input may be");
}

TEST(ReadRegularFile, CapAndWhatAreTheCallers) {
  graspsim::testing::TempDir tmp;
  const std::string path = tmp.file("x.yaml");
  graspsim::testing::WriteText(path, std::string(3000, 'a'));
  EXPECT_EQ(base::ReadRegularFile(path, 3000).size(), 3000u);
  try {
    base::ReadRegularFile(path, 2048, "a scene");
    FAIL();
  } catch (const base::InputError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": 2.9 KiB is larger than the 2 KiB a scene may be");
  }
}

TEST(JsonExceptionText, DropsTheLibraryPrefix) {
  try {
    nlohmann::json j = 3;
    (void)j.at("x");
    FAIL();
  } catch (const nlohmann::json::exception& e) {
    EXPECT_EQ(base::JsonExceptionText(e).find("[json"), std::string::npos) << base::JsonExceptionText(e);
  }
}

// ---------------------------------------------------------------------------------------------
// the one writer

std::string WriteRefusal(const std::string& path, const std::string& content = "{}\n") {
  try {
    base::WriteFileAtomic(path, content);
  } catch (const base::InputError& e) {
    return e.what();
  }
  return "";
}

TEST(WriteFileAtomic, WritesEveryByteAndLeavesNoTemporary) {
  graspsim::testing::TempDir tmp;
  const std::string path = tmp.file("big.pcd");
  std::string content(5u << 20, '\0');
  for (size_t i = 0; i < content.size(); ++i) content[i] = static_cast<char>((i * 2654435761u) >> 24);
  base::WriteFileAtomic(path, content);
  EXPECT_EQ(graspsim::testing::ReadText(path), content);
  base::WriteFileAtomic(path, "second");
  EXPECT_EQ(graspsim::testing::ReadText(path), "second");
  base::WriteFileAtomic(tmp.file("empty.json"), "");
  EXPECT_EQ(std::filesystem::file_size(tmp.file("empty.json")), 0u);
  EXPECT_EQ(Entries(tmp.path()), (std::set<std::string>{"big.pcd", "empty.json"}));
}

// SIGTERM, SIGINT or SIGHUP in the middle of a write: the handlers of the command line remove the
// temporary, and the process still ends by the signal. A child writes 64 MiB (long enough to be
// caught in the act: the parent signals as soon as the temporary appears); without the handlers
// the same kill leaves the temporary (the control, which shows the test can fail).
TEST(WriteFileAtomic, ASignalDuringTheWriteLeavesNoTemporary) {
  for (int sig : {SIGTERM, SIGINT, SIGHUP}) {
    for (bool handlers : {true, false}) {
      graspsim::testing::TempDir tmp;
      const std::string path = tmp.file("cloud.pcd");
      const pid_t child = ::fork();
      ASSERT_GE(child, 0);
      if (child == 0) {
        if (handlers) base::RemoveTemporariesOnSignals();
        try {
          base::WriteFileAtomic(path, std::string(64u << 20, 'x'));
        } catch (...) {
          ::_exit(3);
        }
        ::_exit(0);
      }
      // the temporary appears; then the signal
      bool seen = false;
      const auto t0 = std::chrono::steady_clock::now();
      while (!seen && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(20)) {
        seen = !Entries(tmp.path()).empty() && !std::filesystem::exists(path);
        if (!seen) std::this_thread::sleep_for(std::chrono::microseconds(200));
      }
      ASSERT_TRUE(seen) << "no temporary seen";
      ::kill(child, sig);
      int status = 0;
      ASSERT_EQ(::waitpid(child, &status, 0), child);
      if (!WIFSIGNALED(status)) {  // the write finished first: nothing to judge (rare)
        ADD_FAILURE() << "the write ended before signal " << sig << " (status " << status << ")";
        continue;
      }
      EXPECT_EQ(WTERMSIG(status), sig) << "the process ends by the signal, handlers or not";
      const std::set<std::string> left = Entries(tmp.path());
      if (handlers)
        EXPECT_TRUE(left.empty()) << "signal " << sig << " left " << *left.begin();
      else
        EXPECT_EQ(left.size(), 1u) << "signal " << sig << ": the control leaves its temporary";
    }
  }
}

TEST(WriteFileAtomic, FullFileSystemIsOneLineWithTheReasonAndLeavesNothing) {
  SmallTmpfs fs(64);
  if (!fs.mounted()) GTEST_SKIP() << "cannot mount a tmpfs here (" << fs.why() << "): full-disk case not run";
  // a file larger than the whole file system: the write fails part-way
  const std::string path = fs.file("out.pcd");
  EXPECT_EQ(WriteRefusal(path, std::string(200000, 'p')), path + ": cannot write: No space left on device");
  EXPECT_TRUE(Entries(fs.path()).empty());
  // an old file under the name stays as it was
  base::WriteFileAtomic(fs.file("old.json"), "{\"old\": 1}\n");
  ASSERT_GT(fs.Fill(), 0u);
  EXPECT_EQ(WriteRefusal(fs.file("old.json"), "{\"new\": 2}\n"),
            fs.file("old.json") + ": cannot write: No space left on device");
  EXPECT_EQ(graspsim::testing::ReadText(fs.file("old.json")), "{\"old\": 1}\n");
  EXPECT_EQ(Entries(fs.path()), (std::set<std::string>{"filler", "old.json"}));
}

TEST(WriteFileAtomic, ReadOnlyFileSystemIsRefusedBeforeWriting) {
  SmallTmpfs fs(64);
  if (!fs.mounted()) GTEST_SKIP() << "cannot mount a tmpfs here (" << fs.why() << "): read-only case not run";
  base::WriteFileAtomic(fs.file("kept.json"), "{}\n");
  ASSERT_TRUE(fs.RemountReadOnly()) << std::strerror(errno);
  const std::string path = fs.file("out.json");
  const std::string expected =
      path + ": cannot write: folder '" + fs.path() + "' is not writable (Read-only file system)";
  EXPECT_EQ(WriteRefusal(path), expected);
  try {
    base::CheckWritablePath(path);
    ADD_FAILURE() << "not refused";
  } catch (const base::InputError& e) {
    EXPECT_EQ(std::string(e.what()), expected);
  }
  EXPECT_EQ(Entries(fs.path()), (std::set<std::string>{"kept.json"}));
}

// the node at `path` and what it refers to, to check that a refused write left it as it was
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
  return a.type == b.type && a.rdev == b.rdev && a.ino == b.ino && a.link == b.link;
}

TEST(WriteFileAtomic, RefusesAnythingButARegularFileAndLeavesItAsItWas) {
  graspsim::testing::TempDir tmp;
  const std::string tail = ", not a regular file; refusing to replace it";
  // a FIFO: no reader ever opens it, so a write into it would hang here
  const std::string fifo = tmp.file("grasps.json");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  // a symbolic link to a file elsewhere: neither the link nor its target change
  const std::string target = tmp.file("target.json"), link = tmp.file("report.json");
  graspsim::testing::WriteText(target, "target\n");
  ASSERT_EQ(::symlink(target.c_str(), link.c_str()), 0);
  const std::string dangling = tmp.file("dangling.png");
  ASSERT_EQ(::symlink(tmp.file("nowhere.png").c_str(), dangling.c_str()), 0);
  // a socket
  const std::string sock = tmp.file("view.pcd");
  const int sfd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  ASSERT_GE(sfd, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  ASSERT_LT(sock.size(), sizeof addr.sun_path);
  std::strncpy(addr.sun_path, sock.c_str(), sizeof addr.sun_path - 1);
  ASSERT_EQ(::bind(sfd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr), 0);
  std::vector<std::pair<std::string, std::string>> cases = {
      {fifo, "a FIFO"}, {link, "a symbolic link"}, {dangling, "a symbolic link"}, {sock, "a socket"}};
  // a character device: a /dev/null of our own where mknod is allowed (root), else /dev/null itself
  const std::string device = tmp.file("model.ply");
  if (::mknod(device.c_str(), S_IFCHR | 0666, makedev(1, 3)) == 0) cases.push_back({device, "a character device"});
  cases.push_back({"/dev/null", "a character device"});
  for (const auto& [path, kind] : cases) {
    const Node before = NodeAt(path);
    EXPECT_EQ(WriteRefusal(path, "data"), path + ": is " + kind + tail);
    try {
      base::CheckWritablePath(path);
      ADD_FAILURE() << path << " not refused";
    } catch (const base::InputError& e) {
      EXPECT_EQ(std::string(e.what()), path + ": is " + kind + tail);
    }
    EXPECT_TRUE(Same(NodeAt(path), before)) << path << " changed";
  }
  ::close(sfd);
  EXPECT_TRUE(S_ISCHR(NodeAt("/dev/null").type));
  EXPECT_EQ(NodeAt("/dev/null").rdev, makedev(1, 3));
  EXPECT_EQ(graspsim::testing::ReadText(target), "target\n");
  EXPECT_FALSE(std::filesystem::exists(tmp.file("nowhere.png")));
  // nothing else appeared: no temporary file
  std::set<std::string> expected = {"grasps.json", "target.json", "report.json", "dangling.png", "view.pcd"};
  if (std::filesystem::exists(device)) expected.insert("model.ply");
  EXPECT_EQ(Entries(tmp.path()), expected);
}

TEST(CheckWritablePath, NamesWhatIsWrong) {
  graspsim::testing::TempDir tmp;
  const auto refusal = [](const std::string& path) {
    try {
      base::CheckWritablePath(path);
    } catch (const base::InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(refusal(tmp.path()), tmp.path() + ": is a directory; give an output file name");
  EXPECT_EQ(refusal(tmp.file("missing/out.json")),
            tmp.file("missing/out.json") + ": cannot write: folder '" + tmp.file("missing") + "' does not exist");
  graspsim::testing::WriteText(tmp.file("plain"), "x");
  EXPECT_EQ(refusal(tmp.file("plain/out.json")),
            tmp.file("plain/out.json") + ": cannot write: '" + tmp.file("plain") + "' is not a folder");
  EXPECT_EQ(refusal(""), "(empty path): no output file name given");
  EXPECT_EQ(refusal(tmp.file("plain")), "");  // an existing regular file is replaced
  EXPECT_EQ(refusal(tmp.file("new.json")), "");
}

TEST(AtomicWrite, ReplacesWholeFileAndLeavesNoTemporary) {
  TempDir tmp;
  const std::string path = tmp.file("out.json");
  base::WriteFileAtomic(path, "first");
  base::WriteFileAtomic(path, "second");
  EXPECT_EQ(graspsim::testing::ReadText(path), "second");
  int entries = 0;
  for (const auto& e : std::filesystem::directory_iterator(tmp.path())) {
    (void)e;
    ++entries;
  }
  EXPECT_EQ(entries, 1);
}

TEST(AtomicWrite, FailureKeepsTheOldFile) {
  TempDir tmp;
  EXPECT_THROW(base::WriteFileAtomic(tmp.file("missing/out.json"), "x"), base::InputError);
  EXPECT_THROW(base::WriteFileAtomic(tmp.path(), "x"), base::InputError);
  EXPECT_THROW(base::WriteFileAtomic("", "x"), base::InputError);
}

TEST(ReadJson, NamesTheFileOnParseError) {
  TempDir tmp;
  graspsim::testing::WriteText(tmp.file("bad.json"), "{\"a\": [1, 2,");
  try {
    base::ReadJsonFile(tmp.file("bad.json"));
    FAIL();
  } catch (const base::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.json: not valid JSON"), std::string::npos) << e.what();
  }
  base::WriteJsonAtomic(tmp.file("ok.json"), nlohmann::json{{"k", 1.5}});
  EXPECT_EQ(base::ReadJsonFile(tmp.file("ok.json"))["k"].get<double>(), 1.5);
}

TEST(FileExtension, LowerCaseAndDirectoryDots) {
  EXPECT_EQ(base::FileExtension("a/b.PCD"), "pcd");
  EXPECT_EQ(base::FileExtension("a.dir/file"), "");
  EXPECT_EQ(base::FileExtension("x.tar.gz"), "gz");
}

}  // namespace
}  // namespace graspsim
