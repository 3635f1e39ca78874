// graspsim scan: six-sensor rig scan of a mesh fused into one model cloud (paper §2).
#include <filesystem>
#include <nlohmann/json.hpp>

#include "apps/cli.h"
#include "base/diagnostics.h"
#include "base/error.h"
#include "base/io.h"
#include "base/pose.h"
#include "base/version.h"
#include "pipeline/scan.h"
#include "planner/cloud.h"
#include "sim/depth_sensor.h"
#include "sim/mesh.h"
#include "sim/rig.h"
#include "sim/world_model.h"

namespace graspsim::app {

namespace {

struct ScanOptions {
  std::string scene;
  std::string mesh;
  std::string out;
  std::string views;
  std::string frame = "O";
  double scale = 1.0;
  sim::ScanParams params;
  std::string noise_model = "gaussian";
  CLI::Option *noise_model_given = nullptr;
  CLI::Option *noise_given = nullptr, *resolution_given = nullptr, *cube_given = nullptr, *scale_given = nullptr;
  CommonOptions common;
};

void RunScan(ScanOptions& o) {
  // fail early on unwritable outputs
  CheckOutput(o.out);
  if (base::FileExtension(o.out) != "pcd" && base::FileExtension(o.out) != "ply")
    throw base::InputError(o.out, "output must end in .pcd or .ply");
  if (!o.views.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(o.views, ec);
    if (ec) throw base::InputError(o.views, "cannot create the views folder: " + ec.message());
    for (const char* sensor : {"A", "B", "C", "D", "E", "F"}) CheckOutput(o.views + "/view_" + sensor + ".pcd");
  }
  base::Diagnostics diag(base::StderrSink(o.common.quiet));
  const int threads = ApplyCommonOptions(o.common, diag);
  if (o.scene.empty() == o.mesh.empty()) throw base::InputError("scan", "give --mesh or --scene (one of them)");
  // the scene's target and rig (sensors.rig), as `run` scans it
  sim::TriangleMesh mesh;
  if (!o.scene.empty()) {
    for (const auto* given : {o.noise_given, o.noise_model_given, o.resolution_given, o.cube_given, o.scale_given})
      if (given->count() > 0) throw base::InputError(given->get_name(), "comes from the scene with --scene");
    const sim::Scene scene = sim::LoadScene(o.scene);
    o.params = pipeline::ScanParamsFromScene(scene, o.common.seed, threads);
    mesh = sim::LoadObjectMesh(scene.target());
    o.mesh = scene.target().mesh;
  } else {
    o.params.sensor.noise_model = sim::NoiseModelFromString(o.noise_model, "--noise-model");
    sim::MeshLoadOptions lo;
    lo.scale = Eigen::Vector3d::Constant(o.scale);
    CheckNotDirectory(o.mesh, "mesh file");
    mesh = sim::LoadMesh(o.mesh, lo);
  }
  o.params.frame = o.frame[0];
  o.params.seed = o.common.seed;
  o.params.threads = threads;
  o.params.Validate();
  diag.Progress("scan", "rendering six views of " + std::to_string(mesh.triangles.size()) + " triangles");
  const sim::ScanResult r = pipeline::Scan(mesh, o.params, &diag);

  // outputs: the views first, the model last
  nlohmann::json j = pipeline::ScanToJson(r, o.params);
  for (int i = 0; i < 6 && !o.views.empty(); ++i) {
    const std::string file = o.views + "/view_" + std::string(1, sim::kRigSensorNames[i]) + ".pcd";
    SaveCloud(file, r.views_S[i]);
    j["views"][i]["file"] = file;
  }
  SaveCloud(o.out, r.model);
  j["command"] = "scan";
  j["mesh"] = o.mesh;
  if (!o.scene.empty()) j["scene"] = o.scene;
  j["scale"] = o.scale;
  j["out"] = o.out;
  PrintLine(base::WithVersion(j).dump(2));
}

}  // namespace

void RegisterScan(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<ScanOptions>();
  auto* sub = app.add_subcommand("scan", "Six-sensor rig scan of a mesh fused into one model cloud (paper §2)");
  sub->footer(
      "Places the mesh (frame O) at the centre of a cube with a Kinect V2-like depth sensor at each\n"
      "face centre (A..F, paper Fig. 1; A at the origin looking +z, B as paper eq. 3), renders the\n"
      "six depth views, moves them into frame A (paper eq. 1), fuses them, downsamples on a voxel\n"
      "grid and estimates normals oriented towards the sensor that saw each point. The model PCD\n"
      "(points + normals) is in frame O by default, or A with --frame A; X_AO is printed either way.\n"
      "Prints a JSON summary on stdout. Units: metres, mm for noise.\n"
      "--scene S.yaml instead of --mesh: the scene's target mesh (with its scale) and the scene's rig\n"
      "(sensors.rig: cube_side, noise_mm, resolution), as `run` scans it.");
  sub->add_option("--scene", o->scene, "Scene file (YAML): scan its target with its rig parameters");
  sub->add_option("--mesh", o->mesh, "Object mesh (STL/OBJ/PLY/DAE/...)");
  sub->add_option("--out", o->out, "Model cloud to write (.pcd or .ply)")->required();
  o->scale_given = sub->add_option("--scale", o->scale, "Mesh units to metres (0.001 for a mesh in mm)")
                       ->check(CLI::PositiveNumber)
                       ->capture_default_str();
  o->noise_given = sub->add_option("--noise-mm", o->params.noise_mm, "Sensor depth noise sigma, mm (0: exact)")
                       ->check(CLI::NonNegativeNumber)
                       ->capture_default_str();
  o->noise_model_given =
      sub->add_option("--noise-model", o->noise_model,
                      "gaussian or kinect_v2 (sigma by depth and incidence angle, missing returns on grazing "
                      "surfaces, flying pixels; --noise-mm / 1.5 scales it)")
          ->check(CLI::IsMember({"gaussian", "kinect_v2"}))
          ->capture_default_str();
  o->resolution_given =
      sub->add_option("--resolution", o->params.resolution_m, "Voxel-grid leaf of the model, m (0: no downsampling)")
          ->check(CLI::NonNegativeNumber)
          ->capture_default_str();
  o->cube_given = sub->add_option("--cube-side", o->params.cube_side_m, "Side of the rig cube, m")
                      ->check(CLI::PositiveNumber)
                      ->capture_default_str();
  sub->add_option("--frame", o->frame, "Frame of the model: O (object) or A (sensor A, as the paper)")
      ->check(CLI::IsMember({"O", "A"}))
      ->capture_default_str();
  sub->add_option("--views", o->views, "Also write the six raw views (sensor frames) as DIR/view_A.pcd ...");
  AddCommonOptions(sub, o->common);
  sub->callback([o, &exit_code] {
    RunScan(*o);
    exit_code = kDone;
  });
}

}  // namespace graspsim::app
