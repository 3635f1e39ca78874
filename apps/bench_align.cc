// bench align: the default alignment against the paper's SAC-IA on the same
// synthetic partial views, in one run (issue 4).
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>

#include "apps/bench.h"
#include "base/diagnostics.h"
#include "base/error.h"
#include "base/pose.h"
#include "base/seed.h"
#include "planner/align.h"
#include "planner/align_synth.h"
#include "planner/metrics.h"
#include "sim/mesh.h"

namespace graspsim::app {
namespace {

struct Shape {
  std::string name;
  std::string kind;  // what it stands for in the held-out set
  bool symmetric = false;
  sim::TriangleMesh mesh;
};

// a mesh centred on its bounding box and scaled so that its largest side is size_m
sim::TriangleMesh Normalised(sim::TriangleMesh m, double size_m) {
  const auto box = sim::Bounds(m);
  const double s = size_m / box.sizes().maxCoeff();
  for (auto& v : m.vertices) v = (v - box.center()) * s;
  return m;
}

sim::TriangleMesh Moved(const sim::TriangleMesh& m, const Eigen::Vector3d& t) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = t;
  return sim::TransformMesh(m, X);
}

std::vector<Shape> BuiltInShapes() {
  std::vector<Shape> out;
  out.push_back({"box", "flat-faced, symmetric", true, sim::MakeBox({0.12, 0.08, 0.05})});

  // a box with a handle: body plus three bars, the handle in the upper half
  // (centred, it would make the shape symmetric under a half-turn about x)
  sim::TriangleMesh mug = sim::MakeBox({0.08, 0.08, 0.10});
  sim::AppendMesh(mug, Moved(sim::MakeBox({0.03, 0.015, 0.015}), {0.055, 0, 0.040}));
  sim::AppendMesh(mug, Moved(sim::MakeBox({0.015, 0.015, 0.055}), {0.0775, 0, 0.020}));
  sim::AppendMesh(mug, Moved(sim::MakeBox({0.03, 0.015, 0.015}), {0.055, 0, 0.000}));
  out.push_back({"box_handle", "mechanical part with a handle", false, mug});

  // an L-bracket with unequal arms
  sim::TriangleMesh l = Moved(sim::MakeBox({0.14, 0.05, 0.015}), {0.07, 0, 0.0075});
  sim::AppendMesh(l, Moved(sim::MakeBox({0.015, 0.05, 0.085}), {0.0075, 0, 0.015 + 0.0425}));
  out.push_back({"l_bracket", "flat-faced, concave", false, Normalised(l, 0.14)});

  out.push_back({"cylinder", "symmetric mechanical part", true, sim::MakeCylinder(0.035, 0.14, 48)});

  // a bumpy ellipsoid: a smooth organic shape
  sim::TriangleMesh blob = sim::MakeIcosphere(1.0, 4);
  for (auto& v : blob.vertices) {
    const Eigen::Vector3d u = v.normalized();
    const double r = 1.0 + 0.12 * std::sin(3.0 * u.x() + 1.0) * std::sin(2.0 * u.y()) + 0.08 * std::cos(4.0 * u.z());
    v = Eigen::Vector3d(0.075 * u.x(), 0.055 * u.y(), 0.045 * u.z()) * r;
  }
  out.push_back({"bumpy_ellipsoid", "smooth organic", false, blob});

  out.push_back({"hex_prism", "flat-faced polyhedron, symmetric", true, sim::MakeCylinder(0.05, 0.035, 6)});

  // a wedge: a box whose +x top edge is lowered to the bottom
  sim::TriangleMesh wedge = sim::MakeBox({0.13, 0.07, 0.06});
  for (auto& v : wedge.vertices)
    if (v.x() > 0 && v.z() > 0) v.z() = -0.03 + 0.008;
  out.push_back({"wedge", "flat-faced polyhedron", false, wedge});

  // a stepped block: two boxes, the upper one set back (flat-faced, asymmetric)
  sim::TriangleMesh step = Moved(sim::MakeBox({0.12, 0.07, 0.03}), {0, 0, -0.015});
  sim::AppendMesh(step, Moved(sim::MakeBox({0.06, 0.07, 0.03}), {0.03, 0, 0.015}));
  sim::AppendMesh(step, Moved(sim::MakeBox({0.03, 0.035, 0.025}), {-0.045, 0.0175, 0.0125}));
  out.push_back({"stepped_block", "flat-faced, concave, asymmetric", false, step});

  // a flange: a disc on a hub (symmetric mechanical part)
  sim::TriangleMesh flange = Moved(sim::MakeCylinder(0.05, 0.015, 40), {0, 0, -0.02});
  sim::AppendMesh(flange, Moved(sim::MakeCylinder(0.02, 0.06, 32), {0, 0, 0.005}));
  out.push_back({"flange", "symmetric mechanical part", true, flange});

  out.push_back({"tri_prism", "flat-faced polyhedron, symmetric", true, sim::MakeCylinder(0.05, 0.12, 3)});
  return out;
}

// closed-ish meshes bundled with assimp, when present
std::vector<Shape> AssimpShapes(Diagnostics& diag) {
  std::vector<Shape> out;
  const std::string dir = "/usr/share/assimp/models/";
  const std::vector<std::tuple<std::string, std::string, double, bool>> files = {
      {"STL/Wuson.stl", "wuson", 0.2, false},
      {"Collada/duck.dae", "duck", 0.15, false},
      {"STL/sphereWithHole.stl", "sphere_with_hole", 0.15, true},
      {"STL/Spider_binary.stl", "spider", 0.25, false}};
  for (const auto& [file, name, size, symmetric] : files) {
    if (!std::filesystem::exists(dir + file)) continue;
    try {
      sim::MeshLoadOptions lo;
      out.push_back({name, "real mesh (assimp)", symmetric, Normalised(sim::LoadMesh(dir + file, lo), size)});
    } catch (const InputError& e) {
      diag.Warning(std::string("bench align: skipping ") + e.what());
    }
  }
  return out;
}

// the 1-minute load average (/proc/loadavg; -1 where there is none): the
// machine may be shared, and the default's threads suffer more from that than
// single-threaded SAC-IA does
double LoadAverage() {
  std::ifstream in("/proc/loadavg");
  double load = -1.0;
  if (!(in >> load)) return -1.0;
  return load;
}

// threads each stage of a method used: features are PCL's OMP estimators for
// both; the default's RANSAC and refinement split over the workers; PCL's
// SAC-IA and ICP are single-threaded
nlohmann::json ThreadsUsed(const std::string& method, int threads) {
  const int own = method == "sac-ia" ? 1 : threads;
  return {{"features", threads}, {"coarse", own}, {"refine", own}};
}

// FNV-1a: a stable seed per shape name
uint64_t NameHash(const std::string& s) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
  return h;
}

