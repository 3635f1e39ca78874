// graspsim: physics-in-the-loop grasp simulator. Command-line entry point:
// parse, call the libraries, map outcomes to exit codes (docs/design.md §4).
#include <csignal>
#include <cstdio>
#include <exception>

#include "apps/cli.h"
#include "base/error.h"

int main(int argc, char** argv) {
  using namespace graspsim::app;
  // stdout is written as work goes (run's table): a reader that goes away
  // (`graspsim run | head -3`) must not kill the run before its files are written
  std::signal(SIGPIPE, SIG_IGN);
  CLI::App app{
      "graspsim: scan a known object with a six-sensor rig, locate it from a partial view,\n"
      "plan thumb-against-fingers grasps and prove them in a zero-gravity Bullet world.\n"
      "Exit codes: 0 done; 2 bad input or usage; 3 done, negative verdict; 1 internal error.",
      "graspsim"};
  app.require_subcommand(1, 1);
  app.set_version_flag("--version", "graspsim 0.1.0");
  int exit_code = kDone;
  RegisterInspect(app, exit_code);
  RegisterPrepare(app, exit_code);
  RegisterScan(app, exit_code);
  RegisterView(app, exit_code);
  RegisterExtract(app, exit_code);
  RegisterAlign(app, exit_code);
  RegisterPlan(app, exit_code);
  RegisterSimulate(app, exit_code);
  RegisterSnapshot(app, exit_code);
  RegisterRun(app, exit_code);
  RegisterBench(app, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? kDone : kBadInput;
  } catch (const graspsim::InputError& e) {
    std::fprintf(stderr, "graspsim: %s\n", e.what());
    return kBadInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "graspsim: internal error: %s\n", e.what());
    return kInternal;
  }
  return exit_code;
}
