#include "base/io.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "base/error.h"
#include "base/version.h"

namespace graspsim::base {

namespace {
std::string ParentDir(const std::string& path) {
  const auto slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

const char* FileKind(mode_t m) {
  if (S_ISFIFO(m)) return "a FIFO";
  if (S_ISCHR(m)) return "a character device";
  if (S_ISBLK(m)) return "a block device";
  if (S_ISSOCK(m)) return "a socket";
  return "not a plain file";
}

}  // namespace

namespace {
std::string SizeText(std::uint64_t bytes);
}  // namespace

void CheckReadableFile(const std::string& path, std::uint64_t max_bytes, const std::string& what) {
  struct stat st {};
  if (path.empty()) throw InputError("(empty path)", "no file name given");
  if (::stat(path.c_str(), &st) != 0) throw InputError(path, std::string("cannot open: ") + std::strerror(errno));
  if (S_ISDIR(st.st_mode)) throw InputError(path, "is a directory, not a file");
  // a FIFO or a device would block or never end: refused without opening it
  if (!S_ISREG(st.st_mode)) throw InputError(path, std::string("is not a regular file (") + FileKind(st.st_mode) + ")");
  if (::access(path.c_str(), R_OK) != 0) throw InputError(path, "cannot read: permission denied");
  if (st.st_size == 0) throw InputError(path, "file is empty");
  const auto size = static_cast<std::uint64_t>(st.st_size);
  if (max_bytes > 0 && size > max_bytes) {
    std::string found = SizeText(size);
    if (found == SizeText(max_bytes)) found = std::to_string(size) + " bytes";
    throw InputError(path, found + " is larger than the " + SizeText(max_bytes) + " " + what + " may be");
  }
}

std::string ReadFileToString(const std::string& path) {
  CheckReadableFile(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot open for reading");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string FileExtension(const std::string& path) {
  const auto slash = path.find_last_of('/');
  const auto dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string ext = path.substr(dot + 1);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

namespace {

// "a character device", ... for the refusal of an output path that is not a regular file
const char* OutputNodeKind(mode_t m) {
  if (S_ISLNK(m)) return "a symbolic link";
  if (S_ISCHR(m)) return "a character device";
  if (S_ISBLK(m)) return "a block device";
  if (S_ISFIFO(m)) return "a FIFO";
  if (S_ISSOCK(m)) return "a socket";
  return "not a plain file";
}

// the node at an output path: nothing, a regular file (fine), a directory or anything else (refused);
// lstat, so a symbolic link is seen as one and never followed
void CheckOutputNode(const std::string& path) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) {
    if (errno == ENOENT || errno == ENOTDIR) return;  // nothing there; the folder checks say why
    throw InputError(path, std::string("cannot write: ") + std::strerror(errno));
  }
  if (S_ISREG(st.st_mode)) return;
  if (S_ISDIR(st.st_mode)) throw InputError(path, "is a directory; give an output file name");
  throw InputError(path,
                   std::string("is ") + OutputNodeKind(st.st_mode) + ", not a regular file; refusing to replace it");
}

// write(2) until all of `data` is written; false with errno set on failure
bool WriteAll(int fd, const char* data, std::size_t size) {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    if (n == 0) {  // no progress and no error: treat as a full device rather than loop
      errno = ENOSPC;
      return false;
    }
    data += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}

}  // namespace

void CheckWritablePath(const std::string& path) {
  if (path.empty()) throw InputError("(empty path)", "no output file name given");
  CheckOutputNode(path);
  struct stat st {};
  const std::string dir = ParentDir(path);
  if (::stat(dir.c_str(), &st) != 0) throw InputError(path, "cannot write: folder '" + dir + "' does not exist");
  if (!S_ISDIR(st.st_mode)) throw InputError(path, "cannot write: '" + dir + "' is not a folder");
  if (::access(dir.c_str(), W_OK) != 0)
    throw InputError(path, "cannot write: folder '" + dir + "' is not writable (" + std::strerror(errno) + ")");
}

namespace {

// The temporaries of the atomic writes in progress, for the signal handler: fixed slots (no
// allocation, nothing a handler could find half-built), each owned by the process that wrote it
// (a forked child inherits the table and must not remove its parent's files).
struct TemporarySlot {
  std::atomic<int> state{0};  // 0 free, 1 being filled, 2 holds a path
  pid_t pid = 0;
  char path[4096] = {};
};
TemporarySlot g_temporaries[64];

// Registers `tmp` for the duration of a write; a path too long for a slot, or every slot taken
// (64 concurrent writes), is written all the same, just not removed by a signal.
class TemporaryRegistration {
 public:
  explicit TemporaryRegistration(const std::string& tmp) {
    if (tmp.size() >= sizeof(TemporarySlot::path)) return;
    for (TemporarySlot& s : g_temporaries) {
      int expected = 0;
      if (!s.state.compare_exchange_strong(expected, 1, std::memory_order_acquire)) continue;
      std::memcpy(s.path, tmp.c_str(), tmp.size() + 1);
      s.pid = ::getpid();
      s.state.store(2, std::memory_order_release);
      slot_ = &s;
      return;
    }
  }
  ~TemporaryRegistration() {
    if (slot_ != nullptr) slot_->state.store(0, std::memory_order_release);
  }
  TemporaryRegistration(const TemporaryRegistration&) = delete;
  TemporaryRegistration& operator=(const TemporaryRegistration&) = delete;

