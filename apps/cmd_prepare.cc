// graspsim prepare: what the simulator will use for a mesh, computed by the same code as run.

#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <optional>

#include "apps/cli.h"
#include "base/clock.h"
#include "base/diagnostics.h"
#include "base/error.h"
#include "base/io.h"
#include "base/pose.h"
#include "base/version.h"
#include "sim/collision_shapes.h"
#include "sim/render.h"
#include "sim/scene_render.h"
#include "sim/trial_report.h"
#include "sim/world_model.h"

namespace graspsim::app {

namespace {

struct PrepareOptions {
  std::string mesh;
  std::string out_dir;
  double scale = 1.0;
  std::string origin = "file";
  double density = 1000.0;
  std::optional<double> mass;
  CacheOption cache;
  sim::DecompositionParams decomposition;
  bool no_wall_time = false;
  CommonOptions common;
};

nlohmann::json PrepareJson(const PrepareOptions& o, const sim::BodyModel& b, double seconds) {
  const sim::MeshCheck check = sim::CheckMesh(b.mesh_O);
  const auto box = sim::Bounds(b.mesh_O);
  const std::string advice = sim::ScaleAdvice(box);
  nlohmann::json j;
  j["file"] = o.mesh;
  j["scale"] = o.scale;
  j["origin"] = o.origin;
  j["origin_shift_m"] = base::VectorToJson(b.load.shift_m);
  j["mesh"] = {{"vertices", b.mesh_O.vertices.size()},
               {"triangles", b.mesh_O.triangles.size()},
               {"weld",
                {{"tolerance_m", b.load.weld_tolerance_m},
                 {"tolerance_relative", sim::kWeldToleranceRelative},
                 {"file_vertices", b.load.file_vertices},
                 {"welded_vertices", b.load.welded_vertices}}},
               {"dropped_triangles", b.load.dropped_triangles},
               {"shells", sim::CountShells(b.mesh_O)},
               {"closed", check.closed},
               {"consistently_oriented", check.consistently_oriented},
               {"boundary_edges", check.boundary_edges},
               {"nonmanifold_edges", check.nonmanifold_edges},
               {"bounds",
                {{"min", base::VectorToJson(box.min())},
                 {"max", base::VectorToJson(box.max())},
                 {"size", base::VectorToJson(box.sizes())}}},
               {"scale_advice", advice.empty() ? nlohmann::json(nullptr) : nlohmann::json(advice)}};
  Eigen::Matrix3d inertia_O = b.X_OB.linear() * b.inertia_B.asDiagonal() * b.X_OB.linear().transpose();
  j["solid"] = {{"surrogate", b.surrogate},
                {"note", b.surrogate_note.empty() ? nlohmann::json(nullptr) : nlohmann::json(b.surrogate_note)},
                {"volume_m3", b.volume_m3},
                {"density_kg_m3", o.mass ? nlohmann::json(nullptr) : nlohmann::json(o.density)},
                {"mass_kg", b.mass_kg},
                {"center_of_mass", base::VectorToJson(b.X_OB.translation())},
                {"inertia_kg_m2", base::MatrixToJson(inertia_O)},
                {"principal_moments_kg_m2", base::VectorToJson(b.inertia_B)},
                {"X_OB", base::PoseToJson(b.X_OB)}};
  nlohmann::json collision = sim::BodyModelJson(b)["collision"];
  collision["from_cache"] = b.collision.from_cache;
  collision["seconds"] = o.no_wall_time ? nlohmann::json(nullptr) : nlohmann::json(b.collision.seconds);
  collision["params"] = {{"method", o.decomposition.method},
                         {"convex_ratio", o.decomposition.convex_ratio},
                         {"max_parts", o.decomposition.max_parts},
                         {"resolution", o.decomposition.resolution},
                         {"max_error_percent", o.decomposition.max_error_percent},
                         {"max_vertices_per_part", o.decomposition.max_vertices_per_part},
                         {"fill", o.decomposition.fill}};
  j["collision"] = collision;
  j["seconds"] = o.no_wall_time ? nlohmann::json(nullptr) : nlohmann::json(seconds);
  return j;
}

int RunPrepare(const PrepareOptions& o) {
  base::Diagnostics diag(base::StderrSink(o.common.quiet));
  ApplyCommonOptions(o.common, diag);
  if (!std::isfinite(o.scale) || !(o.scale > 0)) throw base::InputError("--scale", "must be positive and finite");
  sim::SceneObject object;
  object.name = "part";
  CheckNotDirectory(o.mesh, "mesh file");
  object.mesh = o.mesh;
  object.scale = Eigen::Vector3d::Constant(o.scale);
  object.origin = sim::ParseMeshOrigin(o.origin, "--origin");
  if (o.mass)
    object.mass_kg = *o.mass;
  else
    object.density_kg_m3 = o.density;
  object.decomposition = o.decomposition;
  sim::CheckDecompositionParams(object.decomposition, "prepare");
  sim::CompileOptions co;
  co.cache_dir = o.cache.Resolve();
  if (!o.out_dir.empty()) {
    base::MakeDirectory(o.out_dir);
    CheckOutput(o.out_dir + "/prepare.json");
  }
  const auto t0 = base::Clock::now();
  const sim::BodyModel body = sim::CompileObject(object, co, &diag);
  const double seconds = base::SecondsSince(t0);
  nlohmann::json j = PrepareJson(o, body, seconds);
  if (o.out_dir.empty()) {
    PrintLine(base::WithVersion(j).dump(2));
    return kDone;
  }
  sim::Renderer renderer(640, 480);
  sim::SavePng(o.out_dir + "/parts.png", sim::RenderConvexParts(renderer, body));
  j["outputs"] = {{"summary", "prepare.json"}, {"picture", "parts.png"}};
  base::WriteJsonAtomic(o.out_dir + "/prepare.json", j);
  PrintLine(base::WithVersion(j).dump(2));
  return kDone;
}

}  // namespace

void RegisterPrepare(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<PrepareOptions>();
  auto* sub = app.add_subcommand("prepare", "What the simulator will use for a mesh: topology, solid, convex parts");
  sub->footer(
      "Loads MESH as a scene object is loaded (welding, zero-area triangles dropped), gives it the\n"
      "solid physics uses (the mesh when closed; else a closed surrogate: reoriented, holes\n"
      "capped, or the convex hull; docs/meshes.md), its mass properties (--density or --mass),\n"
      "and its collision geometry: one hull when convex, else a convex decomposition with its\n"
      "quality figures (parts, hull volume / solid volume, largest distance from the mesh to the\n"
      "hulls and from the hulls to the mesh), cached by content (docs/decomposition.md). `run`\n"
      "and `simulate` compile every scene object with the same code.\n"
      "Output: the JSON summary on stdout; with --out DIR also DIR/prepare.json and\n"
      "DIR/parts.png (top: the mesh from two sides; bottom: its convex parts, one colour each).");
  sub->add_option("mesh", o->mesh, "Mesh file (any format assimp reads)")->required();
  sub->add_option("--scale", o->scale, "Mesh units to metres (0.001 for a mesh in mm)")->capture_default_str();
  sub->add_option("--origin", o->origin,
                  "Where the part's frame O is: file (the file's origin, kept wherever it lies), bbox (the centre "
                  "of its bounding box) or centroid (of its volume); the scene key origin does the same")
      ->check(CLI::IsMember({"file", "bbox", "centroid"}))
      ->capture_default_str();
  sub->add_option("--density", o->density, "Density for mass properties, kg/m^3")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub->add_option("--mass", o->mass, "Mass in kg instead of a density (inertia scales with it)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--out", o->out_dir, "Folder for prepare.json and parts.png (created if missing)");
  sub->add_option("--method", o->decomposition.method,
                  "Convex decomposition: auto (one hull when convex, else vhacd), vhacd, hacd or hull")
      ->check(CLI::IsMember({"auto", "vhacd", "hacd", "hull"}))
      ->capture_default_str();
  sub->add_option("--max-parts", o->decomposition.max_parts, "V-HACD: most convex parts")->capture_default_str();
  sub->add_option("--resolution", o->decomposition.resolution, "V-HACD: voxels of the solid")->capture_default_str();
  sub->add_option("--fill", o->decomposition.fill, "V-HACD interior fill: flood, raycast or surface")
      ->check(CLI::IsMember({"flood", "raycast", "surface"}))
      ->capture_default_str();
  sub->add_flag("--no-wall-time", o->no_wall_time, "Write the timings as null (byte-identical reruns)");
  AddCacheOption(sub, o->cache);
  AddCommonOptions(sub, o->common);
  sub->callback([o, &exit_code] { exit_code = RunPrepare(*o); });
}

}  // namespace graspsim::app
