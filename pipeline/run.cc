#include "pipeline/run.h"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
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

RunSummary Run(const RunOptions& o, base::Diagnostics& diagnostics, const TableSink& on_table) {
  const auto t_start = Clock::now();
  auto seconds = [&](double s) { return o.wall_time ? nlohmann::json(s) : nlohmann::json(nullptr); };
  // the files of a run are named relative to its folder (as a chain run inside it names them)
  const std::string dir = o.out_dir + "/";

  // inputs, all checked before any long work; the folder locked as soon as the scene reads, so
  // that a second run into it is refused at once
  const sim::Scene loaded_scene = sim::LoadScene(o.scene_path);
  // the simulate stage's options over the scene's trial section (checked before the folder is made)
  const SimulateSettings simulate_settings = ResolveSimulation(loaded_scene, o.simulate);
  const bool robust = simulate_settings.robustness.samples > 0;
  struct stat dir_st {};
  const bool made_dir = ::stat(o.out_dir.c_str(), &dir_st) != 0;
  base::MakeDirectory(o.out_dir);
  std::shared_ptr<const sim::WorldModel> world_model;
  base::PointCloud model_O;
  base::RunFolderLock lock(o.out_dir, &diagnostics);
  try {
    for (const std::string& f : RunOutputFiles()) base::CheckWritablePath(dir + f);
    world_model = sim::WorldModel::Compile(loaded_scene, &diagnostics, sim::CompileOptions{o.cache_dir});
    const double opening = world_model->hand().max_opening_m();
    if (!(loaded_scene.planner.min_width_m < opening)) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "planner.min_width %g m must be below the hand's opening of %g m",
                    loaded_scene.planner.min_width_m, opening);
      throw base::InputError(o.scene_path, buf);
    }
    // before the files of an earlier run go: --model may name the model.pcd of one
    if (!o.model_path.empty()) model_O = LoadModelCloud(o.model_path);
  } catch (const base::InputError&) {
    if (made_dir) ::rmdir(o.out_dir.c_str());  // only if still empty: a folder made for nothing
    throw;
  }
  const sim::WorldModel& world = *world_model;
  // the folder holds one run: what an earlier run left goes before the first write (docs/outputs.md)
  const std::vector<std::string> stale = RemoveStaleTemporaries(o.out_dir);
  if (!stale.empty())
    diagnostics.Progress("run", "removed " + std::to_string(stale.size()) + " temporary file" +
                                    (stale.size() == 1 ? "" : "s") + " left by a killed run (" + stale.front() +
                                    (stale.size() == 1 ? ")" : ", ...)"));
  const std::vector<std::string> earlier = RemoveRunOutputs(o.out_dir);
  if (!earlier.empty())
    diagnostics.Progress("run", "removed " + std::to_string(earlier.size()) + " file" +
                                    (earlier.size() == 1 ? "" : "s") + " of an earlier run (" + earlier.front() +
                                    (earlier.size() == 1 ? ")" : ", ...)"));
  const sim::Scene& scene = world.scene();
  nlohmann::json report, stages = nlohmann::json::object(), outputs = nlohmann::json::object();
  report["scene"] = scene.path;
  report["seed"] = o.seed;
  report["run_id"] = base::MakeRunId(scene.path, o.seed, !o.wall_time);
  report["target"] = {{"name", world.target().name},
                      {"mesh", world.target().mesh_path},
                      {"X_WO", base::PoseToJson(world.scene().target().X_WO)},
                      {"body", sim::BodyModelJson(world.target())}};
  report["hand"] = {{"urdf", scene.hand_urdf}, {"max_opening_m", world.hand().max_opening_m()}};
  Verdict verdict = Verdict::kHeld;
  // the table: each line to on_table as soon as it is known, and kept whole for RunSummary
  std::string table;
  const auto emit = [&](const std::string& line) {
    table += line;
    if (on_table) on_table(line);
  };
  emit("graspsim run " + scene.path + " (seed " + std::to_string(o.seed) + ")\n");

  // 1. scan: the six-sensor rig (paper §2), or a given model cloud
  diagnostics.Progress("run", "scanning " + world.target().name + " with the six-sensor rig");
  auto t0 = Clock::now();
  if (!o.model_path.empty()) {
    stages["scan"] = {{"source", o.model_path}, {"points", model_O.size()}};
  } else {
    const sim::ScanParams sp = ScanParamsFromScene(scene, o.seed, o.threads);
    sim::ScanResult scan = Scan(world.target().mesh_O, sp, &diagnostics);
    model_O = std::move(scan.model);
    nlohmann::json per_view = nlohmann::json::object();
    for (int i = 0; i < 6; ++i) per_view[std::string(1, sim::kRigSensorNames[i])] = scan.view_points[i];
    stages["scan"] = {{"source", "rig"},
                      {"points", model_O.size()},
                      {"fused_points", scan.fused_points},
                      {"view_points", per_view},
                      {"resolution_m", sp.resolution_m},
                      {"noise_mm", sp.noise_mm},
                      {"noise_model", sim::ToString(sp.sensor.noise_model)},
                      {"X_AO", base::PoseToJson(scan.X_AO)}};
  }
  SaveCloud(dir + "model.pcd", model_O);
  outputs["model"] = "model.pcd";
  stages["scan"]["seconds"] = seconds(SecondsSince(t0));
  emit("  scan      " + std::to_string(model_O.size()) + " model points (frame O)\n");

  // 2. view and 3. extract: the work sensor's view of the scene, the object's partial view in it
  diagnostics.Progress("run", "work sensor view and object extraction");
  t0 = Clock::now();
  const sim::DepthView scene_view = WorkView(world, o.seed);
  // the whole frame, organized (WIDTH x HEIGHT, NaN where a pixel has no return)
  SaveCloud(dir + "scene_view.pcd", sim::OrganizedCloud(scene_view));
  outputs["scene_view"] = "scene_view.pcd";
  diagnostics.Progress("view", "the work sensor sees " + std::to_string(scene_view.cloud.size()) +
                                   " points; removing planes, clustering (" + base::FormatFixed(SecondsSince(t0), 1) +
                                   " s)");
  ExtractParams ep;
  ep.segment.seed = o.seed;
  const ExtractResult extracted = Extract(scene_view.cloud, model_O, ep);
  nlohmann::json view_json = ExtractToJson(extracted, scene_view.cloud.size());
  // against the renderer's labels (ground truth, for scoring only)
  view_json.update(ScoreExtraction(extracted, scene_view.labels, scene.target_index));
  view_json["X_WS"] = base::PoseToJson(world.scene().work.X_WS);
  if (extracted.found) {
    SaveCloud(dir + "view.pcd", extracted.segment.object);
    outputs["view"] = "view.pcd";
  }
  view_json["seconds"] = seconds(SecondsSince(t0));
  stages["view"] = view_json;
  emit("  view      " + std::to_string(scene_view.cloud.size()) + " points seen, " +
       std::to_string(extracted.segment.object.size()) + " on the object (" +
       std::to_string(extracted.segment.planes_removed) + " planes removed)\n");

  // 4. align (paper §3): X_SM, so the model is known in the current pose
  std::optional<AlignStageResult> align;
  if (!extracted.found) {
    verdict = Verdict::kObjectNotFound;
  } else {
    diagnostics.Progress("run", "aligning the model to the partial view");
    AlignStageParams ap;
    ap.align.method = o.align_method;
    ap.align.seed = o.seed;
    ap.align.threads = o.threads;
    ap.align.model_cache.dir = o.cache_dir;
    ap.tolerance = o.tolerance;
    try {
      align = Align(model_O, extracted.segment.object, ap, {world.scene().work.X_WS, world.scene().target().X_WO},
                    &diagnostics);
    } catch (const base::InputError& err) {
      // the view is what the sensor saw, valid but too little to align (fewer
      // points than one feature neighbourhood): the object is not located
      stages["align"] = {{"method", o.align_method}, {"converged", false}, {"error", err.problem()}};
      emit("  align     not possible: " + err.problem() + "\n");
      verdict = Verdict::kObjectNotLocated;
    }
  }
  if (align) {
    base::WriteJsonAtomic(dir + "alignment.json", AlignToJson(*align, "model.pcd", "view.pcd", o.wall_time));
    outputs["alignment"] = "alignment.json";
    const AlignResult& a = align->result;
    const AlignError& e = *align->error;
    stages["align"] = {{"method", a.method},
                       {"converged", a.converged},
                       {"fitness", a.fitness},
                       {"rmse_m", a.rmse_m},
                       {"ambiguous", a.ambiguous},
                       {"confidence", a.confidence},
                       {"error_translation_m", e.translation_m},
                       {"error_rotation_deg", e.rotation_deg},
                       {"add_m", e.add_m},
                       {"add_s_m", e.add_s_m},
                       {"within_tolerance", e.within_tolerance},
                       {"seconds", seconds(a.seconds)}};
    emit(std::string("  align     ") + (a.converged ? "converged" : "NOT converged") + ", error " +
         base::FormatFixed(e.translation_m * 1000, 1) + " mm, " + base::FormatFixed(e.rotation_deg, 2) +
         " deg, ADD-S " + base::FormatFixed(e.add_s_m * 1000, 1) + " mm" +
         (e.within_tolerance ? "" : " (outside tolerance)") + ", fitness " + base::FormatFixed(a.fitness, 2) +
         (a.ambiguous ? " (ambiguous)" : "") + "\n");
    if (!a.converged) verdict = Verdict::kObjectNotLocated;
  }

  // 5. plan (paper §4) on the model placed where the alignment put it, in W;
  // the grasps in the TRUE object frame O, so an alignment error shows up in
  // physics as it would on a station
  std::optional<PlanStageResult> plan;
  if (verdict == Verdict::kHeld) {
    diagnostics.Progress("run", "planning grasps");
    t0 = Clock::now();
    PlanStageParams pp;
    pp.planner.friction = world.planner_friction();
    pp.planner.top = o.top > 0 ? o.top : scene.planner.top;
    pp.planner.min_width_m = scene.planner.min_width_m;
    pp.planner.max_width_m = world.hand().max_opening_m();
    pp.planner.threads = o.threads;
    pp.planner.seed = o.seed;
    pp.frame = "O";
    plan = Plan(model_O, PlacementOf(*align), pp);
    base::WriteJsonAtomic(dir + "grasps.json", PlanToJson(*plan, "model.pcd", o.wall_time));
    outputs["grasps"] = "grasps.json";
    const base::GraspSet& g = plan->grasps;
    stages["plan"] = {{"graspable", g.graspable},
                      {"grasps", g.grasps.size()},
                      {"best_angle_rad", plan->stats.best_angle_rad},
                      {"pairs_accepted", plan->stats.pairs_accepted},
                      {"resolution_m", g.resolution_m},
                      {"max_width_m", pp.planner.max_width_m},
                      {"verdict", plan->stats.verdict},
                      {"seconds", seconds(SecondsSince(t0))}};
    emit("  plan      " + std::to_string(g.grasps.size()) + " grasps, best angle " +
         base::FormatFixed(plan->stats.best_angle_rad, 4) + " rad" + (g.graspable ? "" : " (not graspable)") + "\n");
    if (!g.graspable || g.grasps.empty()) verdict = Verdict::kNotGraspable;
  }

  // the pictures that do not depend on the trials (Fig. 5, Fig. 7, the scene without the hand),
  // so that a run killed during the trials leaves them
  SnapshotInputs si;
  si.world = &world;
  si.model_O = &model_O;
  si.view_S = &extracted.segment.object;
  si.align = align ? &*align : nullptr;
  si.plan = plan ? &*plan : nullptr;
  const SnapshotParams snapshot_size{o.image_width, o.image_height, true, o.hand_geometry};
  nlohmann::json pics = nlohmann::json::object();
  double snapshot_seconds = 0.0;
  if (o.snapshots) {
    diagnostics.Progress("run", "snapshots of the alignment, the grasps and the scene");
    t0 = Clock::now();
    pics = SaveSnapshotsBeforeTrials(o.out_dir, si, snapshot_size);
    snapshot_seconds += SecondsSince(t0);
  }

  // 6. simulate: the trials in the zero-gravity world, against the true object;
  // each row of the table as soon as the trials up to it are done, in grasp order; the slip columns
  // are the larger of the slip from the end of close (the moment the grasp formed, as the hand
  // pictures show it) and from the end of settle: the verdict holds both to the tolerances
  std::optional<SimulateResult> sim;
  if (verdict == Verdict::kHeld) {
    diagnostics.Progress("run", "executing " + std::to_string(plan->grasps.grasps.size()) + " grasps in zero gravity");
    SimulateParams sp;
    sp.options = o.simulate;
    sp.threads = o.threads;
    sp.seed = o.seed;
    // with robustness a `robust` column (the fraction held); its rows come when the samples are done
    emit(std::string("\n  #  outcome      width_mm  grasp    angle_rad  slip_mm  slip_deg  min_force_N  ") +
         (robust ? "robust  " : "") + "phase\n");
    const auto row_text = [](const sim::TrialResult& r, const sim::GraspRobustness* gr) {
      char line[256], fraction[16] = "";
      if (gr != nullptr) std::snprintf(fraction, sizeof fraction, "%6.2f  ", gr->fraction);
      std::snprintf(line, sizeof line, "  %-2d %-12s %8.1f  %-7s  %9.4f  %7.2f  %8.2f  %11.2f  %s%s\n", r.index,
                    sim::ToString(r.outcome), r.grasp_O.width_m * 1000, sim::ToString(r.grasp_type),
                    r.grasp_O.angle_rad, std::max(r.max_slip_m, r.max_slip_from_close_m) * 1000,
                    std::max(r.max_slip_rad, r.max_slip_from_close_rad) * 180 / M_PI, r.min_normal_force_n, fraction,
                    r.failed_phase == sim::Phase::kNone ? "-" : sim::ToString(r.failed_phase));
      return std::string(line);
    };
    TrialDoneCallback row;
    if (!robust) row = [&](size_t, const sim::TrialResult& r) { emit(row_text(r, nullptr)); };
    sim = Simulate(world, plan->grasps, sp, dir + "grasps.json", &diagnostics, row);
    if (robust) {
      for (const auto& r : sim->trials) {
        const sim::GraspRobustness* gr = sim->robustness ? sim->robustness->Find(r.index) : nullptr;
        emit(row_text(r, gr));
      }
    }
    base::WriteJsonAtomic(dir + "trials.json", SimulateToJson(*sim, world, "grasps.json", o.wall_time));
    outputs["trials"] = "trials.json";
    double sim_total = 0.0;
    for (const auto& r : sim->trials) sim_total += r.sim_seconds;
    stages["simulate"] = {{"trials", sim->trials.size()},
                          {"outcomes", sim::OutcomeCounts(sim->trials)},
                          {"best_held", sim->best_held >= 0 ? nlohmann::json(sim->best_held) : nlohmann::json(nullptr)},
                          {"sim_seconds", sim_total},
                          {"seconds", seconds(sim->wall_seconds)}};
    if (sim->best_held < 0) verdict = Verdict::kNoneHeld;
    std::string robust_note;
    if (sim->robustness) {
      int samples_held = 0;
      for (const auto& g : sim->robustness->grasps) samples_held += g.held;
      robust_note = "; robustness " + std::to_string(sim->robustness->params.samples) + " samples per grasp, " +
                    std::to_string(samples_held) + " of " +
                    std::to_string(sim->robustness->params.samples * sim->trials.size()) + " held" +
                    (sim->robustness->params.best_by_robustness ? ", best by robustness" : "");
    }
    emit("  simulate  " + std::to_string(sim->trials.size()) + " trials, " + std::to_string(sim->held) + " held" +
         robust_note + "\n");
  }

  // 7. report: the pictures of the shown trial (and the scene again, with its hand), report.json
  if (o.snapshots) {
    if (sim) {
      diagnostics.Progress("run", "snapshots of the hand");
      t0 = Clock::now();
      si.simulate = &*sim;
      pics.update(SaveSnapshotsAfterTrials(o.out_dir, si, snapshot_size));
      snapshot_seconds += SecondsSince(t0);
    }
    stages["snapshots"] = {{"images", pics}, {"seconds", seconds(snapshot_seconds)}};
    for (auto& [k, v] : pics.items()) outputs[k + "_png"] = v["file"];
  }
  const int best = sim ? sim->best_held : -1;
  const bool held = verdict == Verdict::kHeld;
  if (o.report_page) {  // the interactive page (docs/report.md), from what the pictures draw
    si.simulate = sim ? &*sim : nullptr;
    outputs["report_html"] =
        o.report_page(o.out_dir, si,
                      {{"scene", scene.path},
                       {"seed", o.seed},
                       {"verdict", VerdictName(verdict)},
                       {"best_trial", best >= 0 ? nlohmann::json(best) : nlohmann::json(nullptr)}});
  }
  RunSummary out;
  out.verdict = verdict;
  out.exit_code = held ? 0 : 3;
  report["stages"] = stages;
  report["outputs"] = outputs;
  report["verdict"] = {{"result", VerdictName(verdict)},
                       {"held", held},
                       {"best_trial", best >= 0 ? nlohmann::json(best) : nlohmann::json(nullptr)},
                       {"exit_code", out.exit_code}};
  report["wall_seconds"] = seconds(SecondsSince(t_start));
  report = base::WithVersion(std::move(report));  // RunSummary::report is report.json as written
  base::WriteJsonAtomic(dir + "report.json", report);
  emit(std::string("\nverdict: ") + VerdictName(verdict) + (best >= 0 ? " (grasp #" + std::to_string(best) + ")" : "") +
       "; outputs in " + o.out_dir + "/\n");
  out.report = report;
  out.table = std::move(table);
  return out;
}

}  // namespace graspsim::pipeline
