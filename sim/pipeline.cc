#include "sim/pipeline.h"

#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "planner/align.h"
#include "planner/error.h"
#include "planner/grasp_search.h"
#include "planner/io.h"
#include "planner/pose.h"
#include "planner/progress.h"
#include "planner/segment.h"
#include "sim/bullet_hand.h"
#include "sim/depth_sensor.h"
#include "sim/rig.h"
#include "sim/scene_render.h"
#include "sim/trial.h"
#include "sim/trial_report.h"
#include "sim/world_model.h"

namespace graspsim::sim {

namespace {

using Clock = std::chrono::steady_clock;

double Since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }


void MakeDirectory(const std::string& dir) {
  struct stat st {};
  if (::stat(dir.c_str(), &st) == 0) {
    if (!S_ISDIR(st.st_mode)) throw InputError(dir, "exists and is not a folder");
    return;
  }
  if (::mkdir(dir.c_str(), 0775) != 0) throw InputError(dir, "cannot create the output folder");
}

// a grasp planned in W, expressed in the frame O of a body at X_WO
Grasp GraspInObject(const Grasp& g_W, const Eigen::Isometry3d& X_WO) {
  const Eigen::Isometry3d X_OW = X_WO.inverse();
  Grasp g = g_W;
  g.p = X_OW * g_W.p;
  g.t = X_OW * g_W.t;
  g.normal_p = X_OW.linear() * g_W.normal_p;
  g.normal_t = X_OW.linear() * g_W.normal_t;
  g.approach = X_OW.linear() * g_W.approach;
  g.X_CG = X_OW * g_W.X_CG;
  return g;
}

// mean distance of the model's points under two poses (ADD), metres
double AverageDistance(const PointCloud& model_O, const Eigen::Isometry3d& X_a, const Eigen::Isometry3d& X_b) {
  if (model_O.empty()) return 0.0;
  double sum = 0.0;
  for (const auto& p : model_O.points) sum += (X_a * p.cast<double>() - X_b * p.cast<double>()).norm();
  return sum / static_cast<double>(model_O.size());
}

// ADD-S: mean distance from each model point under X_a to the nearest model
// point under X_b (symmetric objects score 0 for an equivalent pose), on an
// evenly spaced subset of at most 600 points
double AverageSymmetricDistance(const PointCloud& model_O, const Eigen::Isometry3d& X_a, const Eigen::Isometry3d& X_b) {
  if (model_O.empty()) return 0.0;
  std::vector<Eigen::Vector3d> b;
  b.reserve(model_O.size());
  for (const auto& p : model_O.points) b.push_back(X_b * p.cast<double>());
  const size_t step = std::max<size_t>(1, model_O.size() / 600);
  double sum = 0.0;
  size_t n = 0;
  for (size_t i = 0; i < model_O.size(); i += step, ++n) {
    const Eigen::Vector3d a = X_a * model_O.points[i].cast<double>();
    double best = 1e300;
    for (const auto& q : b) best = std::min(best, (a - q).squaredNorm());
    sum += std::sqrt(best);
  }
  return sum / static_cast<double>(n);
}

Eigen::AlignedBox3d CloudBounds(const PointCloud& c, const Eigen::Isometry3d& X) {
  Eigen::AlignedBox3d b;
  for (const auto& p : c.points) b.extend(X * p.cast<double>());
  return b;
}

struct Snapshotter {
  Renderer renderer;
  int width, height;
  Snapshotter(int w, int h) : renderer(w, h), width(w), height(h) {}
  // frames the items drawn so far from `view_dir`, saves out_dir/name
  nlohmann::json Save(const std::string& out_dir, const std::string& name, const Eigen::Vector3d& view_dir,
                      const Eigen::Vector3d& up, const Eigen::AlignedBox3d* frame_box = nullptr) {
    const Eigen::AlignedBox3d box = frame_box ? *frame_box : renderer.Bounds();
    Camera cam = FramingCamera(box, width, height, view_dir, up);
    // see what lies beyond the framed box too (walls behind the object)
    cam.far_m = std::max(cam.far_m, 8.0);
    const Image img = renderer.RenderColor(cam);
    SavePng(out_dir + "/" + name, img);
    renderer.Clear();
    return {{"file", name}, {"width", img.width}, {"height", img.height}, {"X_WC", PoseToJson(cam.X_WC)}};
  }
};

// a view direction that is not parallel to `up`
Eigen::Vector3d SafeView(Eigen::Vector3d d, const Eigen::Vector3d& up) {
  d.normalize();
  if (std::abs(d.dot(up.normalized())) > 0.95) d = (d + 0.5 * up.unitOrthogonal()).normalized();
  return d;
}

std::string Fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

}  // namespace

