#pragma once
// Shared helpers for graspsim tests: temporary folders, running the CLI,
// pose comparisons.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace graspsim::testing {

/// A fresh folder under the system temp dir, removed at destruction.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "graspsim_test_XXXXXX").string();
    char* made = ::mkdtemp(tmpl.data());
    if (made == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = made;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::string file(const std::string& name) const { return path_ + "/" + name; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

inline std::string SourcePath(const std::string& rel) { return std::string(GRASPSIM_SOURCE_DIR) + "/" + rel; }

inline void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

inline std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct CommandResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

/// Runs the built graspsim binary with `args` (a shell-quoted string).
inline CommandResult RunGraspsim(const std::string& args) {
  TempDir tmp;
  const std::string out = tmp.file("stdout"), err = tmp.file("stderr");
  const std::string cmd = std::string("'") + GRASPSIM_BIN + "' " + args + " >'" + out + "' 2>'" + err + "' </dev/null";
  const int status = std::system(cmd.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadText(out);
  r.err = ReadText(err);
  return r;
}

inline int CountLines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  if (!s.empty() && s.back() != '\n') ++n;
  return n;
}

/// Pose equality within a translation (m) and rotation (rad) tolerance.
inline ::testing::AssertionResult PoseNear(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double tol_m,
                                           double tol_rad) {
  const double dt = (a.translation() - b.translation()).norm();
  const Eigen::Matrix3d R = a.linear().transpose() * b.linear();
  const double angle = std::acos(std::clamp((R.trace() - 1.0) / 2.0, -1.0, 1.0));
  if (dt <= tol_m && angle <= tol_rad) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "poses differ by " << dt << " m and " << angle << " rad";
}

}  // namespace graspsim::testing
