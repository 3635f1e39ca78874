// graspsim merge: the shards of one batch joined into one results.csv and summary.json (docs/batch.md).
#include <cstdio>
#include <string>
#include <vector>

#include "apps/cli.h"
#include "base/error.h"
#include "pipeline/batch.h"
#include "pipeline/report_html.h"

namespace graspsim::app {

void RegisterMerge(CLI::App& app, int& exit_code) {
  struct Options {
    std::vector<std::string> dirs;
    std::string out;
    bool no_wall_time = false;
    bool quiet = false;
  };
  auto o = std::make_shared<Options>();
  auto* sub = app.add_subcommand("merge", "Join the shard folders of one batch (batch --shard I/N)");
  sub->footer(
      "Reads each folder's batch.json and items, and writes into --out results.csv and summary.json,\n"
      "the same bytes as one unsharded `graspsim batch` of the manifest gives (apart from the\n"
      "wall_seconds* columns and keys; --no-wall-time leaves them empty/null), merge.json, and\n"
      "index.html (the parts' held rates with intervals and pictures, the items linked in their shards).\n"
      "Refused (exit 2, one line naming the shard's batch.json, nothing written): a folder that is not\n"
      "a complete batch, shards of different manifests (the manifest hash in every batch.json: any\n"
      "setting, part, mesh, pose or seed changed), different shard counts, a shard given twice, a\n"
      "missing shard, a missing or incomplete item. Exit codes as batch: 0 every item held, 3 some\n"
      "verdict negative, 4 some item failed.");
  sub->add_option("dirs", o->dirs, "The shard folders (batch --out of each shard)")->required();
  sub->add_option("--out", o->out, "Output folder (created if missing)")->required();
  sub->add_flag("--no-wall-time", o->no_wall_time, "Leave the wall-clock columns and keys empty/null");
  sub->add_flag("--quiet", o->quiet, "No summary line on stderr");
  sub->callback([o, &exit_code] {
    base::Diagnostics diag(base::StderrSink(o->quiet));
    const pipeline::BatchOutcome r =
        pipeline::MergeBatches(o->dirs, o->out, !o->no_wall_time, diag, pipeline::BatchIndexHtml);
    if (!o->quiet)
      std::fprintf(stderr, "merge: %d items (%d failed, %d negative), %d trials, %d held; %s/results.csv\n", r.items,
                   r.items_failed, r.items_negative, r.trials, r.held, o->out.c_str());
    exit_code = r.exit_code;
  });
}

}  // namespace graspsim::app
