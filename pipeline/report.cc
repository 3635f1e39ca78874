#include "pipeline/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <string>
#include <tuple>
#include <vector>

#include "base/format.h"
#include "base/pose.h"
#include "planner/metrics.h"
#include "sim/hand_check.h"
#include "sim/image_text.h"
#include "sim/render.h"
#include "sim/scene_render.h"
#include "sim/trial_report.h"

namespace graspsim::pipeline {

namespace {

// colours of the pictures and their legends
const Eigen::Vector3f kGreyModel(0.55f, 0.55f, 0.55f), kRedView(0.9f, 0.1f, 0.1f), kGreenModel(0.1f, 0.75f, 0.2f);
const Eigen::Vector3f kGraspModel(0.1f, 0.7f, 0.2f), kThumbPoint(0.9f, 0.05f, 0.05f), kFingerPoint(0.15f, 0.35f, 0.95f),
    kArrow(0.05f, 0.05f, 0.05f);
const Eigen::Vector3f kObject(0.85f, 0.55f, 0.15f), kHand(0.75f, 0.77f, 0.8f), kSensor(0.2f, 0.4f, 0.95f);
const Eigen::Vector3f kDark(0.12f, 0.13f, 0.16f);  // background after Fig. 7
// grasps.png draws the best pairs up to this many (the rest are in grasps.json and the table)
constexpr size_t kGraspsDrawn = 5;
// the hand pictures: the thumb and the fingers in their own colours, the contacts and force arrows, the
// ghost of the object at the end of close
const Eigen::Vector3f kThumb(0.85f, 0.35f, 0.75f), kFingers(0.35f, 0.78f, 0.45f), kForce(1.0f, 0.86f, 0.1f),
    kGhost(0.92f, 0.92f, 0.95f);

// text on a light and on a dark picture
struct TextStyle {
  sim::Rgb8 text, bar, box;
};
const TextStyle kOnLight{{50, 52, 60}, {228, 230, 234}, {245, 245, 247}};
const TextStyle kOnDark{{232, 232, 236}, {22, 23, 28}, {40, 42, 50}};

// what is written on a picture after it is rendered: a title bar, a legend in the lower left
// corner, more lines under the title, and labels drawn by `annotate` (with the camera)
struct Labels {
  bool on = true;
  TextStyle style = kOnLight;
  std::string title;
  std::vector<std::string> lines;
  std::vector<sim::LegendEntry> legend;
  std::function<void(sim::Image&, const sim::Camera&, int scale, int top)> annotate;
  /// drawn on the picture before any text, with or without labels (force arrows)
  std::function<void(sim::Image&, const sim::Camera&, int scale)> overlay;
};

sim::LegendEntry Entry(const Eigen::Vector3f& rgb, std::string label) { return {sim::ToRgb8(rgb), std::move(label)}; }

struct Snapshotter {
  sim::Renderer renderer;
  int width, height;
  bool labels;
  Snapshotter(int w, int h, bool with_labels)
      : renderer(w, h), width(w), height(h), labels(with_labels && sim::LabelsFit(w, h)) {}
  // frames the items drawn so far from `view_dir`, writes the labels on the picture, saves out_dir/name
  nlohmann::json Save(const std::string& out_dir, const std::string& name, const Eigen::Vector3d& view_dir,
                      const Eigen::Vector3d& up, const Labels& text, const Eigen::AlignedBox3d* frame_box = nullptr) {
    const Eigen::AlignedBox3d box = frame_box ? *frame_box : renderer.Bounds();
    sim::Camera cam = sim::FramingCamera(box, width, height, view_dir, up);
    // see what lies beyond the framed box too (walls behind the object)
    cam.far_m = std::max(cam.far_m, 8.0);
    const int scale = sim::TextScaleFor(width, height), pad = 3 * scale;
    const int bar = sim::TextHeight(scale) + 2 * pad;
    if (labels) sim::LeaveRoomForTitleBar(cam, bar);
    sim::Image img = renderer.RenderColor(cam);
    if (text.overlay) text.overlay(img, cam, scale);
    if (labels) {
      int top = sim::DrawTitleBar(img, text.title, text.style.text, text.style.bar, scale, pad).height;
      for (const auto& line : text.lines) {
        const sim::TextBox b =
            sim::DrawTextOnBox(img, pad, top + pad, line, text.style.text, text.style.box, scale, pad, 0.85);
        top = b.y + b.height;
      }
      if (text.annotate) text.annotate(img, cam, scale, top);
      sim::DrawLegend(img, text.legend, sim::Corner::kBottomLeft, text.style.text, text.style.box, scale, pad, 0.85);
    }
    sim::SavePng(out_dir + "/" + name, img);
    renderer.Clear();
    return {{"file", name}, {"width", img.width}, {"height", img.height}, {"X_WC", base::PoseToJson(cam.X_WC)},
            {"fx", cam.fx}, {"fy", cam.fy},       {"cx", cam.cx},         {"cy", cam.cy}};
  }
};

// the hand's rows of a legend: its colour, and each material colour of its visuals ("hand pads")
void AddHandLegend(std::vector<sim::LegendEntry>& legend, const std::vector<sim::ShapeInstance>& shapes,
                   sim::HandGeometry geometry) {
  legend.push_back(Entry(kHand, geometry == sim::HandGeometry::kCollision ? "hand (collision shapes)" : "hand"));
  for (const auto& [name, rgb] : sim::HandMaterials(shapes))
    legend.push_back(Entry(rgb, name.empty() ? "hand (material)" : "hand " + name));
}

// a view direction that is not parallel to `up`
Eigen::Vector3d SafeView(Eigen::Vector3d d, const Eigen::Vector3d& up) {
  d.normalize();
  if (std::abs(d.dot(up.normalized())) > 0.95) d = (d + 0.5 * up.unitOrthogonal()).normalized();
  return d;
}

Eigen::AlignedBox3d CloudBounds(const base::PointCloud& c, const Eigen::Isometry3d& X) {
  Eigen::AlignedBox3d b;
  for (const auto& p : c.points) b.extend(X * p.cast<double>());
  return b;
}

// the contacts of one digit in a snapshot: their total normal force, its force-weighted point and
// normal (into the object)
struct DigitForce {
  std::string name;
  double force_n = 0.0;
  Eigen::Vector3d point_W = Eigen::Vector3d::Zero(), normal_W = Eigen::Vector3d::Zero();
};

std::vector<DigitForce> DigitForces(const sim::TrialSnapshot& s, const sim::HandModel& hand) {
  std::vector<DigitForce> out(hand.finger_names().size());
  for (size_t d = 0; d < out.size(); ++d) out[d].name = hand.finger_names()[d];
  for (const auto& c : s.contacts) {
    const int d = c.link >= 0 ? hand.FingerOfLink(c.link) : -1;
    if (d < 0 || c.normal_force_n <= 0) continue;
    out[d].force_n += c.normal_force_n;
    out[d].point_W += c.normal_force_n * c.p_W;
    out[d].normal_W += c.normal_force_n * c.n_W;
  }
  std::vector<DigitForce> touching;
  for (auto& f : out) {
    if (f.force_n < 1e-3 || f.normal_W.norm() < 1e-9) continue;
    f.point_W /= f.force_n;
    f.normal_W.normalize();
    touching.push_back(f);
  }
  return touching;
}

// each label beside its world point as DrawLabelAt places it, moved down (then up) by whole label
// heights until it overlaps no label drawn before it
void DrawLabelsApart(sim::Image& img, const sim::Camera& cam,
                     const std::vector<std::pair<Eigen::Vector3d, std::string>>& labels, sim::Rgb8 ink, sim::Rgb8 box,
                     int scale, int top) {
  const int pad = scale, h = sim::TextHeight(scale) + 2 * pad;
  std::vector<sim::TextBox> placed;
  const auto overlaps = [&placed](const sim::TextBox& b) {
    for (const auto& o : placed)
      if (b.x < o.x + o.width && o.x < b.x + b.width && b.y < o.y + o.height && o.y < b.y + b.height) return true;
    return false;
  };
  for (const auto& [p_W, text] : labels) {
    double depth = 0.0;
    const Eigen::Vector2d px = sim::ProjectToPixel(cam, p_W, &depth);
    if (!(depth > 0) || !px.allFinite()) continue;
    const int w = sim::TextWidth(text, scale) + 2 * pad;
    sim::TextBox b{static_cast<int>(std::lround(px.x())) + 2 * scale, static_cast<int>(std::lround(px.y())) - h / 2, w,
                   h};
    b.x = std::clamp(b.x, 0, std::max(0, img.width - w));
    const int y0 = b.y;
    for (int k = 1; k < 24 && overlaps(b); ++k) b.y = y0 + (k % 2 == 1 ? 1 : -1) * ((k + 1) / 2) * (h + scale);
    b.y = std::clamp(b.y, top, std::max(top, img.height - h));
    if (b.y != y0)  // moved: a leader line from the point to the label's near edge
      sim::DrawArrow(img, px, Eigen::Vector2d(b.x, b.y + 0.5 * h), ink, box, std::max(1, scale / 2), 0);
    sim::DrawTextOnBox(img, b.x + pad, b.y + pad, text, ink, box, scale, pad, 0.8);
    placed.push_back(b);
  }
}

// each contact point as a dot and each digit's normal force as an arrow ending on its contact point,
// m_per_n metres per newton, drawn over the picture so that the hand does not hide them
void DrawDigitForces(sim::Image& img, const sim::Camera& cam, int scale, const std::vector<DigitForce>& forces,
                     const std::vector<sim::SnapshotContact>& contacts, double m_per_n) {
  const sim::Rgb8 ink = sim::ToRgb8(kForce), outline{20, 20, 24};
  double depth = 0.0;
  for (const auto& c : contacts) {
    if (c.link < 0) continue;
    const Eigen::Vector2d p = sim::ProjectToPixel(cam, c.p_W, &depth);
    if (depth > 0) sim::DrawArrow(img, p, p, ink, outline, 2 * scale, 0);
  }
  for (const DigitForce& f : forces) {
    double d0 = 0.0, d1 = 0.0;
    const Eigen::Vector2d tail = sim::ProjectToPixel(cam, f.point_W - m_per_n * f.force_n * f.normal_W, &d0);
    const Eigen::Vector2d tip = sim::ProjectToPixel(cam, f.point_W, &d1);
    if (d0 > 0 && d1 > 0) sim::DrawArrow(img, tail, tip, ink, outline, 2 * scale, 7 * scale);
  }
}

}  // namespace

namespace {

enum Passes : int { kBeforeTrials = 1, kAfterTrials = 2, kBoth = 3 };

// The pictures of `passes`. Both passes together draw exactly what one pass
// did before the split: the same items in the same order on the same
// background, so the files are the same. The before pass draws the scene
// without a hand; the after pass redraws it only when it adds one.
nlohmann::json Draw(const std::string& out_dir, const SnapshotInputs& in, const SnapshotParams& sp, int passes) {
  const bool before = (passes & kBeforeTrials) != 0, after = (passes & kAfterTrials) != 0;
  const sim::WorldModel& world = *in.world;
  const base::PointCloud& model_O = *in.model_O;
  const Eigen::Isometry3d& X_WO_true = world.scene().target().X_WO;
  const Eigen::Isometry3d& X_WS = world.scene().work.X_WS;
  const sim::TrialResult* shown = nullptr;
  if (after && in.simulate) {
    for (const auto& r : in.simulate->trials)
      if (r.index == in.simulate->best_held) shown = &r;
    if (shown == nullptr && !in.simulate->trials.empty()) shown = &in.simulate->trials.front();
  }
  const bool hand_in_scene = shown != nullptr && (shown->after_close.valid || shown->struck.valid);
  nlohmann::json pics = nlohmann::json::object();
  if (!before && shown == nullptr) return pics;  // nothing the trials add
  const double diameter = Diameter(model_O);
  Snapshotter snap(sp.width, sp.height, sp.labels);
  // point sizes follow the image size (3 px at 1280 wide)
  const float px = std::max(1.0f, static_cast<float>(sp.width) / 430.0f);
  const Eigen::Vector3d up_S(0, -1, 0);
  // "<picture> — scene <file>, part <target> — <what>"
  const std::string where = "scene " + std::filesystem::path(world.scene().path).filename().string() + ", part " +
                            world.scene().target().name;
  const auto title = [&](const std::string& picture, const std::string& what) {
    return picture + " \u2014 " + where + " \u2014 " + what;
  };
  if (before && in.view_S && !in.view_S->empty() && in.align) {
    // Fig. 5: grey model beside the view, red partial view, green aligned model (frame S)
    Eigen::Vector3d c_view = Eigen::Vector3d::Zero();
    for (const auto& p : in.view_S->points) c_view += p.cast<double>();
    c_view /= static_cast<double>(in.view_S->size());
    Eigen::Isometry3d X_S_grey = Eigen::Isometry3d::Identity();
    X_S_grey.translation() = c_view + Eigen::Vector3d(-1.4 * diameter, 0, 0);
    snap.renderer.AddPoints(model_O, X_S_grey, kGreyModel, px);
    snap.renderer.AddPoints(*in.view_S, Eigen::Isometry3d::Identity(), kRedView, 1.3f * px);
    snap.renderer.AddPoints(model_O, in.align->result.X_SM, kGreenModel, 0.7f * px);
    Labels text;
    text.title = title("alignment", "partial view and aligned model, sensor frame");
    text.legend = {Entry(kGreyModel, "model cloud (beside)"), Entry(kRedView, "partial view"),
                   Entry(kGreenModel, "aligned model")};
    pics["alignment"] = snap.Save(out_dir, "alignment.png", SafeView({0.3, -0.35, 1.0}, up_S), up_S, text);
  }
  if (in.plan && !in.plan->grasps.grasps.empty() && in.plan->X_WO_estimated) {
    if (before) {
      // Fig. 7: green model cloud at the estimated pose, a red sphere on each thumb point and a blue one on
      // each finger point, a black force arrow on every point (in W), each pair's number beside its points
      snap.renderer.SetBackground({1.f, 1.f, 1.f});
      snap.renderer.AddPoints(model_O, *in.plan->X_WO_estimated, kGraspModel, px);
      const auto& grasps_W = in.plan->grasps.grasps;
      const Eigen::Isometry3d X_WF = in.plan->grasps.X_WF.value_or(Eigen::Isometry3d::Identity());
      const size_t n = grasps_W.size(), shown_n = std::min(n, kGraspsDrawn);
      std::vector<base::Grasp> drawn;
      for (size_t i = 0; i < shown_n; ++i) {
        const base::Grasp g = base::TransformGrasp(grasps_W[i], X_WF);  // back to W
        drawn.push_back(g);
        const double r = (i == 0 ? 0.05 : 0.03) * diameter;
        for (const auto& [p, nrm, rgb] :
             {std::make_tuple(g.p, g.normal_p, kThumbPoint), std::make_tuple(g.t, g.normal_t, kFingerPoint)}) {
          snap.renderer.AddSphere(p, r, rgb);
          snap.renderer.AddArrow(p + 0.05 * nrm, p + 0.006 * nrm, 0.0015, kArrow);
        }
      }
      Labels text;
      text.title = title("grasps", (shown_n < n ? "the best " + std::to_string(shown_n) + " of " : std::string()) +
                                       std::to_string(n) + (n == 1 ? " pair" : " pairs") + ", numbered as the table");
      // the pairs drawn, three to a line: "#0 92.8 mm 3.141 rad"
      std::string line;
      for (size_t i = 0; i < shown_n; ++i) {
        if (i > 0 && i % 3 == 0) text.lines.push_back(line), line.clear();
        line += (line.empty() ? "" : "    ") + ("#" + std::to_string(i)) + " " +
                base::FormatFixed(1000 * drawn[i].width_m, 1) + " mm " + base::FormatFixed(drawn[i].angle_rad, 3) +
                " rad";
      }
      if (!line.empty()) text.lines.push_back(line);
      text.legend = {Entry(kGraspModel, "model at the estimated pose"), Entry(kThumbPoint, "thumb point"),
                     Entry(kFingerPoint, "finger point"), Entry(kArrow, "force direction")};
      // the number of each pair at the outer end of both its arrows, moved apart where they would overlap
      // (with a leader line), the best pair first
      text.annotate = [&drawn, style = text.style](sim::Image& img, const sim::Camera& cam, int scale, int top) {
        std::vector<std::pair<Eigen::Vector3d, std::string>> labels;
        for (size_t k = 0; k < drawn.size(); ++k)
          for (const auto& [p, nrm] :
               {std::make_pair(drawn[k].p, drawn[k].normal_p), std::make_pair(drawn[k].t, drawn[k].normal_t)})
            labels.push_back({p + 0.05 * nrm, std::to_string(k)});
        DrawLabelsApart(img, cam, labels, style.text, style.box, scale, top);
      };
      const base::Grasp& g0 = drawn.front();
      pics["grasps"] = snap.Save(
          out_dir, "grasps.png",
          SafeView(-g0.approach + 0.3 * (g0.t - g0.p).normalized().cross(g0.approach), Eigen::Vector3d::UnitZ()),
          Eigen::Vector3d::UnitZ(), text);
    }
    snap.renderer.SetBackground(kDark);
  }
  // the hand and scene pictures are dark after the grasps picture, else white
  const TextStyle& style = in.plan && !in.plan->grasps.grasps.empty() && in.plan->X_WO_estimated ? kOnDark : kOnLight;
  // "trial K  pinch  held  slip X mm / Y° from close"
  std::string trial_line;
  if (shown != nullptr) {
    trial_line = sim::TrialPictureLine(shown->index, sim::ToString(shown->grasp_type), sim::ToString(shown->outcome),
                                       shown->max_slip_from_close_m, shown->max_slip_from_close_rad,
                                       sim::ToString(shown->failed_phase), sim::PushSummary(shown->push));
  }
  const std::string which = shown == nullptr                         ? ""
                            : shown->index == in.simulate->best_held ? "best held trial"
                                                                     : "first trial (none held)";
  if (shown != nullptr) {
    const sim::HandModel& hand = world.hand();
    const auto digit_of_link = [&hand](int link) { return hand.FingerOfLink(link); };
    const Eigen::Vector3d approach_W = shown->X_WH_grasp.linear() * hand.X_GH().inverse().linear().col(2);
    const Eigen::Vector3d side_W = X_WO_true.linear() * (shown->grasp_O.t - shown->grasp_O.p).normalized();
    // the view: from where the thumb and the fingers opposing it are both seen past the object at the
    // end of close (or where it struck), one view for every hand picture of the trial
    Eigen::Vector3d view = SafeView(side_W.cross(approach_W) + 0.5 * approach_W - 0.3 * Eigen::Vector3d::UnitZ(),
                                    Eigen::Vector3d::UnitZ());
    const sim::TrialSnapshot& framing = shown->after_close.valid ? shown->after_close : shown->struck;
    if (framing.valid) {
      snap.renderer.AddMesh(world.target().mesh_O, framing.X_WO, kObject, 0);
      sim::AddHandShapesByDigit(snap.renderer, sim::HandShapesOf(framing, sp.hand_geometry), digit_of_link, kHand,
                                kThumb, kFingers, 1);
      for (const auto& c : framing.contacts) {  // a mark on each contact: label 4 the thumb's, 5 the fingers'
        const int digit = c.link >= 0 ? hand.FingerOfLink(c.link) : -1;
        if (digit >= 0) snap.renderer.AddSphere(c.p_W, 0.02 * diameter, kForce, digit == 0 ? 4 : 5);
      }
      view = sim::ChooseHandView(snap.renderer, framing.X_WO.linear() * (shown->grasp_O.t - shown->grasp_O.p), view, 2);
      snap.renderer.Clear();
    }
    // one force scale for the pictures of the trial: the strongest digit's arrow a third of the object
    double strongest_n = 0.0;
    for (const sim::TrialSnapshot* s : {&shown->after_close, &shown->after_disturb})
      for (const DigitForce& f : DigitForces(*s, hand)) strongest_n = std::max(strongest_n, f.force_n);
    const double m_per_n = strongest_n > 0 ? diameter / 3.0 / strongest_n : 0.0;
    std::string tolerance_line =
        "tolerance: slip " + base::FormatG(1000 * in.simulate->trial_params.translation_tol_m) + " mm / " +
        base::FormatG(in.simulate->trial_params.rotation_tol_rad * 180 / M_PI) + "\u00b0 from close";
    if (!shown->margins.note.empty()) tolerance_line += "; near: " + shown->margins.note;
    for (const auto& [snapshot, name, phase] :
         {std::make_tuple(&shown->struck, "hand_struck", "struck on the approach"),
          std::make_tuple(&shown->after_close, "hand_closed", "end of close"),
          std::make_tuple(&shown->after_disturb, "hand_disturbed", "after disturbance")}) {
      if (!snapshot->valid) continue;
      snap.renderer.AddMesh(world.target().mesh_O, snapshot->X_WO, kObject);
      const auto& hand_shapes = sim::HandShapesOf(*snapshot, sp.hand_geometry);
      sim::AddHandShapesByDigit(snap.renderer, hand_shapes, digit_of_link, kHand, kThumb, kFingers);
      Labels text;
      text.style = style;
      text.title = title(name, std::string(phase) + ", t " + base::FormatFixed(snapshot->time_s, 3) + " s, " + which);
      text.lines = {trial_line, tolerance_line};
      text.legend = {Entry(kObject, "object (" + world.scene().target().name + ")")};
      // after the disturbance: the object where the end of close left it in the palm, as a ghost of points
      if (snapshot == &shown->after_disturb && shown->after_close.valid) {
        const Eigen::Isometry3d X_WO_ghost =
            snapshot->X_WH * shown->after_close.X_WH.inverse() * shown->after_close.X_WO;
        snap.renderer.AddPoints(model_O, X_WO_ghost, kGhost, 0.6f * px);
        text.legend.push_back(Entry(kGhost, "object at the end of close, in the palm"));
      }
      text.legend.push_back(Entry(kThumb, "thumb"));
      text.legend.push_back(Entry(kFingers, "fingers"));
      AddHandLegend(text.legend, hand_shapes, sp.hand_geometry);
      const std::vector<DigitForce> forces = DigitForces(*snapshot, hand);
      if (!forces.empty()) text.legend.push_back(Entry(kForce, "normal force of each digit, N"));
      text.overlay = [forces, m_per_n, contacts = snapshot->contacts](sim::Image& img, const sim::Camera& cam,
                                                                      int scale) {
        DrawDigitForces(img, cam, scale, forces, contacts, m_per_n);
      };
      text.annotate = [forces, m_per_n, style = text.style](sim::Image& img, const sim::Camera& cam, int scale,
                                                            int top) {
        std::vector<std::pair<Eigen::Vector3d, std::string>> labels;
        for (const DigitForce& f : forces)
          labels.push_back(
              {f.point_W - m_per_n * f.force_n * f.normal_W, f.name + " " + base::FormatFixed(f.force_n, 1) + " N"});
        DrawLabelsApart(img, cam, labels, style.text, style.box, scale, top);
      };
      pics[name] = snap.Save(out_dir, std::string(name) + ".png", view, Eigen::Vector3d::UnitZ(), text);
    }
  }
  // the scene: station structure, the object, the sensor and the hand of the shown trial
  if (before || hand_in_scene) {
    const sim::SceneDrawOptions scene_colours{};
    sim::AddSceneToRenderer(snap.renderer, world, scene_colours);
    snap.renderer.AddSphere(X_WS.translation(), 0.03, kSensor);
    snap.renderer.AddArrow(X_WS.translation(), X_WS * Eigen::Vector3d(0, 0, 0.25), 0.008, kSensor);
    const std::vector<sim::ShapeInstance> hand_shapes =
        hand_in_scene
            ? sim::HandShapesOf(shown->after_close.valid ? shown->after_close : shown->struck, sp.hand_geometry)
            : std::vector<sim::ShapeInstance>{};
    sim::AddHandShapes(snap.renderer, hand_shapes, kHand);
    Eigen::AlignedBox3d box = CloudBounds(model_O, X_WO_true);
    box.extend(X_WS.translation());
    Labels text;
    text.style = style;
    text.title = title(
        "scene", hand_in_scene ? (shown->after_close.valid ? "station, sensor and the hand at the end of close"
                                                           : "station, sensor and the hand where it struck the object")
                               : "station and sensor, before the trials");
    if (hand_in_scene) text.lines = {trial_line};
    text.legend = {Entry(scene_colours.target_rgb, "target (" + world.scene().target().name + ")")};
    if (world.scene().objects.size() > 1) text.legend.push_back(Entry(scene_colours.object_rgb, "other objects"));
    if (!world.scene().obstacles.empty()) text.legend.push_back(Entry(scene_colours.obstacle_rgb, "obstacles"));
    text.legend.push_back(Entry(kSensor, "work sensor, arrow: view axis"));
    if (hand_in_scene) AddHandLegend(text.legend, hand_shapes, sp.hand_geometry);
    pics["scene"] = snap.Save(out_dir, "scene.png", SafeView({0.55, 0.9, -0.5}, Eigen::Vector3d::UnitZ()),
                              Eigen::Vector3d::UnitZ(), text, &box);
  }
  return pics;
}

}  // namespace

nlohmann::json SaveHandPicture(const std::string& out_dir, const sim::HandModel& hand, const std::string& hand_path,
                               const SnapshotParams& sp) {
  Snapshotter snap(sp.width, sp.height, sp.labels);
  const sim::UrdfModel& u = hand.urdf();
  const auto digit_of_link = [&hand](int link) { return hand.FingerOfLink(link); };
  const auto open = sim::HandShapesAt(u, Eigen::Isometry3d::Identity(), sim::HandPose(hand, false), sp.hand_geometry);
  sim::AddHandShapesByDigit(snap.renderer, open, digit_of_link, kHand, kThumb, kFingers);
  // the closed hand beside the open one, along the palm's x (the fingers' direction)
  const Eigen::AlignedBox3d open_box = snap.renderer.Bounds();
  Eigen::Isometry3d X_W_closed = Eigen::Isometry3d::Identity();
  X_W_closed.translation().x() = 1.2 * open_box.sizes().x() + 0.02;
  const auto closed = sim::HandShapesAt(u, X_W_closed, sim::HandPose(hand, true), sp.hand_geometry);
  sim::AddHandShapesByDigit(snap.renderer, closed, digit_of_link, kHand, kThumb, kFingers);
  // the grasp frame's axes on both (x red, y green, z blue), the pinch frame as a point with its z
  const double axis = std::max(0.3 * hand.max_opening_m(), 0.01);
  const Eigen::Vector3f kX(0.9f, 0.15f, 0.15f), kY(0.15f, 0.75f, 0.2f), kZ(0.2f, 0.35f, 0.95f), kP(0.1f, 0.8f, 0.85f);
  for (const Eigen::Isometry3d& X_WH : {Eigen::Isometry3d::Identity(), X_W_closed}) {
    const Eigen::Isometry3d X_WG = X_WH * hand.X_GH().inverse();
    for (const auto& [k, rgb] : {std::pair{0, kX}, {1, kY}, {2, kZ}})
      snap.renderer.AddArrow(X_WG.translation(), X_WG * Eigen::Vector3d(axis * Eigen::Vector3d::Unit(k)), 0.04 * axis,
                             rgb);
    if (hand.has_pinch()) {
      const Eigen::Isometry3d X_WP = X_WH * hand.X_PH().inverse();
      snap.renderer.AddSphere(X_WP.translation(), 0.06 * axis, kP);
      snap.renderer.AddArrow(X_WP.translation(), X_WP * Eigen::Vector3d(0, 0, 0.6 * axis), 0.03 * axis, kP);
    }
  }
  Labels text;
  text.title = "hand \u2014 " + std::filesystem::path(hand_path).filename().string() +
               " \u2014 pre-grasp (left) and closed (right)";
  std::string digits;
  for (size_t d = 0; d < hand.finger_names().size(); ++d)
    digits += (d == 0 ? "" : d == 1 ? " against " : ", ") + hand.finger_names()[d];
  text.lines = {digits + "; opening " + base::FormatG(1000 * hand.max_opening_m(), 4) + " mm" +
                (hand.has_pinch() ? ", pinch up to " + base::FormatG(1000 * hand.pinch_max_width_m(), 4) + " mm" : "")};
  text.legend = {Entry(kThumb, "thumb"), Entry(kFingers, "fingers")};
  AddHandLegend(text.legend, open, sp.hand_geometry);
  text.legend.push_back(Entry(kX, "grasp frame G: x"));
  text.legend.push_back(Entry(kY, "G: y"));
  text.legend.push_back(Entry(kZ, "G: z (the approach)"));
  if (hand.has_pinch()) text.legend.push_back(Entry(kP, "pinch frame P and its z"));
  return snap.Save(out_dir, "hand.png", SafeView({0.3, 1.0, -0.45}, Eigen::Vector3d::UnitZ()), Eigen::Vector3d::UnitZ(),
                   text);
}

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
