#include "pipeline/run.h"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "base/clock.h"
#include "base/diagnostics.h"
#include "base/enum_names.h"
#include "base/error.h"
#include "base/format.h"
#include "base/io.h"
#include "base/pose.h"
#include "base/run_folder.h"
#include "base/version.h"
#include "pipeline/extract.h"
#include "pipeline/plan.h"
#include "pipeline/report.h"
#include "pipeline/scan.h"
#include "pipeline/simulate.h"
#include "pipeline/view.h"
#include "planner/cloud.h"
#include "sim/robustness.h"
#include "sim/trial_report.h"
#include "sim/world_model.h"

namespace graspsim::pipeline {

namespace {

using base::Clock;
using base::SecondsSince;

}  // namespace

const std::vector<std::string>& RunOutputFiles() {
  static const std::vector<std::string> files = {
      "model.pcd",          "scene_view.pcd", "view.pcd",      "alignment.json", "grasps.json",
      "trials.json",        "report.json",    "alignment.png", "grasps.png",     "hand_closed.png",
      "hand_disturbed.png", "scene.png",      "report.html"};
  return files;
}

std::vector<std::string> RemoveStaleTemporaries(const std::string& dir) {
  return base::RemoveStaleTemporaries(dir, RunOutputFiles());
}

std::vector<std::string> RemoveRunOutputs(const std::string& dir) {
  std::vector<std::string> names = RunOutputFiles();
  // report.json first: a folder with a report.json always holds that run's files
  std::stable_partition(names.begin(), names.end(), [](const std::string& n) { return n == "report.json"; });
  return base::RemoveFilesOf(dir, names, "cannot remove the file of an earlier run");
}

namespace {
constexpr std::pair<Verdict, const char*> kVerdictNames[] = {{Verdict::kHeld, "held"},
                                                             {Verdict::kObjectNotFound, "object_not_found"},
                                                             {Verdict::kObjectNotLocated, "object_not_located"},
                                                             {Verdict::kNotGraspable, "not_graspable"},
                                                             {Verdict::kNoneHeld, "none_held"}};
}  // namespace

const char* VerdictName(Verdict v) { return base::NameOf(kVerdictNames, v); }

namespace {

// One run as it goes: the checked inputs, the locked folder, the stages' results, report.json and
// the table as they grow. One member per stage; Run calls them in order.
class RunState {
 public:
  RunState(const RunOptions& o, base::Diagnostics& diagnostics, const TableSink& on_table)
      : o_(o), diagnostics_(diagnostics), on_table_(on_table), dir_(o.out_dir + "/"), t_start_(Clock::now()) {
    CheckInputsAndLockFolder();
    ClearFolder();
    StartReport();
  }

  // 1. scan: the six-sensor rig (paper §2), or a given model cloud
  void Scan() {
    diagnostics_.Progress("run", "scanning " + world().target().name + " with the six-sensor rig");
    const auto t0 = Clock::now();
    if (!o_.model_path.empty()) {
      stages_["scan"] = {{"source", o_.model_path}, {"points", model_O_.size()}};
    } else {
      const sim::ScanParams sp = ScanParamsFromScene(scene(), o_.seed, o_.threads);
      sim::ScanResult scan = pipeline::Scan(world().target().mesh_O, sp, &diagnostics_);
      stages_["scan"] = ScanBrief(scan, sp);
      model_O_ = std::move(scan.model);
    }
    SaveCloud(dir_ + "model.pcd", model_O_);
    outputs_["model"] = "model.pcd";
    EndStage("scan", t0);
    Emit(ScanTableLine(model_O_.size()));
  }

