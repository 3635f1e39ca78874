#include "sim/scene.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>

#include "base/error.h"
#include "base/format.h"
#include "base/io.h"
#include "base/pose.h"
#include "sim/mass_properties.h"
#include "sim/mesh.h"
#include "sim/yaml_check.h"

namespace graspsim::sim {

namespace fs = std::filesystem;

namespace {

struct Ctx : YamlCheck {
  int Int(const YAML::Node& n, const std::string& what) const {
    if (!n.IsScalar()) Fail(n, what + " must be an integer");
    try {
      return n.as<int>();
    } catch (const YAML::BadConversion&) {
      Fail(n, what + " must be an integer, got '" + n.Scalar() + "'");
    }
  }
  bool Bool(const YAML::Node& n, const std::string& what) const {
    if (!n.IsScalar()) Fail(n, what + " must be true or false");
    try {
      return n.as<bool>();
    } catch (const YAML::BadConversion&) {
      Fail(n, what + " must be true or false, got '" + n.Scalar() + "'");
    }
  }
  std::string Str(const YAML::Node& n, const std::string& what) const {
    if (!n.IsScalar()) Fail(n, what + " must be a string");
    return n.Scalar();
  }
  Eigen::Vector3d Vec3(const YAML::Node& n, const std::string& what) const {
    if (!n.IsSequence() || n.size() != 3) Fail(n, what + " must be a list of 3 numbers");
    return Eigen::Vector3d(Num(n[0], what), Num(n[1], what), Num(n[2], what));
  }
  Eigen::Isometry3d Pose(const YAML::Node& n, const std::string& what) const {
    Keys(n, what, {"xyz", "rpy_deg"});
    Eigen::Vector3d xyz = Eigen::Vector3d::Zero(), rpy = Eigen::Vector3d::Zero();
    if (n["xyz"]) xyz = Vec3(n["xyz"], what + ".xyz");
    if (n["rpy_deg"]) rpy = Vec3(n["rpy_deg"], what + ".rpy_deg") * (M_PI / 180.0);
    return base::PoseFromXyzRpy(xyz, rpy);
  }
  Eigen::Vector3d Scale(const YAML::Node& n, const std::string& what) const {
    if (n.IsSequence()) {
      const Eigen::Vector3d s = Vec3(n, what);
      if (!(s.minCoeff() > 0.0)) Fail(n, what + " must be positive");
      return s;
    }
    return Eigen::Vector3d::Constant(Positive(n, what));
  }
  DecompositionParams Decomposition(const YAML::Node& n, const std::string& what) const {
    Keys(n, what,
         {"method", "convex_ratio", "max_parts", "resolution", "max_error_percent", "max_vertices_per_part",
          "min_clusters", "concavity", "fill"});
    DecompositionParams p;
    if (n["method"]) p.method = Str(n["method"], what + ".method");
    if (n["convex_ratio"]) p.convex_ratio = Num(n["convex_ratio"], what + ".convex_ratio");
    if (n["max_parts"]) p.max_parts = Int(n["max_parts"], what + ".max_parts");
    if (n["resolution"]) p.resolution = Int(n["resolution"], what + ".resolution");
    if (n["max_error_percent"]) p.max_error_percent = Num(n["max_error_percent"], what + ".max_error_percent");
    if (n["max_vertices_per_part"])
      p.max_vertices_per_part = Int(n["max_vertices_per_part"], what + ".max_vertices_per_part");
    if (n["min_clusters"]) p.min_clusters = Int(n["min_clusters"], what + ".min_clusters");
    if (n["concavity"]) p.concavity = Num(n["concavity"], what + ".concavity");
    if (n["fill"]) p.fill = Str(n["fill"], what + ".fill");
    try {
      CheckDecompositionParams(p, what);
    } catch (const base::InputError& e) {
      // the check names the field ("decomposition.max_parts ..."); the scene adds its file, line and object
      std::string problem = e.problem();
      if (problem.rfind("decomposition.", 0) == 0) problem = what + problem.substr(std::string("decomposition").size());
      Fail(n, problem);
    }
    return p;
  }
  std::string File(const YAML::Node& n, const std::string& what) const {
    const std::string rel = Str(n, what);
    const fs::path p = fs::path(rel).is_absolute() ? fs::path(rel) : dir / rel;
    std::error_code ec;
    if (fs::is_directory(p, ec)) Fail(n, what + " '" + rel + "' is a directory (" + p.string() + "), not a file");
    if (fs::exists(p, ec) && !fs::is_regular_file(p, ec))
      Fail(n, what + " '" + rel + "' is not a regular file (" + p.string() + ")");
    if (!fs::is_regular_file(p, ec)) Fail(n, what + " '" + rel + "' not found (looked for " + p.string() + ")");
    return p.lexically_normal().string();
  }
  // a mesh file: there, and one that sim::CheckMeshFile takes (readable, within its cap, a format
  // assimp reads), at the key's line: a misspelt or wrong file is found when the scene is read
  std::string MeshFile(const YAML::Node& n, const std::string& what) const {
    const std::string p = File(n, what);
    try {
      CheckMeshFile(p);
    } catch (const base::InputError& e) {
      Fail(n, what + " '" + Str(n, what) + "': " + e.problem());
    }
    return p;
  }
};

// sensors.*.noise_model: gaussian or kinect_v2 (sim::NoiseModel)
NoiseModel NoiseModelKey(const Ctx& c, const YAML::Node& n, const std::string& what) {
  const std::string name = c.Str(n, what);
  for (const NoiseModel m : {NoiseModel::kGaussian, NoiseModel::kKinectV2})
    if (name == ToString(m)) return m;
  c.Fail(n, what + " must be gaussian or kinect_v2, not '" + name + "'");
}

// the scene's trial section: the disturbance, the tolerances, the protocol, the convergence gate and
// robustness sampling (docs/design.md §7)
void LoadTrialSection(const Ctx& c, const YAML::Node& t, Scene& s) {
  c.Keys(t, "trial",
         {"linear_accel", "angular_accel", "pulse_s", "carry_residual", "tolerance", "robustness", "protocol",
          "convergence"});
  if (t["protocol"]) {
    const std::string name = c.Str(t["protocol"], "trial.protocol");
    const std::optional<Protocol> protocol = ProtocolFromString(name);
    if (!protocol)
      c.Fail(t["protocol"], std::string("trial.protocol must be ") + ProtocolNames() + ", not '" + name + "'");
    s.trial.protocol = *protocol;
  }
  if (t["linear_accel"]) s.trial.linear_accel = c.Num(t["linear_accel"], "trial.linear_accel");
  if (t["angular_accel"]) s.trial.angular_accel = c.Num(t["angular_accel"], "trial.angular_accel");
  if (s.trial.linear_accel < 0) c.Fail(t["linear_accel"], "trial.linear_accel must be >= 0");
  if (s.trial.angular_accel < 0) c.Fail(t["angular_accel"], "trial.angular_accel must be >= 0");
  if (t["pulse_s"]) {
    // the disturbance's quarter period: at least kMinStepsPerPulse steps (the step limit bounds it above)
    s.trial.pulse_s = c.Positive(t["pulse_s"], "trial.pulse_s");
    if (s.trial.pulse_s < kMinStepsPerPulse * s.world.time_step_s)
      c.Fail(t["pulse_s"], "trial.pulse_s " + base::FormatG(s.trial.pulse_s) + " s is shorter than " +
                               std::to_string(kMinStepsPerPulse) + " steps of world.time_step " +
                               base::FormatG(s.world.time_step_s) + " s");
  }
  if (t["carry_residual"]) {
    const double r = c.Num(t["carry_residual"], "trial.carry_residual");
    if (!(r > 0.0 && r <= 1.0))
      c.Fail(t["carry_residual"],
             "trial.carry_residual must be in (0, 1] (a fraction of m·a), got " + base::FormatG(r));
    s.trial.carry_residual = r;
  }
  if (const YAML::Node tol = t["tolerance"]) {
    c.Keys(tol, "trial.tolerance", {"translation_m", "rotation_deg"});
    if (tol["translation_m"])
      s.trial.translation_tol_m = c.Positive(tol["translation_m"], "trial.tolerance.translation_m");
    if (tol["rotation_deg"])
      s.trial.rotation_tol_rad = c.Positive(tol["rotation_deg"], "trial.tolerance.rotation_deg") * M_PI / 180.0;
  }
  if (const YAML::Node cv = t["convergence"]) {
    // the convergence gate (docs/physics.md, "Near a tolerance and the convergence gate")
    c.Keys(cv, "trial.convergence", {"verify", "near_band", "refine_factor"});
    if (cv["verify"]) {
      const std::string name = c.Str(cv["verify"], "trial.convergence.verify");
      const std::optional<Verify> verify = VerifyFromString(name);
      if (!verify) c.Fail(cv["verify"], "trial.convergence.verify must be " + VerifyNames() + ", not '" + name + "'");
      s.trial.verify = *verify;
    }
    if (cv["near_band"]) {
      const double band = c.Num(cv["near_band"], "trial.convergence.near_band");
      if (!(band > 0.0 && band <= 1.0))
        c.Fail(cv["near_band"], "trial.convergence.near_band must be in (0, 1] (a fraction of each tolerance), got " +
                                    base::FormatG(band));
      s.trial.near_band = band;
    }
    if (cv["refine_factor"]) {
      const int f = c.Int(cv["refine_factor"], "trial.convergence.refine_factor");
      if (f < kMinRefineFactor || f > kMaxRefineFactor)
        c.Fail(cv["refine_factor"], "trial.convergence.refine_factor must be from " + std::to_string(kMinRefineFactor) +
                                        " to " + std::to_string(kMaxRefineFactor) +
                                        " (the refined step is the step over it), got " + std::to_string(f));
      s.trial.refine_factor = f;
    }
  }
  if (const YAML::Node rb = t["robustness"]) {
    // docs/robustness.md; the limits are sim/robustness.h's, as for simulate --robustness
    c.Keys(rb, "trial.robustness",
           {"samples", "position_sigma_m", "rotation_sigma_deg", "friction_range", "mass_range", "best_by_robustness"});
    if (!rb["samples"]) c.Fail(rb, "trial.robustness needs samples (perturbed repeats per grasp)");
    RobustnessParams& r = s.robustness;
    const auto value = [&](const char* key, RobustnessKey which) {
      const std::string what = std::string("trial.robustness.") + key;
      const double v = which == RobustnessKey::kSamples ? c.Int(rb[key], what) : c.Num(rb[key], what);
      const std::string problem = RobustnessValueProblem(which, v);
      if (!problem.empty()) c.Fail(rb[key], what + " " + problem);
      return v;
    };
    r.samples = static_cast<int>(value("samples", RobustnessKey::kSamples));
    if (rb["position_sigma_m"]) r.position_sigma_m = value("position_sigma_m", RobustnessKey::kPositionSigma);
    if (rb["rotation_sigma_deg"]) r.rotation_sigma_deg = value("rotation_sigma_deg", RobustnessKey::kRotationSigma);
    if (rb["friction_range"]) r.friction_range = value("friction_range", RobustnessKey::kFrictionRange);
    if (rb["mass_range"]) r.mass_range = value("mass_range", RobustnessKey::kMassRange);
    if (rb["best_by_robustness"])
      r.best_by_robustness = c.Bool(rb["best_by_robustness"], "trial.robustness.best_by_robustness");
  }
}

}  // namespace

Scene LoadScene(const std::string& path) {
  base::CheckReadableFile(path, base::kMaxSceneInputBytes, "a scene file");
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw base::InputError(path + ":" + std::to_string(e.mark.line + 1), "malformed YAML: " + e.msg);
  }
  Ctx c{{path, fs::path(path).parent_path()}};
  Scene s;
  s.path = path;
  if (!root.IsMap()) c.Fail(root, "a scene must be a mapping with world, hand, objects, ...");
  c.Keys(root, "the scene", {"world", "hand", "objects", "obstacles", "sensors", "planner", "trial"});

