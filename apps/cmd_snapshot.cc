// graspsim snapshot: off-screen PNG picture of meshes and clouds.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <nlohmann/json.hpp>
#include <sstream>

#include "apps/cli.h"
#include "base/clock.h"
#include "base/diagnostics.h"
#include "base/error.h"
#include "base/io.h"
#include "base/pose.h"
#include "base/version.h"
#include "planner/cloud.h"
#include "sim/image_text.h"
#include "sim/mesh.h"
#include "sim/render.h"
#include "sim/scene.h"
#include "sim/scene_render.h"
#include "sim/trial_report.h"
#include "sim/urdf_model.h"
#include "sim/world_model.h"

namespace graspsim::app {

namespace {

struct SnapshotOptions {
  std::vector<std::string> meshes;
  std::vector<std::string> poses;
  std::vector<std::string> mesh_colors;
  std::vector<std::string> clouds;
  std::vector<std::string> cloud_colors;
  std::vector<std::string> cloud_poses;
  std::string out;
  std::string camera;
  std::string look_at;
  std::string view_dir = "-1,0.8,-0.6";
  std::string background = "1,1,1";
  int width = 1280;
  int height = 960;
  double fov_deg = 40.0;
  double scale = 1.0;
  float point_size = 3.0f;
  std::string title;
  bool no_labels = false;
  std::string hand;  ///< a hand URDF to draw
  std::string hand_pose;
  std::vector<std::string> hand_joints;  ///< name=position
  std::string hand_geometry = "visual";
  // a trial of a trials.json (--scene, --trials, --trial, --phase)
  std::string scene;
  std::string trials;
  int trial = -1;
  std::string phase = "closed";
  bool trial_given = false, phase_given = false, view_dir_given = false, background_given = false;
  CommonOptions common;
  CacheOption cache;
};

// comma-separated numbers, exactly n of them
std::vector<double> ParseNumbers(const std::string& text, size_t n, const std::string& source) {
  std::vector<double> values;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      size_t used = 0;
      values.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw base::InputError(source, "'" + text + "' is not " + std::to_string(n) + " comma-separated numbers");
    }
    if (!std::isfinite(values.back())) throw base::InputError(source, "'" + text + "' has a non-finite number");
  }
  if (values.size() != n)
    throw base::InputError(source, "'" + text + "' is not " + std::to_string(n) + " comma-separated numbers");
  return values;
}

Eigen::Vector3f ParseColour(const std::string& text, const std::string& source) {
  const auto v = ParseNumbers(text, 3, source);
  for (double c : v)
    if (c < 0 || c > 1) throw base::InputError(source, "colour components must be within [0, 1]: '" + text + "'");
  return Eigen::Vector3d(v[0], v[1], v[2]).cast<float>();
}

// default colours: the paper's figures use a grey model, a red view, a green aligned model
const Eigen::Vector3f kMeshPalette[] = {{0.72f, 0.72f, 0.72f}, {0.35f, 0.55f, 0.8f}, {0.85f, 0.65f, 0.35f}};
const Eigen::Vector3f kCloudPalette[] = {
    {0.9f, 0.1f, 0.1f}, {0.1f, 0.75f, 0.2f}, {0.15f, 0.3f, 0.95f}, {0.95f, 0.55f, 0.05f}, {0.6f, 0.2f, 0.8f}};

nlohmann::json CameraJson(const sim::Camera& c) {
  return {{"X_WC", base::PoseToJson(c.X_WC)},
          {"width", c.width},
          {"height", c.height},
          {"fx", c.fx},
          {"fy", c.fy},
          {"cx", c.cx},
          {"cy", c.cy}};
}

// colours of the trial pictures: those of run's hand pictures, the station in a warm grey that is not
// the hand's, the contacts in yellow
const Eigen::Vector3f kTrialObject(0.85f, 0.55f, 0.15f), kTrialHand(0.75f, 0.77f, 0.8f),
    kTrialBackground(0.12f, 0.13f, 0.16f), kTrialObstacle(0.56f, 0.5f, 0.44f), kContact(1.0f, 0.86f, 0.1f),
    kSensor(0.2f, 0.4f, 0.95f);  // the work sensor, as scene.png draws it

