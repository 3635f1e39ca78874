#include "pipeline/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "base/pose.h"
#include "planner/metrics.h"
#include "sim/render.h"
#include "sim/scene_render.h"

namespace graspsim::pipeline {

namespace {

struct Snapshotter {
  sim::Renderer renderer;
  int width, height;
  Snapshotter(int w, int h) : renderer(w, h), width(w), height(h) {}
  // frames the items drawn so far from `view_dir`, saves out_dir/name
  nlohmann::json Save(const std::string& out_dir, const std::string& name, const Eigen::Vector3d& view_dir,
                      const Eigen::Vector3d& up, const Eigen::AlignedBox3d* frame_box = nullptr) {
    const Eigen::AlignedBox3d box = frame_box ? *frame_box : renderer.Bounds();
    sim::Camera cam = sim::FramingCamera(box, width, height, view_dir, up);
    // see what lies beyond the framed box too (walls behind the object)
    cam.far_m = std::max(cam.far_m, 8.0);
    const sim::Image img = renderer.RenderColor(cam);
    sim::SavePng(out_dir + "/" + name, img);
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

Eigen::AlignedBox3d CloudBounds(const PointCloud& c, const Eigen::Isometry3d& X) {
  Eigen::AlignedBox3d b;
  for (const auto& p : c.points) b.extend(X * p.cast<double>());
  return b;
}

}  // namespace

std::string Fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

namespace {

enum Passes : int { kBeforeTrials = 1, kAfterTrials = 2, kBoth = 3 };

// The pictures of `passes`. Both passes together draw exactly what one pass
// did before the split: the same items in the same order on the same
// background, so the files are the same. The before pass draws the scene
// without a hand; the after pass redraws it only when it adds one.
nlohmann::json Draw(const std::string& out_dir, const SnapshotInputs& in, const SnapshotParams& sp, int passes) {
  const bool before = (passes & kBeforeTrials) != 0, after = (passes & kAfterTrials) != 0;
  const sim::WorldModel& world = *in.world;
  const PointCloud& model_O = *in.model_O;
  const Eigen::Isometry3d& X_WO_true = world.scene().target().X_WO;
  const Eigen::Isometry3d& X_WS = world.scene().work.X_WS;
  const sim::TrialResult* shown = nullptr;
  if (after && in.simulate) {
    for (const auto& r : in.simulate->trials)
      if (r.index == in.simulate->best_held) shown = &r;
    if (shown == nullptr && !in.simulate->trials.empty()) shown = &in.simulate->trials.front();
  }
  const bool hand_in_scene = shown != nullptr && shown->after_close.valid;
  nlohmann::json pics = nlohmann::json::object();
  if (!before && shown == nullptr) return pics;  // nothing the trials add
  const double diameter = Diameter(model_O);
  Snapshotter snap(sp.width, sp.height);
  // point sizes follow the image size (3 px at 1280 wide)
  const float px = std::max(1.0f, static_cast<float>(sp.width) / 430.0f);
  const Eigen::Vector3d up_S(0, -1, 0);
  const Eigen::Vector3f kDark(0.12f, 0.13f, 0.16f);  // background after Fig. 7
  if (before && in.view_S && !in.view_S->empty() && in.align) {
    // Fig. 5: grey model beside the view, red partial view, green aligned model (frame S)
    Eigen::Vector3d c_view = Eigen::Vector3d::Zero();
    for (const auto& p : in.view_S->points) c_view += p.cast<double>();
    c_view /= static_cast<double>(in.view_S->size());
    Eigen::Isometry3d X_S_grey = Eigen::Isometry3d::Identity();
    X_S_grey.translation() = c_view + Eigen::Vector3d(-1.4 * diameter, 0, 0);
    snap.renderer.AddPoints(model_O, X_S_grey, {0.55f, 0.55f, 0.55f}, px);
    snap.renderer.AddPoints(*in.view_S, Eigen::Isometry3d::Identity(), {0.9f, 0.1f, 0.1f}, 1.3f * px);
    snap.renderer.AddPoints(model_O, in.align->result.X_SM, {0.1f, 0.75f, 0.2f}, 0.7f * px);
    pics["alignment"] = snap.Save(out_dir, "alignment.png", SafeView({0.3, -0.35, 1.0}, up_S), up_S);
  }
  if (in.plan && !in.plan->grasps.grasps.empty() && in.plan->X_WO_estimated) {
    if (before) {
      // Fig. 7: green model cloud at the estimated pose, red spheres on the grasp points, black force arrows (in W)
      snap.renderer.SetBackground({1.f, 1.f, 1.f});
      snap.renderer.AddPoints(model_O, *in.plan->X_WO_estimated, {0.1f, 0.7f, 0.2f}, px);
      const auto grasps_W = in.plan->grasps.grasps;
      const Eigen::Isometry3d X_WF = in.plan->grasps.X_WF.value_or(Eigen::Isometry3d::Identity());
      for (size_t i = 0; i < grasps_W.size(); ++i) {
        const Grasp g = TransformGrasp(grasps_W[i], X_WF);  // back to W
        const double r = (i == 0 ? 0.05 : 0.03) * diameter;
        for (const auto& [p, n] : {std::make_pair(g.p, g.normal_p), std::make_pair(g.t, g.normal_t)}) {
          snap.renderer.AddSphere(p, r, {0.9f, 0.05f, 0.05f});
          if (i < 3) snap.renderer.AddArrow(p + 0.05 * n, p + 0.006 * n, 0.0015, {0.05f, 0.05f, 0.05f});
        }
      }
      const Grasp g0 = TransformGrasp(grasps_W[0], X_WF);
      pics["grasps"] = snap.Save(
          out_dir, "grasps.png",
          SafeView(-g0.approach + 0.3 * (g0.t - g0.p).normalized().cross(g0.approach), Eigen::Vector3d::UnitZ()),
          Eigen::Vector3d::UnitZ());
    }
    snap.renderer.SetBackground(kDark);
  }
  if (shown != nullptr) {
    const Eigen::Vector3d approach_W = shown->X_WH_grasp.linear() * world.hand().X_GH().inverse().linear().col(2);
    const Eigen::Vector3d side_W = X_WO_true.linear() * (shown->grasp_O.t - shown->grasp_O.p).normalized();
    const Eigen::Vector3d view = SafeView(side_W.cross(approach_W) + 0.5 * approach_W - 0.3 * Eigen::Vector3d::UnitZ(),
                                          Eigen::Vector3d::UnitZ());
    for (const auto& [snapshot, name] : {std::make_pair(&shown->after_close, "hand_closed"),
                                         std::make_pair(&shown->after_disturb, "hand_disturbed")}) {
      if (!snapshot->valid) continue;
      snap.renderer.AddMesh(world.target().mesh_O, snapshot->X_WO, {0.85f, 0.55f, 0.15f});
      sim::AddHandShapes(snap.renderer, snapshot->hand_shapes, {0.75f, 0.77f, 0.8f});
      pics[name] = snap.Save(out_dir, std::string(name) + ".png", view, Eigen::Vector3d::UnitZ());
    }
  }
  // the scene: station structure, the object, the sensor and the hand of the shown trial
  if (before || hand_in_scene) {
    sim::AddSceneToRenderer(snap.renderer, world, sim::SceneDrawOptions{});
    snap.renderer.AddSphere(X_WS.translation(), 0.03, {0.2f, 0.4f, 0.95f});
    snap.renderer.AddArrow(X_WS.translation(), X_WS * Eigen::Vector3d(0, 0, 0.25), 0.008, {0.2f, 0.4f, 0.95f});
    if (hand_in_scene) sim::AddHandShapes(snap.renderer, shown->after_close.hand_shapes, {0.75f, 0.77f, 0.8f});
    Eigen::AlignedBox3d box = CloudBounds(model_O, X_WO_true);
    box.extend(X_WS.translation());
    pics["scene"] = snap.Save(out_dir, "scene.png", SafeView({0.55, 0.9, -0.5}, Eigen::Vector3d::UnitZ()),
                              Eigen::Vector3d::UnitZ(), &box);
  }
  return pics;
}

}  // namespace

nlohmann::json SaveSnapshots(const std::string& out_dir, const SnapshotInputs& in, const SnapshotParams& sp) {
  return Draw(out_dir, in, sp, kBoth);
}

nlohmann::json SaveSnapshotsBeforeTrials(const std::string& out_dir, const SnapshotInputs& in,
                                         const SnapshotParams& sp) {
  return Draw(out_dir, in, sp, kBeforeTrials);
}

nlohmann::json SaveSnapshotsAfterTrials(const std::string& out_dir, const SnapshotInputs& in,
                                        const SnapshotParams& sp) {
  return Draw(out_dir, in, sp, kAfterTrials);
}

}  // namespace graspsim::pipeline
