// graspsim batch: many parts x poses x seeds, each item one run of the stage functions (docs/batch.md).
#include <cstdio>
#include <string>
#include <tuple>

#include "apps/cli.h"
#include "base/error.h"
#include "pipeline/batch.h"
#include "pipeline/report_html.h"

namespace graspsim::app {

void RegisterBatch(CLI::App& app, int& exit_code) {
  struct Options {
    std::string manifest, out, shard;
    bool no_wall_time = false;
    CommonOptions common;
    CacheOption cache;
  };
  auto o = std::make_shared<Options>();
  auto* sub = app.add_subcommand("batch", "Many parts x poses x seeds from a manifest, resumable, shardable");
  sub->footer(
      "The manifest (YAML, docs/batch.md; example scenes/batch/example.yaml) names:\n"
      "  scene: TEMPLATE.yaml        the scene whose target each part replaces (paths relative to the manifest)\n"
      "  hand: URDF                  optional: another hand than the template's\n"
      "  stages: plan+simulate       run (the whole pipeline, as `graspsim run`), plan+simulate (scan, plan\n"
      "                              on the model at the TRUE pose, simulate; default) or simulate (each\n"
      "                              part's `grasps:` file)\n"
      "  protocol: graspsim          optional: graspsim or dexgraspbench (default: the template's)\n"
      "  top: K                      grasps per item (default: the template's planner.top); margin: true|false\n"
      "  robustness: N               perturbed repeats per grasp (results.csv robustness: the fraction held)\n"
      "  timeline: 0                 seconds between the trials' timeline samples (0, the default: none;\n"
      "                              `graspsim run` records one every 0.02 s, about 0.1 MB per trial)\n"
      "  pictures: false             with stages: run, true writes each item's pictures at 320x240 (index.html\n"
      "                              shows each part's best hand_closed.png)\n"
      "  seeds: [1, 2]               default: [--seed]\n"
      "  parts: [{name, mesh, scale, mass | density, friction, grasps}]   name: A-Z a-z 0-9 _ - .\n"
      "  poses: [{xyz, rpy_deg}, ...] or {random: N, seed: S, xyz: [..], position_jitter_m: J}\n"
      "Items are part x pose x seed in that order (item index = (part*poses + pose)*seeds + seed); each\n"
      "is written to DIR/items/<id>/ (item.json, the stages' files, done.json last) through a temporary\n"
      "folder renamed into place; its scene is DIR/scenes/<id>.yaml (`graspsim run` of it, with\n"
      "--timeline-dt the manifest's timeline, gives the same files). Then\n"
      "DIR/results.csv (one row per trial; an item without trials has one row with its verdict or\n"
      "error; RFC 4180 quoting, header row), DIR/summary.json (per part and overall: held\n"
      "rate with its Wilson 95% interval, outcome counts, verdicts, alignment success, times) and\n"
      "DIR/batch.json, and DIR/index.html (per part: held rate with its interval, outcomes, the best\n"
      "trial's picture; a row per item: part, pose, seed, held trials, verdict, a link to the item's\n"
      "report.html, which `run` items write; docs/report.md; sortable). Items run in parallel on\n"
      "--threads (default all cores); the files do not depend on it. Rerunning the same command skips\n"
      "the items already complete (done.json with the hash of the item's inputs: settings, part, mesh\n"
      "and template contents, pose, seed) and redoes the rest.\n"
      "A failing item (a bad mesh: its stage's bad-input error) is recorded and the others go on.\n"
      "--shard I/N runs the items whose index mod N is I; `graspsim merge` joins the N folders.\n"
      "Wall times are only in the columns/keys named wall_seconds*; --no-wall-time leaves them empty.\n"
      "Exit codes: 0 every item done and held; 3 every item done, some verdict negative (none held,\n"
      "not found, not located, not graspable); 4 some item failed (its error in results.csv and\n"
      "summary.json); 2 bad manifest or usage (one line naming the file, nothing written); 1 internal.");
  sub->add_option("manifest", o->manifest, "Batch manifest (YAML)")->required();
  sub->add_option("--out", o->out, "Output folder (created if missing; an earlier run of the same batch is resumed)")
      ->required();
  sub->add_option("--shard", o->shard, "Run only shard I of N (items with index mod N == I), e.g. 0/4");
  sub->add_flag("--no-wall-time", o->no_wall_time,
                "Leave the wall-clock columns and keys empty/null (byte-identical results.csv and summary.json)");
  AddCacheOption(sub, o->cache);
  AddCommonOptions(sub, o->common);
  sub->callback([o, &exit_code] {
    base::Diagnostics diag(base::StderrSink(o->common.quiet));
    const int threads = ApplyCommonOptions(o->common, diag);
    pipeline::BatchOptions bo;
    if (!o->shard.empty()) std::tie(bo.shard_index, bo.shard_count) = pipeline::ParseShard(o->shard);
    const pipeline::BatchManifest manifest = pipeline::LoadBatchManifest(o->manifest, o->common.seed);
    bo.out_dir = o->out;
    bo.threads = threads;
    bo.wall_time = !o->no_wall_time;
    bo.cache_dir = o->cache.Resolve();
    bo.report_page = pipeline::WriteReportPage;  // run items: report.html; DIR/index.html links every item
    bo.index_page = pipeline::BatchIndexHtml;
    const pipeline::BatchOutcome r = pipeline::RunBatch(manifest, bo, diag);
    if (!o->common.quiet)
      std::fprintf(stderr, "batch: %d items (%d skipped, %d failed, %d negative), %d trials, %d held; %s/results.csv\n",
                   r.items, r.items_skipped, r.items_failed, r.items_negative, r.trials, r.held, o->out.c_str());
    exit_code = r.exit_code;
  });
}

}  // namespace graspsim::app
