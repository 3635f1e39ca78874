// graspsim align: Locate the model in a partial view (paper §3).
#include "apps/cli.h"

namespace graspsim::app {

void RegisterAlign(CLI::App& app, int& exit_code) {
  AddUnavailableCommand(app, "align", "Locate the model in a partial view (paper §3)", exit_code);
}

}  // namespace graspsim::app
