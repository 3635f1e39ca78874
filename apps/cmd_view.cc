// graspsim view: The work sensor's partial view of a mesh at a pose.
#include "apps/cli.h"

namespace graspsim::app {

void RegisterView(CLI::App& app, int& exit_code) {
  AddUnavailableCommand(app, "view", "The work sensor's partial view of a mesh at a pose", exit_code);
}

}  // namespace graspsim::app
