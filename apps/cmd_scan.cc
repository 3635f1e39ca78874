// graspsim scan: Six-sensor rig scan of a mesh fused into one model cloud (paper §2).
#include "apps/cli.h"

namespace graspsim::app {

void RegisterScan(CLI::App& app, int& exit_code) {
  AddUnavailableCommand(app, "scan", "Six-sensor rig scan of a mesh fused into one model cloud (paper §2)", exit_code);
}

}  // namespace graspsim::app
