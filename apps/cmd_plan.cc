// graspsim plan: Grasp-point-pair search on a cloud (paper §4).
#include "apps/cli.h"

namespace graspsim::app {

void RegisterPlan(CLI::App& app, int& exit_code) {
  AddUnavailableCommand(app, "plan", "Grasp-point-pair search on a cloud (paper §4)", exit_code);
}

}  // namespace graspsim::app
