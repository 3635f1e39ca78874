#pragma once
/// `graspsim batch` and `graspsim merge` (docs/batch.md): many parts x poses x
/// seeds, each item one run of the same stage functions `graspsim run` uses
/// (pipeline::Run, or Scan + Plan + Simulate on the true pose, or Simulate of
/// given grasps), written to its own folder atomically; the trials as one table
/// (results.csv) and the held rates with Wilson intervals (summary.json);
/// resumable; `--shard I/N` slices that `merge` joins into the same files.
#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "base/diagnostics.h"
#include "base/stats.h"
#include "pipeline/report.h"
#include "pipeline/run.h"

namespace graspsim::pipeline {

/// What each item runs: pipeline::Run with these stages ("run", "plan+simulate", "simulate"; the
/// "simulate" items execute the part's grasps file).
using BatchStages = RunStages;
const char* BatchStagesName(BatchStages stages);
/// The stages of a name ("run", "plan+simulate", "simulate"); nullopt for another.
std::optional<BatchStages> BatchStagesFromName(const std::string& name);

/// Bounds of a manifest (docs/batch.md, docs/limits.md style: refused before any work).
inline constexpr int kMaxBatchItems = 100000;
inline constexpr int kMaxBatchShards = 10000;

struct BatchPart {
  std::string name;                              ///< [A-Za-z0-9_.-], 1..64 characters, unique in the manifest
  std::string mesh;                              ///< resolved (absolute)
  std::optional<Eigen::Vector3d> scale;          ///< none: 1
  std::string origin;                            ///< file, bbox or centroid; "": file (the scene key origin)
  std::optional<double> mass_kg, density_kg_m3;  ///< at most one; none: density 1000
  std::optional<double> friction;                ///< none: the template target's
  std::string grasps;                            ///< resolved; stages simulate only
};

/// A pose of the target, X_WO.
struct BatchPose {
  Eigen::Vector3d xyz_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d rpy_deg = Eigen::Vector3d::Zero();
};

struct BatchManifest {
  std::string path;   ///< the manifest file as given
  std::string scene;  ///< the scene template, resolved
  std::string hand;   ///< the hand URDF, resolved ("" : the template's)
  BatchStages stages = BatchStages::kPlanSimulate;
  int top = 0;  ///< grasps per item; 0: the template's planner.top
  int template_top = 0;  ///< the template's planner.top (read with it)
  /// `pictures: true`: `run` items write their pictures at 320 x 240 (the index page shows each
  /// part's best hand_closed.png); false (default): no pictures
  bool pictures = false;
  /// the simulate stage's options over the template's trial section: the manifest's `protocol`,
  /// `margin` and `robustness` (perturbed repeats per grasp; unset: the template's trial.robustness)
  SimulateOptions simulate;
  std::vector<BatchPart> parts;
  std::vector<BatchPose> poses;
  std::vector<uint64_t> seeds;
  /// LoadBatchManifest's default_seed (--seed): recorded in batch.json, so that `merge` can read the
  /// manifest again as the batch did and check the shards against it
  uint64_t default_seed = 1;
  /// 16 hex digits: the FNV-1a hash of every item's input hash (BatchItem::input_hash), so it changes
  /// with any setting, part, mesh or grasps file content, pose, seed or the template's content.
  std::string hash;
};

/// Reads and checks a manifest (docs/batch.md). Throws InputError "<file>[:<line>]: <problem>" for
/// malformed YAML, unknown or duplicate keys, wrong types, a missing or empty `parts`, `poses` or
/// `seeds`, duplicate part names, both mass and density, grasps without `stages: simulate` (or
/// missing with it), values out of range, more than kMaxBatchItems items, or a scene template
/// that does not load (sim::LoadScene's error). Every file the items read is checked before any item runs
/// (the parts' meshes by sim::CheckMeshFile: present, readable, a known format; grasps files; the
/// hand, read whole by sim::LoadUrdf: its bounds and every mesh it names), and
/// every failing one is listed with its line, in one message; a
/// mesh's content is not read here: a mesh that does not load fails its items only. `default_seed` (--seed) is the seed
/// list when `seeds` is absent and the seed of random poses without their own.
BatchManifest LoadBatchManifest(const std::string& path, uint64_t default_seed);

/// One item: part x pose x seed, in that nesting order (index = (part * poses + pose) * seeds + seed).
struct BatchItem {
  int index = 0;
  std::string id;  ///< "<index, 5 digits>_<part>_p<pose>_s<seed>", the item's folder name
  int part = 0, pose = 0;
  uint64_t seed = 1;
  std::string input_hash;  ///< 16 hex digits over everything the item's results depend on
};
std::vector<BatchItem> BatchItems(const BatchManifest& manifest);

/// The scene file of an item: the template with its target replaced by the part at the pose and
/// every path absolute (what `graspsim run` of the item reads; docs/batch.md).
std::string BatchItemScene(const BatchManifest& manifest, const BatchItem& item);

/// "I/N" -> {I, N}; InputError("--shard", ...) for a malformed value or I outside 0..N-1.
std::pair<int, int> ParseShard(const std::string& text);

struct BatchOptions {
  std::string out_dir;
  int threads = 1;  ///< items in parallel; results do not depend on it
  int shard_index = 0, shard_count = 1;
  bool wall_time = true;  ///< false: every wall-clock figure in results.csv/summary.json is empty/null
  std::string cache_dir;  ///< convex-decomposition cache ("" : none)
  /// `run` items: their report page (RunOptions::report_page); empty: none
  std::function<std::string(const std::string&, const SnapshotInputs&, const nlohmann::json&)> report_page;
  /// the batch's index.html (out_dir, the item.json documents in item order, each item's folder) ->
  /// its text; written after results.csv and summary.json; empty: none (`graspsim batch` and
  /// `graspsim merge` set BatchIndexHtml)
  std::function<std::string(const std::string&, const std::vector<nlohmann::json>&, const std::vector<std::string>&)>
      index_page;
};

/// What the items of a batch are expected to write (docs/batch.md, "Disk"): figures measured on
/// plan+simulate items of the 6 cm box with the NUAA hand; a larger part's model cloud is larger.
struct BatchDiskEstimate {
  double bytes_per_item = 0.0;
  double bytes = 0.0;    ///< bytes_per_item x items
  std::string per_item;  ///< what the figure is made of, e.g. "3 trials with a timeline every 0.02 s"
};
/// `items` items of manifest `m`, each running `trials_per_item` nominal trials.
BatchDiskEstimate EstimateBatchDisk(const BatchManifest& m, int trials_per_item, size_t items);
/// RunBatch warns before any item runs when its items left are estimated to write more than this, or
/// more than the output folder's file system has free.
inline constexpr double kBatchDiskWarnBytes = 10.0e9;
/// The warning for `e` (of `items` items into `out_dir`, which has `free_bytes` free; negative:
/// unknown), or "" when the estimate is below both bounds.
std::string BatchDiskWarning(const BatchDiskEstimate& e, size_t items, double free_bytes, const std::string& out_dir);

struct BatchOutcome {
  int items = 0;           ///< items of this shard (or of the merge)
  int items_skipped = 0;   ///< complete from an earlier run, not redone
  int items_failed = 0;    ///< an item whose stage threw (its error is in results.csv and summary.json)
  int items_negative = 0;  ///< done, verdict not held
  int trials = 0, held = 0;
  /// 0 every item done and held; 3 every item done, some verdict negative; 4 some item failed
  int exit_code = 0;
  nlohmann::json summary;  ///< summary.json as written
};

/// Exit code of a batch or merge with some failed item (docs/batch.md).
inline constexpr int kBatchItemFailed = 4;

/// Runs the shard's items (index mod shard_count == shard_index) into out_dir/items/<id>/ (each
/// written in out_dir/items/.tmp-<id>-<pid>/ and renamed into place when its done.json, written
/// last, records its input hash); items already complete with the same input hash are skipped.
/// Then writes out_dir/results.csv, summary.json and batch.json (each atomically). out_dir is
/// locked (RunFolderLock) for the whole batch. Throws InputError before writing anything when
/// out_dir holds the batch of another manifest or shard. Progress (items done/total, trials per
/// second, time left) to `diagnostics`.
BatchOutcome RunBatch(const BatchManifest& manifest, const BatchOptions& options, base::Diagnostics& diagnostics);

/// Joins the folders of the shards 0..N-1 of one manifest into out_dir's results.csv,
/// summary.json, merge.json and (with index_page) index.html, whose links point into the shards' folders: the same
/// bytes as one unsharded batch gives (apart from wall times). Throws InputError (naming the shard's batch.json) for a
/// folder that is not a complete batch, shards of different manifests, shard counts that differ, a missing or duplicate
/// shard, before writing anything.
BatchOutcome MergeBatches(const std::vector<std::string>& dirs, const std::string& out_dir, bool wall_time,
                          base::Diagnostics& diagnostics, const decltype(BatchOptions::index_page)& index_page = {});

/// Wilson score interval (95 %, z = 1.959964) of `successes` of `n`; {0, 1} when n == 0 (base/stats.h).
using base::WilsonInterval;

/// RFC 4180 field: quoted (quotes doubled) when it holds a comma, quote, CR or LF.
std::string CsvField(const std::string& text);

}  // namespace graspsim::pipeline
