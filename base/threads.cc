#include "base/threads.h"

#include <thread>

#include "base/diagnostics.h"
#include "base/error.h"

namespace graspsim::base {

int MachineCores() {
  const unsigned hw = std::thread::hardware_concurrency();
  return hw == 0 ? 1 : static_cast<int>(hw);
}

int ResolveThreads(long long requested, const std::string& what, Diagnostics* diagnostics) {
  if (requested < 0 || requested > kMaxThreads)
    throw InputError(
        what, "must be from 0 to " + std::to_string(kMaxThreads) + " (0: all cores), got " + std::to_string(requested));
  const int cores = MachineCores();
  if (requested == 0) return cores;
  if (requested > cores) {
    if (diagnostics)
      diagnostics->Warning(what + " " + std::to_string(requested) + " is more than this machine's " +
                           std::to_string(cores) + " cores; using " + std::to_string(cores) +
                           " (results do not depend on the thread count)");
    return cores;
  }
  return static_cast<int>(requested);
}

}  // namespace graspsim::base
