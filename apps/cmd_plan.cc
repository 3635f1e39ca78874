// graspsim plan: grasp-point-pair search on a cloud (paper §4) and ranked grasps.
#include <nlohmann/json.hpp>

#include "apps/cli.h"
#include "planner/cloud.h"
#include "planner/error.h"
#include "planner/grasp.h"
#include "planner/grasp_search.h"
#include "planner/io.h"
#include "planner/progress.h"

namespace graspsim::app {

namespace {

struct PlanOptions {
  std::string cloud;
  std::string out;
  PlanParams params;
  bool drop_nonfinite = false;
  CommonOptions common;
};

}  // namespace

void RegisterPlan(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<PlanOptions>();
  auto* sub = app.add_subcommand("plan", "Grasp-point-pair search on a cloud (paper §4)");
  sub->footer(
      "Modes: 'ranked' (default) returns up to --top distinct grasps (non-maximum suppression on\n"
      "midpoint and axis) whose pair axis lies in both Coulomb friction cones (--friction, default 0.5,\n"
      "half-angle 26.6 deg) or, with --min-angle, whose normals' angle exceeds it; widths must lie in\n"
      "[--min-width, --max-width]. 'paper' is the paper's single best pair over the whole cloud,\n"
      "accepted when its angle exceeds 3.12 rad (a 1.24 deg deviation from exactly opposite normals).\n"
      "The cloud's normals are used when present (they must point outward); otherwise they are\n"
      "estimated and oriented outward (per-point viewpoints, else MST propagation).\n"
      "Grasps are in the cloud's frame (--frame names it). Exit 3 when nothing is graspable.");
  sub->add_option("--cloud", o->cloud, "Object cloud (PCD/PLY), normals optional")->required();
  sub->add_option("--out", o->out, "Grasps JSON to write (atomically)")->required();
  sub->add_option("--mode", o->params.mode, "ranked or paper")
      ->check(CLI::IsMember({"ranked", "paper"}))
      ->capture_default_str();
  sub->add_option("--top", o->params.top, "Number of distinct grasps (ranked mode)")->capture_default_str();
  sub->add_option("--friction", o->params.friction, "Coulomb friction coefficient at the contacts")
      ->capture_default_str();
  sub->add_option("--min-angle", o->params.min_angle_rad,
                  "Accept by the normals' angle > RAD instead of the friction cone (0: cone; paper mode 3.12)")
      ->capture_default_str();
  sub->add_option("--max-width", o->params.max_width_m, "Hand opening: widest pair, m")->capture_default_str();
  sub->add_option("--min-width", o->params.min_width_m, "Narrowest pair, m (about a finger's thickness)")
      ->capture_default_str();
  sub->add_option("--search", o->params.search, "fast (default) or reference (the O(N^2) scan; same result)")
      ->check(CLI::IsMember({"fast", "reference"}))
      ->capture_default_str();
  sub->add_option("--frame", o->params.frame, "Name of the cloud's frame, written in the output")
      ->capture_default_str();
  sub->add_flag("--drop-nonfinite", o->drop_nonfinite,
                "Drop non-finite points and normals (with a warning) instead of rejecting the cloud");
  AddCommonOptions(sub, o->common);
  sub->callback([o, &exit_code] {
    o->params.threads = ApplyCommonOptions(o->common);
    o->params.seed = o->common.seed;
    o->params.Validate();
    CheckWritablePath(o->out);
    PointCloud cloud = LoadCloud(o->cloud);
    if (o->drop_nonfinite) {
      const size_t dropped = RemoveNonFinite(cloud);
      if (dropped > 0) Warn("plan: dropped " + std::to_string(dropped) + " non-finite points; indices refer to the rest");
    }
    PlanStats st;
    GraspSet set;
    try {
      ReportProgress("plan", "searching " + std::to_string(cloud.size()) + " points");
      set = PlanGrasps(cloud, o->params, &st);
    } catch (const InputError& e) {
      // name the file rather than "cloud"
      throw InputError(o->cloud, e.problem());
    }
    if (st.normals_orientation == "given" && st.away_from_centroid_fraction < 0.5)
      Warn("plan: most of the cloud's normals point towards its centroid; the planner expects outward normals");
    nlohmann::json j = GraspSetToJson(set);
    j["cloud"] = o->cloud;
    j["points"] = st.points;
    j["normals"] = st.normals_orientation;
    j["search"] = o->params.search;
    j["radius_m"] = st.radius_m;
    j["search_seconds"] = st.search_seconds;
    j["best_angle_rad"] = st.best_angle_rad;
    j["pairs_found"] = st.pairs_found;
    j["pairs_accepted"] = st.pairs_accepted;
    j["verdict"] = st.verdict;
    j["normals_away_from_centroid"] = st.away_from_centroid_fraction;
    j["params"] = {{"friction", o->params.friction},
                   {"cone_half_angle_rad", st.cone_half_angle_rad},
                   {"min_angle_rad", st.min_angle_rad},
                   {"max_width_m", o->params.max_width_m},
                   {"min_width_m", o->params.min_width_m},
                   {"top", o->params.top},
                   {"radius_factor", o->params.radius_factor},
                   {"nms_distance_m", o->params.nms_distance_m},
                   {"nms_angle_rad", o->params.nms_angle_rad}};
    WriteJsonAtomic(o->out, j);
    if (!set.graspable) Warn("plan: not graspable: " + st.verdict);
    exit_code = set.graspable ? kDone : kNegative;
  });
}

}  // namespace graspsim::app
