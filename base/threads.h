#pragma once
/// Thread counts, as every front end takes them (the command line's --threads, the Python module's
/// threads=): one rule, one place (docs/limits.md).
#include <string>

namespace graspsim::base {

class Diagnostics;

inline constexpr int kMaxThreads = 1024;  ///< the largest thread count accepted

/// 0: all cores; 1 .. kMaxThreads: that many, but more than the machine's cores are clamped to them,
/// with a warning to `diagnostics` when given (results do not depend on the thread count). Throws
/// InputError(what, "must be from 0 to 1024 (0: all cores), got N") for anything else.
int ResolveThreads(long long requested, const std::string& what, Diagnostics* diagnostics);

/// The machine's cores (std::thread::hardware_concurrency, at least 1).
int MachineCores();

}  // namespace graspsim::base
