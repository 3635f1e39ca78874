#include "base/diagnostics.h"

#include <unistd.h>

#include <cstdio>

namespace graspsim::base {

void Diagnostics::Warning(const std::string& message) {
  std::lock_guard<std::mutex> lock(mutex_);
  warnings_.push_back(message);
  if (sink_) sink_(Kind::kWarning, message);
}

void Diagnostics::Progress(const std::string& stage, const std::string& message) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (sink_) sink_(Kind::kProgress, stage + ": " + message);
}

std::vector<std::string> Diagnostics::warnings() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return warnings_;
}

Diagnostics::Sink StderrSink(bool quiet) {
  if (quiet) return [](Diagnostics::Kind, const std::string&) {};
  const bool terminal = ::isatty(STDERR_FILENO) != 0;
  return [terminal](Diagnostics::Kind kind, const std::string& line) {
    if (kind == Diagnostics::Kind::kWarning) {
      std::fprintf(stderr, "warning: %s\n", line.c_str());
    } else if (terminal) {
      std::fprintf(stderr, "\r\033[K%s\n", line.c_str());
    }
  };
}

}  // namespace graspsim::base