  // 2. view and 3. extract: the work sensor's view of the scene, the object's partial view in it
  void ViewAndExtract() {
    diagnostics_.Progress("run", "work sensor view and object extraction");
    const auto t0 = Clock::now();
    sim::DepthView scene_view;
    if (recorded_view_) {
      // a real sensor's view: its points with a return, no renderer's labels; saved as it came
      for (size_t i = 0; i < recorded_view_->size(); ++i)
        if (recorded_view_->points[i].allFinite()) scene_view.cloud.points.push_back(recorded_view_->points[i]);
      SaveCloud(dir_ + "scene_view.pcd", *recorded_view_);
    } else {
      scene_view = WorkView(world(), o_.seed);
      // the whole frame, organized (WIDTH x HEIGHT, NaN where a pixel has no return)
      SaveCloud(dir_ + "scene_view.pcd", sim::OrganizedCloud(scene_view));
    }
    outputs_["scene_view"] = "scene_view.pcd";
    diagnostics_.Progress("view", "the work sensor sees " + std::to_string(scene_view.cloud.size()) +
                                      " points; removing planes, clustering (" +
                                      base::FormatFixed(SecondsSince(t0), 1) + " s)");
    ExtractParams ep;
    ep.segment.seed = o_.seed;
    extracted_ = Extract(scene_view.cloud, model_O_, ep);
    // scored against the renderer's labels (ground truth, for scoring only)
    stages_["view"] = ViewBrief(extracted_, scene_view, scene().target_index, scene().work.X_WS);
    if (extracted_.found) {
      SaveCloud(dir_ + "view.pcd", extracted_.segment.object);
      outputs_["view"] = "view.pcd";
    }
    EndStage("view", t0);
    Emit(ViewTableLine(extracted_, scene_view.cloud.size()));
    if (!extracted_.found) {
      verdict_ = Verdict::kObjectNotFound;
      reason_ = "no cluster of the work sensor's view (" + std::to_string(scene_view.cloud.size()) +
                " points) fits the model with at least " + std::to_string(ExtractParams{}.min_object_points) +
                " points";
    }
  }

  // 4. align (paper §3): X_SM, so the model is known in the current pose
  void Align() {
    if (verdict_ != Verdict::kHeld) return;
    diagnostics_.Progress("run", "aligning the model to the partial view");
    const auto t0 = Clock::now();
    AlignStageParams ap;
    ap.align.method = o_.align_method;
    ap.align.seed = o_.seed;
    ap.align.threads = o_.threads;
    ap.align.model_cache.dir = o_.cache_dir;
    ap.tolerance = o_.tolerance;
    try {
      align_ = pipeline::Align(model_O_, extracted_.segment.object, ap, {scene().work.X_WS, scene().target().X_WO},
                               &diagnostics_);
    } catch (const base::InputError& err) {
      // the view is what the sensor saw, valid but too little to align (fewer points than one
      // feature neighbourhood): the object is not located
      stages_["align"] = {{"method", o_.align_method}, {"converged", false}, {"error", err.problem()}};
      Emit("  align     not possible: " + err.problem() + "\n");
      verdict_ = Verdict::kObjectNotLocated;
      reason_ = "alignment not possible: " + err.problem();
      return;
    }
    base::WriteJsonAtomic(dir_ + "alignment.json", AlignToJson(*align_, "model.pcd", "view.pcd", o_.wall_time));
    outputs_["alignment"] = "alignment.json";
    stages_["align"] = AlignBrief(*align_, o_.wall_time);
    stage_seconds_["align"] = SecondsSince(t0);
    Emit(AlignTableLine(*align_));
    placement_ = PlacementOf(*align_);
    if (!align_->result.converged) {
      verdict_ = Verdict::kObjectNotLocated;
      reason_ = "the alignment did not converge" +
                (align_->result.message.empty() ? std::string() : ": " + align_->result.message);
    }
  }

  // in place of view, extract and align: the model placed at the TRUE pose (a perfect alignment)
  void PlaceAtTruePose() { placement_ = PlacementAtTruePose(scene()); }

  // 5. plan (paper §4) on the model placed where the alignment put it, in W; the grasps in the TRUE
  // object frame O, so an alignment error shows up in physics as it would on a station
  void Plan() {
    if (verdict_ != Verdict::kHeld) return;
    diagnostics_.Progress("run", "planning grasps");
    const auto t0 = Clock::now();
    const PlanStageParams pp = PlanParamsForRun(world(), o_.top, o_.threads, o_.seed);
    plan_ = pipeline::Plan(model_O_, placement_, pp);
    base::WriteJsonAtomic(dir_ + "grasps.json", PlanToJson(*plan_, "model.pcd", o_.wall_time));
    outputs_["grasps"] = "grasps.json";
    stages_["plan"] = PlanBrief(*plan_, pp);
    EndStage("plan", t0);
    Emit(PlanTableLine(*plan_));
    grasps_ = &plan_->grasps;
    grasps_file_ = "grasps.json";
    if (!plan_->grasps.graspable || plan_->grasps.grasps.empty()) {
      verdict_ = Verdict::kNotGraspable;
      reason_ = plan_->stats.verdict.empty() ? "the planner found no grasp" : plan_->stats.verdict;
    }
  }

