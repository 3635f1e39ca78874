#pragma once
/// Wall-clock time of the work itself (stage seconds, progress lines, benchmarks): the one steady
/// clock of the project. Never part of a result that must repeat: outputs write wall times as null
/// with --no-wall-time.
#include <chrono>

namespace graspsim::base {

using Clock = std::chrono::steady_clock;

/// Seconds of wall time since `t0`.
inline double SecondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

}  // namespace graspsim::base
