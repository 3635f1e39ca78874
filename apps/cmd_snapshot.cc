// graspsim snapshot: Off-screen PNG picture of a scene, mesh or clouds.
#include "apps/cli.h"

namespace graspsim::app {

void RegisterSnapshot(CLI::App& app, int& exit_code) {
  AddUnavailableCommand(app, "snapshot", "Off-screen PNG picture of a scene, mesh or clouds", exit_code);
}

}  // namespace graspsim::app
