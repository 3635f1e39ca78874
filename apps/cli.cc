#include "apps/cli.h"

#include <cstdio>
#include <filesystem>
#include <thread>

#include "base/diagnostics.h"
#include "base/error.h"
#include "base/io.h"
#include "base/run_folder.h"
#include "base/threads.h"
#include "pipeline/simulate.h"
#include "planner/grasp_search.h"
#include "sim/decomposition_cache.h"

namespace graspsim::app {

void AddCommonOptions(CLI::App* sub, CommonOptions& c) {
  sub->add_option("--seed", c.seed, "Seed of every random choice (0 .. 2^63-1); recorded in the output")
      ->capture_default_str()
      ->check(IntegerIn(0, kMaxSeed, "a seed"));
  sub->add_option("--threads", c.threads,
                  "Worker threads (0: all cores; at most 1024, more than the cores are clamped to them); results "
                  "do not depend on it")
      ->capture_default_str()
      ->check(IntegerIn(0, kMaxThreads, "a thread count"));
  sub->add_flag("--quiet", c.quiet, "No progress or warnings on stderr");
}

void AddVerifyOption(CLI::App* sub, std::string& verify) {
  sub->add_option("--verify", verify,
                  "Convergence gate (docs/physics.md, \"Near a tolerance and the convergence gate\"): run again at a "
                  "step refine_factor (4) times smaller, with that many times the solver iterations, the trials "
                  "near a tolerance (near) or every trial (all); the refined verdict wins and trials.json says "
                  "whether it changed. Default: the scene's trial.convergence.verify, else off")
      ->check(CLI::IsMember({"off", "near", "all"}));
}

void AddCacheOption(CLI::App* sub, CacheOption& c) {
  auto* dir = sub->add_option("--cache", c.dir,
                              "Folder of the content cache of convex decompositions and models' alignment features "
                              "(default $XDG_CACHE_HOME/graspsim, else ~/.cache/graspsim); entries are keyed by "
                              "content and checked before use");
  sub->add_flag("--no-cache", c.none,
                "Compute every convex decomposition and model feature set; read and write no cache")
      ->excludes(dir);
}

std::string CacheOption::Resolve() const {
  if (none) return "";
  return dir.empty() ? sim::DefaultCacheDir() : dir;
}

CLI::Validator IntegerIn(int64_t lo, uint64_t hi, const std::string& what) {
  const std::string range = std::to_string(lo) + " .. " + std::to_string(hi);
  return CLI::Validator(
      [=](std::string& s) -> std::string {
        // digits only (an optional sign): CLI11 would wrap "-1" into 2^64-1 for an unsigned option
        size_t i = (s.size() > 1 && (s[0] == '-' || s[0] == '+')) ? 1 : 0;
        bool digits = i < s.size();
        for (size_t k = i; k < s.size(); ++k) digits = digits && s[k] >= '0' && s[k] <= '9';
        if (!digits) return "'" + s + "' is not an integer; expected " + what + " in " + range;
        if (s[0] == '-') {
          bool zero = true;
          for (size_t k = 1; k < s.size(); ++k) zero = zero && s[k] == '0';
          if (!zero || lo > 0) return s + " is negative; expected " + what + " in " + range;
          return std::string();
        }
        const std::string d = s.substr(i);
        const std::string h = std::to_string(hi);
        const size_t first = std::min(d.find_first_not_of('0'), d.size());
        const std::string v = d.substr(first).empty() ? "0" : d.substr(first);
        if (v.size() > h.size() || (v.size() == h.size() && v > h))
          return s + " is above the limit of " + h + "; expected " + what + " in " + range;
        if (lo > 0 && v.size() < 19 && std::stoll(v) < lo) return s + " is below " + std::to_string(lo);
        return std::string();
      },
      what + " in " + range, "INT in " + range);
}

int ApplyCommonOptions(const CommonOptions& c, base::Diagnostics& diag) {
  return base::ResolveThreads(c.threads, "--threads", &diag);
}

int ApplyCommonOptions(const CommonOptions& c) {
  base::Diagnostics diag(base::StderrSink(c.quiet));
  return ApplyCommonOptions(c, diag);
}

void AddDropOutliersOption(CLI::App* sub, bool& drop) {
  sub->add_flag("--drop-outliers", drop,
                "Drop points further than 1000 m from the cloud's median point or with a coordinate beyond "
                "1e4 m (with a warning) instead of rejecting the cloud (docs/limits.md)");
}

void CheckCloudInput(base::PointCloud& cloud, const std::string& path, bool drop, base::Diagnostics& diag,
                     const std::string& command, NonFinitePoints nonfinite) {
  if (drop) {
    const size_t dropped = DropFarPoints(cloud);
    if (dropped > 0)
      diag.Warning(command + ": " + path + ": dropped " + std::to_string(dropped) +
                   " far outliers (beyond the cloud bounds of docs/limits.md); indices refer to the rest");
  }
  CheckCloudBounds(cloud, path, nonfinite, "--drop-outliers");
}

void CheckNotDirectory(const std::string& path, const std::string& kind) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw base::InputError(path, "is a directory, not a " + kind);
}

void CheckOutput(const std::string& path) {
  base::CheckWritablePath(path);
  const std::filesystem::path p(path);
  const std::string dir = p.has_parent_path() ? p.parent_path().string() : std::string(".");
  const std::vector<std::string> removed = base::RemoveStaleTemporaries(dir, {p.filename().string()});
  for (const std::string& name : removed)
    std::fprintf(stderr, "warning: %s/%s: removed, a temporary file left by a killed graspsim\n", dir.c_str(),
                 name.c_str());
}

void PrintLine(const std::string& text) {
  std::fwrite(text.data(), 1, text.size(), stdout);
  std::fputc('\n', stdout);
  std::fflush(stdout);
}

const base::NameMap& SimulateFlagNames() {
  namespace f = pipeline::field;
  static const base::NameMap names = {
      {std::string("needs ") + f::kSamples + " N", "needs --robustness N (or trial.robustness.samples in the scene)"},
      {f::kProtocol, "--protocol"},
      {f::kSamples, "--robustness"},
      {f::kPositionSigma, "--robustness-position-sigma-m"},
      {f::kRotationSigma, "--robustness-rotation-sigma-deg"},
      {f::kFrictionRange, "--robustness-friction-range"},
      {f::kMassRange, "--robustness-mass-range"},
      {f::kBestByRobustness, "--best-by-robustness"},
      {f::kMargin, "--margin"},
      {f::kTimelineDt, "--timeline-dt"},
      {f::kVerify, "--verify"}};
  return names;
}

const base::NameMap& PlanFlagNames() {
  namespace f = plan_field;
  static const base::NameMap names = {{"(an alignment in a known scene)", "(align with --scene or --sensor-pose)"},
                                      {"(an alignment in a scene)", "(align --scene)"},
                                      {f::kTop, "--top"},
                                      {f::kFriction, "--friction"},
                                      {f::kMinAngle, "--min-angle"},
                                      {f::kMinWidth, "--min-width"},
                                      {f::kMaxWidth, "--max-width"},
                                      {f::kMaxCurvature, "--max-curvature"},
                                      {f::kFrame, "--frame"}};
  return names;
}

}  // namespace graspsim::app
