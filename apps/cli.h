#pragma once
/// Shared pieces of the command-line interface (docs/design.md §4).
#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>

#include "base/cloud.h"
#include "base/diagnostics.h"
#include "base/error.h"
#include "base/threads.h"
#include "planner/cloud_check.h"

namespace graspsim::app {

/// Exit codes (contract, docs/design.md §4).
enum ExitCode : int { kDone = 0, kInternal = 1, kBadInput = 2, kNegative = 3 };

/// Bounds of the common options (docs/limits.md).
inline constexpr uint64_t kMaxSeed = (uint64_t{1} << 63) - 1;  ///< --seed: 0 .. 2^63-1
using base::kMaxThreads;                                       ///< --threads: 0 .. 1024 (base/threads.h)

/// --seed, --threads, --quiet: on every command.
struct CommonOptions {
  uint64_t seed = 1;
  int threads = 0;  ///< 0: all cores
  bool quiet = false;
};

/// --cache DIR / --no-cache: where convex decompositions and models' alignment features are cached.
struct CacheOption {
  std::string dir;  ///< empty: the default folder
  bool none = false;
  /// The folder to use: "" with --no-cache, else --cache or $XDG_CACHE_HOME/graspsim (~/.cache/graspsim).
  std::string Resolve() const;
};
void AddCacheOption(CLI::App* sub, CacheOption& cache);
/// --verify off|near|all, the convergence gate of `run` and `simulate` (trial.convergence.verify; "" when
/// not given: the scene's).
void AddVerifyOption(CLI::App* sub, std::string& verify);

/// Adds the common options to a subcommand.
void AddCommonOptions(CLI::App* sub, CommonOptions& common);

/// The thread count to use (>= 1): --threads, 0 for all cores; a count above the machine's
/// cores is clamped to them with a note through `diag` (results do not depend on it). Without
/// `diag` the note goes to a Diagnostics on stderr (silent with --quiet).
int ApplyCommonOptions(const CommonOptions& common, base::Diagnostics& diag);
int ApplyCommonOptions(const CommonOptions& common);

/// A CLI11 check of an integer option: a decimal integer in [lo, hi], else one line naming the bound.
CLI::Validator IntegerIn(int64_t lo, uint64_t hi, const std::string& what);

/// --drop-outliers: on the commands that read clouds (docs/limits.md).
void AddDropOutliersOption(CLI::App* sub, bool& drop);

/// Checks a cloud read from `path` against the bounds of planner/cloud_check.h before any search
/// structure is built: an InputError naming `path` and the first far point, or with `drop` the far
/// points removed with a warning "<command>: <path>: dropped N points ...".
void CheckCloudInput(base::PointCloud& cloud, const std::string& path, bool drop, base::Diagnostics& diag,
                     const std::string& command, NonFinitePoints nonfinite = NonFinitePoints::kSkip);

/// The simulate stage's option fields (pipeline/simulate.h, pipeline::field) as the command line
/// spells them ("trial.protocol" is --protocol, "simulate.margin" --margin, ...): base::WithNames
/// around the stage's checks turns an error about a field into one about the option.
const base::NameMap& SimulateFlagNames();
/// The plan stage's fields (plan_field, planner/grasp_search.h) as the command line spells them.
const base::NameMap& PlanFlagNames();

/// Throws InputError(path, "is a directory, not a mesh file") for a folder given as a file
/// (the loaders would say "not found").
void CheckNotDirectory(const std::string& path, const std::string& kind);

/// An output file of a command, before its work: base::CheckWritablePath, then the temporaries of
/// that file that a killed graspsim left beside it (".NAME.tmpPID_N.EXT" of a process that is gone,
/// base::RemoveStaleTemporaries) are removed, with a warning on stderr. A live writer's are kept.
void CheckOutput(const std::string& path);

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
void RegisterBatch(CLI::App& app, int& exit_code);
void RegisterMerge(CLI::App& app, int& exit_code);
void RegisterBench(CLI::App& app, int& exit_code);
void RegisterHand(CLI::App& app, int& exit_code);

}  // namespace graspsim::app
