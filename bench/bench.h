#pragma once
/// `graspsim bench STAGE`: each stage's benchmark lives in bench/<stage>.cc
/// and registers itself here at start-up. A stage returns one JSON document
/// with its figures, each compared against the paper's baseline measured in
/// the same run (ratios, not absolute claims).
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "base/diagnostics.h"

namespace graspsim::bench {

struct BenchContext {
  uint64_t seed = 1;
  int threads = 1;
  bool quick = false;                        ///< smaller sizes, for CI smoke runs
  base::Diagnostics* diagnostics = nullptr;  ///< progress and warnings (the command's; never null in a run)
};

using BenchFn = std::function<nlohmann::json(const BenchContext&)>;

struct BenchStage {
  std::string name;
  std::string summary;
  BenchFn run;
};

/// Called from a static initialiser in each bench/<stage>.cc.
bool RegisterBenchStage(const std::string& name, const std::string& summary, BenchFn run);
const std::vector<BenchStage>& BenchStages();

}  // namespace graspsim::bench
