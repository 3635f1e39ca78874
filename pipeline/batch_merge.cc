// `graspsim merge`: the complete shards of one batch joined into the tables the whole batch would
// have written (docs/batch.md).
#include "pipeline/batch.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>

#include "base/error.h"
#include "base/io.h"
#include "pipeline/batch_internal.h"

namespace graspsim::pipeline {

namespace fs = std::filesystem;

using namespace internal;  // NOLINT: the batch's own pieces

namespace {

// A shard's batch.json, read as untrusted input: every key checked by type and range (a folder
// may have been edited by hand or by anyone who can write it), one line naming the file on a fault.
struct ShardFile {
  std::string hash, manifest;
  std::optional<uint64_t> seed;  ///< the batch's --seed (absent in folders written before 0.2)
  int index = -1, count = -1;
  size_t total = 0;
  std::vector<std::string> items;
};

// an item id as the batch writes it (NNNNN_part_pP_sS): a single folder name, never a path
bool ValidItemId(const std::string& id) {
  if (id.empty() || id.size() > 200 || id.front() == '.') return false;
  for (char c : id)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.')) return false;
  return true;
}

ShardFile ReadShardFile(const std::string& f) {
  nlohmann::json b;
  try {
    b = base::ReadJsonFile(f);
  } catch (const std::exception&) {
    throw base::InputError(f, "is not a batch file");
  }
  auto fail = [&](const std::string& what) { throw base::InputError(f, what); };
  if (!b.is_object()) fail("is not a batch file (not a JSON object)");
  auto integer = [&](const nlohmann::json& o, const char* key, long long lo, long long hi) {
    if (!o.contains(key) || !o.at(key).is_number_integer()) fail(std::string("has no integer '") + key + "'");
    const long long v = o.at(key).get<long long>();
    if (v < lo || v > hi)
      fail(std::string("'") + key + "' is " + std::to_string(v) + ", outside " + std::to_string(lo) + ".." +
           std::to_string(hi));
    return v;
  };
  if (!b.contains("complete") || !b.at("complete").is_boolean()) fail("has no boolean 'complete'");
  if (!b.at("complete").get<bool>()) fail("the shard is not complete (rerun its batch command)");
  if (!b.contains("manifest_hash") || !b.at("manifest_hash").is_string()) fail("has no 'manifest_hash'");
  ShardFile out;
  out.hash = b.at("manifest_hash").get<std::string>();
  if (b.contains("manifest") && b.at("manifest").is_string()) out.manifest = b.at("manifest").get<std::string>();
  if (b.contains("seed")) {
    if (!b.at("seed").is_number_unsigned()) fail("'seed' is not a non-negative integer");
    out.seed = b.at("seed").get<uint64_t>();
  }
  if (!b.contains("shard") || !b.at("shard").is_object()) fail("has no 'shard' object");
  out.count = static_cast<int>(integer(b.at("shard"), "count", 1, kMaxBatchShards));
  out.index = static_cast<int>(integer(b.at("shard"), "index", 0, out.count - 1));
  out.total = static_cast<size_t>(integer(b, "items_total", 0, kMaxBatchItems));
  if (!b.contains("items") || !b.at("items").is_array()) fail("has no 'items' list");
  for (const auto& id : b.at("items")) {
    if (!id.is_string() || !ValidItemId(id.get<std::string>()))
      fail("lists an item id that is not a folder name of the batch (" + id.dump().substr(0, 80) + ")");
    out.items.push_back(id.get<std::string>());
  }
  return out;
}

// The manifest the shards name, read again as the batch read it (its --seed from batch.json) when
// it is still there: its hash must be theirs, and its items fix the count and each item's id and
// input hash, so that shards edited to agree with each other are still refused. A manifest that is
// gone (shards merged on another machine) leaves the shards' own checks, with a warning.
std::optional<std::vector<BatchItem>> ExpectedItems(const ShardFile& b, const std::string& f, size_t total,
                                                    base::Diagnostics& diagnostics) {
  std::error_code ec;
  if (b.manifest.empty() || !b.seed || !fs::is_regular_file(b.manifest, ec)) {
    diagnostics.Warning(f + ": the manifest " + (b.manifest.empty() ? std::string("(none named)") : b.manifest) +
                        " cannot be read here: the shards are checked against each other only");
    return std::nullopt;
  }
  BatchManifest m;
  try {
    m = LoadBatchManifest(b.manifest, *b.seed);
  } catch (const base::InputError& e) {
    diagnostics.Warning(f + ": the manifest does not load here (" + e.what() +
                        "): the shards are checked against each other only");
    return std::nullopt;
  }
  if (m.hash != b.hash)
    throw base::InputError(f, "its manifest " + b.manifest + " has changed since the shards ran (its hash is " +
                                  m.hash + ", the shards' " + b.hash + "); merge needs the manifest they ran");
  std::vector<BatchItem> items = BatchItems(m);
  if (items.size() != total)
    throw base::InputError(f, "says the batch has " + std::to_string(total) + " items, its manifest " + b.manifest +
                                  " " + std::to_string(items.size()));
  return items;
}

}  // namespace

BatchOutcome MergeBatches(const std::vector<std::string>& dirs, const std::string& out_dir, bool wall_time,
                          base::Diagnostics& diagnostics, const decltype(BatchOptions::index_page)& index_page) {
  if (dirs.empty()) throw base::InputError("merge", "needs at least one batch folder");
  std::string hash, manifest_path;
  int count = -1;
  size_t total = 0;
  std::map<int, std::string> shards;  // index -> folder
  std::vector<nlohmann::json> items;
  // the output is a new folder, never one of the shards it reads (their tables would be overwritten)
  std::error_code canon_ec;
  const fs::path out_canon = fs::weakly_canonical(out_dir, canon_ec);
  for (const std::string& d : dirs) {
    std::error_code ec;
    const fs::path in = fs::weakly_canonical(d, ec);
    if (!ec && !canon_ec) {
      const auto mismatch = std::mismatch(in.begin(), in.end(), out_canon.begin(), out_canon.end());
      if (mismatch.first == in.end())
        throw base::InputError(out_dir, "is " + std::string(out_canon == in ? "" : "inside ") +
                                            "a batch folder being merged (" + d + "); merge into a new folder");
    }
  }
  std::set<int> seen_index;
  std::optional<std::vector<BatchItem>> expected;  // the manifest's items, recomputed (when it can be read)
  for (const std::string& d : dirs) {
    const std::string f = d + "/" + kBatchFile;
    std::error_code ec;
    if (!fs::is_regular_file(f, ec)) throw base::InputError(f, "not found: " + d + " is not a batch folder");
    const ShardFile b = ReadShardFile(f);
    const std::string& h = b.hash;
    const int index = b.index, n = b.count;
    if (hash.empty()) {
      hash = h;
      count = n;
      total = b.total;
      manifest_path = b.manifest;
      expected = ExpectedItems(b, f, total, diagnostics);
    } else if (h != hash) {
      throw base::InputError(f, "is a shard of another manifest (hash " + h + ", the first folder's " + hash + ")");
    } else if (n != count) {
      throw base::InputError(f, "is shard " + std::to_string(index) + "/" + std::to_string(n) +
                                    ", the first folder's count is " + std::to_string(count));
    } else if (b.total != total) {
      throw base::InputError(
          f, "says the batch has " + std::to_string(b.total) + " items, the first folder " + std::to_string(total));
    }
    if (!shards.emplace(index, d).second)
      throw base::InputError(f, "shard " + std::to_string(index) + "/" + std::to_string(n) + " is given twice (also " +
                                    shards[index] + ")");
    for (const std::string& id : b.items) {
      const std::string folder = d + "/items/" + id;
      nlohmann::json j;
      try {
        j = base::ReadJsonFile(folder + "/" + kItemFile);
        const nlohmann::json done = base::ReadJsonFile(folder + "/" + kDoneFile);
        if (!j.is_object() || !done.is_object() || !done.contains("input_hash") || !j.contains("input_hash") ||
            done.at("input_hash") != j.at("input_hash") || !j.contains("manifest_hash") ||
            j.at("manifest_hash") != hash)
          throw std::runtime_error("hash");
      } catch (const std::exception&) {
        throw base::InputError(folder, "the item is missing or incomplete (rerun the shard's batch command)");
      }
      // the item is the one its shard was given: its id, an index of this shard (index mod count), once
      const std::string item_file = folder + "/" + kItemFile;
      if (!j.contains("id") || j.at("id") != id) throw base::InputError(item_file, "is not item '" + id + "'");
      if (!j.contains("index") || !j.at("index").is_number_integer() || j.at("index").get<long long>() < 0 ||
          j.at("index").get<long long>() >= static_cast<long long>(total))
        throw base::InputError(item_file, "has no index within the batch's " + std::to_string(total) + " items");
      const int item_index = j.at("index").get<int>();
      if (item_index % count != index)
        throw base::InputError(item_file, "item " + std::to_string(item_index) + " belongs to shard " +
                                              std::to_string(item_index % count) + ", not to shard " +
                                              std::to_string(index) + " (a shard claims another's items)");
      if (!seen_index.insert(item_index).second)
        throw base::InputError(item_file, "item " + std::to_string(item_index) + " is listed twice");
      if (expected) {
        const BatchItem& e = (*expected)[static_cast<size_t>(item_index)];
        if (e.id != id || !j.at("input_hash").is_string() || j.at("input_hash").get<std::string>() != e.input_hash)
          throw base::InputError(item_file, "is not item " + std::to_string(item_index) + " of the manifest " +
                                                manifest_path + " (expected '" + e.id + "', input hash " +
                                                e.input_hash + ")");
      }
      for (const char* key : {"part", "stages"})
        if (!j.contains(key) || !j.at(key).is_string())
          throw base::InputError(item_file, std::string("has no '") + key + "'");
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
