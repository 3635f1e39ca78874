// graspsim view: the work sensor's partial view of a mesh at a pose.
#include <cstdio>
#include <nlohmann/json.hpp>

#include "apps/cli.h"
#include "base/diagnostics.h"
#include "base/error.h"
#include "base/io.h"
#include "base/pose.h"
#include "base/version.h"
#include "pipeline/view.h"
#include "planner/cloud.h"
#include "sim/depth_sensor.h"
#include "sim/mesh.h"
#include "sim/world_model.h"

namespace graspsim::app {

namespace {

struct ViewOptions {
  std::string scene;
  std::string mesh;
  std::string out;
  std::string pose;
  std::string sensor_pose;
  double scale = 1.0;
  sim::DepthSensorParams sensor;
  std::string noise_model = "gaussian";
  bool organized = false;
  CommonOptions common;
  CacheOption cache;
};

int RunView(ViewOptions& o) {
  o.sensor.noise_model = sim::NoiseModelFromString(o.noise_model, "--noise-model");
  ApplyCommonOptions(o.common);
  CheckOutput(o.out);
  if (base::FileExtension(o.out) != "pcd" && base::FileExtension(o.out) != "ply")
    throw base::InputError(o.out, "output must end in .pcd or .ply");
  if (o.organized && base::FileExtension(o.out) != "pcd")
    throw base::InputError(o.out, "--organized needs a .pcd output (a PLY has no image shape)");
  o.sensor.Validate();

  // the whole scene from its work sensor, as `run` sees it
  if (!o.scene.empty()) {
    if (!o.mesh.empty() || !o.pose.empty() || !o.sensor_pose.empty())
      throw base::InputError("--scene", "give --scene alone, or --mesh and --pose");
    base::Diagnostics diag(base::StderrSink(o.common.quiet));
    const auto world_model =
        sim::WorldModel::Compile(sim::LoadScene(o.scene), &diag, sim::CompileOptions{o.cache.Resolve()});
    const sim::WorldModel& world = *world_model;
    const sim::DepthView view = pipeline::WorkView(world, o.common.seed);
    nlohmann::json j = pipeline::WorkViewToJson(view, world, o.common.seed);
    j["command"] = "view";
    j["scene"] = o.scene;
    j["X_WO"] = base::PoseToJson(world.scene().target().X_WO);
    j["X_SO"] = base::PoseToJson(world.scene().work.X_WS.inverse() * world.scene().target().X_WO);
    if (view.cloud.empty()) {
      j["out"] = nullptr;
      PrintLine(base::WithVersion(j).dump(2));
      std::fprintf(stderr, "graspsim view: the sensor sees nothing of the scene; nothing written\n");
      return kNegative;
    }
    // the whole frame as `run` writes scene_view.pcd: organized, NaN where no return
    SaveCloud(o.out, base::FileExtension(o.out) == "pcd" ? sim::OrganizedCloud(view) : view.cloud);
    j["out"] = o.out;
    PrintLine(base::WithVersion(j).dump(2));
    return kDone;
  }
  if (o.mesh.empty() || o.pose.empty()) throw base::InputError("view", "give --mesh and --pose, or --scene");

  // poses: --pose alone is X_SO; with --sensor-pose it is X_WO and the sensor is X_WS
  Eigen::Isometry3d X_WS = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_WO = base::PoseFromCliString(o.pose, "--pose");
  if (!o.sensor_pose.empty()) X_WS = base::PoseFromCliString(o.sensor_pose, "--sensor-pose");

  base::Diagnostics diag(base::StderrSink(o.common.quiet));
  sim::MeshLoadOptions lo;
  lo.scale = Eigen::Vector3d::Constant(o.scale);
  lo.diagnostics = &diag;
  lo.check_scale = true;
  CheckNotDirectory(o.mesh, "mesh file");
  const sim::TriangleMesh mesh = sim::LoadMesh(o.mesh, lo);
  const sim::DepthView view = pipeline::MeshView(mesh, X_WO, X_WS, o.sensor, o.common.seed);
  const base::PointCloud& view_S = view.cloud;
  nlohmann::json j = pipeline::MeshViewToJson(view, X_WO, X_WS, o.sensor, o.common.seed);
  j["command"] = "view";
  j["mesh"] = o.mesh;
  j["scale"] = o.scale;
  // an empty view is a negative outcome: say so, write nothing
  if (view_S.empty()) {
    j["out"] = nullptr;
    PrintLine(base::WithVersion(j).dump(2));
    std::fprintf(stderr,
                 "graspsim view: the object is not in the sensor's view (no surface within %.2f-%.2f m); "
                 "nothing written\n",
                 o.sensor.min_range_m, o.sensor.max_range_m);
    return kNegative;
  }
  if (o.organized) {
    j["organized"] = {{"width", view.width}, {"height", view.height}};
    SaveCloud(o.out, sim::OrganizedCloud(view));
  } else {
    SaveCloud(o.out, view_S);
  }
  j["out"] = o.out;
  PrintLine(base::WithVersion(j).dump(2));
  return kDone;
}

}  // namespace

void RegisterView(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<ViewOptions>();
  auto* sub = app.add_subcommand("view", "The work sensor's partial view of a mesh at a pose");
  sub->footer(
      "Renders the depth view of a Kinect V2-like sensor (512x424, fx = fy = 365.5, range\n"
      "0.5-4.5 m) and writes it in the sensor's optical frame S (+z view, +x right, +y down).\n"
      "--pose x,y,z,roll,pitch,yaw (metres, degrees, R = Rz*Ry*Rx) is X_SO, the object in the\n"
      "sensor frame; with --sensor-pose it is X_WO and --sensor-pose is X_WS. The JSON on stdout\n"
      "gives the ground-truth X_SO so that an alignment can be scored. Exit 3 (nothing written)\n"
      "when no surface is in view.\n"
      "--scene S.yaml instead of --mesh/--pose: the whole scene (objects, walls, panels) seen by its\n"
      "work sensor (the scene's sensors.work pose X_WS and noise_mm, Kinect V2 optics; the sensor\n"
      "options are not used), as `run` writes scene_view.pcd; the JSON gives X_WS, X_WO and X_SO.\n"
      "Organized clouds: --scene writes a .pcd as the sensor's whole image (WIDTH 512 HEIGHT 424,\n"
      "point v*512+u is pixel (u,v), NaN where it has no return), as scene_view.pcd; --mesh writes\n"
      "the points with a return (\"points\" in the JSON), or the whole image with --organized.");
  sub->add_option("--scene", o->scene, "Scene file (YAML): view the whole scene from its work sensor");
  sub->add_option("--mesh", o->mesh, "Object mesh (STL/OBJ/PLY/DAE/...)");
  sub->add_option("--pose", o->pose, "Object pose x,y,z,roll,pitch,yaw (m, deg): X_SO, or X_WO with --sensor-pose");
  sub->add_option("--out", o->out, "View cloud to write (.pcd or .ply), frame S")->required();
  sub->add_option("--sensor-pose", o->sensor_pose, "Sensor pose X_WS x,y,z,roll,pitch,yaw (m, deg)");
  sub->add_option("--scale", o->scale, "Mesh units to metres (0.001 for a mesh in mm)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub->add_option("--noise-mm", o->sensor.noise_mm, "Depth noise sigma, mm (0: exact)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  sub->add_option("--noise-model", o->noise_model,
                  "gaussian (the same sigma everywhere) or kinect_v2 (sigma by depth and incidence angle, "
                  "missing returns on grazing surfaces, flying pixels at depth jumps; --noise-mm / 1.5 scales it)")
      ->check(CLI::IsMember({"gaussian", "kinect_v2"}))
      ->capture_default_str();
  sub->add_option("--min-range", o->sensor.min_range_m, "Minimum sensor range, m")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub->add_option("--max-range", o->sensor.max_range_m, "Maximum sensor range, m")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub->add_flag("--organized", o->organized,
                "With --mesh: write the whole image (WIDTH x HEIGHT, NaN where no return; .pcd only)");
  AddCacheOption(sub, o->cache);
  AddCommonOptions(sub, o->common);
  sub->callback([o, &exit_code] { exit_code = RunView(*o); });
}

}  // namespace graspsim::app