  // world
  if (const YAML::Node w = root["world"]) {
    c.Keys(w, "world", {"gravity", "time_step", "solver_iterations", "warm_start"});
    if (w["warm_start"]) s.world.warm_start = c.Bool(w["warm_start"], "world.warm_start");
    if (w["gravity"]) s.world.gravity = c.Vec3(w["gravity"], "world.gravity");
    if (w["time_step"]) s.world.time_step_s = c.Positive(w["time_step"], "world.time_step");
    if (w["solver_iterations"]) {
      s.world.solver_iterations = c.Int(w["solver_iterations"], "world.solver_iterations");
      if (s.world.solver_iterations < 1) c.Fail(w["solver_iterations"], "world.solver_iterations must be >= 1");
      if (s.world.solver_iterations > kMaxSolverIterations)
        c.Fail(w["solver_iterations"], "world.solver_iterations " + std::to_string(s.world.solver_iterations) +
                                           " is above the limit of " + std::to_string(kMaxSolverIterations));
    }
    if (s.world.time_step_s > kMaxTimeStepS)
      c.Fail(w["time_step"], "world.time_step " + base::FormatG(s.world.time_step_s) + " s is above the limit of " +
                                 base::FormatG(kMaxTimeStepS) + " s");
    if (s.world.time_step_s < kMinTimeStepS)
      c.Fail(w["time_step"], "world.time_step " + base::FormatG(s.world.time_step_s) + " s is below the limit of " +
                                 base::FormatG(kMinTimeStepS) + " s");
  }
  // hand
  if (const YAML::Node h = root["hand"]) {
    c.Keys(h, "hand", {"urdf", "friction"});
    if (h["urdf"]) s.hand_urdf = c.File(h["urdf"], "hand.urdf");
    if (h["friction"]) {
      s.hand_friction = c.Num(h["friction"], "hand.friction");
      if (s.hand_friction < 0.0) c.Fail(h["friction"], "hand.friction must be >= 0");
    }
  }
  if (s.hand_urdf.empty()) s.hand_urdf = (c.dir / "../urdf/nuaa_hand.urdf").lexically_normal().string();

