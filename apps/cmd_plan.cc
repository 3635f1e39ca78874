// graspsim plan: grasp-point-pair search on a cloud (paper §4) and ranked grasps.
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>

#include "apps/cli.h"
#include "base/diagnostics.h"
#include "base/error.h"
#include "base/grasp.h"
#include "base/io.h"
#include "pipeline/plan.h"
#include "planner/cloud.h"
#include "planner/grasp_search.h"
#include "sim/world_model.h"

namespace graspsim::app {

namespace {

struct PlanOptions {
  std::string cloud;
  std::string out;
  std::string alignment;
  std::string scene;
  bool no_wall_time = false;
  pipeline::PlanStageParams stage;
  PlanParams& params = stage.planner;
  CLI::Option *top_given = nullptr, *friction_given = nullptr, *max_width_given = nullptr, *min_width_given = nullptr,
              *frame_given = nullptr, *curvature_given = nullptr;
  bool drop_nonfinite = false;
  bool drop_outliers = false;
  CommonOptions common;
};

// Each mode refuses the options it would not use, rather than record them as applied.
void RefuseUnusedOptions(const PlanOptions& o) {
  if (o.params.mode == "paper") {
    const std::pair<const CLI::Option*, const char*> ranked_only[] = {{o.top_given, "--top"},
                                                                      {o.friction_given, "--friction"},
                                                                      {o.max_width_given, "--max-width"},
                                                                      {o.min_width_given, "--min-width"}};
    for (const auto& [opt, name] : ranked_only)
      if (opt->count() > 0)
        throw base::InputError("plan", std::string(name) +
                                           " is not used by --mode paper (the paper's single best pair over the whole "
                                           "cloud, no width limits, accepted by the angle)");
    if (!o.scene.empty())
      throw base::InputError("plan",
                             "--scene supplies ranked-mode defaults (friction, top, widths) that --mode paper "
                             "does not use");
  } else if (o.curvature_given->count() > 0) {
    throw base::InputError("plan", "--max-curvature is used by --mode paper only");
  }
}

}  // namespace

void RegisterPlan(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<PlanOptions>();
  auto* sub = app.add_subcommand("plan", "Grasp-point-pair search on a cloud (paper §4)");
  sub->footer(
      "Modes: 'ranked' (default) returns up to --top distinct grasps (non-maximum suppression on\n"
      "midpoint and axis) whose pair axis lies in both Coulomb friction cones (--friction, default 0.5,\n"
      "half-angle 26.6 deg) or, with --min-angle, whose normals' angle exceeds it; widths must lie in\n"
      "[--min-width, --max-width]. 'paper' is the paper's single best pair over the whole cloud,\n"
      "accepted when its angle exceeds 3.12 rad (a 1.24 deg deviation from exactly opposite normals);\n"
      "a partner must lie beyond p's normal neighbourhood (3 x resolution: closer points share p's normal\n"
      "estimate); --max-curvature C also leaves out edge and vertex points (off by default); --top,\n"
      "--friction, --min-width, --max-width and --scene are refused (paper mode does not use them).\n"
      "The cloud's normals are used when present (they must point outward); otherwise they are\n"
      "estimated and oriented outward (per-point viewpoints, else MST propagation); an organized\n"
      "cloud (a sensor's image, PCD HEIGHT > 1, NaN where no return) gets integral-image normals\n"
      "facing its VIEWPOINT, its pixels without a return are skipped and grasp indices are pixels.\n"
      "Grasps are in the cloud's frame (--frame names it). Exit 3 when nothing is graspable.\n"
      "--alignment A.json (from `graspsim align`): plan on the cloud (the model, frame M) placed where\n"
      "the alignment put it: in W at X_WO_estimated = X_WS * X_SM when the alignment knows X_WS, else in\n"
      "S at X_SM. --frame then names the frame of the written grasps: O, the object's TRUE frame (needs\n"
      "X_WO_true: `align --scene`; what `run` writes: planned at the estimated pose, executed against\n"
      "the real object), W (needs X_WS) or S (default: the planning frame). The file declares the frame's\n"
      "pose in W as X_W<frame> when known, so `simulate` can place it.\n"
      "--scene S.yaml: the planner defaults of the scene (planner.friction, planner.top,\n"
      "planner.min_width) and its hand's opening as --max-width, as `run` plans; explicit options win.");
  sub->add_option("--alignment", o->alignment, "Alignment JSON: plan on the cloud placed by its X_SM (and X_WS)");
  sub->add_option("--scene", o->scene, "Scene file: planner defaults and the hand's opening from it");
  sub->add_flag("--no-wall-time", o->no_wall_time, "Write the seconds figures as null (byte-identical reruns)");
  sub->add_option("--cloud", o->cloud, "Object cloud (PCD/PLY), normals optional")->required();
  sub->add_option("--out", o->out, "Grasps JSON to write (atomically)")->required();
  sub->add_option("--mode", o->params.mode, "ranked or paper")
      ->check(CLI::IsMember({"ranked", "paper"}))
      ->capture_default_str();
  o->top_given =
      sub->add_option("--top", o->params.top, "Number of distinct grasps (ranked mode)")->capture_default_str();
  o->friction_given = sub->add_option("--friction", o->params.friction, "Coulomb friction coefficient at the contacts")
                          ->capture_default_str();
  sub->add_option("--min-angle", o->params.min_angle_rad,
                  "Accept by the normals' angle > RAD instead of the friction cone (0: cone; paper mode 3.12)")
      ->capture_default_str();
  o->max_width_given =
      sub->add_option("--max-width", o->params.max_width_m, "Hand opening: widest pair, m")->capture_default_str();
  o->min_width_given =
      sub->add_option("--min-width", o->params.min_width_m, "Narrowest pair, m (about a finger's thickness)")
          ->capture_default_str();
  o->curvature_given =
      sub->add_option("--max-curvature", o->params.paper_max_curvature,
                      "Paper mode: points whose surface variation exceeds C are edges or vertices, left out "
                      "(0: keep all; for clean clouds only)")
          ->capture_default_str();
  sub->add_option("--search", o->params.search, "fast (default) or reference (the O(N^2) scan; same result)")
      ->check(CLI::IsMember({"fast", "reference"}))
      ->capture_default_str();
  o->frame_given = sub->add_option("--frame", o->params.frame,
                                   "Name of the cloud's frame; with --alignment the frame to write: O, W or S")
                       ->capture_default_str();
  sub->add_flag("--drop-nonfinite", o->drop_nonfinite,
                "Drop non-finite points and normals (with a warning) instead of rejecting the cloud");
  AddDropOutliersOption(sub, o->drop_outliers);
  AddCommonOptions(sub, o->common);
  sub->callback([o, &exit_code] {
    base::Diagnostics diag(base::StderrSink(o->common.quiet));
    o->params.threads = ApplyCommonOptions(o->common, diag);
    o->params.seed = o->common.seed;
    RefuseUnusedOptions(*o);
    if (!o->scene.empty()) {
      const sim::Scene scene = sim::LoadScene(o->scene);
      if (o->friction_given->count() == 0) o->params.friction = sim::PlannerFriction(scene);
      if (o->top_given->count() == 0) o->params.top = scene.planner.top;
      if (o->min_width_given->count() == 0) o->params.min_width_m = scene.planner.min_width_m;
      if (o->max_width_given->count() == 0)
        o->params.max_width_m = sim::HandModel::Load(scene.hand_urdf).max_opening_m();
    }
    std::optional<pipeline::Placement> placement;
    if (!o->alignment.empty()) {
      placement = pipeline::PlacementFromJson(base::ReadJsonFile(o->alignment), o->alignment);
      if (!placement->converged)
        diag.Warning("plan: " + o->alignment + " did not converge; planning at its pose anyway");
      o->stage.frame = o->frame_given->count() > 0 ? o->params.frame : "";
    }
    base::WithNames(PlanFlagNames(), [&] { o->stage.Validate(); });
    CheckOutput(o->out);
    base::PointCloud cloud = LoadCloud(o->cloud);
    // an image of points (a sensor's organized view) without normals keeps its
    // pixels without a return: the planner skips them and indices are pixels
    const bool image = base::IsOrganized(cloud) && !cloud.has_normals();
    if (o->drop_nonfinite && !image) {
      const size_t dropped = base::RemoveNonFinite(cloud);
      if (dropped > 0)
        diag.Warning("plan: dropped " + std::to_string(dropped) + " non-finite points; indices refer to the rest");
    }
    CheckCloudInput(cloud, o->cloud, o->drop_outliers, diag, "plan",
                    o->drop_nonfinite || image ? NonFinitePoints::kSkip : NonFinitePoints::kReject);
    if (image && !base::IsOrganized(cloud)) base::RemoveNonFinite(cloud);  // --drop-outliers dropped pixels: a list now
    pipeline::PlanStageResult r;
    try {
      diag.Progress("plan", "searching " + std::to_string(cloud.size()) + " points");
      r = pipeline::Plan(cloud, placement, o->stage);
    } catch (const base::InputError& e) {
      // an option's error in the command line's spelling; the cloud's naming the file rather than "cloud"
      if (e.source() == plan_field::kFrame) throw base::Renamed(e, PlanFlagNames());
      throw base::InputError(o->cloud, e.problem());
    }
    const PlanStats& st = r.stats;
    const base::GraspSet& set = r.grasps;
    if (st.normals_orientation == "given" && st.away_from_centroid_fraction < 0.5)
      diag.Warning("plan: most of the cloud's normals point towards its centroid; the planner expects outward normals");
    const nlohmann::json j = pipeline::PlanToJson(r, o->cloud, !o->no_wall_time);
    base::WriteJsonAtomic(o->out, j);
    if (!set.graspable) diag.Warning("plan: not graspable: " + st.verdict);
    exit_code = set.graspable ? kDone : kNegative;
  });
}

}  // namespace graspsim::app