  // in place of the stages before: the grasps of a file (RunStages::kSimulate)
  void GivenGrasps() {
    grasps_ = &given_grasps_;
    grasps_file_ = o_.grasps_path;
  }

  // the pictures that do not depend on the trials (Fig. 5, Fig. 7, the scene without the hand), so
  // that a run killed during the trials leaves them
  void SnapshotsBeforeTrials() {
    si_.world = world_model_.get();
    si_.model_O = &model_O_;
    si_.view_S = &extracted_.segment.object;
    si_.align = align_ ? &*align_ : nullptr;
    si_.plan = plan_ ? &*plan_ : nullptr;
    if (!o_.snapshots) return;
    diagnostics_.Progress("run", "snapshots of the alignment, the grasps and the scene");
    const auto t0 = Clock::now();
    pictures_ = SaveSnapshotsBeforeTrials(o_.out_dir, si_, SnapshotSize());
    snapshot_seconds_ += SecondsSince(t0);
  }

  // 6. simulate: the trials in the zero-gravity world, against the true object; each row of the
  // table as soon as the trials up to it are done, in grasp order (with robustness samples, when the
  // samples are done: the rows carry the fraction held)
  void Simulate() {
    if (verdict_ != Verdict::kHeld) return;
    diagnostics_.Progress("run", "executing " + std::to_string(grasps_->grasps.size()) + " grasps in zero gravity");
    SimulateParams sp;
    sp.top = o_.stages == RunStages::kSimulate ? o_.top : 0;  // planned grasps are the top already
    sp.options = o_.simulate;
    sp.threads = o_.threads;
    sp.seed = o_.seed;
    Emit(TrialTableHeader(robust_));
    TrialDoneCallback row;
    if (!robust_) row = [&](size_t, const sim::TrialResult& r) { Emit(TrialTableRow(r, nullptr)); };
    const std::string source = o_.stages == RunStages::kSimulate ? o_.grasps_path : dir_ + "grasps.json";
    sim_ = pipeline::Simulate(world(), *grasps_, sp, source, &diagnostics_, row);
    if (robust_) {
      for (const auto& r : sim_->trials)
        Emit(TrialTableRow(r, sim_->robustness ? sim_->robustness->Find(r.index) : nullptr));
    }
    trials_text_ = base::WithVersion(SimulateToJson(*sim_, world(), grasps_file_, o_.wall_time)).dump(2) + "\n";
    base::WriteFileAtomic(dir_ + "trials.json", trials_text_);
    outputs_["trials"] = "trials.json";
    stages_["simulate"] = SimulateBrief(*sim_, o_.wall_time);
    stage_seconds_["simulate"] = sim_->wall_seconds;
    for (const auto& r : sim_->trials) trial_wall_seconds_.push_back(r.wall_seconds);
    if (sim_->best_held < 0) {
      verdict_ = Verdict::kNoneHeld;
      std::map<std::string, int> counts;
      for (const auto& r : sim_->trials) ++counts[sim::ToString(r.outcome)];
      reason_ = "none of " + std::to_string(sim_->trials.size()) + " trials held (";
      bool first = true;
      for (const auto& [name, n] : counts) {
        reason_ += (first ? "" : ", ") + std::to_string(n) + " " + name;
        first = false;
      }
      reason_ += ")";
    }
    Emit(SimulateTableLine(*sim_));
  }

  // 7. report: the pictures of the shown trial (and the scene again, with its hand)
  void SnapshotsAfterTrials() {
    if (!o_.snapshots) return;
    if (sim_) {
      diagnostics_.Progress("run", "snapshots of the hand");
      const auto t0 = Clock::now();
      si_.simulate = &*sim_;
      pictures_.update(SaveSnapshotsAfterTrials(o_.out_dir, si_, SnapshotSize()));
      snapshot_seconds_ += SecondsSince(t0);
    }
    stages_["snapshots"] = {{"images", pictures_}, {"seconds", Seconds(snapshot_seconds_)}};
    stage_seconds_["snapshots"] = snapshot_seconds_;
    for (auto& [k, v] : pictures_.items()) outputs_[k + "_png"] = v["file"];
  }

