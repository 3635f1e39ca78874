// `graspsim batch`: the items of a manifest (this shard's), resumed from an earlier run of the same
// batch, run on a pool of workers, then the tables (docs/batch.md).
#include "pipeline/batch.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <mutex>
#include <thread>

#include "base/clock.h"
#include "base/error.h"
#include "base/io.h"
#include "base/run_folder.h"
#include "pipeline/batch_internal.h"

namespace graspsim::pipeline {

namespace fs = std::filesystem;

using base::Clock;
using base::SecondsSince;
using namespace internal;  // NOLINT: the batch's own pieces

namespace {

nlohmann::json BatchJson(const BatchManifest& m, const BatchOptions& o, const std::vector<BatchItem>& mine,
                         size_t total, bool complete) {
  nlohmann::json ids = nlohmann::json::array();
  for (const auto& it : mine) ids.push_back(it.id);
  return {{"manifest", m.path},
          {"manifest_hash", m.hash},
          {"seed", m.default_seed},
          {"stages", BatchStagesName(m.stages)},
          {"shard", {{"index", o.shard_index}, {"count", o.shard_count}}},
          {"items_total", total},
          {"items", ids},
          {"complete", complete}};
}

std::string Megabytes(double bytes) {
  char b[64];
  if (bytes >= 1e9)
    std::snprintf(b, sizeof b, "%.1f GB", bytes / 1e9);
  else if (bytes >= 1e7)
    std::snprintf(b, sizeof b, "%.0f MB", bytes / 1e6);
  else if (bytes >= 1e6)
    std::snprintf(b, sizeof b, "%.1f MB", bytes / 1e6);
  else
    std::snprintf(b, sizeof b, "%.2f MB", bytes / 1e6);
  return b;
}

}  // namespace

BatchDiskEstimate EstimateBatchDisk(const BatchManifest& m, int trials_per_item, size_t items) {
  // measured (docs/batch.md): model.pcd of a 6 cm part 114 KB and grasps.json, item.json,
  // report.json about 11 KB; trials.json about 15 KB per trial without a timeline, and 860 B per
  // timeline sample of a 2.2 s trial; a run item's clouds and report page about 3.7 MB; 320 x 240
  // pictures about 50 KB
  constexpr double kModel = 114e3, kSmallFiles = 11e3, kPerTrial = 15e3, kPerSample = 860.0, kTrialS = 2.2;
  constexpr double kRunExtra = 3.7e6, kPictures = 50e3;
  BatchDiskEstimate e;
  double b = kSmallFiles + trials_per_item * kPerTrial;
  if (m.stages != BatchStages::kSimulate) b += kModel;
  if (m.stages == BatchStages::kRun) b += kRunExtra;
  if (m.pictures) b += kPictures;
  e.per_item = std::to_string(trials_per_item) + (trials_per_item == 1 ? " trial" : " trials");
  if (m.simulate.timeline_dt_s > 0) {
    b += trials_per_item * kPerSample * std::ceil(kTrialS / m.simulate.timeline_dt_s - 1e-9);
    char dt[32];
    std::snprintf(dt, sizeof dt, "%g", m.simulate.timeline_dt_s);
    e.per_item += std::string(" with a timeline every ") + dt + " s";
  }
  if (m.stages == BatchStages::kRun) e.per_item += ", the run stage's clouds and report page";
  if (m.pictures) e.per_item += ", pictures";
  e.bytes_per_item = b;
  e.bytes = b * static_cast<double>(items);
  return e;
}

std::string BatchDiskWarning(const BatchDiskEstimate& e, size_t items, double free_bytes, const std::string& out_dir) {
  const std::string what = "about " + Megabytes(e.bytes) + " (" + std::to_string(items) + " items x " +
                           Megabytes(e.bytes_per_item) + ": " + e.per_item + ")";
  if (free_bytes >= 0.0 && e.bytes > free_bytes)
    return "batch: the items will write " + what + ", more than the " + Megabytes(free_bytes) + " free on " + out_dir;
  if (e.bytes > kBatchDiskWarnBytes)
    return "batch: the items will write " + what +
           "; without a timeline (manifest key timeline: 0) an item writes less";
  return "";
}

BatchOutcome RunBatch(const BatchManifest& m, const BatchOptions& o, base::Diagnostics& diagnostics) {
  const auto t_start = Clock::now();
  const std::vector<BatchItem> all = BatchItems(m);
  std::vector<BatchItem> mine;
  for (const auto& it : all)
    if (it.index % o.shard_count == o.shard_index) mine.push_back(it);
  // an earlier batch in the folder must be this one (checked before anything is written)
  const std::string batch_file = o.out_dir + "/" + kBatchFile;
  std::error_code ec;
  if (fs::exists(batch_file, ec)) {
    nlohmann::json earlier;
    try {
      earlier = base::ReadJsonFile(batch_file);
    } catch (const std::exception&) {
      throw base::InputError(batch_file, "is not a batch file; use a new --out folder");
    }
    if (earlier.value("manifest_hash", "") != m.hash)
      throw base::InputError(batch_file, "holds the batch of another manifest (hash " +
                                             earlier.value("manifest_hash", "?") + ", this one " + m.hash +
                                             "); use a new --out folder");
    if (earlier["shard"].value("index", -1) != o.shard_index || earlier["shard"].value("count", -1) != o.shard_count)
      throw base::InputError(batch_file, "holds shard " + std::to_string(earlier["shard"].value("index", -1)) + "/" +
                                             std::to_string(earlier["shard"].value("count", -1)) + ", not " +
                                             std::to_string(o.shard_index) + "/" + std::to_string(o.shard_count));
  } else if (fs::exists(o.out_dir, ec) && !fs::is_directory(o.out_dir, ec)) {
    throw base::InputError(o.out_dir, "is not a folder");
  }
  base::MakeDirectory(o.out_dir);
  base::RunFolderLock lock(o.out_dir, &diagnostics);
  base::MakeDirectory(o.out_dir + "/items");
  base::MakeDirectory(o.out_dir + "/scenes");
  // temporaries of a killed batch (the lock says no other batch writes here):
  // item folders in the making, and the atomic writes of its own files
  for (const auto& e : fs::directory_iterator(o.out_dir + "/items", ec))
    if (e.path().filename().string().rfind(".tmp-", 0) == 0) RemoveTree(e.path().string());
  base::RemoveAllStaleTemporaries(o.out_dir);
  base::RemoveAllStaleTemporaries(o.out_dir + "/scenes");
  base::WriteJsonAtomic(batch_file, BatchJson(m, o, mine, all.size(), false));

  // the items complete from an earlier run
  std::vector<nlohmann::json> results(mine.size());
  std::vector<size_t> todo;
  int skipped = 0;
  for (size_t i = 0; i < mine.size(); ++i) {
    results[i] = ReadCompleteItem(o.out_dir + "/items/" + mine[i].id, mine[i]);
    if (results[i].is_null())
      todo.push_back(i);
    else
      ++skipped;
  }
  if (skipped > 0)
    diagnostics.Progress("batch", std::to_string(skipped) + " of " + std::to_string(mine.size()) +
                                      " items complete from an earlier run, skipped");
  // the disk the items left will take, said before any of them runs
  if (!todo.empty()) {
    const int top = m.top > 0 ? m.top : m.template_top;
    const BatchDiskEstimate disk = EstimateBatchDisk(m, top, todo.size());
    const fs::space_info space = fs::space(o.out_dir, ec);
    const std::string warning =
        BatchDiskWarning(disk, todo.size(), ec ? -1.0 : static_cast<double>(space.available), o.out_dir);
    if (!warning.empty())
      diagnostics.Warning(warning);
    else
      diagnostics.Progress("batch", std::to_string(todo.size()) + " items to run, their files about " +
                                        Megabytes(disk.bytes) + " (" + Megabytes(disk.bytes_per_item) +
                                        " per item: " + disk.per_item + ")");
  }
  const int workers = std::max(1, std::min<int>(o.threads, static_cast<int>(todo.size())));
  ItemContext ctx{&m, &o, &diagnostics, std::max(1, o.threads / workers)};
  std::atomic<size_t> next{0};
  std::mutex mu;
  size_t done = 0;
  long trials_done = 0;
  std::exception_ptr failure;
  const auto t_work = Clock::now();
  auto work = [&] {
    for (;;) {
      const size_t k = next.fetch_add(1);
      if (k >= todo.size()) return;
      {
        std::lock_guard<std::mutex> g(mu);
        if (failure) return;
      }
      nlohmann::json j;
      try {
        j = RunOneItem(ctx, mine[todo[k]], o.out_dir);
      } catch (...) {
        std::lock_guard<std::mutex> g(mu);
        if (!failure) failure = std::current_exception();
        return;
      }
      std::lock_guard<std::mutex> g(mu);
      results[todo[k]] = j;
      ++done;
      trials_done += static_cast<long>(j["trials"].size());
      const double elapsed = SecondsSince(t_work);
      const double rate = elapsed > 0 ? trials_done / elapsed : 0.0;
      const double left = elapsed / done * (todo.size() - done);
      char line[256];
      std::snprintf(line, sizeof line,
                    "%zu/%zu items done (%s: %s), %ld trials, %.2f trials/s; %.1f s elapsed, about %.0f s left",
                    skipped + done, mine.size(), mine[todo[k]].id.c_str(), j["verdict"].get<std::string>().c_str(),
                    trials_done, rate, elapsed, left);
      diagnostics.Progress("batch", line);
    }
  };
  std::vector<std::thread> pool;
  for (int w = 1; w < workers; ++w) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);

  BatchOutcome out = WriteTables(m, results, o.out_dir, o.wall_time, static_cast<int>(all.size()));
  if (o.index_page) {
    std::vector<std::string> dirs;
    for (const auto& it : results) dirs.push_back(o.out_dir + "/items/" + it.value("id", std::string()));
    base::WriteFileAtomic(o.out_dir + "/index.html", o.index_page(o.out_dir, results, dirs));
  }
  out.items_skipped = skipped;
  nlohmann::json bj = BatchJson(m, o, mine, all.size(), true);
  bj["exit_code"] = out.exit_code;
  bj["wall_seconds"] = o.wall_time ? nlohmann::json(SecondsSince(t_start)) : nlohmann::json(nullptr);
  base::WriteJsonAtomic(batch_file, bj);
  return out;
}

}  // namespace graspsim::pipeline