// one state of one trial of a trials.json (trials[K].states.closed or .disturbed)
struct TrialState {
  int index = 0;
  std::string phase;  // "closed", "disturbed" or "struck"
  double t_s = 0.0;
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity(), X_WH = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_WH_grasp = Eigen::Isometry3d::Identity();
  Eigen::Vector3d p_O = Eigen::Vector3d::Zero(), t_O = Eigen::Vector3d::UnitX();  // the pair, frame O
  std::vector<std::pair<std::string, double>> joints;
  struct Contact {
    Eigen::Vector3d p_W, n_W;
    double force_n;
  };
  std::vector<Contact> contacts;
  std::string line;  // "trial K  fingers  held  slip ..."
  size_t trials = 0;
};

std::string Fixed3(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.3f", v);
  return buf;
}

Eigen::Vector3d Vec3(const nlohmann::json& j) {
  if (!j.is_array() || j.size() != 3) throw std::invalid_argument("a 3-vector must be an array of 3 numbers");
  return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()};
}

// trial o.trial, state o.phase of o.trials, checked against the scene file's bytes; every problem is
// one InputError naming the trials file
TrialState ReadTrialState(const SnapshotOptions& o, const sim::UrdfModel& urdf) {
  const std::string& file = o.trials;
  const nlohmann::json doc = base::ReadJsonFile(file);
  if (!doc.is_object() || !doc.contains("trials") || !doc["trials"].is_array())
    throw base::InputError(file,
                           "is not a trials file: it has no \"trials\" list (graspsim simulate or run writes one)");
  const size_t n = doc["trials"].size();
  const std::string this_hash = sim::FileContentHash(o.scene);
  if (!doc.contains("scene_hash") || !doc["scene_hash"].is_string())
    throw base::InputError(file, "has no scene_hash, so it cannot be matched to " + o.scene +
                                     " (written by an older graspsim? rerun simulate or run)");
  const std::string hash = doc["scene_hash"];
  if (hash != this_hash)
    throw base::InputError(
        file, "was written for another scene (scene hash " + hash + ", this scene " + o.scene + " " + this_hash + ")");
  if (o.trial < 0 || static_cast<size_t>(o.trial) >= n)
    throw base::InputError(
        file,
        "--trial " + std::to_string(o.trial) + " is out of range: the file has " +
            (n == 0 ? std::string("no trials")
                    : std::to_string(n) + (n == 1 ? " trial (0)" : " trials (0.." + std::to_string(n - 1) + ")")));
  const std::string what = "trial " + std::to_string(o.trial);
  TrialState st;
  st.index = o.trial;
  st.phase = o.phase;
  st.trials = n;
  try {
    const nlohmann::json& t = doc["trials"][o.trial];
    const std::string outcome = t.at("outcome");
    const std::string failed = t.at("failed_phase").is_null() ? "" : t.at("failed_phase").get<std::string>();
    const std::string ended = "(outcome " + outcome + (failed.empty() ? "" : " in " + failed) + ")";
    if (!t.contains("states") || t["states"].is_null())
      throw base::InputError(file, what + " has no recorded states (states is null: the run did not record snapshots)");
    static const nlohmann::json kNone = nullptr;
    const nlohmann::json& s = t["states"].contains(o.phase) ? t["states"][o.phase] : kNone;  // older files: no struck
    if (s.is_null())
      throw base::InputError(file, what + " has no " + o.phase + " state: " +
                                       (o.phase == "closed"   ? "the trial ended before the end of the close "
                                        : o.phase == "struck" ? "the hand did not push the object on the approach "
                                                              : "the trial ended before the disturbance ") +
                                       ended);
    st.t_s = s.at("t_s");
    st.X_WO = base::PoseFromJson(s.at("X_WO"), file + ": " + what + " states." + o.phase + ".X_WO");
    st.X_WH = base::PoseFromJson(s.at("X_WH"), file + ": " + what + " states." + o.phase + ".X_WH");
    st.X_WH_grasp = base::PoseFromJson(t.at("X_WH_grasp"), file + ": " + what + " X_WH_grasp");
    st.p_O = Vec3(t.at("grasp").at("p"));
    st.t_O = Vec3(t.at("grasp").at("t"));
    for (const auto& [name, q] : s.at("joints").items()) {
      if (urdf.JointIndex(name) < 0)
        throw base::InputError(file,
                               what + " states." + o.phase + ": joint '" + name + "' is not a joint of " + urdf.source);
      st.joints.emplace_back(name, q.get<double>());
    }
    for (const auto& c : s.at("contacts"))
      st.contacts.push_back({Vec3(c.at("p_W")), Vec3(c.at("n_W")), c.at("normal_force_n").get<double>()});
    sim::TrialResult::Push push;  // a pushed trial's strike (files before 0.2 have no "push")
    if (t.contains("push") && t["push"].is_object()) {
      push.valid = true;
      push.link = t["push"].at("link");
      push.time_s = t["push"].at("time_s");
      push.moved_m = t["push"].at("moved_m");
      push.moved_rad = t["push"].at("moved_deg").get<double>() * M_PI / 180;
    }
    st.line = sim::TrialPictureLine(o.trial, t.at("grasp_type"), outcome, t.at("max_slip_from_close_m"),
                                    t.at("max_slip_from_close_rad"), failed, sim::PushSummary(push));
  } catch (const base::InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw base::InputError(file, what + ": " + base::JsonExceptionText(e));
  }
  const auto finite = [](const Eigen::Isometry3d& X) { return X.matrix().allFinite(); };
  if (!finite(st.X_WO) || !finite(st.X_WH) || !std::isfinite(st.t_s))
    throw base::InputError(file, what + " states." + o.phase + " has a non-finite number");
  return st;
}

