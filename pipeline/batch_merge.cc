// `graspsim merge`: the complete shards of one batch joined into the tables the whole batch would
// have written (docs/batch.md).
#include "pipeline/batch.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <stdexcept>

#include "base/error.h"
#include "base/io.h"
#include "pipeline/batch_internal.h"

namespace graspsim::pipeline {

namespace fs = std::filesystem;

using namespace internal;  // NOLINT: the batch's own pieces

BatchOutcome MergeBatches(const std::vector<std::string>& dirs, const std::string& out_dir, bool wall_time,
                          base::Diagnostics& diagnostics, const decltype(BatchOptions::index_page)& index_page) {
  if (dirs.empty()) throw base::InputError("merge", "needs at least one batch folder");
  std::string hash, manifest_path;
  int count = -1;
  size_t total = 0;
  std::map<int, std::string> shards;  // index -> folder
  std::vector<nlohmann::json> items;
  for (const std::string& d : dirs) {
    const std::string f = d + "/" + kBatchFile;
    std::error_code ec;
    if (!fs::is_regular_file(f, ec)) throw base::InputError(f, "not found: " + d + " is not a batch folder");
    nlohmann::json b;
    try {
      b = base::ReadJsonFile(f);
    } catch (const std::exception& e) {
      throw base::InputError(f, "is not a batch file");
    }
    if (!b.value("complete", false)) throw base::InputError(f, "the shard is not complete (rerun its batch command)");
    const std::string h = b.value("manifest_hash", "");
    const int index = b["shard"].value("index", -1), n = b["shard"].value("count", -1);
    if (hash.empty()) {
      hash = h;
      count = n;
      total = b.value("items_total", size_t{0});
      manifest_path = b.value("manifest", "");
    } else if (h != hash) {
      throw base::InputError(f, "is a shard of another manifest (hash " + h + ", the first folder's " + hash + ")");
    } else if (n != count) {
      throw base::InputError(f, "is shard " + std::to_string(index) + "/" + std::to_string(n) +
                                    ", the first folder's count is " + std::to_string(count));
    }
    if (!shards.emplace(index, d).second)
      throw base::InputError(f, "shard " + std::to_string(index) + "/" + std::to_string(n) + " is given twice (also " +
                                    shards[index] + ")");
    for (const auto& id : b["items"]) {
      const std::string folder = d + "/items/" + id.get<std::string>();
      nlohmann::json j;
      try {
        j = base::ReadJsonFile(folder + "/" + kItemFile);
        const nlohmann::json done = base::ReadJsonFile(folder + "/" + kDoneFile);
        if (done.value("input_hash", "") != j.value("input_hash", "-") || j.value("manifest_hash", "") != hash)
          throw std::runtime_error("hash");
      } catch (const std::exception&) {
        throw base::InputError(folder, "the item is missing or incomplete (rerun the shard's batch command)");
      }
      j["__folder"] = folder;  // where the item lives, for the index page's links (removed below)
      items.push_back(std::move(j));
    }
  }
  std::string missing;
  for (int i = 0; i < count; ++i)
    if (!shards.count(i)) missing += (missing.empty() ? "" : ", ") + std::to_string(i);
  if (!missing.empty())
    throw base::InputError(dirs.front() + "/" + kBatchFile,
                           "shards missing of " + std::to_string(count) + ": " + missing);
  std::sort(items.begin(), items.end(), [](const nlohmann::json& a, const nlohmann::json& b) {
    return a["index"].get<int>() < b["index"].get<int>();
  });
  if (items.size() != total)
    throw base::InputError(dirs.front() + "/" + kBatchFile, "the shards hold " + std::to_string(items.size()) +
                                                                " items, the manifest " + std::to_string(total));
  // the manifest's parts (in its order) and stages, for the summary
  BatchManifest m;
  m.hash = hash;
  m.path = manifest_path;
  const std::string stages = items.empty() ? "plan+simulate" : items.front()["stages"].get<std::string>();
  m.stages = BatchStagesFromName(stages).value_or(BatchStages::kPlanSimulate);
  for (const auto& it : items) {
    const std::string p = it["part"];
    if (std::none_of(m.parts.begin(), m.parts.end(), [&](const BatchPart& bp) { return bp.name == p; })) {
      BatchPart part;
      part.name = p;
      m.parts.push_back(std::move(part));
    }
  }
  std::vector<std::string> item_dirs;
  for (auto& it : items) {
    item_dirs.push_back(it["__folder"].get<std::string>());
    it.erase("__folder");
  }
  base::MakeDirectory(out_dir);
  BatchOutcome out = WriteTables(m, items, out_dir, wall_time, static_cast<int>(total));
  if (index_page) base::WriteFileAtomic(out_dir + "/index.html", index_page(out_dir, items, item_dirs));
  nlohmann::json bj = {{"manifest", manifest_path}, {"manifest_hash", hash}, {"stages", stages},
                       {"merged_shards", count},    {"items_total", total},  {"complete", true},
                       {"exit_code", out.exit_code}};
  base::WriteJsonAtomic(out_dir + "/merge.json", bj);
  diagnostics.Progress("merge", std::to_string(count) + " shards, " + std::to_string(items.size()) + " items, " +
                                    std::to_string(out.trials) + " trials joined");
  return out;
}

}  // namespace graspsim::pipeline
