#include "base/progress.h"

#include <unistd.h>

#include <atomic>
#include <cstdio>

namespace graspsim {

namespace {
std::atomic<bool> g_quiet{false};
}

void SetQuiet(bool quiet) { g_quiet = quiet; }
bool IsQuiet() { return g_quiet; }

void ReportProgress(const std::string& stage, const std::string& message) {
  if (g_quiet || !::isatty(STDERR_FILENO)) return;
  std::fprintf(stderr, "\r\033[K[%s] %s\n", stage.c_str(), message.c_str());
}

void Warn(const std::string& message) {
  if (g_quiet) return;
  std::fprintf(stderr, "warning: %s\n", message.c_str());
}

}  // namespace graspsim
