// graspsim bench: Stage benchmarks against the paper's baselines, as JSON.
#include "apps/cli.h"

namespace graspsim::app {

void RegisterBench(CLI::App& app, int& exit_code) {
  AddUnavailableCommand(app, "bench", "Stage benchmarks against the paper's baselines, as JSON", exit_code);
}

}  // namespace graspsim::app
