// graspsim run: The whole pipeline on a scene (default: the bundled space station).
#include "apps/cli.h"

namespace graspsim::app {

void RegisterRun(CLI::App& app, int& exit_code) {
  AddUnavailableCommand(app, "run", "The whole pipeline on a scene (default: the bundled space station)", exit_code);
}

}  // namespace graspsim::app