void RunSnapshot(SnapshotOptions& o) {
  const auto t0 = base::Clock::now();
  ApplyCommonOptions(o.common);
  if (o.width < 1 || o.height < 1 || o.width > 8192 || o.height > 8192)
    throw base::InputError("--width/--height", "image size " + std::to_string(o.width) + "x" +
                                                   std::to_string(o.height) + " is not within 1..8192");
  if (base::FileExtension(o.out) != "png") throw base::InputError(o.out, "output must end in .png");
  CheckOutput(o.out);
  if (o.hand.empty() && (!o.hand_pose.empty() || !o.hand_joints.empty()))
    throw base::InputError(o.hand_pose.empty() ? "--hand-joints" : "--hand-pose", "needs --hand");
  // a trial: --scene and --trials together, with --trial K
  const bool trial_mode = !o.trials.empty();
  if (trial_mode && o.scene.empty())
    throw base::InputError(o.trials, "--trials needs --scene, the scene file the trials were run in");
  // the scene alone: --scene without --trials draws the station and its work sensor, as scene.png does
  const bool scene_mode = !trial_mode && !o.scene.empty();
  if (!trial_mode && (o.trial_given || o.phase_given))
    throw base::InputError(o.trial_given ? "--trial" : "--phase", "needs --trials FILE and --scene S.yaml");
  if (trial_mode && !o.trial_given) throw base::InputError(o.trials, "--trials needs --trial K, the trial to draw");
  if (trial_mode && !o.hand.empty()) throw base::InputError("--hand", "give --hand or --trials, not both");
  if (o.meshes.empty() && o.clouds.empty() && o.hand.empty() && !trial_mode && !scene_mode)
    throw base::InputError("snapshot", "nothing to draw: give --mesh, --cloud, --hand, --scene or --trials");
  if (o.poses.size() > o.meshes.size()) throw base::InputError("--pose", "more poses than meshes");
  if (o.mesh_colors.size() > o.meshes.size()) throw base::InputError("--color", "more colours than meshes");
  if (o.cloud_colors.size() > o.clouds.size()) throw base::InputError("--cloud-color", "more colours than clouds");
  if (o.cloud_poses.size() > o.clouds.size()) throw base::InputError("--cloud-pose", "more poses than clouds");

  // a trial: its state read and checked before anything is drawn
  std::optional<sim::Scene> scene;
  std::optional<TrialState> trial;
  if (trial_mode || scene_mode) scene = sim::LoadScene(o.scene);
  if (trial_mode) trial = ReadTrialState(o, sim::LoadUrdf(scene->hand_urdf));

  // the scene: meshes at their poses (X_WO), clouds in W
  sim::Renderer renderer(o.width, o.height);
  const Eigen::Vector3f background = trial_mode && !o.background_given ? kTrialBackground
                                                                       : ParseColour(o.background, "--background");
  renderer.SetBackground(background);
  // text on the picture (sim/image_text.h): a title bar and a legend, unless --no-labels or too small
  const bool labels = !o.no_labels && sim::LabelsFit(o.width, o.height);
  const int scale = sim::TextScaleFor(o.width, o.height), pad = 3 * scale;
  const int bar = sim::TextHeight(scale) + 2 * pad;
  nlohmann::json items = nlohmann::json::array();
  std::vector<sim::LegendEntry> legend;  // one row per mesh and cloud: its colour and file name
  const auto file_name = [](const std::string& path) { return std::filesystem::path(path).filename().string(); };
  base::Diagnostics diag(base::StderrSink(o.common.quiet));
  sim::MeshLoadOptions lo;
  lo.scale = Eigen::Vector3d::Constant(o.scale);
  lo.diagnostics = &diag;
  lo.check_scale = true;
  for (size_t i = 0; i < o.meshes.size(); ++i) {
    const Eigen::Isometry3d X_WO =
        i < o.poses.size() ? base::PoseFromCliString(o.poses[i], "--pose") : Eigen::Isometry3d::Identity();
    const Eigen::Vector3f rgb =
        i < o.mesh_colors.size() ? ParseColour(o.mesh_colors[i], "--color") : kMeshPalette[i % std::size(kMeshPalette)];
    CheckNotDirectory(o.meshes[i], "mesh file");
    renderer.AddMesh(sim::LoadMesh(o.meshes[i], lo), X_WO, rgb, static_cast<int>(i));
    items.push_back({{"mesh", o.meshes[i]}, {"X_WO", base::PoseToJson(X_WO)}, {"rgb", {rgb.x(), rgb.y(), rgb.z()}}});
    legend.push_back({sim::ToRgb8(rgb), "mesh " + file_name(o.meshes[i])});
  }
  for (size_t i = 0; i < o.clouds.size(); ++i) {
    const base::PointCloud cloud = LoadCloud(o.clouds[i]);
    if (cloud.empty()) throw base::InputError(o.clouds[i], "cloud has no points");
    const Eigen::Vector3f rgb = i < o.cloud_colors.size() ? ParseColour(o.cloud_colors[i], "--cloud-color")
                                                          : kCloudPalette[i % std::size(kCloudPalette)];
    const Eigen::Isometry3d X_WC = i < o.cloud_poses.size() ? base::PoseFromCliString(o.cloud_poses[i], "--cloud-pose")
                                                            : Eigen::Isometry3d::Identity();
    renderer.AddPoints(cloud, X_WC, rgb, o.point_size);
    items.push_back({{"cloud", o.clouds[i]},
                     {"points", cloud.size()},
                     {"X_W_cloud", base::PoseToJson(X_WC)},
                     {"rgb", {rgb.x(), rgb.y(), rgb.z()}}});
    legend.push_back(
        {sim::ToRgb8(rgb), "cloud " + file_name(o.clouds[i]) + " (" + std::to_string(cloud.size()) + " points)"});
  }

  if (!o.hand.empty()) {
    // the hand: its palm at --hand-pose, its joints at 0 unless --hand-joints name=position
    const sim::UrdfModel urdf = sim::LoadUrdf(o.hand);
    const Eigen::Isometry3d X_WH =
        o.hand_pose.empty() ? Eigen::Isometry3d::Identity() : base::PoseFromCliString(o.hand_pose, "--hand-pose");
    std::vector<double> q(urdf.joints.size(), 0.0);
    for (const std::string& nv : o.hand_joints) {
      const auto eq = nv.find('=');
      const int j = eq == std::string::npos ? -1 : urdf.JointIndex(nv.substr(0, eq));
      if (j < 0)
        throw base::InputError("--hand-joints", "'" + nv + "' is not JOINT=POSITION with a joint of " + o.hand);
      q[j] = ParseNumbers(nv.substr(eq + 1), 1, "--hand-joints")[0];
    }
    const sim::HandGeometry geometry = *sim::HandGeometryFromString(o.hand_geometry);
    const auto shapes = sim::HandShapesAt(urdf, X_WH, q, geometry);
    const Eigen::Vector3f hand_rgb(0.75f, 0.77f, 0.8f);  // the hand colour of run's pictures
    sim::AddHandShapes(renderer, shapes, hand_rgb, static_cast<int>(o.meshes.size()));
    items.push_back({{"hand", o.hand}, {"X_WH", base::PoseToJson(X_WH)}, {"hand_geometry", o.hand_geometry}});
    legend.push_back(
        {sim::ToRgb8(hand_rgb),
         "hand " + file_name(o.hand) + (geometry == sim::HandGeometry::kCollision ? " (collision shapes)" : "")});
    for (const auto& [name, rgb] : sim::HandMaterials(shapes))
      legend.push_back({sim::ToRgb8(rgb), name.empty() ? "hand (material)" : "hand " + name});
  }

  // the trial: the object at the state's X_WO, the hand at its X_WH with the recorded joints, the contacts
  // with their normal forces; then the station (not framed: the camera frames object and hand)
  std::vector<std::string> lines;
  Eigen::AlignedBox3d frame_box;
  Eigen::Vector3d trial_view = Eigen::Vector3d::Zero();
  std::string trial_title;
  if (trial_mode) {
    base::Diagnostics compile_diag(base::StderrSink(o.common.quiet));
    const auto world_model = sim::WorldModel::Compile(*scene, &compile_diag, sim::CompileOptions{o.cache.Resolve()});
    const sim::WorldModel& world = *world_model;
    const sim::UrdfModel& urdf = world.hand().urdf();
    renderer.AddMesh(world.target().mesh_O, trial->X_WO, kTrialObject, static_cast<int>(o.meshes.size()));
    std::vector<double> q(urdf.joints.size(), 0.0);
    for (const auto& [name, value] : trial->joints) q[urdf.JointIndex(name)] = value;
    const sim::HandGeometry geometry = *sim::HandGeometryFromString(o.hand_geometry);
    const auto shapes = sim::HandShapesAt(urdf, trial->X_WH, q, geometry);
    sim::AddHandShapes(renderer, shapes, kTrialHand, static_cast<int>(o.meshes.size()) + 1);
    // a point on each contact, an arrow of its normal force into the object (1 cm per N, 5 mm to 6 cm)
    for (const auto& c : trial->contacts) {
      renderer.AddSphere(c.p_W, 0.003, kContact);
      if (c.force_n > 1e-3) {
        const double len = std::clamp(0.01 * c.force_n, 0.005, 0.06);
        renderer.AddArrow(c.p_W - len * c.n_W.normalized(), c.p_W, 0.0012, kContact);
      }
    }
    frame_box = renderer.Bounds();
    sim::SceneDrawOptions colours;
    colours.target = false;
    colours.obstacle_rgb = kTrialObstacle;
    sim::AddSceneToRenderer(renderer, world, colours);
    // the view of run's hand pictures: across the pair and a little along the approach
    const Eigen::Vector3d approach_W = trial->X_WH_grasp.linear() * world.hand().X_GH().inverse().linear().col(2);
    const Eigen::Vector3d side_W = world.target().X_WO.linear() * (trial->t_O - trial->p_O).normalized();
    trial_view = side_W.cross(approach_W) + 0.5 * approach_W - 0.3 * Eigen::Vector3d::UnitZ();
    if (std::abs(trial_view.normalized().z()) > 0.95) trial_view = (trial_view.normalized() + 0.5 * Eigen::Vector3d::UnitX());
    const std::string when = trial->phase == "closed"   ? "end of close"
                             : trial->phase == "struck" ? "struck on the approach"
                                                        : "after disturbance";
    trial_title = "trial " + std::to_string(trial->index) + " \u2014 scene " + file_name(o.scene) + ", part " +
                  world.scene().target().name + " \u2014 " + when + ", t " + Fixed3(trial->t_s) + " s, " +
                  file_name(o.trials);
    lines.push_back(trial->line);
    legend.push_back({sim::ToRgb8(kTrialObject), "object (" + world.scene().target().name + ")"});
    legend.push_back({sim::ToRgb8(kTrialHand), geometry == sim::HandGeometry::kCollision ? "hand (collision shapes)"
                                                                                          : "hand"});
    for (const auto& [name, rgb] : sim::HandMaterials(shapes))
      legend.push_back({sim::ToRgb8(rgb), name.empty() ? "hand (material)" : "hand " + name});
    legend.push_back({sim::ToRgb8(kContact), "contacts, arrows: normal force (1 cm per N)"});
    if (world.scene().objects.size() > 1) legend.push_back({sim::ToRgb8(colours.object_rgb), "other objects"});
    if (!world.scene().obstacles.empty()) legend.push_back({sim::ToRgb8(kTrialObstacle), "obstacles"});
    items.push_back({{"trials", o.trials},
                     {"scene", o.scene},
                     {"trial", trial->index},
                     {"phase", trial->phase},
                     {"t_s", trial->t_s},
                     {"X_WO", base::PoseToJson(trial->X_WO)},
                     {"X_WH", base::PoseToJson(trial->X_WH)},
                     {"contacts", trial->contacts.size()},
                     {"hand_geometry", o.hand_geometry}});
  }

  if (scene_mode) {
    // the station as run's scene.png draws it before the trials: objects (the target orange),
    // obstacles, the work sensor (a sphere, its arrow the view axis)
    base::Diagnostics compile_diag(base::StderrSink(o.common.quiet));
    const auto world_model = sim::WorldModel::Compile(*scene, &compile_diag, sim::CompileOptions{o.cache.Resolve()});
    const sim::WorldModel& world = *world_model;
    sim::SceneDrawOptions colours{};
    const Eigen::Isometry3d& X_WS = world.scene().work.X_WS;
    renderer.AddMesh(world.target().mesh_O, world.scene().target().X_WO, colours.target_rgb);
    renderer.AddSphere(X_WS.translation(), 0.03, kSensor);
    renderer.AddArrow(X_WS.translation(), X_WS * Eigen::Vector3d(0, 0, 0.25), 0.008, kSensor);
    // framed as scene.png is: the target, the sensor and what --mesh/--cloud/--hand added, the rest
    // of the station behind them
    frame_box = renderer.Bounds();
    colours.target = false;
    sim::AddSceneToRenderer(renderer, world, colours);
    trial_view = Eigen::Vector3d(0.55, 0.9, -0.5);  // scene.png's direction
    trial_title = "scene " + file_name(o.scene) + ", part " + world.scene().target().name + " \u2014 station and sensor";
    legend.push_back({sim::ToRgb8(colours.target_rgb), "target (" + world.scene().target().name + ")"});
    if (world.scene().objects.size() > 1) legend.push_back({sim::ToRgb8(colours.object_rgb), "other objects"});
    if (!world.scene().obstacles.empty()) legend.push_back({sim::ToRgb8(colours.obstacle_rgb), "obstacles"});
    legend.push_back({sim::ToRgb8(kSensor), "work sensor, arrow: view axis"});
    items.push_back({{"scene", o.scene},
                     {"X_WO_target", base::PoseToJson(world.scene().target().X_WO)},
                     {"X_WS", base::PoseToJson(X_WS)}});
  }

  // camera: an explicit optical-frame pose, a look-at, or framing the whole scene
  sim::Camera camera;
  if (!o.camera.empty() && !o.look_at.empty())
    throw base::InputError("--camera", "give --camera or --look-at, not both");
  const auto bounds = renderer.Bounds();
  if (bounds.isEmpty()) throw base::InputError("snapshot", "nothing to draw (all clouds are non-finite)");
  if (!o.camera.empty() || !o.look_at.empty()) {
    Eigen::Isometry3d X_WC;
    if (!o.camera.empty()) {
      X_WC = base::PoseFromCliString(o.camera, "--camera");
    } else {
      const auto v = ParseNumbers(o.look_at, 6, "--look-at");
      const Eigen::Vector3d eye(v[0], v[1], v[2]), target(v[3], v[4], v[5]);
      // z up, unless looking along z: then -y up (a sensor frame's image up)
      const bool along_z = (target - eye).normalized().cross(Eigen::Vector3d::UnitZ()).norm() < 1e-6;
      X_WC = sim::LookAt(eye, target, along_z ? Eigen::Vector3d(-Eigen::Vector3d::UnitY()) : Eigen::Vector3d::UnitZ());
    }
    camera = sim::MakeCamera(X_WC, o.width, o.height, o.fov_deg);
    // clip planes around the scene as seen from this camera
    double zmin = 1e30, zmax = -1e30;
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3d corner = bounds.corner(static_cast<Eigen::AlignedBox3d::CornerType>(k));
      const double z = (X_WC.inverse(Eigen::Isometry) * corner).z();
      zmin = std::min(zmin, z);
      zmax = std::max(zmax, z);
    }
    camera.far_m = std::max(zmax * 1.05 + 0.01, 0.1);
    camera.near_m = std::max({1e-3, 0.9 * zmin, camera.far_m * 1e-5});
  } else if (trial_mode || scene_mode) {
    // object and hand (or target and sensor) framed as run's pictures frame them, the station behind them visible
    Eigen::Vector3d d = trial_view;
    if (o.view_dir_given) {
      const auto v = ParseNumbers(o.view_dir, 3, "--view-dir");
      d = Eigen::Vector3d(v[0], v[1], v[2]);
    }
    camera = sim::FramingCamera(frame_box, o.width, o.height, d, Eigen::Vector3d::UnitZ(), o.fov_deg);
    camera.far_m = std::max(camera.far_m, 8.0);
    if (labels) sim::LeaveRoomForTitleBar(camera, bar);
  } else {
    const auto d = ParseNumbers(o.view_dir, 3, "--view-dir");
    camera = sim::FramingCamera(bounds, o.width, o.height, {d[0], d[1], d[2]}, Eigen::Vector3d::UnitZ(), o.fov_deg);
    if (labels) sim::LeaveRoomForTitleBar(camera, bar);
  }

  sim::Image image = renderer.RenderColor(camera);
  if (labels) {
    // the title (--title, or what is drawn) on a bar matching the background, the legend in the lower left
    std::string title = o.title.empty() ? trial_title : o.title;
    if (title.empty()) {
      title = "snapshot \u2014 ";
      for (size_t i = 0; i < legend.size(); ++i) title += (i ? ", " : "") + legend[i].label;
    }
    const bool dark = background.sum() < 1.5f;
    const sim::Rgb8 ink = dark ? sim::Rgb8{232, 232, 236} : sim::Rgb8{50, 52, 60};
    const sim::Rgb8 bar_rgb = dark ? sim::Rgb8{22, 23, 28} : sim::Rgb8{228, 230, 234};
    const sim::Rgb8 box = dark ? sim::Rgb8{40, 42, 50} : sim::Rgb8{245, 245, 247};
    int top = sim::DrawTitleBar(image, title, ink, bar_rgb, scale, pad).height;
    for (const auto& line : lines) {  // the trial line under the title, as on run's hand pictures
      const sim::TextBox b = sim::DrawTextOnBox(image, pad, top + pad, line, ink, box, scale, pad, 0.85);
      top = b.y + b.height;
    }
    sim::DrawLegend(image, legend, sim::Corner::kBottomLeft, ink, box, scale, pad, 0.85);
  }
  sim::SavePng(o.out, image);
  nlohmann::json j;
  j["command"] = "snapshot";
  j["out"] = o.out;
  j["width"] = image.width;
  j["height"] = image.height;
  j["camera"] = CameraJson(camera);
  j["items"] = items;
  j["labels"] = labels;
  j["seconds"] = base::SecondsSince(t0);
  PrintLine(base::WithVersion(j).dump(2));
}

}  // namespace

