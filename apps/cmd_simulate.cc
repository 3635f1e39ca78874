// graspsim simulate: Execute grasps in the zero-gravity world.
#include "apps/cli.h"

namespace graspsim::app {

void RegisterSimulate(CLI::App& app, int& exit_code) {
  AddUnavailableCommand(app, "simulate", "Execute grasps in the zero-gravity world", exit_code);
}

}  // namespace graspsim::app
