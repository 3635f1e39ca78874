// graspsim align: locate the model in a partial view (paper §3).
#include <nlohmann/json.hpp>

#include "apps/cli.h"
#include "base/diagnostics.h"
#include "base/error.h"
#include "base/io.h"
#include "base/pose.h"
#include "pipeline/align.h"
#include "planner/align.h"
#include "planner/cloud.h"
#include "sim/scene.h"

namespace graspsim::app {

namespace {
struct AlignOptions {
  std::string model, view, out, aligned, scene, sensor_pose;
  bool no_wall_time = false;
  bool drop_outliers = false;
  std::string method = "default";
  double voxel = 0.0;
  CacheOption cache;
  CommonOptions common;
};
}  // namespace

void RegisterAlign(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<AlignOptions>();
  auto* sub = app.add_subcommand("align", "Locate the model in a partial view (paper §3)");
  sub->footer(
      "Finds X_SM, the pose of the model (frame M) in the view's sensor frame S, and writes it as a\n"
      "4x4 row-major 'transform' with 'coarse_transform' (the coarse pose it was refined from), method,\n"
      "converged, fitness (inlier fraction of the view), rmse_m, ambiguous, runner_up_score and\n"
      "timings (docs/alignment.md). Both clouds are reduced to a working voxel\n"
      "(--voxel; 0 = model diagonal / 30), normals are estimated (view: towards the sensor; model:\n"
      "outward), FPFH radius = 4 voxels, normal radius = 2.5 voxels.\n"
      "--method default: the 30 nearest FPFH candidates of each view point; seeded RANSAC (up to 20k\n"
      "  samples in blocks of 2k, stopping after a block once the best pose lands 95% of its probe\n"
      "  points on the model; half the samples start from mutual or ratio-test-distinctive matches)\n"
      "  with edge-length and normal pre-rejection; the 12 best distinct hypotheses get 8 point-to-plane ICP steps on ~150\n"
      "  view points, the 4 best of those the rest of a 30-step ICP on ~300 points; likewise the best\n"
      "  pose turned by half and quarter turns about the model's principal axes (views of one or two\n"
      "  faces fit those almost as well); all rescored on the view: inlier fraction minus\n"
      "  the fraction of model surface the sensor should see that contradicts the view (in front of\n"
      "  what it saw, or where it saw nothing next to the view). A distinct pose scoring >= 0.9x the\n"
      "  best marks the result ambiguous (symmetry).\n"
      "--method sac-ia: the paper's method and nothing else: PCL SampleConsensusInitialAlignment\n"
      "  (500 iterations, 3 samples, 5 FPFH neighbours, samples >= 4 voxels apart, error truncated at\n"
      "  2 voxels; rand() seeded from --seed), then one PCL IterativeClosestPoint of the whole working\n"
      "  view (point to point, pairs within 3 voxels, at most 30 iterations); scored like the default,\n"
      "  so converged means the same. One hypothesis: no turned variants, runner_up_score 0, never\n"
      "  ambiguous. SAC-IA and ICP are single-threaded (--threads speeds up the features only).\n"
      "'confidence': the estimated probability that the pose is right (ADD-S < 2% of the diameter), a\n"
      "  logistic model of score and of the gap to the best pose that places the model differently\n"
      "  (rival_score), fitted on training shapes and checked on `bench align`'s held-out cases\n"
      "  (docs/alignment.md, \"Confidence\"; sac-ia: a cruder model of score alone).\n"
      "Exit 3 with converged: false when no pose explains the view (fitness < 0.3).\n"
      "Exit 2 (one line naming the file) for a view with fewer points than one FPFH neighbourhood holds\n"
      "  (51 at the working voxel), or a model and a view at very different sizes (more than 50x apart:\n"
      "  the message names the likely units, e.g. a view in mm; align has no scale option).\n"
      "--sensor-pose X_WS (x,y,z,roll,pitch,yaw; m, deg) or --scene S.yaml (its work sensor's X_WS and\n"
      "its target's true X_WO) add X_WS and X_WO_estimated = X_WS * X_SM; with --scene also X_WO_true\n"
      "and 'error' (translation, rotation, ADD, ADD-S of planner/metrics.h, within_tolerance: 10 mm and\n"
      "5 deg, or ADD-S below 2% of the model's diameter), exactly as `run` writes alignment.json.\n"
      "The model's features (its working cloud, normals and FPFH) are computed once per model and\n"
      "resolution and kept in the content cache (--cache; 'model_features': computed, memory or disk,\n"
      "with seconds_model_features): a station aligns many views of parts it knows in advance.\n"
      "`plan --alignment` reads this file.");
  sub->add_option("--model", o->model, "Model cloud (PCD/PLY) in its frame M")->required();
  sub->add_option("--view", o->view, "Partial view (PCD/PLY) in the sensor frame S (sensor at the origin)")->required();
  sub->add_option("--out", o->out, "Alignment JSON to write")->required();
  sub->add_option("--method", o->method, "default or sac-ia (the paper's)")
      ->check(CLI::IsMember({"default", "sac-ia"}))
      ->capture_default_str();
  sub->add_option("--voxel", o->voxel, "Working resolution, m (0: automatic from the model size)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  sub->add_option("--aligned", o->aligned, "Also write the model placed in the view frame S (PCD/PLY)");
  sub->add_option("--scene", o->scene, "Scene whose work sensor took the view: X_WS, the true X_WO and the error");
  sub->add_option("--sensor-pose", o->sensor_pose, "Pose X_WS of the view's sensor: x,y,z,roll,pitch,yaw (m, deg)");
  sub->add_flag("--no-wall-time", o->no_wall_time, "Write the seconds figures as null (byte-identical reruns)");
  AddDropOutliersOption(sub, o->drop_outliers);
  AddCacheOption(sub, o->cache);
  AddCommonOptions(sub, o->common);
  sub->callback([o, &exit_code] {
    base::Diagnostics diag(base::StderrSink(o->common.quiet));
    const int threads = ApplyCommonOptions(o->common, diag);
    CheckOutput(o->out);
    if (!o->aligned.empty()) CheckOutput(o->aligned);
    base::PointCloud model = LoadCloud(o->model);
    CheckCloudInput(model, o->model, o->drop_outliers, diag, "align");
    base::PointCloud view = LoadCloud(o->view);
    CheckCloudInput(view, o->view, o->drop_outliers, diag, "align");
    pipeline::AlignFrames frames;
    if (!o->scene.empty() && !o->sensor_pose.empty())
      throw base::InputError("--sensor-pose", "give --scene or --sensor-pose, not both");
    if (!o->scene.empty()) {
      const sim::Scene scene = sim::LoadScene(o->scene);
      frames = {scene.work.X_WS, scene.target().X_WO};
    } else if (!o->sensor_pose.empty()) {
      frames.X_WS = base::PoseFromCliString(o->sensor_pose, "--sensor-pose");
    }
    pipeline::AlignStageParams p;
    p.align.method = o->method;
    p.align.voxel_m = o->voxel;
    p.align.seed = o->common.seed;
    p.align.threads = threads;
    p.align.model_cache.dir = o->cache.Resolve();
    pipeline::AlignStageResult result;
    try {
      result = pipeline::Align(model, view, p, frames, &diag);
    } catch (const base::InputError& e) {
      // name the file the problem is in
      if (e.source() == "model") throw base::InputError(o->model, e.problem());
      if (e.source() == "view") throw base::InputError(o->view, e.problem());
      throw;
    }
    const AlignResult& r = result.result;
    if (!o->aligned.empty()) SaveCloud(o->aligned, base::TransformCloud(model, r.X_SM.matrix()));
    base::WriteJsonAtomic(o->out, pipeline::AlignToJson(result, o->model, o->view, !o->no_wall_time));
    if (!r.converged) diag.Warning("align: " + r.message);
    exit_code = r.converged ? kDone : kNegative;
  });
}

}  // namespace graspsim::app
