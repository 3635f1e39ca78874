// graspsim scan: six-sensor rig scan of a mesh fused into one model cloud (paper §2).
#include <filesystem>
#include <nlohmann/json.hpp>

#include "apps/cli.h"
#include "planner/cloud.h"
#include "planner/error.h"
#include "planner/io.h"
#include "planner/pose.h"
#include "planner/progress.h"
#include "sim/mesh.h"
#include "sim/rig.h"

namespace graspsim::app {

namespace {

struct ScanOptions {
  std::string mesh;
  std::string out;
  std::string views;
  std::string frame = "O";
  double scale = 1.0;
  sim::ScanParams params;
  CommonOptions common;
};

nlohmann::json SensorJson(const sim::DepthSensorParams& s) {
  const sim::Camera c = s.CameraAt(Eigen::Isometry3d::Identity());
  return {{"width", c.width}, {"height", c.height}, {"fx", c.fx},  {"fy", c.fy},
          {"cx", c.cx},       {"cy", c.cy},         {"min_range_m", s.min_range_m}, {"max_range_m", s.max_range_m}};
}

void RunScan(ScanOptions& o) {
  // fail early on unwritable outputs
  CheckWritablePath(o.out);
  if (FileExtension(o.out) != "pcd" && FileExtension(o.out) != "ply")
    throw InputError(o.out, "output must end in .pcd or .ply");
  if (!o.views.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(o.views, ec);
    if (ec) throw InputError(o.views, "cannot create the views folder: " + ec.message());
    CheckWritablePath(o.views + "/view_A.pcd");
  }
  o.params.frame = o.frame[0];
  o.params.seed = o.common.seed;
  o.params.threads = ApplyCommonOptions(o.common);
  o.params.Validate();

  sim::MeshLoadOptions lo;
  lo.scale = Eigen::Vector3d::Constant(o.scale);
  const sim::TriangleMesh mesh = sim::LoadMesh(o.mesh, lo);
  ReportProgress("scan", "rendering six views of " + std::to_string(mesh.triangles.size()) + " triangles");
  const sim::ScanResult r = sim::ScanMesh(mesh, o.params);

  // outputs: the views first, the model last
  nlohmann::json views = nlohmann::json::array();
  nlohmann::json poses = nlohmann::json::object();
  nlohmann::json counts = nlohmann::json::array();
  for (int i = 0; i < 6; ++i) {
    const std::string name(1, sim::kRigSensorNames[i]);
    nlohmann::json v = {{"name", name}, {"points", r.view_points[i]}, {"X_A" + name, PoseToJson(r.X_A_sensor[i])}};
    if (!o.views.empty()) {
      const std::string file = o.views + "/view_" + name + ".pcd";
      SaveCloud(file, r.views_S[i]);
      v["file"] = file;
    }
    views.push_back(v);
    poses["X_A" + name] = PoseToJson(r.X_A_sensor[i]);
    counts.push_back(r.view_points[i]);
  }
  SaveCloud(o.out, r.model);

  nlohmann::json j;
  j["command"] = "scan";
  j["mesh"] = o.mesh;
  j["scale"] = o.scale;
  j["out"] = o.out;
  j["frame"] = o.frame;
  j["cube_side_m"] = o.params.cube_side_m;
  j["noise_mm"] = o.params.noise_mm;
  j["resolution_m"] = o.params.resolution_m;
  j["seed"] = o.common.seed;
  j["sensor"] = SensorJson(o.params.sensor);
  j["views"] = views;
  j["view_points"] = counts;
  j["poses"] = poses;
  j["X_AO"] = PoseToJson(r.X_AO);
  j["fused_points"] = r.fused_points;
  j["points"] = r.model.size();
  j["dropped_without_normal"] = r.dropped_without_normal;
  j["seconds"] = r.seconds;
  PrintLine(j.dump(2));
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
      "Prints a JSON summary on stdout. Units: metres, mm for noise.");
  sub->add_option("--mesh", o->mesh, "Object mesh (STL/OBJ/PLY/DAE/...)")->required();
  sub->add_option("--out", o->out, "Model cloud to write (.pcd or .ply)")->required();
  sub->add_option("--scale", o->scale, "Mesh units to metres (0.001 for a mesh in mm)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub->add_option("--noise-mm", o->params.noise_mm, "Sensor depth noise sigma, mm (0: exact)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  sub->add_option("--resolution", o->params.resolution_m, "Voxel-grid leaf of the model, m (0: no downsampling)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  sub->add_option("--cube-side", o->params.cube_side_m, "Side of the rig cube, m")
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
