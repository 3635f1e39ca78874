#pragma once
/// What the files of `graspsim batch` and `graspsim merge` share (pipeline/batch*.cc): the item
/// folders' file names, running one item, and the tables. Private to the pipeline library.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "base/diagnostics.h"
#include "pipeline/batch.h"

namespace graspsim::pipeline::internal {

inline constexpr char kItemFile[] = "item.json";    ///< an item folder's result
inline constexpr char kDoneFile[] = "done.json";    ///< written last: the folder holds a whole item
inline constexpr char kBatchFile[] = "batch.json";  ///< the batch (or shard) of an output folder

/// What every item of a batch runs with.
struct ItemContext {
  const BatchManifest* manifest;
  const BatchOptions* options;
  base::Diagnostics* diagnostics;
  int stage_threads = 1;
};

/// Removes a folder and all below it; nothing when it is not there.
void RemoveTree(const std::string& path);

/// item.json of a complete, valid item folder (its done.json and input hash agree), or null.
nlohmann::json ReadCompleteItem(const std::string& folder, const BatchItem& item);

/// Runs one item into `out_dir`/items/<id> (built in a temporary folder, moved into place whole)
/// and returns its item.json. A failing item is a result (status "failed", the error's line), not
/// an exception.
nlohmann::json RunOneItem(const ItemContext& ctx, const BatchItem& item, const std::string& out_dir);

/// Writes results.csv and summary.json of `items` (in index order) into `out_dir`: the same bytes
/// for the same items whatever the shards.
BatchOutcome WriteTables(const BatchManifest& m, const std::vector<nlohmann::json>& items, const std::string& out_dir,
                         bool wall_time, int items_total);

}  // namespace graspsim::pipeline::internal