  // the page, then report.json (written last: a folder with it holds one whole run), the verdict line
  RunSummary Finish() {
    const int best = sim_ ? sim_->best_held : -1;
    const nlohmann::json best_json = best >= 0 ? nlohmann::json(best) : nlohmann::json(nullptr);
    const bool held = verdict_ == Verdict::kHeld;
    if (o_.report_page) {  // the interactive page (docs/report.md), from what the pictures draw
      si_.simulate = sim_ ? &*sim_ : nullptr;
      si_.trials_json = trials_text_.empty() ? nullptr : &trials_text_;
      outputs_["report_html"] = o_.report_page(
          o_.out_dir, si_,
          {{"scene", scene().path}, {"seed", o_.seed}, {"verdict", VerdictName(verdict_)}, {"best_trial", best_json}});
    }
    RunSummary out;
    out.verdict = verdict_;
    out.exit_code = held ? 0 : 3;
    report_["stages"] = stages_;
    report_["outputs"] = outputs_;
    report_["verdict"] = {{"result", VerdictName(verdict_)},
                          {"held", held},
                          {"best_trial", best_json},
                          {"exit_code", out.exit_code},
                          {"reason", held ? nlohmann::json(nullptr) : nlohmann::json(reason_)}};
    report_["wall_seconds"] = Seconds(SecondsSince(t_start_));
    out.report = base::WithVersion(std::move(report_));  // RunSummary::report is report.json as written
    base::WriteJsonAtomic(dir_ + "report.json", out.report);
    Emit(std::string("\nverdict: ") + VerdictName(verdict_) +
         (best >= 0 ? " (grasp #" + std::to_string(best) + ")" : "") + (held ? "" : ": " + reason_) + "; outputs in " +
         o_.out_dir + "/\n");
    out.table = std::move(table_);
    out.stage_seconds = std::move(stage_seconds_);
    out.trial_wall_seconds = std::move(trial_wall_seconds_);
    return out;
  }

 private:
  const sim::WorldModel& world() const { return *world_model_; }
  const sim::Scene& scene() const { return world_model_->scene(); }
  nlohmann::json Seconds(double s) const { return o_.wall_time ? nlohmann::json(s) : nlohmann::json(nullptr); }
  SnapshotParams SnapshotSize() const { return {o_.image_width, o_.image_height, true, o_.hand_geometry}; }

  // each line of the table to on_table as soon as it is known, and kept whole for RunSummary
  void Emit(const std::string& line) {
    table_ += line;
    if (on_table_) on_table_(line);
  }

  // the stage's seconds into its report fragment (null without wall time) and into the summary
  void EndStage(const char* stage, Clock::time_point t0) {
    const double s = SecondsSince(t0);
    stages_[stage]["seconds"] = Seconds(s);
    stage_seconds_[stage] = s;
  }

  // every input checked before any long work; the folder locked as soon as the scene reads, so that a
  // second run into it is refused at once
  void CheckInputsAndLockFolder() {
    sim::Scene loaded_scene = sim::LoadScene(o_.scene_path);
    if (o_.sensor_pose) loaded_scene.work.X_WS = *o_.sensor_pose;  // where the recorded view was seen from
    if (!o_.scene_view_path.empty()) {
      recorded_view_ = LoadCloud(o_.scene_view_path);
      size_t finite = 0;
      for (const auto& p : recorded_view_->points) finite += p.allFinite();
      if (finite == 0) throw base::InputError(o_.scene_view_path, "the recorded view has no finite point");
    }
    // the simulate stage's options over the scene's trial section (checked before the folder is made)
    robust_ = ResolveSimulation(loaded_scene, o_.simulate).robustness.samples > 0;
    struct stat dir_st {};
    const bool made_dir = ::stat(o_.out_dir.c_str(), &dir_st) != 0;
    base::MakeDirectory(o_.out_dir);
    lock_ = std::make_unique<base::RunFolderLock>(o_.out_dir, &diagnostics_);
    try {
      for (const std::string& f : RunOutputFiles()) base::CheckWritablePath(dir_ + f);
      world_model_ = sim::WorldModel::Compile(loaded_scene, &diagnostics_, sim::CompileOptions{o_.cache_dir});
      const double opening = world_model_->hand().max_opening_m();
      if (!(loaded_scene.planner.min_width_m < opening)) {
        char buf[160];
        std::snprintf(buf, sizeof buf, "planner.min_width %g m must be below the hand's opening of %g m",
                      loaded_scene.planner.min_width_m, opening);
        throw base::InputError(o_.scene_path, buf);
      }
      // before the files of an earlier run go: --model may name the model.pcd of one
      if (!o_.model_path.empty()) model_O_ = LoadModelCloud(o_.model_path);
      if (o_.stages == RunStages::kSimulate)
        given_grasps_ = base::GraspSetFromJson(base::ReadJsonFile(o_.grasps_path), o_.grasps_path);
    } catch (const base::InputError&) {
      if (made_dir) ::rmdir(o_.out_dir.c_str());  // only if still empty: a folder made for nothing
      throw;
    }
  }

