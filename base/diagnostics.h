#pragma once
/// Diagnostics: where the non-fatal problems (warnings) and the status lines of
/// long work (progress) of every stage and loader go. One object is passed down
/// by the caller, as Drake's DiagnosticPolicy; the command line makes one that
/// prints on stderr and is silent with --quiet. Bad input is not a diagnostic:
/// it is thrown as InputError (base/error.h).
#include <functional>
#include <mutex>
#include <string>
#include <vector>

namespace graspsim::base {

class Diagnostics {
 public:
  enum class Kind { kWarning, kProgress };
  /// Receives each line as it is reported; calls are serialised, so a sink
  /// need not be thread-safe.
  using Sink = std::function<void(Kind kind, const std::string& line)>;

  /// Collects warnings, prints nothing.
  Diagnostics() = default;
  explicit Diagnostics(Sink sink) : sink_(std::move(sink)) {}
  Diagnostics(const Diagnostics&) = delete;
  Diagnostics& operator=(const Diagnostics&) = delete;

  /// A non-fatal problem, one line "<source>: <problem>"; kept and passed to the sink.
  void Warning(const std::string& message);
  /// A status line of long work, "<stage>: <message>"; passed to the sink only.
  void Progress(const std::string& stage, const std::string& message);
  /// The warnings so far, in the order reported.
  std::vector<std::string> warnings() const;

 private:
  Sink sink_;
  mutable std::mutex mutex_;
  std::vector<std::string> warnings_;
};

/// The command line's sink: warnings as "warning: <line>" on stderr, progress
/// as "stage: message" only when stderr is a terminal; nothing at all when
/// `quiet`.
Diagnostics::Sink StderrSink(bool quiet);

}  // namespace graspsim::base
