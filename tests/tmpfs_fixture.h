#pragma once
// A small tmpfs for full-disk and read-only tests (mounting needs root; CI runs as root), and the
// names in a folder.
#include <sys/mount.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <set>
#include <string>

#include "tests/fixture.h"

namespace graspsim::testing {

/// The names of the entries of `dir` (empty when it cannot be read).
inline std::set<std::string> Entries(const std::string& dir) {
  std::set<std::string> names;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) names.insert(e.path().filename().string());
  return names;
}

/// A tmpfs of `kib` KiB mounted on a fresh folder, unmounted at destruction (root only: mounted()
/// is false and why() says why otherwise).
class SmallTmpfs {
 public:
  explicit SmallTmpfs(int kib) : options_("size=" + std::to_string(kib) + "k") {
    if (::mount("tmpfs", dir_.path().c_str(), "tmpfs", 0, options_.c_str()) == 0)
      mounted_ = true;
    else
      why_ = std::strerror(errno);
  }
  ~SmallTmpfs() {
    if (mounted_) ::umount2(dir_.path().c_str(), MNT_DETACH);
  }
  bool mounted() const { return mounted_; }
  const std::string& why() const { return why_; }
  std::string file(const std::string& name) const { return dir_.file(name); }
  const std::string& path() const { return dir_.path(); }
  /// fills every block with one file, "filler"; returns the bytes it holds
  size_t Fill() const {
    FILE* f = std::fopen(file("filler").c_str(), "wb");
    if (f == nullptr) return 0;
    std::setvbuf(f, nullptr, _IONBF, 0);
    const std::string block(4096, 'x');
    size_t total = 0;
    while (std::fwrite(block.data(), 1, block.size(), f) == block.size()) total += block.size();
    std::fclose(f);
    return total;
  }
  bool RemountReadOnly() const {
    return ::mount(nullptr, dir_.path().c_str(), nullptr, MS_REMOUNT | MS_RDONLY, options_.c_str()) == 0;
  }

 private:
  TempDir dir_;
  std::string options_;
  bool mounted_ = false;
  std::string why_;
};

}  // namespace graspsim::testing