  // the folder holds one run: what an earlier run left goes before the first write (docs/outputs.md)
  void ClearFolder() {
    // "removed 2 files of an earlier run (model.pcd, ...)"
    const auto note = [&](const std::vector<std::string>& files, const std::string& noun, const std::string& whose) {
      if (files.empty()) return;
      const bool one = files.size() == 1;
      diagnostics_.Progress("run", "removed " + std::to_string(files.size()) + " " + noun + (one ? "" : "s") + " " +
                                       whose + " (" + files.front() + (one ? ")" : ", ...)"));
    };
    note(RemoveStaleTemporaries(o_.out_dir), "temporary file", "left by a killed run");
    note(RemoveRunOutputs(o_.out_dir), "file", "of an earlier run");
  }

  void StartReport() {
    const sim::Scene& sc = scene();
    report_["scene"] = sc.path;
    report_["seed"] = o_.seed;
    report_["run_id"] = base::MakeRunId(sc.path, o_.seed, !o_.wall_time);
    report_["target"] = {{"name", world().target().name},
                         {"mesh", world().target().mesh_path},
                         {"X_WO", base::PoseToJson(sc.target().X_WO)},
                         {"body", sim::BodyModelJson(world().target())}};
    report_["hand"] = {{"urdf", sc.hand_urdf}, {"max_opening_m", world().hand().max_opening_m()}};
    Emit("graspsim run " + sc.path + " (seed " + std::to_string(o_.seed) + ")\n");
  }

  const RunOptions& o_;
  base::Diagnostics& diagnostics_;
  const TableSink& on_table_;
  const std::string dir_;  // the files of a run are named relative to its folder (as a chain run inside it names them)
  const Clock::time_point t_start_;
  std::unique_ptr<base::RunFolderLock> lock_;
  std::shared_ptr<const sim::WorldModel> world_model_;
  bool robust_ = false;
  base::PointCloud model_O_;
  ExtractResult extracted_;
  std::optional<AlignStageResult> align_;
  std::optional<Placement> placement_;
  std::optional<PlanStageResult> plan_;
  base::GraspSet given_grasps_;
  const base::GraspSet* grasps_ = nullptr;
  std::string grasps_file_;
  std::optional<SimulateResult> sim_;
  SnapshotInputs si_;
  nlohmann::json pictures_ = nlohmann::json::object();
  double snapshot_seconds_ = 0.0;
  std::string trials_text_;                        ///< trials.json as written (the report page embeds it from memory)
  std::optional<base::PointCloud> recorded_view_;  ///< RunOptions::scene_view_path, read before the folder is touched
  Verdict verdict_ = Verdict::kHeld;
  std::string reason_;  ///< one line: why the verdict is not held
  nlohmann::json report_, stages_ = nlohmann::json::object(), outputs_ = nlohmann::json::object();
  nlohmann::json stage_seconds_ = nlohmann::json::object();
  std::string table_;
  std::vector<double> trial_wall_seconds_;
};

}  // namespace

RunSummary Run(const RunOptions& options, base::Diagnostics& diagnostics, const TableSink& on_table) {
  RunState run(options, diagnostics, on_table);
  switch (options.stages) {
    case RunStages::kRun:
      run.Scan();
      run.ViewAndExtract();
      run.Align();
      run.Plan();
      break;
    case RunStages::kPlanSimulate:
      run.Scan();
      run.PlaceAtTruePose();
      run.Plan();
      break;
    case RunStages::kSimulate:
      run.GivenGrasps();
      break;
  }
  run.SnapshotsBeforeTrials();
  run.Simulate();
  run.SnapshotsAfterTrials();
  return run.Finish();
}

}  // namespace graspsim::pipeline