  // objects
  const YAML::Node objs = root["objects"];
  if (!objs) c.Fail(root, "the scene has no 'objects'");
  if (!objs.IsSequence() || objs.size() == 0) c.Fail(objs, "objects must be a non-empty list");
  if (objs.size() > static_cast<size_t>(kMaxSceneObjects))
    c.Fail(objs, std::to_string(objs.size()) + " objects is above the limit of " + std::to_string(kMaxSceneObjects));
  int targets = 0;
  std::set<std::string> names;
  for (size_t i = 0; i < objs.size(); ++i) {
    const YAML::Node o = objs[i];
    const std::string where = "objects[" + std::to_string(i) + "]";
    c.Keys(o, where,
           {"name", "mesh", "scale", "origin", "pose", "mass", "density", "center_of_mass", "inertia", "friction",
            "target", "decomposition"});
    SceneObject so;
    if (!o["name"]) c.Fail(o, where + " has no name");
    so.name = c.Str(o["name"], where + ".name");
    if (!names.insert(so.name).second) c.Fail(o["name"], "duplicate name '" + so.name + "'");
    if (!o["mesh"]) c.Fail(o, where + " has no mesh");
    so.mesh = c.MeshFile(o["mesh"], where + ".mesh");
    if (o["scale"]) so.scale = c.Scale(o["scale"], where + ".scale");
    if (o["origin"]) {
      const std::string origin = c.Str(o["origin"], where + ".origin");
      try {
        so.origin = ParseMeshOrigin(origin, where + ".origin");
      } catch (const base::InputError& e) {
        c.Fail(o["origin"], where + ".origin: " + e.problem());
      }
    }
    if (o["pose"]) so.X_WO = c.Pose(o["pose"], where + ".pose");
    if (o["mass"] && o["density"]) c.Fail(o, where + " gives both mass and density");
    if (o["mass"]) so.mass_kg = c.Positive(o["mass"], where + ".mass");
    if (o["density"]) so.density_kg_m3 = c.Positive(o["density"], where + ".density");
    if (!so.mass_kg && !so.density_kg_m3) so.density_kg_m3 = 1000.0;
    if (o["center_of_mass"]) so.center_of_mass_O = c.Vec3(o["center_of_mass"], where + ".center_of_mass");
    if (const YAML::Node in = o["inertia"]) {
      const std::string what = where + ".inertia";
      Eigen::Matrix3d I;
      if (in.IsSequence() && in.size() == 3 && in[0].IsSequence()) {
        for (int r = 0; r < 3; ++r) I.row(r) = c.Vec3(in[r], what + " row " + std::to_string(r + 1)).transpose();
      } else if (in.IsSequence() && in.size() == 6) {
        // ixx, iyy, izz, ixy, ixz, iyz (the URDF order)
        double v[6];
        for (int k = 0; k < 6; ++k) v[k] = c.Num(in[k], what);
        I << v[0], v[3], v[4], v[3], v[1], v[5], v[4], v[5], v[2];
      } else {
        c.Fail(in, what +
                       " must be a 3x3 list of rows or [ixx, iyy, izz, ixy, ixz, iyz] (kg m^2, about the centre of "
                       "mass, axes of the mesh frame)");
      }
      const std::string problem = InertiaProblem(I);
      if (!problem.empty()) c.Fail(in, what + ": " + problem);
      if (!so.mass_kg) c.Fail(in, what + " needs the object's mass (an inertia belongs to one mass)");
      so.inertia_com_O = I;
    }
    if (o["friction"]) {
      so.friction = c.Num(o["friction"], where + ".friction");
      if (so.friction < 0.0) c.Fail(o["friction"], where + ".friction must be >= 0");
    }
    if (o["decomposition"]) so.decomposition = c.Decomposition(o["decomposition"], where + ".decomposition");
    if (o["target"]) so.target = c.Bool(o["target"], where + ".target");
    if (so.target) {
      if (++targets > 1) c.Fail(o["target"], "more than one object has target: true");
      s.target_index = static_cast<int>(i);
    }
    s.objects.push_back(so);
  }
  if (targets == 0) s.objects[0].target = true;

