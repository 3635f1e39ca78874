// graspsim inspect: JSON summary of a mesh or a point cloud.
#include <fstream>
#include <nlohmann/json.hpp>

#include "apps/cli.h"
#include "base/diagnostics.h"
#include "base/error.h"
#include "base/io.h"
#include "base/pose.h"
#include "base/version.h"
#include "planner/cloud.h"
#include "sim/mass_properties.h"
#include "sim/mesh.h"

namespace graspsim::app {

namespace {

struct InspectOptions {
  std::string file;
  std::string out;
  std::string as = "auto";
  double density = 1000.0;
  double scale = 1.0;
  std::string origin = "file";
  bool allow_degenerate = false;  ///< accepted for old scripts; zero-area triangles are always dropped
  CommonOptions common;
};

// A PLY holds a mesh when it declares a non-empty face element.
bool PlyHasFaces(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("end_header", 0) == 0) break;
    if (line.rfind("element face", 0) == 0) {
      long long n = 0;
      try {
        n = std::stoll(line.substr(12));
      } catch (const std::exception&) {
        throw base::InputError(path, "malformed PLY header line '" + line + "'");
      }
      return n > 0;
    }
  }
  return false;
}

nlohmann::json InspectMesh(const InspectOptions& o, base::Diagnostics& diag) {
  sim::MeshLoadOptions lo;
  lo.scale = Eigen::Vector3d::Constant(o.scale);
  lo.diagnostics = &diag;
  sim::MeshLoadReport load;
  lo.report = &load;
  lo.check_scale = true;
  lo.origin = sim::ParseMeshOrigin(o.origin, "--origin");
  CheckNotDirectory(o.file, "mesh file");
  const sim::TriangleMesh mesh = sim::LoadMesh(o.file, lo);
  const sim::MeshCheck check = sim::CheckMesh(mesh);
  const auto box = sim::Bounds(mesh);
  nlohmann::json j;
  j["file"] = o.file;
  j["kind"] = "mesh";
  j["format"] = base::FileExtension(o.file);
  j["scale"] = o.scale;
  j["origin"] = o.origin;
  j["origin_shift_m"] = {load.shift_m.x(), load.shift_m.y(), load.shift_m.z()};
  j["vertices"] = mesh.vertices.size();
  j["triangles"] = mesh.triangles.size();
  j["weld"] = {{"tolerance_m", load.weld_tolerance_m},
               {"tolerance_relative", sim::kWeldToleranceRelative},
               {"file_vertices", load.file_vertices},
               {"welded_vertices", load.welded_vertices}};
  j["dropped_triangles"] = load.dropped_triangles;
  j["shells"] = sim::CountShells(mesh);
  j["bounds"] = {{"min", base::VectorToJson(box.min())},
                 {"max", base::VectorToJson(box.max())},
                 {"size", base::VectorToJson(box.sizes())}};
  const std::string advice = sim::ScaleAdvice(box);
  j["scale_advice"] = advice.empty() ? nlohmann::json(nullptr) : nlohmann::json(advice);
  j["surface_area_m2"] = sim::SurfaceArea(mesh);
  j["closed"] = check.closed;
  j["consistently_oriented"] = check.consistently_oriented;
  j["boundary_edges"] = check.boundary_edges;
  j["nonmanifold_edges"] = check.nonmanifold_edges;
  j["misoriented_edges"] = check.misoriented_edges;
  j["degenerate_triangles"] = check.degenerate_triangles;
  j["density_kg_m3"] = o.density;
  // what the mesh is: mass properties of the mesh itself, when it is a closed solid
  const auto mp = sim::ComputeMassProperties(mesh, o.density);
  if (mp) {
    j["volume_m3"] = mp->volume_m3;
    j["mass_kg"] = mp->mass_kg;
    j["center_of_mass"] = base::VectorToJson(mp->com_O);
    j["inertia_kg_m2"] = base::MatrixToJson(mp->inertia_com);
    j["inward_oriented"] = mp->inward_oriented;
    j["mass_properties_unavailable"] = nullptr;
  } else {
    j["volume_m3"] = nullptr;
    j["mass_kg"] = nullptr;
    j["center_of_mass"] = nullptr;
    j["inertia_kg_m2"] = nullptr;
    j["inward_oriented"] = nullptr;
    j["mass_properties_unavailable"] =
        !check.closed ? "mesh is not closed (watertight)" : "mesh is not consistently oriented";
  }
  // what the simulator uses: the same when closed, else the surrogate solid
  const auto solid = sim::SolidFromMesh(mesh, o.density);
  if (solid) {
    j["simulated"] = {
        {"surrogate", solid->surrogate},
        {"note", solid->note.empty() ? nlohmann::json(nullptr) : nlohmann::json(solid->note)},
        {"volume_m3", solid->mass.volume_m3},
        {"hull_volume_m3", solid->hull_volume_m3},
        {"volume_to_hull", solid->hull_volume_m3 > 0 ? solid->mass.volume_m3 / solid->hull_volume_m3 : 0.0},
        {"holes_capped", solid->holes_capped},
        {"flipped_triangles", solid->flipped_triangles},
        {"mass_kg", solid->mass.mass_kg},
        {"center_of_mass", base::VectorToJson(solid->mass.com_O)},
        {"inertia_kg_m2", base::MatrixToJson(solid->mass.inertia_com)}};
  } else {
    j["simulated"] = {{"surrogate", nullptr},
                      {"note",
                       "the mesh encloses no volume, not even its hull: a scene must give mass, "
                       "center_of_mass and inertia"}};
  }
  return j;
}