nlohmann::json RunAlignBench(const BenchContext& ctx) {
  std::vector<Shape> shapes = BuiltInShapes();
  for (auto& s : AssimpShapes(*ctx.diagnostics)) shapes.push_back(std::move(s));
  // development aids (environment), checked like any other input
  int poses = ctx.quick ? 1 : 8;
  if (const char* n = std::getenv("GRASPSIM_BENCH_POSES")) {
    char* end = nullptr;
    const long v = std::strtol(n, &end, 10);
    if (end == n || *end != '\0' || v < 1 || v > 1000)
      throw InputError("GRASPSIM_BENCH_POSES", std::string("must be a whole number in [1, 1000], got '") + n + "'");
    poses = static_cast<int>(v);
  }
  if (const char* only = std::getenv("GRASPSIM_BENCH_ONLY")) {
    shapes.erase(std::remove_if(shapes.begin(), shapes.end(), [&](const Shape& s) { return s.name != only; }),
                 shapes.end());
    if (shapes.empty()) throw InputError("GRASPSIM_BENCH_ONLY", std::string("no shape is named '") + only + "'");
  }
  std::vector<std::string> methods = {"default", "sac-ia"};
  if (const char* m = std::getenv("GRASPSIM_BENCH_METHOD")) {
    if (std::string(m) != "default" && std::string(m) != "sac-ia")
      throw InputError("GRASPSIM_BENCH_METHOD", std::string("must be 'default' or 'sac-ia', got '") + m + "'");
    methods = {m};
  }

  struct Stats {
    std::vector<double> rot_deg, trans_m, seconds;
    int success = 0, cases = 0, converged = 0, ambiguous = 0;
    nlohmann::json per_shape = nlohmann::json::object();
  };
  std::map<std::string, Stats> stats;
  const double load_start = LoadAverage();
  nlohmann::json cases = nlohmann::json::array();
  SyntheticCamera cam;

  for (size_t si = 0; si < shapes.size(); ++si) {
    const Shape& shape = shapes[si];
    // poses of a shape from its own stream: a subset of shapes gives the same cases
    std::mt19937_64 rng(StageSeed(ctx.seed, Stream::kBenchPoses, NameHash(shape.name)));
    const PointCloud model =
        sim::SampleSurface(shape.mesh, 30000, StageSeed(ctx.seed, Stream::kBenchSurface, NameHash(shape.name)));
    const double diameter = Diameter(model);
    for (int k = 0; k < poses; ++k) {
      // one case: a random pose, its partial view, both methods on it
      const Eigen::Isometry3d X_SO = RandomObjectPose(rng);
      const PointCloud view = RenderSyntheticView(shape.mesh.vertices, shape.mesh.triangles, X_SO, cam, rng);
      nlohmann::json c = {{"shape", shape.name}, {"symmetric", shape.symmetric}, {"view_points", view.size()}};
      for (const auto& method : methods) {
        AlignParams p;
        p.method = method;
        p.seed = StageSeed(ctx.seed, Stream::kBenchCase, static_cast<uint64_t>(k));
        p.threads = ctx.threads;
        ctx.diagnostics->Progress("bench align", shape.name + " #" + std::to_string(k) + " " + method);
        AlignResult r;
        try {
          r = AlignModelToView(model, view, p);
        } catch (const InputError& e) {
          r.message = e.what();
        }
        const double adds = AddS(model, r.X_SM, X_SO);
        const double rot = RotationAngleBetween(r.X_SM, X_SO) * 180.0 / M_PI;
        const double trans = (r.X_SM.translation() - X_SO.translation()).norm();
        bool ok = r.converged && adds < 0.02 * diameter;
        if (!shape.symmetric) ok = ok && rot < 5.0 && trans < 0.01;
        auto& s = stats[method];
        ++s.cases;
        s.success += ok;
        s.converged += r.converged;
        s.ambiguous += r.ambiguous;
        s.rot_deg.push_back(rot);
        s.trans_m.push_back(trans);
        s.seconds.push_back(r.seconds);
        auto& ps = s.per_shape[shape.name];
        if (ps.is_null()) ps = {{"success", 0}, {"cases", 0}};
        ps["success"] = ps["success"].get<int>() + ok;
        ps["cases"] = ps["cases"].get<int>() + 1;
        c[method] = {{"success", ok},
                     {"adds_m", adds},
                     {"rotation_deg", rot},
                     {"translation_m", trans},
                     {"coarse_rotation_deg", RotationAngleBetween(r.X_SM_coarse, X_SO) * 180.0 / M_PI},
                     {"coarse_translation_m", (r.X_SM_coarse.translation() - X_SO.translation()).norm()},
                     {"seconds", r.seconds},
                     {"fitness", r.fitness},
                     {"score", r.score},
                     {"runner_up_score", r.runner_up_score},
                     {"ambiguous", r.ambiguous},
                     {"converged", r.converged},
                     {"correspondences", r.correspondences},
                     {"hypotheses", r.hypotheses_refined},
                     {"seconds_features", r.seconds_features},
                     {"seconds_coarse", r.seconds_coarse},
                     {"seconds_refine", r.seconds_refine},
                     {"view_points_used", r.view_points},
                     {"model_points_used", r.model_points},
                     {"message", r.message}};
      }
      cases.push_back(c);
    }
  }

  // summary per method and the speed ratio
  nlohmann::json out;
  out["threads"] = ctx.threads;
  out["load_average_1min"] = {{"start", load_start}, {"end", LoadAverage()}};
  out["noise_sigma_m"] = cam.noise_sigma_m;
  out["camera"] = {{"fx", cam.fx}, {"fy", cam.fy}, {"width", cam.width}, {"height", cam.height}};
  out["success_criterion"] =
      "converged and ADD-S < 2% of the diameter (planner/metrics.h); asymmetric shapes also rotation < 5 deg and "
      "translation < 1 cm";
  out["shapes"] = nlohmann::json::array();
  for (const auto& s : shapes)
    out["shapes"].push_back({{"name", s.name}, {"kind", s.kind}, {"symmetric", s.symmetric}});
  for (const auto& method : methods) {
    const auto& s = stats[method];
    out[method] = {{"cases", s.cases},
                   {"success", s.success},
                   {"success_rate", s.cases ? double(s.success) / s.cases : 0.0},
                   {"converged", s.converged},
                   {"ambiguous", s.ambiguous},
                   {"median_rotation_deg", Median(s.rot_deg)},
                   {"median_translation_m", Median(s.trans_m)},
                   {"median_seconds", Median(s.seconds)},
                   {"threads_used", ThreadsUsed(method, ctx.threads)},
                   {"per_shape", s.per_shape}};
  }
  const double md = Median(stats["default"].seconds), ms = Median(stats["sac-ia"].seconds);
  out["speed_ratio_sacia_over_default"] = md > 0 ? ms / md : 0.0;
  out["cases"] = cases;
  return out;
}

const bool kRegistered = RegisterBenchStage(
    "align", "default alignment vs the paper's SAC-IA on synthetic partial views (success, error, time)",
    RunAlignBench);

}  // namespace
}  // namespace graspsim::app
