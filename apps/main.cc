// graspsim: physics-in-the-loop grasp simulator. Command-line entry point:
// parse, call the libraries, map outcomes to exit codes (docs/design.md §4).
#include <csignal>
#include <cstdio>
#include <exception>
#include <new>
#include <string>

#include "apps/cli.h"
#include "base/error.h"
#include "base/io.h"
#include "base/version.h"

namespace {

// one line: newlines of a library's message become "; "
std::string OneLine(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  for (size_t i = 0; (i = s.find('\n', i)) != std::string::npos;) s.replace(i, 1, "; ");
  return s;
}

// the subcommand named on the command line ("" when none), as CLI11 matched it or by name
std::string SubcommandName(CLI::App& app, int argc, char** argv) {
  for (const CLI::App* sub : app.get_subcommands()) return sub->get_name();
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (!a.empty() && a[0] == '-') continue;
    try {
      return app.get_subcommand(a)->get_name();
    } catch (const CLI::OptionNotFound&) {
      return "";
    }
  }
  return "";
}

// the input files given to the subcommand, for "out of memory" ("" when none)
std::string Inputs(CLI::App& app, const std::string& sub_name) {
  if (sub_name.empty()) return "";
  std::string list;
  const CLI::App* sub = app.get_subcommand(sub_name);
  for (const CLI::Option* opt : sub->get_options()) {
    const std::string name = opt->get_name(false, true);
    static const char* const kInputs[] = {"--cloud",     "--model", "--view", "--scene", "--grasps", "--mesh",
                                          "--alignment", "scene",   "mesh",   "file",    "manifest", "dirs"};
    bool input = false;
    for (const char* k : kInputs) input = input || opt->check_name(k);
    if (!input || opt->count() == 0) continue;
    for (const std::string& v : opt->results()) list += (list.empty() ? "" : ", ") + v;
  }
  return list;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace graspsim::app;
  // stdout is written as work goes (run's table): a reader that goes away
  // (`graspsim run | head -3`) must not kill the run before its files are written
  std::signal(SIGPIPE, SIG_IGN);
  // SIGTERM, SIGINT, SIGHUP: the output being written is not left as a temporary beside its name
  graspsim::base::RemoveTemporariesOnSignals();
  CLI::App app{
      "graspsim: scan a known object with a six-sensor rig, locate it from a partial view,\n"
      "plan thumb-against-fingers grasps and prove them in a zero-gravity Bullet world.\n"
      "Exit codes: 0 done; 2 bad input or usage; 3 done, negative verdict; 1 internal error.",
      "graspsim"};
  app.require_subcommand(1, 1);
  app.set_version_flag("--version", std::string("graspsim ") + graspsim::base::kVersion);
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
  RegisterHand(app, exit_code);
  RegisterRun(app, exit_code);
  RegisterBatch(app, exit_code);
  RegisterMerge(app, exit_code);
#ifdef GRASPSIM_HAVE_BENCH
  RegisterBench(app, exit_code);
#endif
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version print as CLI11 does and exit 0
    if (e.get_exit_code() == 0) return app.exit(e) == 0 ? kDone : kBadInput;
    // a usage error: one line naming the program and the subcommand
    const std::string sub = SubcommandName(app, argc, argv);
    if (sub.empty() && argc > 1 && argv[1][0] != '-') {
      std::fprintf(stderr, "graspsim: unknown command '%s'; see 'graspsim --help'\n", argv[1]);
      return kBadInput;
    }
    const std::string where = sub.empty() ? "" : sub + ": ";
    const std::string help = sub.empty() ? "graspsim --help" : "graspsim " + sub + " --help";
    std::fprintf(stderr, "graspsim: %s%s; see '%s'\n", where.c_str(), OneLine(e.what()).c_str(), help.c_str());
    return kBadInput;
  } catch (const graspsim::base::InputError& e) {
    std::fprintf(stderr, "graspsim: %s\n", OneLine(e.what()).c_str());
    return kBadInput;
  } catch (const std::bad_alloc&) {
    const std::string sub = SubcommandName(app, argc, argv);
    const std::string inputs = Inputs(app, sub);
    std::fprintf(stderr, "graspsim: %s: out of memory while running %s\n",
                 inputs.empty() ? (sub.empty() ? "graspsim" : sub.c_str()) : inputs.c_str(),
                 sub.empty() ? "graspsim" : ("'graspsim " + sub + "'").c_str());
    return kBadInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "graspsim: internal error: %s\n", e.what());
    return kInternal;
  }
  return exit_code;
}
