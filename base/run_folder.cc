#include "base/run_folder.h"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <sstream>

#include "base/diagnostics.h"
#include "base/error.h"
#include "base/hash.h"
#include "base/io.h"
#include "base/seed.h"

namespace graspsim::base {

namespace {

// "<digits>" as a pid, or -1
long ParsePid(const std::string& digits) {
  if (digits.empty() || digits.size() > 9) return -1;
  for (char c : digits)
    if (c < '0' || c > '9') return -1;
  return std::stol(digits);
}

bool ProcessExists(long pid) {
  if (pid <= 0) return true;  // not a pid we can judge: keep the file
  if (pid == static_cast<long>(::getpid())) return true;
  return ::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH;  // EPERM: someone else's, alive
}

// the file a temporary ".<file>.tmp<pid>_<n>.<ext of file>" (TemporaryPathFor)
// stands for, when `name` is one and its process no longer exists; "" otherwise
std::string StaleTemporaryOf(const std::string& name) {
  const auto at = name.rfind(".tmp");
  if (name.size() < 2 || name[0] != '.' || at == std::string::npos || at < 2) return "";
  const std::string file = name.substr(1, at - 1);
  const std::string tail = "." + FileExtension(file), rest = name.substr(at + 4);
  if (rest.size() <= tail.size() || rest.compare(rest.size() - tail.size(), tail.size(), tail) != 0) return "";
  const std::string middle = rest.substr(0, rest.size() - tail.size());
  const auto underscore = middle.find('_');
  if (underscore == std::string::npos || ParsePid(middle.substr(underscore + 1)) < 0) return "";
  const long pid = ParsePid(middle.substr(0, underscore));
  if (pid < 0 || ProcessExists(pid)) return "";
  return file;
}

std::vector<std::string> RemoveStaleTemporariesIf(const std::string& dir,
                                                  const std::function<bool(const std::string&)>& of_file) {
  std::vector<std::string> removed;
  DIR* d = ::opendir(dir.c_str());
  if (d == nullptr) return removed;
  std::vector<std::string> names;
  while (const dirent* e = ::readdir(d)) names.emplace_back(e->d_name);
  ::closedir(d);
  std::sort(names.begin(), names.end());
  for (const std::string& name : names) {
    const std::string file = StaleTemporaryOf(name);
    if (file.empty() || !of_file(file)) continue;
    if (std::remove((dir + "/" + name).c_str()) == 0) removed.push_back(name);
  }
  return removed;
}

}  // namespace

std::vector<std::string> RemoveStaleTemporaries(const std::string& dir, const std::vector<std::string>& files) {
  return RemoveStaleTemporariesIf(
      dir, [&](const std::string& f) { return std::find(files.begin(), files.end(), f) != files.end(); });
}

std::vector<std::string> RemoveAllStaleTemporaries(const std::string& dir) {
  return RemoveStaleTemporariesIf(dir, [](const std::string&) { return true; });
}

std::vector<std::string> RemoveFilesOf(const std::string& dir, const std::vector<std::string>& names,
                                       const std::string& why) {
  std::vector<std::string> removed;
  for (const std::string& name : names) {
    const std::string path = dir + "/" + name;
    struct stat st {};
    if (::lstat(path.c_str(), &st) != 0) continue;
    if (!S_ISREG(st.st_mode)) CheckWritablePath(path);  // the refusal of a node that is not a file
    if (::unlink(path.c_str()) != 0) throw InputError(path, why + ": " + std::strerror(errno));
    removed.push_back(name);
  }
  return removed;
}

namespace {

// the pid holding a flock on the file `fd` refers to, from /proc/locks ("1: FLOCK  ADVISORY  WRITE
// <pid> <major>:<minor>:<inode> 0 EOF", device numbers in hex), or -1
long FlockHolder(int fd) {
  struct stat st {};
  if (::fstat(fd, &st) != 0) return -1;
  std::ifstream locks("/proc/locks");
  std::string line;
  while (std::getline(locks, line)) {
    std::istringstream ls(line);
    std::string id, kind, mode, access, pid, where;
    if (!(ls >> id >> kind)) continue;
    if (kind == "->") ls >> kind;  // a waiter's line
    if (!(ls >> mode >> access >> pid >> where) || kind != "FLOCK") continue;
    unsigned major_n = 0, minor_n = 0;
    unsigned long long inode = 0;
    if (std::sscanf(where.c_str(), "%x:%x:%llu", &major_n, &minor_n, &inode) != 3) continue;
    if (inode == static_cast<unsigned long long>(st.st_ino) && major_n == major(st.st_dev) &&
        minor_n == minor(st.st_dev))
      return ParsePid(pid);
  }
  return -1;
}

}  // namespace

RunFolderLock::RunFolderLock(const std::string& dir, Diagnostics* diagnostics) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) throw InputError(dir, std::string("cannot open the output folder: ") + std::strerror(errno));
  if (::flock(fd, LOCK_EX | LOCK_NB) == 0) {
    fd_ = fd;
    return;
  }
  const int err = errno;
  if (err == EWOULDBLOCK) {
    const long pid = FlockHolder(fd);
    ::close(fd);
    throw InputError(dir, "another graspsim run is writing this folder" +
                              (pid > 0 ? " (pid " + std::to_string(pid) + ")" : std::string()));
  }
  ::close(fd);
  if (diagnostics != nullptr)
    diagnostics->Warning(dir + ": cannot lock the folder (" + std::strerror(err) +
                         "); a second run into it at the same time would not be refused");
}

RunFolderLock::~RunFolderLock() {
  if (fd_ >= 0) ::close(fd_);  // closing the only descriptor releases the flock
}

std::string MakeRunId(const std::string& key, uint64_t seed, bool deterministic) {
  const uint64_t h = Fnv1a64(key.data(), key.size());
  uint64_t id = SplitMix64(h ^ SplitMix64(seed));
  if (!deterministic) {
    const auto now = std::chrono::system_clock::now().time_since_epoch();
    id = SplitMix64(id ^ static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(now).count()));
    id = SplitMix64(id ^ static_cast<uint64_t>(::getpid()));
  }
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(id));
  return hex;
}

}  // namespace graspsim::base
