// graspsim bench: stage benchmarks against the paper's baselines, as JSON.
#include <algorithm>
#include <chrono>
#include <cstdio>

#include "apps/cli.h"
#include "base/diagnostics.h"
#include "base/error.h"
#include "base/io.h"
#include "base/version.h"
#include "bench/bench.h"

namespace graspsim::app {

using bench::BenchContext;
using bench::BenchStage;
using bench::BenchStages;

void RegisterBench(CLI::App& app, int& exit_code) {
  struct Options {
    std::vector<std::string> stages;
    std::string out;
    bool quick = false;
    bool list = false;
    CommonOptions common;
  };
  auto o = std::make_shared<Options>();
  auto* sub = app.add_subcommand("bench", "Stage benchmarks against the paper's baselines, as JSON");
  std::string footer = "Stages (none given: all):";
  for (const auto& s : BenchStages()) footer += "\n  " + s.name + ": " + s.summary;
  footer += "\nEach stage measures the paper's method and graspsim's default in the same run and reports ratios.";
  sub->footer(footer);
  sub->add_option("stages", o->stages, "Stages to run");
  sub->add_option("--out", o->out, "Write the JSON to this file instead of stdout");
  sub->add_flag("--quick", o->quick, "Smaller problem sizes (a smoke run)");
  sub->add_flag("--list", o->list, "List the stages and exit");
  AddCommonOptions(sub, o->common);
  sub->callback([o, &exit_code] {
    base::Diagnostics diag(base::StderrSink(o->common.quiet));
    const int threads = ApplyCommonOptions(o->common, diag);
    if (o->list) {
      for (const auto& s : BenchStages()) PrintLine(s.name + "\t" + s.summary);
      exit_code = kDone;
      return;
    }
    if (!o->out.empty()) CheckOutput(o->out);
    std::vector<const BenchStage*> run;
    for (const auto& name : o->stages) {
      auto it =
          std::find_if(BenchStages().begin(), BenchStages().end(), [&](const BenchStage& s) { return s.name == name; });
      if (it == BenchStages().end()) throw base::InputError("bench", "unknown stage '" + name + "' (see --list)");
      run.push_back(&*it);
    }
    if (o->stages.empty())
      for (const auto& s : BenchStages()) run.push_back(&s);
    if (run.empty()) throw base::InputError("bench", "no benchmark stages are available in this build");
    BenchContext ctx{o->common.seed, threads, o->quick, &diag};
    nlohmann::json j;
    j["seed"] = o->common.seed;
    j["threads"] = threads;
    j["quick"] = o->quick;
    for (const auto* s : run) {
      diag.Progress("bench", s->name);
      j[s->name] = s->run(ctx);
    }
    if (o->out.empty())
      PrintLine(base::WithVersion(j).dump(2));
    else
      base::WriteJsonAtomic(o->out, j);
    exit_code = kDone;
  });
}

}  // namespace graspsim::app
