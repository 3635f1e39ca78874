// One item of a batch: its stages (the whole run, or plan and simulate on the true pose, or
// simulate) into a folder of its own that appears whole or not at all.
#include "pipeline/batch_internal.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>

#include "base/clock.h"
#include "base/error.h"
#include "base/io.h"
#include "pipeline/run.h"

namespace graspsim::pipeline::internal {

namespace fs = std::filesystem;
using base::Clock;
using base::SecondsSince;

namespace {

// ---------------------------------------------------------------------------------------------
// one item

nlohmann::json TrialRow(const nlohmann::json& t) {
  nlohmann::json r;
  r["grasp"] = t["index"];
  r["outcome"] = t["outcome"];
  r["grasp_type"] = t["grasp_type"];
  r["width_m"] = t["grasp"].contains("width_m") ? t["grasp"]["width_m"] : nlohmann::json(nullptr);
  r["slip_m"] = std::max(t["max_slip_m"].get<double>(), t["max_slip_from_close_m"].get<double>());
  r["slip_rad"] = std::max(t["max_slip_rad"].get<double>(), t["max_slip_from_close_rad"].get<double>());
  r["min_normal_force_n"] = t["min_normal_force_n"];
  r["finger_forces_n"] = t["finger_forces_n"];
  r["margin_m_s2"] = t.contains("margin_m_s2") ? t["margin_m_s2"] : nlohmann::json(nullptr);
  const bool robust = t.contains("robustness") && t["robustness"].is_object();
  r["robustness"] = robust ? t["robustness"]["fraction"] : nlohmann::json(nullptr);
  r["robustness_ci95"] = robust ? t["robustness"]["fraction_ci95"] : nlohmann::json(nullptr);
  r["near_tolerance"] = t.value("near_tolerance", false);
  r["converged"] = t.contains("convergence") && t["convergence"].is_object() ? t["convergence"]["converged"]
                                                                             : nlohmann::json(nullptr);
  r["failed_phase"] = t["failed_phase"];
  r["sim_seconds"] = t["sim_seconds"];
  r["wall_seconds"] = t["wall_seconds"];
  return r;
}

// runs the item's stages (pipeline::Run with the manifest's stages) into `dir` (a fresh folder);
// returns item.json without the wall times of the batch itself
nlohmann::json RunItemStages(const ItemContext& ctx, const BatchItem& item, const std::string& scene_path,
                             const std::string& dir, base::Diagnostics& diag) {
  const BatchManifest& m = *ctx.manifest;
  const auto t0 = Clock::now();
  RunOptions ro;
  ro.scene_path = scene_path;
  ro.out_dir = dir;
  ro.seed = item.seed;
  ro.threads = ctx.stage_threads;
  ro.top = m.top;
  ro.stages = m.stages;
  if (m.stages == BatchStages::kSimulate) ro.grasps_path = m.parts[item.part].grasps;
  ro.snapshots = m.pictures;  // small pictures for the index page, when the manifest asks
  ro.image_width = 320;
  ro.image_height = 240;
  ro.simulate = m.simulate;
  ro.wall_time = false;  // the item's stage files byte-identical to `graspsim run --no-wall-time`
  ro.cache_dir = ctx.options->cache_dir;
  if (m.stages == BatchStages::kRun) ro.report_page = ctx.options->report_page;
  const RunSummary s = Run(ro, diag);
  nlohmann::json alignment = nullptr;
  const nlohmann::json& stages = s.report["stages"];
  if (stages.contains("align") && stages["align"].contains("error_translation_m")) {
    alignment = {{"converged", stages["align"]["converged"]},
                 {"translation_m", stages["align"]["error_translation_m"]},
                 {"rotation_deg", stages["align"]["error_rotation_deg"]},
                 {"within_tolerance", stages["align"]["within_tolerance"]}};
  } else if (s.verdict == Verdict::kObjectNotFound || s.verdict == Verdict::kObjectNotLocated) {
    alignment = {
        {"converged", false}, {"translation_m", nullptr}, {"rotation_deg", nullptr}, {"within_tolerance", false}};
  }
  nlohmann::json rows = nlohmann::json::array();
  if (fs::exists(dir + "/trials.json")) {
    nlohmann::json trials_doc = base::ReadJsonFile(dir + "/trials.json");
    // the files have no wall times (byte-identical reruns); the table has each trial's
    for (size_t i = 0; i < trials_doc["trials"].size(); ++i) {
      trials_doc["trials"][i]["wall_seconds"] = s.trial_wall_seconds[i];
      rows.push_back(TrialRow(trials_doc["trials"][i]));
    }
  }
  nlohmann::json result;
  result["verdict"] = VerdictName(s.verdict);
  result["alignment"] = alignment;
  result["trials"] = rows;
  result["stage_wall_seconds"] = SecondsSince(t0);
  result["stages_wall_seconds"] = s.stage_seconds;
  return result;
}

}  // namespace

void RemoveTree(const std::string& path) {
  std::error_code ec;
  fs::remove_all(path, ec);
}

namespace {

void SyncDir(const std::string& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

}  // namespace

nlohmann::json ReadCompleteItem(const std::string& folder, const BatchItem& item) {
  try {
    std::error_code ec;
    if (!fs::is_regular_file(folder + "/" + kDoneFile, ec)) return nullptr;
    const nlohmann::json done = base::ReadJsonFile(folder + "/" + kDoneFile);
    if (done.value("input_hash", "") != item.input_hash || done.value("id", "") != item.id) return nullptr;
    nlohmann::json j = base::ReadJsonFile(folder + "/" + kItemFile);
    if (j.value("input_hash", "") != item.input_hash) return nullptr;
    return j;
  } catch (const std::exception&) {
    return nullptr;
  }
}

nlohmann::json RunOneItem(const ItemContext& ctx, const BatchItem& item, const std::string& out_dir) {
  const BatchManifest& m = *ctx.manifest;
  const auto t0 = Clock::now();
  const std::string items_dir = out_dir + "/items";
  const std::string tmp = items_dir + "/.tmp-" + item.id + "-" + std::to_string(::getpid());
  const std::string final_dir = items_dir + "/" + item.id;
  RemoveTree(tmp);
  base::MakeDirectory(tmp);
  const BatchPart& part = m.parts[item.part];
  const BatchPose& pose = m.poses[item.pose];
  nlohmann::json j;
  j["id"] = item.id;
  j["index"] = item.index;
  j["part"] = part.name;
  j["pose"] = item.pose;
  j["xyz_m"] = {pose.xyz_m.x(), pose.xyz_m.y(), pose.xyz_m.z()};
  j["rpy_deg"] = {pose.rpy_deg.x(), pose.rpy_deg.y(), pose.rpy_deg.z()};
  j["seed"] = item.seed;
  j["input_hash"] = item.input_hash;
  j["manifest_hash"] = m.hash;
  j["stages"] = BatchStagesName(m.stages);
  // the item's warnings reach the batch's diagnostics, named by the item; its progress does not
  base::Diagnostics item_diag([&](base::Diagnostics::Kind kind, const std::string& line) {
    if (kind == base::Diagnostics::Kind::kWarning) ctx.diagnostics->Warning(item.id + ": " + line);
  });
  const std::string scene_path = out_dir + "/scenes/" + item.id + ".yaml";
  try {
    base::WriteFileAtomic(scene_path, BatchItemScene(m, item));
    j["scene"] = "scenes/" + item.id + ".yaml";
    j.update(RunItemStages(ctx, item, scene_path, tmp, item_diag));
    j["status"] = "ok";
    j["error"] = nullptr;
  } catch (const base::InputError& e) {
    j["status"] = "failed";
    j["error"] = e.what();
  } catch (const std::exception& e) {
    j["status"] = "failed";
    j["error"] = std::string("internal error: ") + e.what();
  }
  if (j["status"] == "failed") {
    j["verdict"] = "error";
    j["alignment"] = nullptr;
    j["trials"] = nlohmann::json::array();
    j["stages_wall_seconds"] = nlohmann::json::object();
  }
  j["wall_seconds"] = SecondsSince(t0);
  base::WriteJsonAtomic(tmp + "/" + kItemFile, j);
  // the marker last: a folder with it holds a whole item
  base::WriteJsonAtomic(tmp + "/" + kDoneFile, {{"id", item.id}, {"input_hash", item.input_hash}});
  SyncDir(tmp);
  RemoveTree(final_dir);  // an incomplete or outdated folder of an earlier run
  if (::rename(tmp.c_str(), final_dir.c_str()) != 0)
    throw base::InputError(final_dir, std::string("cannot move the item's folder into place: ") + std::strerror(errno));
  SyncDir(items_dir);
  return j;
}

}  // namespace graspsim::pipeline::internal