nlohmann::json InspectCloud(const InspectOptions& o) {
  const base::PointCloud cloud = LoadCloud(o.file);
  const CloudStats s = ComputeCloudStats(cloud);
  nlohmann::json j;
  j["file"] = o.file;
  j["kind"] = "cloud";
  j["format"] = base::FileExtension(o.file);
  j["points"] = s.points;
  j["finite_points"] = s.points - s.nonfinite_points;
  j["nonfinite_points"] = s.nonfinite_points;
  j["has_normals"] = s.has_normals;
  j["nonfinite_normals"] = s.nonfinite_normals;
  j["bounds"] = {{"min", base::VectorToJson(s.min)},
                 {"max", base::VectorToJson(s.max)},
                 {"size", base::VectorToJson(s.max - s.min)}};
  j["mean_spacing_m"] = s.mean_spacing_m;
  j["sensor_origin"] = {cloud.sensor_origin.x(), cloud.sensor_origin.y(), cloud.sensor_origin.z()};
  return j;
}

}  // namespace

void RegisterInspect(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<InspectOptions>();
  auto* sub =
      app.add_subcommand("inspect", "JSON summary of a mesh (STL/OBJ/PLY/DAE/OFF...) or a point cloud (PCD/PLY)");
  sub->footer(
      "Meshes: vertex and triangle counts after welding (vertices closer than 1e-5 of the\n"
      "bounding-box diagonal are one; 'weld' gives the tolerance and how many were merged) and\n"
      "dropping zero-area triangles, shells, bounds (with a scale suggestion when the size looks\n"
      "like millimetres or inches), surface area, whether the mesh is closed and consistently\n"
      "oriented, and for a closed mesh its volume, mass, centre of mass and inertia about the\n"
      "centre of mass (uniform --density; null with the reason otherwise). 'simulated' is what\n"
      "physics uses: the mesh itself, or for an open or misoriented mesh a closed surrogate\n"
      "(reoriented, holes capped, or the convex hull; docs/meshes.md) with its volume against the\n"
      "hull's. Clouds: point count, non-finite points, bounds, mean nearest-neighbour\n"
      "spacing, normals. A .ply with faces is a mesh, without faces a cloud (override with --as).\n"
      "Units: metres after --scale, kg, kg*m^2.");
  sub->add_option("file", o->file, "Mesh or cloud file")->required();
  sub->add_option("--out", o->out, "Write the JSON to this file instead of stdout (atomically)");
  sub->add_option("--as", o->as, "Read the file as: auto, mesh or cloud")
      ->check(CLI::IsMember({"auto", "mesh", "cloud"}))
      ->capture_default_str();
  sub->add_option("--density", o->density, "Density for mass properties, kg/m^3")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub->add_option("--scale", o->scale, "Mesh units to metres (0.001 for a mesh in mm)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub->add_option("--origin", o->origin,
                  "Where the part's frame O is: file (the file's origin, kept wherever it lies), bbox (the centre "
                  "of its bounding box) or centroid (of its volume); the scene key origin does the same")
      ->check(CLI::IsMember({"file", "bbox", "centroid"}))
      ->capture_default_str();
  // zero-area triangles are always dropped with one warning; the flag stays accepted for old scripts
  sub->add_flag("--allow-degenerate", o->allow_degenerate)->group("");
  AddCommonOptions(sub, o->common);
  sub->callback([o, &exit_code] {
    ApplyCommonOptions(o->common);
    if (!o->out.empty()) CheckOutput(o->out);
    std::string as = o->as;
    if (as == "auto") {
      base::CheckReadableFile(o->file);
      const std::string ext = base::FileExtension(o->file);
      if (ext == "pcd")
        as = "cloud";
      else if (ext == "ply")
        as = PlyHasFaces(o->file) ? "mesh" : "cloud";
      else
        as = "mesh";
    }
    base::Diagnostics diag(base::StderrSink(o->common.quiet));
    const nlohmann::json j = as == "cloud" ? InspectCloud(*o) : InspectMesh(*o, diag);
    if (o->out.empty())
      PrintLine(base::WithVersion(j).dump(2));
    else
      base::WriteJsonAtomic(o->out, j);
    exit_code = kDone;
  });
}

}  // namespace graspsim::app
