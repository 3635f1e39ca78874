#pragma once
/// Shared pieces of the command-line interface (docs/design.md §4).
#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>

namespace graspsim::app {

/// Exit codes (contract, docs/design.md §4).
enum ExitCode : int { kDone = 0, kInternal = 1, kBadInput = 2, kNegative = 3 };

/// --seed, --threads, --quiet: on every command.
struct CommonOptions {
  uint64_t seed = 1;
  int threads = 0;  ///< 0: all cores
  bool quiet = false;
};

/// --cache DIR / --no-cache: where convex decompositions are cached.
struct CacheOption {
  std::string dir;  ///< empty: the default folder
  bool none = false;
  /// The folder to use: "" with --no-cache, else --cache or $XDG_CACHE_HOME/graspsim (~/.cache/graspsim).
  std::string Resolve() const;
};
void AddCacheOption(CLI::App* sub, CacheOption& cache);

/// Adds the common options to a subcommand.
void AddCommonOptions(CLI::App* sub, CommonOptions& common);

/// The thread count to use (>= 1). --quiet reaches each command through its
/// Diagnostics (StderrSink(common.quiet)).
int ApplyCommonOptions(const CommonOptions& common);

/// Prints `text` on stdout with a trailing newline.
void PrintLine(const std::string& text);

// Each command registers itself on the root app and stores its exit code.
void RegisterInspect(CLI::App& app, int& exit_code);
void RegisterPrepare(CLI::App& app, int& exit_code);
void RegisterScan(CLI::App& app, int& exit_code);
void RegisterView(CLI::App& app, int& exit_code);
void RegisterExtract(CLI::App& app, int& exit_code);
void RegisterAlign(CLI::App& app, int& exit_code);
void RegisterPlan(CLI::App& app, int& exit_code);
void RegisterSimulate(CLI::App& app, int& exit_code);
void RegisterSnapshot(CLI::App& app, int& exit_code);
void RegisterRun(CLI::App& app, int& exit_code);
void RegisterBench(CLI::App& app, int& exit_code);

}  // namespace graspsim::app
