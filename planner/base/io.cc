#include "base/io.h"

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

namespace graspsim {

namespace {
std::string ParentDir(const std::string& path) {
  const auto slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}
}  // namespace

void CheckReadableFile(const std::string& path) {
  struct stat st {};
  if (path.empty()) throw InputError("(empty path)", "no file name given");
  if (::stat(path.c_str(), &st) != 0) throw InputError(path, std::string("cannot open: ") + std::strerror(errno));
  if (S_ISDIR(st.st_mode)) throw InputError(path, "is a directory, not a file");
  if (::access(path.c_str(), R_OK) != 0) throw InputError(path, "cannot read: permission denied");
  if (S_ISREG(st.st_mode) && st.st_size == 0) throw InputError(path, "file is empty");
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

void CheckWritablePath(const std::string& path) {
  if (path.empty()) throw InputError("(empty path)", "no output file name given");
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode))
    throw InputError(path, "is a directory; give an output file name");
  const std::string dir = ParentDir(path);
  if (::stat(dir.c_str(), &st) != 0) throw InputError(path, "cannot write: folder '" + dir + "' does not exist");
  if (!S_ISDIR(st.st_mode)) throw InputError(path, "cannot write: '" + dir + "' is not a folder");
  if (::access(dir.c_str(), W_OK) != 0) throw InputError(path, "cannot write: folder '" + dir + "' is not writable");
}

std::string TemporaryPathFor(const std::string& final_path) {
  static std::atomic<unsigned> counter{0};
  const std::string dir = ParentDir(final_path);
  const auto slash = final_path.find_last_of('/');
  const std::string base = slash == std::string::npos ? final_path : final_path.substr(slash + 1);
  // keep the extension last: PCL picks a writer by it
  return dir + "/." + base + ".tmp" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + "." +
         FileExtension(final_path);
}

void CommitTemporary(const std::string& tmp, const std::string& final_path) {
  if (std::rename(tmp.c_str(), final_path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp.c_str());
    throw InputError(final_path, "cannot write: " + why);
  }
}

void WriteFileAtomic(const std::string& path, const std::string& content) {
  CheckWritablePath(path);
  const std::string tmp = TemporaryPathFor(path);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError(path, std::string("cannot write: ") + std::strerror(errno));
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
    out.flush();
    if (!out) {
      out.close();
      std::remove(tmp.c_str());
      throw InputError(path, "cannot write: write failed (disk full?)");
    }
  }
  CommitTemporary(tmp, path);
}

void WriteJsonAtomic(const std::string& path, const nlohmann::json& j) { WriteFileAtomic(path, j.dump(2) + "\n"); }

nlohmann::json ReadJsonFile(const std::string& path) {
  const std::string text = ReadFileToString(path);
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(path, "not valid JSON (at byte " + std::to_string(e.byte) + ")");
  }
}

}  // namespace graspsim
