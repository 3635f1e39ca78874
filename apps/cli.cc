#include "apps/cli.h"

#include <cstdio>
#include <thread>

#include "base/diagnostics.h"
#include "base/error.h"
#include "sim/decomposition_cache.h"

namespace graspsim::app {

void AddCommonOptions(CLI::App* sub, CommonOptions& c) {
  sub->add_option("--seed", c.seed, "Seed of every random choice; recorded in the output")->capture_default_str();
  sub->add_option("--threads", c.threads, "Worker threads (0: all cores); results do not depend on it")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  sub->add_flag("--quiet", c.quiet, "No progress or warnings on stderr");
}

void AddCacheOption(CLI::App* sub, CacheOption& c) {
  auto* dir = sub->add_option("--cache", c.dir,
                              "Folder of the convex-decomposition cache (default $XDG_CACHE_HOME/graspsim, else "
                              "~/.cache/graspsim); entries are keyed by content and checked before use");
  sub->add_flag("--no-cache", c.none, "Compute every convex decomposition; read and write no cache")->excludes(dir);
}

std::string CacheOption::Resolve() const {
  if (none) return "";
  return dir.empty() ? sim::DefaultCacheDir() : dir;
}

int ApplyCommonOptions(const CommonOptions& c) {
  if (c.threads > 0) return c.threads;
  const unsigned hw = std::thread::hardware_concurrency();
  return hw == 0 ? 1 : static_cast<int>(hw);
}

void PrintLine(const std::string& text) {
  std::fwrite(text.data(), 1, text.size(), stdout);
  std::fputc('\n', stdout);
  std::fflush(stdout);
}

}  // namespace graspsim::app