void RegisterSnapshot(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<SnapshotOptions>();
  auto* sub = app.add_subcommand("snapshot", "Off-screen PNG picture of meshes and clouds");
  sub->footer(
      "Draws meshes (flat shaded, each at its --pose X_WO, x,y,z,roll,pitch,yaw in m and degrees)\n"
      "and point clouds (in W, or at --cloud-pose) off-screen with OSMesa and writes a PNG. --mesh,\n"
      "--pose and --color pair up in order, as do --cloud, --cloud-pose and --cloud-color; clouds\n"
      "are red, green, blue, ... unless --cloud-color is given.\n"
      "The camera frames the whole scene from --view-dir unless --camera (its optical-frame pose\n"
      "X_WC: +z view, +x right, +y down) or --look-at eye,target is given.\n"
      "From 320x240 pixels on the picture carries a title bar (--title, or the files drawn) and a\n"
      "legend of the colours in its lower left corner, unless --no-labels; with automatic framing the\n"
      "scene is then framed a little smaller and lower, below the bar.\n"
      "--hand URDF draws a hand: its palm (root link) at --hand-pose, its joints at --hand-joints\n"
      "(default 0: straight fingers), with its URDF visuals (--hand-geometry visual, the default; links\n"
      "without visuals show their collision shapes) or the collision shapes the physics uses\n"
      "(--hand-geometry collision), in the hand colour of run's pictures and the URDF materials' colours.\n"
      "--scene S.yaml --trials trials.json --trial K [--phase closed|disturbed|struck] draws trial K of a\n"
      "`simulate` or `run` in that scene at a recorded state (trials[K].states: the end of close, default,\n"
      "after the disturbance, or where a pushed trial's hand struck the object): the station, the object\n"
      "at the state's X_WO, the hand at its X_WH with the recorded joints, the contact points and their\n"
      "normal forces (yellow arrows, 1 cm per N), with the title and trial line of run's hand pictures,\n"
      "framed as they are (--view-dir, --camera, --look-at override). A trials file written for other scene bytes (its "
      "scene_hash), a trial out of\n"
      "range or without that state is refused (exit 2, nothing written).\n"
      "--scene S.yaml alone draws the station as run's scene.png does before the trials: the objects\n"
      "(the target orange), the obstacles and the work sensor (blue, its arrow the view axis), framed\n"
      "on the target and the sensor as scene.png is (--view-dir, --camera, --look-at override);\n"
      "--mesh, --cloud and --hand add to it (all in W).");
  sub->add_option("--mesh", o->meshes, "Mesh to draw (repeatable)");
  sub->add_option("--pose", o->poses, "Pose X_WO of the matching --mesh: x,y,z,roll,pitch,yaw (repeatable)");
  sub->add_option("--color", o->mesh_colors, "Colour r,g,b in [0,1] of the matching --mesh (repeatable)");
  sub->add_option("--cloud", o->clouds, "Point cloud (PCD/PLY) to draw, in W unless --cloud-pose (repeatable)");
  sub->add_option("--cloud-color", o->cloud_colors, "Colour r,g,b of the matching --cloud (repeatable)");
  sub->add_option("--cloud-pose", o->cloud_poses,
                  "Pose in W of the matching --cloud's frame, e.g. X_WS for a view (default identity; repeatable)");
  sub->add_option("--out", o->out, "PNG to write")->required();
  sub->add_option("--width", o->width, "Image width, pixels")->capture_default_str();
  sub->add_option("--height", o->height, "Image height, pixels")->capture_default_str();
  sub->add_option("--camera", o->camera, "Camera optical-frame pose X_WC: x,y,z,roll,pitch,yaw (m, deg)");
  sub->add_option("--look-at", o->look_at, "Camera at eye looking at target: ex,ey,ez,tx,ty,tz (m), z up");
  sub->add_option("--view-dir", o->view_dir, "View direction for automatic framing: dx,dy,dz")->capture_default_str();
  sub->add_option("--fov", o->fov_deg, "Vertical field of view, degrees")
      ->check(CLI::Range(1.0, 170.0))
      ->capture_default_str();
  sub->add_option("--point-size", o->point_size, "Cloud point size, pixels")
      ->check(CLI::Range(1.0, 64.0))
      ->capture_default_str();
  sub->add_option("--background", o->background, "Background colour r,g,b in [0,1]")->capture_default_str();
  sub->add_option("--title", o->title, "Title line on the picture (default: the meshes and clouds drawn)");
  sub->add_flag("--no-labels", o->no_labels, "No title bar and no legend on the picture");
  sub->add_option("--hand", o->hand,
                  "A hand URDF, or a hand description (.yaml) naming one, to draw (its palm at --hand-pose, joints at "
                  "0 or --hand-joints)");
  sub->add_option("--hand-pose", o->hand_pose, "Pose X_WH of the --hand's root link: x,y,z,roll,pitch,yaw");
  sub->add_option("--hand-joints", o->hand_joints,
                  "Joint position of the --hand, JOINT=POSITION in rad or m (repeatable; others at 0, mimic "
                  "joints follow their leaders)");
  sub->add_option("--hand-geometry", o->hand_geometry,
                  "What to draw of the --hand: visual (its URDF <visual> shapes) or collision (the shapes the "
                  "physics uses)")
      ->check(CLI::IsMember({"visual", "collision"}))
      ->capture_default_str();
  sub->add_option("--scene", o->scene, "Scene file (YAML): alone, its station and sensor; with --trials, the scene they ran in");
  sub->add_option("--trials", o->trials,
                  "trials.json of `simulate` or `run` in --scene: draw its --trial K at a recorded state");
  sub->add_option("--trial", o->trial, "The trial of --trials to draw (its index, 0..)")
      ->each([o](const std::string&) { o->trial_given = true; });
  sub->add_option("--phase", o->phase,
                  "The state of the --trial: closed (end of close, default), disturbed (after the disturbance) or "
                  "struck (a pushed trial: where the hand struck the object on the approach)")
      ->check(CLI::IsMember({"closed", "disturbed", "struck"}))
      ->each([o](const std::string&) { o->phase_given = true; })
      ->capture_default_str();
  sub->add_option("--scale", o->scale, "Mesh units to metres (0.001 for meshes in mm)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  AddCacheOption(sub, o->cache);
  AddCommonOptions(sub, o->common);
  CLI::Option* view_dir_opt = sub->get_option("--view-dir");
  CLI::Option* background_opt = sub->get_option("--background");
  sub->callback([o, view_dir_opt, background_opt, &exit_code] {
    o->view_dir_given = view_dir_opt->count() > 0;
    o->background_given = background_opt->count() > 0;
    RunSnapshot(*o);
    exit_code = kDone;
  });
}

}  // namespace graspsim::app