  // obstacles
  if (const YAML::Node obs = root["obstacles"]) {
    if (!obs.IsSequence()) c.Fail(obs, "obstacles must be a list");
    if (obs.size() > static_cast<size_t>(kMaxSceneObstacles))
      c.Fail(obs,
             std::to_string(obs.size()) + " obstacles is above the limit of " + std::to_string(kMaxSceneObstacles));
    int mesh_obstacles = 0;
    for (size_t i = 0; i < obs.size(); ++i) {
      const YAML::Node o = obs[i];
      const std::string where = "obstacles[" + std::to_string(i) + "]";
      c.Keys(o, where, {"name", "box", "cylinder", "mesh", "scale", "pose", "friction", "decomposition"});
      SceneObstacle so;
      so.name = o["name"] ? c.Str(o["name"], where + ".name") : where;
      const int kinds = (o["box"] ? 1 : 0) + (o["cylinder"] ? 1 : 0) + (o["mesh"] ? 1 : 0);
      if (kinds != 1) c.Fail(o, where + " needs exactly one of box, cylinder, mesh");
      if (o["box"]) {
        so.kind = SceneObstacle::kBox;
        so.box_size = c.Vec3(o["box"], where + ".box");
        if (!(so.box_size.minCoeff() > 0.0)) c.Fail(o["box"], where + ".box sizes must be positive");
      } else if (o["cylinder"]) {
        so.kind = SceneObstacle::kCylinder;
        const YAML::Node cy = o["cylinder"];
        c.Keys(cy, where + ".cylinder", {"radius", "length"});
        if (!cy["radius"] || !cy["length"]) c.Fail(cy, where + ".cylinder needs radius and length");
        so.radius_m = c.Positive(cy["radius"], where + ".cylinder.radius");
        so.length_m = c.Positive(cy["length"], where + ".cylinder.length");
      } else {
        so.kind = SceneObstacle::kMesh;
        so.mesh = c.MeshFile(o["mesh"], where + ".mesh");
        // each is loaded, decomposed and put into every trial's world as a compound of convex parts
        if (++mesh_obstacles > kMaxSceneMeshObstacles)
          c.Fail(o["mesh"], where + " is mesh obstacle " + std::to_string(mesh_obstacles) + ", above the limit of " +
                                std::to_string(kMaxSceneMeshObstacles) +
                                " (each is decomposed and in every trial's world; boxes and cylinders are cheap)");
      }
      if (o["scale"]) so.scale = c.Scale(o["scale"], where + ".scale");
      if (o["pose"]) so.X_W = c.Pose(o["pose"], where + ".pose");
      if (o["friction"]) {
        so.friction = c.Num(o["friction"], where + ".friction");
        if (so.friction < 0.0) c.Fail(o["friction"], where + ".friction must be >= 0");
      }
      if (o["decomposition"]) so.decomposition = c.Decomposition(o["decomposition"], where + ".decomposition");
      s.obstacles.push_back(so);
    }
  }
  // sensors
  s.work.X_WS = base::PoseFromXyzRpy(Eigen::Vector3d(0, -0.8, 1.1), Eigen::Vector3d(-M_PI / 2, 0, 0));
  if (const YAML::Node se = root["sensors"]) {
    c.Keys(se, "sensors", {"rig", "work"});
    if (const YAML::Node r = se["rig"]) {
      c.Keys(r, "sensors.rig", {"cube_side", "noise_mm", "resolution", "noise_model"});
      if (r["noise_model"]) s.rig.noise_model = NoiseModelKey(c, r["noise_model"], "sensors.rig.noise_model");
      if (r["cube_side"]) s.rig.cube_side_m = c.Positive(r["cube_side"], "sensors.rig.cube_side");
      if (r["noise_mm"]) s.rig.noise_mm = c.Num(r["noise_mm"], "sensors.rig.noise_mm");
      if (r["resolution"]) s.rig.resolution_m = c.Positive(r["resolution"], "sensors.rig.resolution");
      if (s.rig.noise_mm < 0) c.Fail(r["noise_mm"], "sensors.rig.noise_mm must be >= 0");
    }
    if (const YAML::Node w = se["work"]) {
      c.Keys(w, "sensors.work", {"pose", "noise_mm", "noise_model"});
      if (w["noise_model"]) s.work.noise_model = NoiseModelKey(c, w["noise_model"], "sensors.work.noise_model");
      if (w["pose"]) s.work.X_WS = c.Pose(w["pose"], "sensors.work.pose");
      if (w["noise_mm"]) s.work.noise_mm = c.Num(w["noise_mm"], "sensors.work.noise_mm");
      if (s.work.noise_mm < 0) c.Fail(w["noise_mm"], "sensors.work.noise_mm must be >= 0");
    }
  }
  // planner
  if (const YAML::Node p = root["planner"]) {
    c.Keys(p, "planner", {"friction", "top", "min_width"});
    if (p["friction"]) s.planner.friction = c.Positive(p["friction"], "planner.friction");
    if (p["top"]) {
      s.planner.top = c.Int(p["top"], "planner.top");
      if (s.planner.top < 1) c.Fail(p["top"], "planner.top must be >= 1");
    }
    if (p["min_width"]) {
      s.planner.min_width_m = c.Num(p["min_width"], "planner.min_width");
      if (s.planner.min_width_m < 0.0)
        c.Fail(p["min_width"],
               "planner.min_width must be non-negative, got " + base::FormatG(s.planner.min_width_m) + " m");
    }
    if (s.planner.top > kMaxPlannerTop)
      c.Fail(p["top"], "planner.top " + std::to_string(s.planner.top) + " is above the limit of " +
                           std::to_string(kMaxPlannerTop));
  }
  // trial
  if (const YAML::Node t = root["trial"]) LoadTrialSection(c, t, s);
  // steps per trial: the longest trial the protocol schedules at this time step (at the refined step when
  // the convergence gate runs trials again)
  const double steps =
      MaxTrialSeconds(s.trial) / s.world.time_step_s * (s.trial.verify == Verify::kOff ? 1 : s.trial.refine_factor);
  if (steps > kMaxStepsPerTrial) {
    const YAML::Node w = root["world"];
    const YAML::Node at = w && w.IsMap() && w["time_step"] ? w["time_step"] : root;
    c.Fail(at, "world.time_step " + base::FormatG(s.world.time_step_s) + " s gives " + base::FormatG(std::ceil(steps)) +
                   " steps per trial (" + base::FormatG(MaxTrialSeconds(s.trial)) + " s simulated by the " +
                   ToString(s.trial.protocol) + " protocol" +
                   (s.trial.verify == Verify::kOff ? std::string(")")
                                                   : "; the convergence gate's refined step is " +
                                                         std::to_string(s.trial.refine_factor) + " times smaller)") +
                   ", above the limit of " + base::FormatG(kMaxStepsPerTrial));
  }
  // and the solver's work per trial, steps x iterations (at the refined step and iterations with the gate)
  const int refine = s.trial.verify == Verify::kOff ? 1 : s.trial.refine_factor;
  const double work = std::ceil(steps) * s.world.solver_iterations * refine;
  if (work > kMaxSolverWorkPerTrial) {
    const YAML::Node w = root["world"];
    const YAML::Node at = w && w.IsMap() && w["solver_iterations"] ? w["solver_iterations"]
                          : w && w.IsMap() && w["time_step"]       ? w["time_step"]
                                                                   : root;
    c.Fail(at, "world.time_step " + base::FormatG(s.world.time_step_s) + " s with world.solver_iterations " +
                   std::to_string(s.world.solver_iterations) +
                   (refine > 1 ? " (x" + std::to_string(refine) + " refined by the convergence gate)" : std::string()) +
                   " gives " + base::FormatG(work, 3) + " step-iterations per trial, above the limit of " +
                   base::FormatG(kMaxSolverWorkPerTrial) + " (minutes of one core per trial; docs/limits.md)");
  }
  return s;
}

}  // namespace graspsim::sim
