// graspsim extract: the object's partial view cut out of a sensor's view of the scene.
#include <cstdio>
#include <nlohmann/json.hpp>

#include "apps/cli.h"
#include "base/error.h"
#include "base/io.h"
#include "base/version.h"
#include "pipeline/extract.h"
#include "planner/cloud.h"

namespace graspsim::app {

void RegisterExtract(CLI::App& app, int& exit_code) {
  struct Options {
    std::string view, model, out, summary;
    bool drop_outliers = false;
    pipeline::ExtractParams params;
    CommonOptions common;
  };
  auto o = std::make_shared<Options>();
  auto* sub = app.add_subcommand("extract", "The object's partial view out of a sensor's view of the scene");
  sub->footer(
      "Removes large planes (walls, panels: at least --min-plane-points points spanning more than\n"
      "0.3 m both ways) by seeded RANSAC, splits the rest into Euclidean clusters (--cluster-tolerance)\n"
      "and keeps the largest cluster no larger than the model (its bounding-box diagonal, 1.2x + 1 cm,\n"
      "and its diameter + 12 mm), as `run` does. A larger cluster (the part touching a handrail, a\n"
      "neighbour object) is split: cylinders longer than the model removed (seeded RANSAC), the rest cut\n"
      "into smooth regions joined across convex creases; pieces that fit the model compete with the\n"
      "clusters, and other pieces join the kept one while it still fits. The view is in its sensor\n"
      "frame S and so is the output. Prints a JSON summary on stdout (found, scene_points,\n"
      "object_points, planes_removed, plane_points_removed, clusters, chosen_extent_m, clusters_split,\n"
      "bars_removed, pieces_joined, seed; also written to --summary). Exit 3 (no cloud written) when no\n"
      "cluster with at least 30 points fits the model.");
  sub->add_option("--view", o->view, "Sensor view of the scene (PCD/PLY), frame S (e.g. `view --scene`)")->required();
  sub->add_option("--model", o->model, "Model cloud (PCD/PLY) of the object: its size bounds the cluster")->required();
  sub->add_option("--out", o->out, "Partial view to write (.pcd or .ply), frame S")->required();
  sub->add_option("--summary", o->summary, "Also write the JSON summary to this file");
  sub->add_option("--cluster-tolerance", o->params.segment.cluster_tolerance_m,
                  "Points closer than this join a cluster, m")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub->add_option("--min-plane-points", o->params.segment.min_plane_points,
                  "A plane with this many points is structure")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  AddDropOutliersOption(sub, o->drop_outliers);
  AddCommonOptions(sub, o->common);
  sub->callback([o, &exit_code] {
    base::Diagnostics diag(base::StderrSink(o->common.quiet));
    ApplyCommonOptions(o->common, diag);
    CheckOutput(o->out);
    if (base::FileExtension(o->out) != "pcd" && base::FileExtension(o->out) != "ply")
      throw base::InputError(o->out, "output must end in .pcd or .ply");
    if (!o->summary.empty()) CheckOutput(o->summary);
    base::PointCloud view = LoadCloud(o->view);
    CheckCloudInput(view, o->view, o->drop_outliers, diag, "extract");
    base::PointCloud model = LoadCloud(o->model);
    CheckCloudInput(model, o->model, o->drop_outliers, diag, "extract");
    o->params.segment.seed = o->common.seed;
    const pipeline::ExtractResult r = pipeline::Extract(view, model, o->params);
    // the scene's points: its returns (an organized view also holds its pixels without one)
    size_t returns = 0;
    for (const auto& p : view.points) returns += p.allFinite() ? 1 : 0;
    nlohmann::json j = pipeline::ExtractToJson(r, returns);
    j["view"] = o->view;
    j["model"] = o->model;
    j["out"] = r.found ? nlohmann::json(o->out) : nlohmann::json(nullptr);
    if (r.found) SaveCloud(o->out, r.segment.object);
    if (!o->summary.empty()) base::WriteJsonAtomic(o->summary, j);
    PrintLine(base::WithVersion(j).dump(2));
    if (!r.found) std::fprintf(stderr, "graspsim extract: no cluster fits the model; nothing written\n");
    exit_code = r.found ? kDone : kNegative;
  });
}

}  // namespace graspsim::app