RunSummary RunPipeline(const RunOptions& o) {
  const auto t_start = Clock::now();
  RunSummary out;
  nlohmann::json report;
  nlohmann::json stages = nlohmann::json::object();
  auto seconds = [&](double s) { return o.wall_time ? nlohmann::json(s) : nlohmann::json(nullptr); };

  // inputs, all checked before any long work
  const Scene scene = LoadScene(o.scene_path);
  std::vector<std::string> warnings;
  const std::shared_ptr<const WorldModel> world = WorldModel::Compile(scene, &warnings);
  for (const auto& w : warnings) Warn(w);  // unless --quiet
  const HandModel& hand = world->hand();
  MakeDirectory(o.out_dir);
  CheckWritablePath(o.out_dir + "/report.json");
  const SceneObject& target = scene.target();
  const TriangleMesh& target_mesh_O = world->target().mesh_O;
  const Eigen::Isometry3d X_WO_true = target.X_WO;
  const Eigen::Isometry3d X_WS = scene.work.X_WS;
  report["scene"] = scene.path;
  report["seed"] = o.seed;
  report["target"] = {{"name", target.name}, {"mesh", target.mesh}, {"X_WO", PoseToJson(X_WO_true)}};
  report["hand"] = {{"urdf", scene.hand_urdf}, {"max_opening_m", hand.max_opening_m()}};
  nlohmann::json outputs = nlohmann::json::object();
  std::string verdict = "held";
  std::ostringstream table;
  table << "graspsim run " << scene.path << " (seed " << o.seed << ")\n";

  // 1. model: the six-sensor rig scan (paper §2), or a given model cloud
  ReportProgress("run", "scanning " + target.name + " with the six-sensor rig");
  auto t0 = Clock::now();
  PointCloud model_O;
  nlohmann::json scan_json;
  if (!o.model_path.empty()) {
    model_O = LoadCloud(o.model_path);
    RemoveNonFinite(model_O);
    ValidateCloud(model_O, o.model_path, 100);
    scan_json = {{"source", o.model_path}, {"points", model_O.size()}};
  } else {
    ScanParams sp;
    sp.cube_side_m = scene.rig.cube_side_m;
    sp.noise_mm = scene.rig.noise_mm;
    sp.resolution_m = scene.rig.resolution_m;
    sp.seed = o.seed;
    sp.threads = o.threads;
    const ScanResult scan = ScanMesh(target_mesh_O, sp);
    model_O = scan.model;
    nlohmann::json per_view = nlohmann::json::object();
    for (int i = 0; i < 6; ++i) per_view[std::string(1, kRigSensorNames[i])] = scan.view_points[i];
    scan_json = {{"source", "rig"},
                 {"points", model_O.size()},
                 {"fused_points", scan.fused_points},
                 {"view_points", per_view},
                 {"resolution_m", sp.resolution_m},
                 {"noise_mm", sp.noise_mm},
                 {"X_AO", PoseToJson(scan.X_AO)}};
  }
  SaveCloud(o.out_dir + "/model.pcd", model_O);
  outputs["model"] = "model.pcd";
  scan_json["seconds"] = seconds(Since(t0));
  stages["scan"] = scan_json;
  table << "  scan      " << model_O.size() << " model points (frame O)\n";

  // 2. the work sensor's view of the scene, and the object's partial view in it
  ReportProgress("run", "work sensor view and object extraction");
  t0 = Clock::now();
  DepthView scene_view;
  {
    DepthSensorParams dp;
    dp.noise_mm = scene.work.noise_mm;
    Renderer sensor(dp.width, dp.height);
    AddSceneToRenderer(sensor, *world, SceneDrawOptions{});
    scene_view = CaptureDepthViewLabelled(sensor, X_WS, dp, o.seed * 7919 + 17);
  }
  SaveCloud(o.out_dir + "/scene_view.pcd", scene_view.cloud);
  outputs["scene_view"] = "scene_view.pcd";
  SegmentParams seg;
  seg.model_diameter_m = ModelDiameter(model_O);
  seg.seed = o.seed;
  const SegmentResult extracted = ExtractObjectView(scene_view.cloud, seg);
  size_t target_in_view = 0, target_kept = 0;
  for (int l : scene_view.labels) target_in_view += l == scene.target_index;
  for (int i : extracted.indices) target_kept += scene_view.labels[i] == scene.target_index;
  nlohmann::json view_json = {
      {"scene_points", scene_view.cloud.size()},
      {"object_points", extracted.object.size()},
      {"planes_removed", extracted.planes_removed},
      {"plane_points_removed", extracted.plane_points_removed},
      {"clusters", extracted.clusters},
      {"found", extracted.found},
      // against the renderer's labels (ground truth, for scoring only)
      {"precision", extracted.indices.empty() ? 0.0 : double(target_kept) / double(extracted.indices.size())},
      {"recall", target_in_view == 0 ? 0.0 : double(target_kept) / double(target_in_view)},
      {"X_WS", PoseToJson(X_WS)}};
  if (extracted.found) {
    SaveCloud(o.out_dir + "/view.pcd", extracted.object);
    outputs["view"] = "view.pcd";
  }
  view_json["seconds"] = seconds(Since(t0));
  stages["view"] = view_json;
  table << "  view      " << scene_view.cloud.size() << " points seen, " << extracted.object.size()
        << " on the object (" << extracted.planes_removed << " planes removed)\n";

  // 3. alignment (paper §3): X_SM, so the model is known in the current pose
  AlignResult align;
  Eigen::Isometry3d X_WO_est = Eigen::Isometry3d::Identity();
  if (!extracted.found || extracted.object.size() < 30) {
    verdict = "object_not_found";
  } else {
    ReportProgress("run", "aligning the model to the partial view");
    AlignParams ap;
    ap.method = o.align_method;
    ap.seed = o.seed;
    ap.threads = o.threads;
    align = AlignModelToView(model_O, extracted.object, ap);
    X_WO_est = X_WS * align.X_SM;
    nlohmann::json aj = AlignResultToJson(align);
    const double et = (X_WO_est.translation() - X_WO_true.translation()).norm();
    const double er = RotationAngleBetween(X_WO_est, X_WO_true) * 180.0 / M_PI;
    const double add = AverageDistance(model_O, X_WO_est, X_WO_true);
    const double adds = AverageSymmetricDistance(model_O, X_WO_est, X_WO_true);
    const double diameter = ModelDiameter(model_O);
    // correct: the pose itself, or a pose the object's symmetry cannot tell apart
    const bool ok = (et <= o.align_tol_translation_m && er <= o.align_tol_rotation_deg) ||
                    adds <= o.align_tol_adds_fraction * diameter;
    aj["X_WS"] = PoseToJson(X_WS);
    aj["X_WO_estimated"] = PoseToJson(X_WO_est);
    aj["X_WO_true"] = PoseToJson(X_WO_true);
    aj["error"] = {{"translation_m", et},
                   {"rotation_deg", er},
                   {"add_m", add},
                   {"add_s_m", adds},
                   {"tolerance",
                    {{"translation_m", o.align_tol_translation_m},
                     {"rotation_deg", o.align_tol_rotation_deg},
                     {"add_s_m", o.align_tol_adds_fraction * diameter}}},
                   {"within_tolerance", ok}};
    if (!o.wall_time)
      for (const char* k : {"seconds", "seconds_features", "seconds_coarse", "seconds_refine"}) aj[k] = nullptr;
    aj.erase("threads");  // the result does not depend on it
    WriteJsonAtomic(o.out_dir + "/alignment.json", aj);
    outputs["alignment"] = "alignment.json";
    stages["align"] = {{"method", align.method},
                       {"converged", align.converged},
                       {"fitness", align.fitness},
                       {"rmse_m", align.rmse_m},
                       {"ambiguous", align.ambiguous},
                       {"error_translation_m", et},
                       {"error_rotation_deg", er},
                       {"add_m", add},
                       {"add_s_m", adds},
                       {"within_tolerance", ok},
                       {"seconds", seconds(align.seconds)}};
    table << "  align     " << (align.converged ? "converged" : "NOT converged") << ", error " << Fixed(et * 1000, 1)
          << " mm, " << Fixed(er, 2) << " deg, ADD-S " << Fixed(adds * 1000, 1) << " mm"
          << (ok ? "" : " (outside tolerance)") << ", fitness " << Fixed(align.fitness, 2)
          << (align.ambiguous ? " (ambiguous)" : "") << "\n";
    if (!align.converged) verdict = "object_not_located";
  }

  // 4. grasp planning (paper §4) on the model placed where alignment put it
  GraspSet grasps_O;
  if (verdict == "held") {
    ReportProgress("run", "planning grasps");
    t0 = Clock::now();
    const PointCloud model_W = TransformCloud(model_O, X_WO_est.matrix());
    PlanParams pp;
    pp.friction = world->planner_friction();
    pp.top = o.top > 0 ? o.top : scene.planner.top;
    pp.min_width_m = scene.planner.min_width_m;
    pp.max_width_m = hand.max_opening_m();
    pp.threads = o.threads;
    pp.seed = o.seed;
    pp.frame = "W";
    PlanStats ps;
    const GraspSet grasps_W = PlanGrasps(model_W, pp, &ps);
    // executed against the true object: expressed in its true frame O, so an
    // alignment error shows up in physics as it would on a station
    grasps_O = grasps_W;
    grasps_O.frame = "O";
    for (auto& g : grasps_O.grasps) g = GraspInObject(g, X_WO_true);
    if (!o.wall_time) grasps_O.seconds = 0.0;
    nlohmann::json gj = GraspSetToJson(grasps_O);
    gj["planned_in"] = "W, on the model placed at X_WO_estimated; expressed here in the true object frame O";
    gj["X_WO_estimated"] = PoseToJson(X_WO_est);
    gj["verdict"] = ps.verdict;
    WriteJsonAtomic(o.out_dir + "/grasps.json", gj);
    outputs["grasps"] = "grasps.json";
    stages["plan"] = {{"graspable", grasps_O.graspable},
                      {"grasps", grasps_O.grasps.size()},
                      {"best_angle_rad", ps.best_angle_rad},
                      {"pairs_accepted", ps.pairs_accepted},
                      {"resolution_m", grasps_O.resolution_m},
                      {"max_width_m", pp.max_width_m},
                      {"verdict", ps.verdict},
                      {"seconds", seconds(Since(t0))}};
    table << "  plan      " << grasps_O.grasps.size() << " grasps, best angle " << Fixed(ps.best_angle_rad, 4)
          << " rad" << (grasps_O.graspable ? "" : " (not graspable)") << "\n";
    if (!grasps_O.graspable || grasps_O.grasps.empty()) verdict = "not_graspable";
  }

  // 5. trials in the zero-gravity world, against the true object
  std::vector<TrialResult> trials;
  int best = -1;
  if (verdict == "held") {
    ReportProgress("run", "executing " + std::to_string(grasps_O.grasps.size()) + " grasps in zero gravity");
    t0 = Clock::now();
    const TrialParams tp = TrialParamsFromScene(scene);
    trials = RunTrials(*world, grasps_O.grasps, tp, o.threads);
    if (o.margin)
      for (auto& r : trials)
        if (r.outcome == Outcome::kHeld) r.margin_m_s2 = HoldingMargin(*world, grasps_O.grasps[r.index], tp);
    const double wall = Since(t0);
    WriteJsonAtomic(o.out_dir + "/trials.json", TrialsDocument(*world, tp, trials, o.seed, o.wall_time, wall));
    outputs["trials"] = "trials.json";
    best = BestHeldTrial(trials);
    double sim_total = 0.0;
    for (const auto& r : trials) sim_total += r.sim_seconds;
    stages["simulate"] = {{"trials", trials.size()},
                          {"outcomes", OutcomeCounts(trials)},
                          {"best_held", best >= 0 ? nlohmann::json(best) : nlohmann::json(nullptr)},
                          {"sim_seconds", sim_total},
                          {"seconds", seconds(wall)}};
    if (best < 0) verdict = "none_held";
    table << "  simulate  " << trials.size() << " trials, " << OutcomeCounts(trials)[ToString(Outcome::kHeld)].get<int>() << " held\n\n";
    table << "  #  outcome      width_mm  angle_rad  slip_mm  slip_deg  min_force_N  phase\n";
    for (const auto& r : trials) {
      char line[256];
      std::snprintf(line, sizeof line, "  %-2d %-12s %8.1f  %9.4f  %7.2f  %8.2f  %11.2f  %s\n", r.index, ToString(r.outcome),
                    r.grasp_O.width_m * 1000, r.grasp_O.angle_rad, r.max_slip_m * 1000, r.max_slip_rad * 180 / M_PI,
                    r.min_normal_force_n, r.failed_phase == Phase::kNone ? "-" : ToString(r.failed_phase));
      table << line;
    }
  }

  // 6. pictures: the paper's Fig. 5 and Fig. 7, the hand on the object, the scene
  if (o.snapshots) {
    ReportProgress("run", "snapshots");
    t0 = Clock::now();
    Snapshotter snap(o.image_width, o.image_height);
    // point sizes follow the image size (3 px at 1280 wide)
    const float px = std::max(1.0f, static_cast<float>(o.image_width) / 430.0f);
    nlohmann::json pics = nlohmann::json::object();
    const Eigen::Vector3d up_S(0, -1, 0);
    if (!extracted.object.empty() && stages.contains("align")) {
      // Fig. 5: grey model beside the view, red partial view, green aligned model (frame S)
      const double d = ModelDiameter(model_O);
      Eigen::Vector3d c_view = Eigen::Vector3d::Zero();
      for (const auto& p : extracted.object.points) c_view += p.cast<double>();
      c_view /= static_cast<double>(extracted.object.size());
      Eigen::Isometry3d X_S_grey = Eigen::Isometry3d::Identity();
      X_S_grey.translation() = c_view + Eigen::Vector3d(-1.4 * d, 0, 0);
      snap.renderer.AddPoints(model_O, X_S_grey, {0.55f, 0.55f, 0.55f}, px);
      snap.renderer.AddPoints(extracted.object, Eigen::Isometry3d::Identity(), {0.9f, 0.1f, 0.1f}, 1.3f * px);
      snap.renderer.AddPoints(model_O, align.X_SM, {0.1f, 0.75f, 0.2f}, 0.7f * px);
      pics["alignment"] = snap.Save(o.out_dir, "alignment.png", SafeView({0.3, -0.35, 1.0}, up_S), up_S);
    }
    if (!grasps_O.grasps.empty()) {
      // Fig. 7: green model cloud, red spheres on the grasp points, black force arrows (in W)
      snap.renderer.SetBackground({1.f, 1.f, 1.f});
      snap.renderer.AddPoints(model_O, X_WO_est, {0.1f, 0.7f, 0.2f}, px);
      for (size_t i = 0; i < grasps_O.grasps.size(); ++i) {
        const Grasp g = GraspInObject(grasps_O.grasps[i], X_WO_true.inverse());  // back to W
        const double r = (i == 0 ? 0.05 : 0.03) * ModelDiameter(model_O);
        for (const auto& [p, n] : {std::make_pair(g.p, g.normal_p), std::make_pair(g.t, g.normal_t)}) {
          snap.renderer.AddSphere(p, r, {0.9f, 0.05f, 0.05f});
          if (i < 3) snap.renderer.AddArrow(p + 0.05 * n, p + 0.006 * n, 0.0015, {0.05f, 0.05f, 0.05f});
        }
      }
      const Grasp g0 = GraspInObject(grasps_O.grasps[0], X_WO_true.inverse());
      pics["grasps"] = snap.Save(o.out_dir, "grasps.png", SafeView(-g0.approach + 0.3 * (g0.t - g0.p).normalized().cross(g0.approach), Eigen::Vector3d::UnitZ()), Eigen::Vector3d::UnitZ());
      snap.renderer.SetBackground({0.12f, 0.13f, 0.16f});
    }
    const TrialResult* shown = nullptr;
    for (const auto& r : trials)
      if (r.index == best) shown = &r;
    if (shown == nullptr && !trials.empty()) shown = &trials.front();
    if (shown != nullptr) {
      const Eigen::Vector3d approach_W = shown->X_WH_grasp.linear() * hand.X_GH().inverse().linear().col(2);
      const Eigen::Vector3d side_W = X_WO_true.linear() * (shown->grasp_O.t - shown->grasp_O.p).normalized();
      const Eigen::Vector3d view = SafeView(side_W.cross(approach_W) + 0.5 * approach_W - 0.3 * Eigen::Vector3d::UnitZ(),
                                            Eigen::Vector3d::UnitZ());
      for (const auto& [snapshot, name] : {std::make_pair(&shown->after_close, "hand_closed.png"),
                                           std::make_pair(&shown->after_disturb, "hand_disturbed.png")}) {
        if (!snapshot->valid) continue;
        snap.renderer.AddMesh(target_mesh_O, snapshot->X_WO, {0.85f, 0.55f, 0.15f});
        AddHandShapes(snap.renderer, snapshot->hand_shapes, {0.75f, 0.77f, 0.8f});
        pics[std::string(name).substr(0, std::string(name).size() - 4)] =
            snap.Save(o.out_dir, name, view, Eigen::Vector3d::UnitZ());
      }
    }
    // the scene: station structure, the object, the sensor and the hand of the shown trial
    {
      AddSceneToRenderer(snap.renderer, *world, SceneDrawOptions{});
      snap.renderer.AddSphere(X_WS.translation(), 0.03, {0.2f, 0.4f, 0.95f});
      snap.renderer.AddArrow(X_WS.translation(), X_WS * Eigen::Vector3d(0, 0, 0.25), 0.008, {0.2f, 0.4f, 0.95f});
      if (shown != nullptr && shown->after_close.valid) AddHandShapes(snap.renderer, shown->after_close.hand_shapes, {0.75f, 0.77f, 0.8f});
      Eigen::AlignedBox3d box = CloudBounds(model_O, X_WO_true);
      box.extend(X_WS.translation());
      pics["scene"] = snap.Save(o.out_dir, "scene.png", SafeView({0.55, 0.9, -0.5}, Eigen::Vector3d::UnitZ()),
                                Eigen::Vector3d::UnitZ(), &box);
    }
    stages["snapshots"] = {{"images", pics}, {"seconds", seconds(Since(t0))}};
    for (auto& [k, v] : pics.items()) outputs[k + "_png"] = v["file"];
  }

  // 7. the report
  out.exit_code = verdict == "held" ? 0 : 3;
  report["stages"] = stages;
  report["outputs"] = outputs;
  report["verdict"] = {{"result", verdict},
                       {"held", verdict == "held"},
                       {"best_trial", best >= 0 ? nlohmann::json(best) : nlohmann::json(nullptr)},
                       {"exit_code", out.exit_code}};
  report["wall_seconds"] = seconds(Since(t_start));
  WriteJsonAtomic(o.out_dir + "/report.json", report);
  table << "\nverdict: " << verdict;
  if (best >= 0) table << " (grasp #" << best << ")";
  table << "; outputs in " << o.out_dir << "/\n";
  out.report = report;
  out.table = table.str();
  return out;
}

}  // namespace graspsim::sim