 private:
  TemporarySlot* slot_ = nullptr;
};

extern "C" void RemoveTemporariesAndExit(int sig) {
  const pid_t me = ::getpid();
  for (TemporarySlot& s : g_temporaries)
    if (s.state.load(std::memory_order_acquire) == 2 && s.pid == me) ::unlink(s.path);  // async-signal-safe
  // then the signal's own default action: the process ends as it would have without the handler
  ::signal(sig, SIG_DFL);
  ::raise(sig);
}

}  // namespace

void RemoveTemporariesOnSignals() {
  struct sigaction sa {};
  sa.sa_handler = RemoveTemporariesAndExit;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_NODEFER;  // (the raise in the handler ends the process at once)
  for (int sig : {SIGTERM, SIGINT, SIGHUP}) {
    struct sigaction old {};
    // a signal the caller ignores (nohup) stays ignored
    if (::sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) continue;
    ::sigaction(sig, &sa, nullptr);
  }
}

std::string TemporaryPathFor(const std::string& final_path) {
  static std::atomic<unsigned> counter{0};
  const std::string dir = ParentDir(final_path);
  const auto slash = final_path.find_last_of('/');
  const std::string base = slash == std::string::npos ? final_path : final_path.substr(slash + 1);
  // keep the extension last: RemoveStaleTemporaries recognises the files by it
  return dir + "/." + base + ".tmp" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + "." +
         FileExtension(final_path);
}

void WriteFileAtomic(const std::string& path, const std::string& content) {
  CheckWritablePath(path);
  const std::string tmp = TemporaryPathFor(path);
  const TemporaryRegistration registered(tmp);  // removed by SIGTERM, SIGINT or SIGHUP meanwhile
  // O_EXCL: never write through something that is already there (a planted link or FIFO)
  int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC | O_NOFOLLOW, 0666);
  if (fd < 0) throw InputError(path, std::string("cannot write: ") + std::strerror(errno));
  const auto fail = [&](int err) {
    if (fd >= 0) ::close(fd);
    ::unlink(tmp.c_str());
    return InputError(path, std::string("cannot write: ") + std::strerror(err));
  };
  if (!WriteAll(fd, content.data(), content.size())) throw fail(errno);
  if (::fsync(fd) != 0 && errno != EINVAL) throw fail(errno);
  const int closed = ::close(fd);
  fd = -1;
  if (closed != 0 && errno != EINTR) throw fail(errno);
  // what is at `path` now (not what was there when the work began) decides
  try {
    CheckOutputNode(path);
  } catch (const InputError&) {
    ::unlink(tmp.c_str());
    throw;
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) throw fail(errno);
  // the rename itself survives a power cut only once the folder is synced; a folder that cannot
  // be synced (some network file systems) still has the complete file under its name
  const int dir_fd = ::open(ParentDir(path).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd >= 0) {
    ::fsync(dir_fd);
    ::close(dir_fd);
  }
}

nlohmann::json WithVersion(nlohmann::json j) {
  if (j.is_object()) j[kVersionKey] = kVersion;
  return j;
}

void WriteJsonAtomic(const std::string& path, const nlohmann::json& j) {
  WriteFileAtomic(path, (j.is_object() ? WithVersion(j) : j).dump(2) + "\n");
}

namespace {

std::string SizeText(std::uint64_t bytes) {
  char buf[64];
  if (bytes < (1u << 10)) {
    std::snprintf(buf, sizeof buf, "%llu bytes", static_cast<unsigned long long>(bytes));
  } else if (bytes < (1u << 20)) {
    std::snprintf(buf, sizeof buf, "%.1f KiB", bytes / 1024.0);
  } else if (bytes < (1ull << 30)) {
    std::snprintf(buf, sizeof buf, "%.1f MiB", bytes / 1048576.0);
  } else {
    std::snprintf(buf, sizeof buf, "%.1f GiB", bytes / 1073741824.0);
  }
  std::string s = buf;
  // "256.0 MiB" -> "256 MiB"
  const auto dot0 = s.find(".0 ");
  if (dot0 != std::string::npos) s.erase(dot0, 2);
  return s;
}

struct Fd {
  int fd = -1;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

// line and column (1-based) of byte offset `byte` in text
std::string LineColumn(const std::string& text, std::size_t byte) {
  byte = std::min(byte, text.size());
  std::size_t line = 1, col = 1;
  for (std::size_t i = 0; i < byte; ++i) {
    if (text[i] == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(col);
}

// records where the first error is (nlohmann's parse() drops the position of
// out_of_range errors such as a number overflow)
struct ErrorPosition : nlohmann::json_sax<nlohmann::json> {
  std::size_t position = 0;
  std::string token;
  bool null() override { return true; }
  bool boolean(bool) override { return true; }
  bool number_integer(number_integer_t) override { return true; }
  bool number_unsigned(number_unsigned_t) override { return true; }
  bool number_float(number_float_t, const string_t&) override { return true; }
  bool string(string_t&) override { return true; }
  bool binary(binary_t&) override { return true; }
  bool start_object(std::size_t) override { return true; }
  bool key(string_t&) override { return true; }
  bool end_object() override { return true; }
  bool start_array(std::size_t) override { return true; }
  bool end_array() override { return true; }
  bool parse_error(std::size_t pos, const std::string& last_token, const nlohmann::detail::exception&) override {
    position = pos;
    token = last_token;
    return false;
  }
};

constexpr int kMaxJsonDepth = 10000;
struct TooDeep {};

}  // namespace

std::string JsonExceptionText(const std::exception& e) {
  std::string s = e.what();
  if (s.rfind("[json.exception.", 0) == 0) {
    const auto close = s.find("] ");
    if (close != std::string::npos) s.erase(0, close + 2);
  }
  return s;
}

std::string ReadRegularFile(const std::string& path, std::uint64_t max_bytes, const std::string& what) {
  if (path.empty()) throw InputError("(empty path)", "no file name given");
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw InputError(path, std::string("cannot open: ") + std::strerror(errno));
  if (S_ISDIR(st.st_mode)) throw InputError(path, "is a directory, not a file");
  if (!S_ISREG(st.st_mode)) throw InputError(path, std::string("is not a regular file (") + FileKind(st.st_mode) + ")");
  if (st.st_size == 0) throw InputError(path, "file is empty");
  const auto too_big = [&](std::uint64_t size) {
    std::string found = SizeText(size);
    if (found == SizeText(max_bytes)) found = std::to_string(size) + " bytes";  // not "256 MiB is larger than 256 MiB"
    return InputError(path, found + " is larger than the " + SizeText(max_bytes) + " " + what + " may be");
  };
  if (static_cast<std::uint64_t>(st.st_size) > max_bytes) throw too_big(static_cast<std::uint64_t>(st.st_size));
  // O_NONBLOCK: should the path have become a FIFO since the stat, open does not wait for a writer
  Fd f;
  f.fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (f.fd < 0) {
    if (errno == EACCES) throw InputError(path, "cannot read: permission denied");
    throw InputError(path, std::string("cannot open: ") + std::strerror(errno));
  }
  if (::fstat(f.fd, &st) != 0) throw InputError(path, std::string("cannot read: ") + std::strerror(errno));
  if (!S_ISREG(st.st_mode)) throw InputError(path, std::string("is not a regular file (") + FileKind(st.st_mode) + ")");
  std::string out;
  out.reserve(static_cast<std::size_t>(st.st_size));
  char buf[1 << 16];
  for (;;) {
    const ssize_t n = ::read(f.fd, buf, sizeof buf);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw InputError(path, std::string("cannot read: ") + std::strerror(errno));
    }
    if (n == 0) break;
    out.append(buf, static_cast<std::size_t>(n));
    if (out.size() > max_bytes) throw too_big(out.size());
  }
  if (out.empty()) throw InputError(path, "file is empty");
  return out;
}

nlohmann::json ReadJsonFile(const std::string& path) {
  const std::string text = ReadRegularFile(path, kMaxJsonInputBytes, "a JSON input");
  const nlohmann::json::parser_callback_t depth_limit = [](int depth, nlohmann::json::parse_event_t, nlohmann::json&) {
    if (depth > kMaxJsonDepth) throw TooDeep{};
    return true;
  };
  try {
    return nlohmann::json::parse(text, depth_limit);
  } catch (const TooDeep&) {
    throw InputError(path, "not a usable JSON file: nested deeper than " + std::to_string(kMaxJsonDepth) + " levels");
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(path, "not valid JSON at " + LineColumn(text, e.byte == 0 ? 0 : e.byte - 1) + " (byte " +
                               std::to_string(e.byte) + "): " + JsonExceptionText(e));
  } catch (const nlohmann::json::exception& e) {
    // out_of_range.406: a number that overflows a double (1e999); find where
    ErrorPosition where;
    nlohmann::json::sax_parse(text, &where);
    if (e.id == 406) {
      std::string number = where.token;
      if (number.size() > 40) number = number.substr(0, 40) + "...";
      throw InputError(
          path, "number " + number + " at " +
                    LineColumn(text, where.position >= where.token.size() ? where.position - where.token.size() : 0) +
                    " is out of range (not a finite double)");
    }
    throw InputError(path, "not valid JSON at " + LineColumn(text, where.position) + ": " + JsonExceptionText(e));
  }
}

void MakeDirectory(const std::string& dir) {
  struct stat st {};
  if (::stat(dir.c_str(), &st) == 0) {
    if (!S_ISDIR(st.st_mode)) throw InputError(dir, "exists and is not a folder");
    return;
  }
  if (::mkdir(dir.c_str(), 0775) != 0)
    throw InputError(dir, std::string("cannot create the output folder: ") + std::strerror(errno));
}

}  // namespace graspsim::base
