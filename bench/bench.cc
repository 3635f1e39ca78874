// The registry of `graspsim bench` stages: each bench/<stage>.cc adds itself at start-up.
#include "bench/bench.h"

#include <algorithm>
#include <utility>

namespace graspsim::bench {

namespace {
std::vector<BenchStage>& Registry() {
  static std::vector<BenchStage> stages;
  return stages;
}
}  // namespace

bool RegisterBenchStage(const std::string& name, const std::string& summary, BenchFn run) {
  Registry().push_back({name, summary, std::move(run)});
  std::sort(Registry().begin(), Registry().end(),
            [](const BenchStage& a, const BenchStage& b) { return a.name < b.name; });
  return true;
}

const std::vector<BenchStage>& BenchStages() { return Registry(); }

}  // namespace graspsim::bench
