// bench align: the default alignment against the paper's SAC-IA on the same
// partial views, in one run (issue 4), in tiers of noise, sensor, coverage and
// clutter, with the confidence's calibration (issue 17).
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <random>
#include <unordered_map>

#include "base/diagnostics.h"
#include "base/error.h"
#include "base/hash.h"
#include "base/pose.h"
#include "base/seed.h"
#include "bench/bench.h"
#include "pipeline/extract.h"
#include "planner/align.h"
#include "planner/align_synth.h"
#include "planner/metrics.h"
#include "sim/depth_sensor.h"
#include "sim/mesh.h"
#include "sim/render.h"
#include "sim/scene_render.h"

namespace graspsim::bench {
namespace {

// resolutions each shape's features are precomputed at: the model's voxel and
// the coarser rungs of AlignModelToView's ladder (steps of 2^(1/4))
constexpr int kPrecomputedRungs = 4;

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
std::vector<Shape> AssimpShapes(base::Diagnostics& diag) {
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
    } catch (const base::InputError& e) {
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
  const int own = method == "default" ? threads : 1;
  return {{"features", threads}, {"coarse", own}, {"refine", own}};
}

// FNV-1a: a stable seed per shape name. Its start value is FNV's offset basis with its last digit
// lost (1469598103934665603, not ...6037), kept so that every case keeps the pose it had.
uint64_t NameHash(const std::string& s) { return base::Fnv1a64(s.data(), s.size(), 1469598103934665603ull); }

// Training shapes for the confidence model (GRASPSIM_BENCH_TRAINING=1): other
// shapes than the held-out ones above, of the same kinds
std::vector<Shape> TrainingShapes() {
  std::vector<Shape> out;
  out.push_back({"t_box", "flat-faced, symmetric", true, sim::MakeBox({0.10, 0.06, 0.04})});
  sim::TriangleMesh tee = Moved(sim::MakeBox({0.12, 0.03, 0.03}), {0, 0, 0.045});
  sim::AppendMesh(tee, Moved(sim::MakeBox({0.03, 0.03, 0.09}), {0.02, 0, 0.0}));
  sim::AppendMesh(tee, Moved(sim::MakeBox({0.02, 0.04, 0.02}), {-0.04, 0.02, 0.02}));
  out.push_back({"t_tee", "flat-faced, concave, asymmetric", false, Normalised(tee, 0.13)});
  out.push_back({"t_pent_prism", "flat-faced, symmetric", true, sim::MakeCylinder(0.045, 0.05, 5)});
  out.push_back({"t_can", "round, symmetric", true, sim::MakeCylinder(0.03, 0.11, 40)});
  sim::TriangleMesh frustum = sim::MakeCylinder(0.05, 0.08, 32);
  for (auto& v : frustum.vertices)
    if (v.z() > 0) v.x() *= 0.5, v.y() *= 0.5;
  out.push_back({"t_frustum", "round, symmetric", true, frustum});
  sim::TriangleMesh potato = sim::MakeIcosphere(1.0, 4);
  for (auto& v : potato.vertices) {
    const Eigen::Vector3d u = v.normalized();
    const double r = 1.0 + 0.15 * std::sin(2.0 * u.x() + 0.5) * std::cos(3.0 * u.z()) + 0.1 * std::sin(5.0 * u.y());
    v = Eigen::Vector3d(0.065 * u.x(), 0.045 * u.y(), 0.04 * u.z()) * r;
  }
  out.push_back({"t_potato", "smooth organic", false, potato});
  sim::TriangleMesh corner = Moved(sim::MakeBox({0.1, 0.1, 0.02}), {0.05, 0.05, 0.01});
  sim::AppendMesh(corner, Moved(sim::MakeBox({0.02, 0.1, 0.06}), {0.01, 0.05, 0.05}));
  sim::AppendMesh(corner, Moved(sim::MakeBox({0.04, 0.02, 0.03}), {0.06, 0.01, 0.035}));
  out.push_back({"t_corner", "flat-faced, concave, asymmetric", false, Normalised(corner, 0.12)});
  sim::TriangleMesh knob = Moved(sim::MakeCylinder(0.04, 0.03, 32), {0, 0, -0.015});
  sim::AppendMesh(knob, Moved(sim::MakeBox({0.02, 0.07, 0.03}), {0.0, 0.01, 0.015}));
  out.push_back({"t_knob", "mechanical part, asymmetric", false, knob});
  return out;
}

// The tiers of views (issue 17): Gaussian depth noise of three sigmas on the
// synthetic camera; the Kinect V2 sensor model at 1-2 m in front of a wall
// (extract first); views showing little of the surface (cropped out of
// frame); the part touching a handrail and a box in front of a wall (extract
// first).
enum class TierKind { kGaussian, kKinect, kLowCoverage, kClutter };
struct Tier {
  std::string name;
  TierKind kind;
  double sigma_m;    // Gaussian tiers and the low-coverage tier
  int poses_full;    // poses per shape in a full run
  int shapes_quick;  // shapes in a --quick run (0: all), one pose each
  std::string about;
};

std::vector<Tier> AllTiers() {
  return {{"gauss_1.5mm", TierKind::kGaussian, 0.0015, 3, 0,
           "synthetic pinhole camera, Gaussian noise 1.5 mm along the ray, object 0.8-1.2 m (the cases of the "
           "top-level keys)"},
          {"gauss_2.5mm", TierKind::kGaussian, 0.0025, 2, 2, "as gauss_1.5mm at 2.5 mm (the same poses)"},
          {"gauss_3mm", TierKind::kGaussian, 0.003, 2, 2, "as gauss_1.5mm at 3 mm (the same poses)"},
          {"kinect_v2", TierKind::kKinect, 0.0, 2, 2,
           "sim::DepthSensor with NoiseModel::kKinectV2 (depth-dependent sigma, missing returns at grazing "
           "angles, flying pixels), object 1-2 m away, a wall 0.35 m behind it; pipeline::Extract first"},
          {"low_coverage", TierKind::kLowCoverage, 0.0015, 2, 2,
           "the synthetic 1.5 mm view cut by a random straight line in the image (the object partly out of "
           "frame), keeping 30-50% of its points: visible_fraction says how much of the surface is seen"},
          {"clutter", TierKind::kClutter, 0.0, 2, 2,
           "sim::DepthSensor (Gaussian 1.5 mm): the part touching a handrail bar (r 16 mm, 0.4 m) below it and "
           "a 6 cm box beside it, a wall 0.3 m behind; pipeline::Extract (the pipeline's function) first"}};
}

// fraction of the model's surface (its uniform samples placed at the true
// pose) with a view point within `reach`: how much of the object the view shows
double VisibleFraction(const base::PointCloud& model_M, const Eigen::Isometry3d& X_SM, const base::PointCloud& view_S,
                       double reach) {
  std::unordered_map<uint64_t, std::vector<Eigen::Vector3f>> grid;
  const float inv = static_cast<float>(1.0 / reach);
  auto key = [](int x, int y, int z) {
    return (static_cast<uint64_t>(x + (1 << 20)) << 42) | (static_cast<uint64_t>(y + (1 << 20)) << 21) |
           static_cast<uint64_t>(z + (1 << 20));
  };
  for (const auto& p : view_S.points)
    if (p.allFinite()) {
      const Eigen::Vector3i c = (p * inv).array().floor().cast<int>();
      grid[key(c.x(), c.y(), c.z())].push_back(p);
    }
  const float r2 = static_cast<float>(reach * reach);
  const Eigen::Isometry3f X = X_SM.cast<float>();
  size_t seen = 0, total = 0;
  for (const auto& p0 : model_M.points) {
    if (!p0.allFinite()) continue;
    ++total;
    const Eigen::Vector3f p = X * p0;
    const Eigen::Vector3i c = (p * inv).array().floor().cast<int>();
    bool hit = false;
    for (int dz = -1; dz <= 1 && !hit; ++dz)
      for (int dy = -1; dy <= 1 && !hit; ++dy)
        for (int dx = -1; dx <= 1 && !hit; ++dx) {
          auto it = grid.find(key(c.x() + dx, c.y() + dy, c.z() + dz));
          if (it == grid.end()) continue;
          for (const auto& q : it->second)
            if ((q - p).squaredNorm() <= r2) {
              hit = true;
              break;
            }
        }
    seen += hit;
  }
  return total ? static_cast<double>(seen) / total : 0.0;
}

// the view cut by a random straight line in the image: keeps the points on one
// side, `keep` of them (the object partly out of frame)
base::PointCloud CropOutOfFrame(const base::PointCloud& view, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> angle(0.0, 2.0 * M_PI), keep(0.3, 0.5);
  const double a = angle(rng), k = keep(rng);
  std::vector<std::pair<double, size_t>> t;
  for (size_t i = 0; i < view.size(); ++i) {
    const auto& p = view.points[i];
    t.emplace_back(std::cos(a) * p.x() / p.z() + std::sin(a) * p.y() / p.z(), i);
  }
  std::sort(t.begin(), t.end());
  base::PointCloud out;
  const size_t n = static_cast<size_t>(k * static_cast<double>(t.size()));
  for (size_t i = 0; i < n; ++i) out.points.push_back(view.points[t[i].second]);
  return out;
}

struct SceneView {
  base::PointCloud scene;   // the whole depth view
  base::PointCloud object;  // after extract
  bool found = false;
  double precision = 0.0, recall = 0.0;
};

// a depth view of the object at X_SO with a wall behind and, for clutter, a
// handrail under it and a box beside it (both touching it), then extract
SceneView RenderScene(sim::Renderer& renderer, const sim::TriangleMesh& mesh, const Eigen::Isometry3d& X_SO,
                      const base::PointCloud& model, bool clutter, uint64_t seed) {
  sim::AddTouchingClutterScene(renderer, mesh, X_SO, clutter ? 0.3 : 0.35, clutter);
  sim::DepthSensorParams dp;
  dp.noise_mm = 1.5;
  dp.noise_model = clutter ? sim::NoiseModel::kGaussian : sim::NoiseModel::kKinectV2;
  const sim::DepthView view = sim::CaptureDepthViewLabelled(renderer, Eigen::Isometry3d::Identity(), dp, seed);
  pipeline::ExtractParams ep;
  ep.segment.seed = seed;
  const pipeline::ExtractResult ex = pipeline::Extract(view.cloud, model, ep);
  SceneView out;
  out.scene = view.cloud;
  out.found = ex.found;
  out.object = ex.segment.object;
  const nlohmann::json score = pipeline::ScoreExtraction(ex, view.labels, 0);
  out.precision = score["precision"].get<double>();
  out.recall = score["recall"].get<double>();
  return out;
}

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const size_t i = static_cast<size_t>(std::floor(pos));
  const size_t j = std::min(v.size() - 1, i + 1);
  return v[i] + (pos - static_cast<double>(i)) * (v[j] - v[i]);
}

// per confidence bin: predicted mean against the observed success rate; and
// the Brier score (mean squared difference of confidence and outcome)
nlohmann::json Calibration(const std::vector<std::pair<double, bool>>& cases) {
  const double edges[5] = {0.0, 0.5, 0.8, 0.95, 1.0000001};
  nlohmann::json bins = nlohmann::json::array();
  double brier = 0.0;
  for (const auto& [c, ok] : cases) brier += (c - (ok ? 1.0 : 0.0)) * (c - (ok ? 1.0 : 0.0));
  for (int b = 0; b < 4; ++b) {
    double sum = 0.0;
    int n = 0, k = 0;
    for (const auto& [c, ok] : cases)
      if (c >= edges[b] && c < edges[b + 1]) ++n, sum += c, k += ok;
    char name[32];
    std::snprintf(name, sizeof name, "[%.2f,%.2f%s", edges[b], std::min(1.0, edges[b + 1]), b == 3 ? "]" : ")");
    bins.push_back({{"bin", name},
                    {"cases", n},
                    {"predicted_mean", n ? nlohmann::json(sum / n) : nlohmann::json()},
                    {"observed_success_rate", n ? nlohmann::json(double(k) / n) : nlohmann::json()}});
  }
  return {{"cases", cases.size()}, {"bins", bins}, {"brier", cases.empty() ? 0.0 : brier / cases.size()}};
}

nlohmann::json RunAlignBench(const BenchContext& ctx) {
  const bool training = [] {
    const char* t = std::getenv("GRASPSIM_BENCH_TRAINING");
    return t && std::string(t) == "1";
  }();
  std::vector<Shape> shapes = training ? TrainingShapes() : BuiltInShapes();
  if (!training)
    for (auto& s : AssimpShapes(*ctx.diagnostics)) shapes.push_back(std::move(s));
  // training cases draw from other seeds than the held-out ones
  const uint64_t seed = training ? base::StageSeed(ctx.seed, base::Stream::kBenchCase, 0x7124A1ull) : ctx.seed;
  // development aids (environment), checked like any other input
  int poses_override = 0;
  if (const char* n = std::getenv("GRASPSIM_BENCH_POSES")) {
    char* end = nullptr;
    const long v = std::strtol(n, &end, 10);
    if (end == n || *end != '\0' || v < 1 || v > 1000)
      throw base::InputError("GRASPSIM_BENCH_POSES",
                             std::string("must be a whole number in [1, 1000], got '") + n + "'");
    poses_override = static_cast<int>(v);
  }
  if (const char* only = std::getenv("GRASPSIM_BENCH_ONLY")) {
    shapes.erase(std::remove_if(shapes.begin(), shapes.end(), [&](const Shape& s) { return s.name != only; }),
                 shapes.end());
    if (shapes.empty()) throw base::InputError("GRASPSIM_BENCH_ONLY", std::string("no shape is named '") + only + "'");
  }
  // a third method, PCL's SampleConsensusPrerejective (library only, not a CLI method)
  std::vector<std::string> methods = {"default", "sac-ia", "prerejective"};
  if (const char* m = std::getenv("GRASPSIM_BENCH_METHOD")) {
    if (std::string(m) != "default" && std::string(m) != "sac-ia" && std::string(m) != "prerejective")
      throw base::InputError("GRASPSIM_BENCH_METHOD",
                             std::string("must be 'default', 'sac-ia' or 'prerejective', got '") + m + "'");
    methods = {m};
  }
  std::vector<Tier> tiers = AllTiers();
  if (const char* t = std::getenv("GRASPSIM_BENCH_TIERS")) {
    std::vector<Tier> chosen;
    std::string list = t;
    size_t at = 0;
    while (at <= list.size()) {
      const size_t comma = std::min(list.find(',', at), list.size());
      const std::string name = list.substr(at, comma - at);
      auto it = std::find_if(tiers.begin(), tiers.end(), [&](const Tier& x) { return x.name == name; });
      if (it == tiers.end()) {
        std::string known;
        for (const auto& x : tiers) known += (known.empty() ? "" : ", ") + x.name;
        throw base::InputError("GRASPSIM_BENCH_TIERS", "no tier is named '" + name + "' (tiers: " + known + ")");
      }
      chosen.push_back(*it);
      at = comma + 1;
    }
    tiers = chosen;
  }
  std::unique_ptr<sim::Renderer> renderer;
  auto need_renderer = [&] {
    if (!renderer) renderer = std::make_unique<sim::Renderer>(512, 424);
    return renderer.get();
  };

  struct Stats {
    std::vector<double> rot_deg, trans_m, seconds, confidence;
    int model_features_computed = 0;  // cases whose model features were not in the cache (another voxel)
    int success = 0, cases = 0, converged = 0, ambiguous = 0;
    nlohmann::json per_shape = nlohmann::json::object();
  };
  // [tier][method]
  std::map<std::string, std::map<std::string, Stats>> stats;
  std::map<std::string, std::vector<std::pair<double, bool>>> calibration;  // per method, all tiers
  std::vector<double> model_feature_seconds;                                // per shape, when precomputed
  std::map<std::string, std::vector<double>> visible, precision, recall;    // per tier
  std::map<std::string, int> not_found;
  const double load_start = LoadAverage();
  nlohmann::json base_cases = nlohmann::json::array();
  std::map<std::string, nlohmann::json> tier_cases;
  SyntheticCamera cam;

  for (const Tier& tier : tiers) {
    tier_cases[tier.name] = nlohmann::json::array();
    const size_t nshapes =
        ctx.quick && tier.shapes_quick > 0 ? std::min<size_t>(tier.shapes_quick, shapes.size()) : shapes.size();
    const int poses = poses_override ? poses_override : (ctx.quick ? 1 : tier.poses_full);
    for (size_t si = 0; si < nshapes; ++si) {
      // a --quick run's few shapes spread over the list
      const Shape& shape = shapes[nshapes == shapes.size() ? si : (si * shapes.size() + 1) / nshapes];
      // poses of a shape from its own stream: a subset of shapes gives the same
      // cases; the Gaussian tiers share it (the same poses at each sigma)
      const uint64_t stream =
          tier.kind == TierKind::kGaussian ? NameHash(shape.name) : NameHash(shape.name + "/" + tier.name);
      std::mt19937_64 rng(base::StageSeed(seed, base::Stream::kBenchPoses, stream));
      const base::PointCloud model = sim::SampleSurface(
          shape.mesh, 30000, base::StageSeed(seed, base::Stream::kBenchSurface, NameHash(shape.name)));
      const double diameter = Diameter(model);
      // a station knows its parts and its sensors' range: each shape's
      // features are computed once, before its cases, at the resolution of
      // views as dense as the model's voxel and the next kPrecomputedRungs - 1
      // coarser rungs (views up to 2^(3/4) sparser: farther away; a still
      // sparser view's rung is computed on first use), so that the cases'
      // seconds are those of work time for every method
      {
        AlignParams p;
        p.threads = ctx.threads;
        const CachedFeatures pre = PrecomputeModelFeatures(model, p, kPrecomputedRungs);
        if (pre.source == FeatureSource::kComputed) model_feature_seconds.push_back(pre.seconds);
      }
      for (int k = 0; k < poses; ++k) {
        // one case: a random pose, its view, both methods on it
        Eigen::Isometry3d X_SO;
        base::PointCloud view;
        nlohmann::json c = {{"tier", tier.name}, {"shape", shape.name}, {"symmetric", shape.symmetric}};
        bool found = true;
        if (tier.kind == TierKind::kGaussian || tier.kind == TierKind::kLowCoverage) {
          X_SO = RandomObjectPose(rng);
          SyntheticCamera tc = cam;
          tc.noise_sigma_m = tier.sigma_m;
          view = RenderSyntheticView(shape.mesh.vertices, shape.mesh.triangles, X_SO, tc, rng);
          if (tier.kind == TierKind::kLowCoverage) view = CropOutOfFrame(view, rng);
        } else {
          const bool clutter = tier.kind == TierKind::kClutter;
          X_SO = clutter ? RandomObjectPose(rng) : RandomObjectPose(rng, 1.0, 2.0, 0.15);
          const SceneView sv = RenderScene(*need_renderer(), shape.mesh, X_SO, model, clutter, rng());
          view = sv.object;
          found = sv.found;
          c["scene_points"] = sv.scene.size();
          c["extract"] = {{"found", sv.found}, {"precision", sv.precision}, {"recall", sv.recall}};
          precision[tier.name].push_back(sv.precision);
          recall[tier.name].push_back(sv.recall);
          if (!found) ++not_found[tier.name];
        }
        c["view_points"] = view.size();
        const double spacing = X_SO.translation().z() / cam.fx;
        const double vis = VisibleFraction(model, X_SO, view, std::max(0.003, 2.0 * spacing));
        c["visible_fraction"] = vis;
        visible[tier.name].push_back(vis);
        for (const auto& method : methods) {
          AlignParams p;
          p.method = method;
          p.seed = base::StageSeed(seed, base::Stream::kBenchCase, static_cast<uint64_t>(k));
          p.threads = ctx.threads;
          ctx.diagnostics->Progress("bench align",
                                    tier.name + " " + shape.name + " #" + std::to_string(k) + " " + method);
          AlignResult r;
          if (!found) {
            r.message = "extract found no object";
          } else {
            try {
              r = AlignModelToView(model, view, p);
            } catch (const base::InputError& e) {
              r.message = e.what();
            }
          }
          const double adds = AddS(model, r.X_SM, X_SO);
          const double rot = base::RotationAngleBetween(r.X_SM, X_SO) * 180.0 / M_PI;
          const double trans = (r.X_SM.translation() - X_SO.translation()).norm();
          bool ok = r.converged && adds < 0.02 * diameter;
          if (!shape.symmetric) ok = ok && rot < 5.0 && trans < 0.01;
          auto& s = stats[tier.name][method];
          ++s.cases;
          s.success += ok;
          s.converged += r.converged;
          s.ambiguous += r.ambiguous;
          s.rot_deg.push_back(rot);
          s.trans_m.push_back(trans);
          s.seconds.push_back(r.seconds);
          s.model_features_computed += r.model_features == "computed" && found ? 1 : 0;
          s.confidence.push_back(r.confidence);
          calibration[method].emplace_back(r.confidence, ok);
          auto& ps = s.per_shape[shape.name];
          if (ps.is_null()) ps = {{"success", 0}, {"cases", 0}};
          ps["success"] = ps["success"].get<int>() + ok;
          ps["cases"] = ps["cases"].get<int>() + 1;
          c[method] = {{"success", ok},
                       {"adds_m", adds},
                       {"rotation_deg", rot},
                       {"translation_m", trans},
                       {"coarse_rotation_deg", base::RotationAngleBetween(r.X_SM_coarse, X_SO) * 180.0 / M_PI},
                       {"coarse_translation_m", (r.X_SM_coarse.translation() - X_SO.translation()).norm()},
                       {"seconds", r.seconds},
                       {"fitness", r.fitness},
                       {"rmse_m", r.rmse_m},
                       {"voxel_m", r.voxel_m},
                       {"seen_through", r.seen_through},
                       {"score", r.score},
                       {"runner_up_score", r.runner_up_score},
                       {"rival_score", r.rival_score},
                       {"view_model_ratio", r.view_model_ratio},
                       {"confidence", r.confidence},
                       {"ambiguous", r.ambiguous},
                       {"converged", r.converged},
                       {"correspondences", r.correspondences},
                       {"hypotheses", r.hypotheses_refined},
                       {"ransac_samples", r.ransac_samples},
                       {"seconds_features", r.seconds_features},
                       {"seconds_coarse", r.seconds_coarse},
                       {"seconds_refine", r.seconds_refine},
                       {"model_features", r.model_features},
                       {"seconds_model_features", r.seconds_model_features},
                       {"view_points_used", r.view_points},
                       {"model_points_used", r.model_points},
                       {"message", r.message}};
        }
        (tier.name == "gauss_1.5mm" ? base_cases : tier_cases[tier.name]).push_back(c);
      }
    }
  }

  auto method_summary = [&](const Stats& s, const std::string& method) {
    return nlohmann::json{{"cases", s.cases},
                          {"success", s.success},
                          {"success_rate", s.cases ? double(s.success) / s.cases : 0.0},
                          {"converged", s.converged},
                          {"ambiguous", s.ambiguous},
                          {"median_rotation_deg", Median(s.rot_deg)},
                          {"median_translation_m", Median(s.trans_m)},
                          {"median_seconds", Median(s.seconds)},
                          {"p90_seconds", Percentile(s.seconds, 0.9)},
                          {"median_confidence", Median(s.confidence)},
                          {"model_features_computed", s.model_features_computed},
                          {"threads_used", ThreadsUsed(method, ctx.threads)},
                          {"per_shape", s.per_shape}};
  };

  nlohmann::json out;
  out["threads"] = ctx.threads;
  out["training"] = training;
  out["noise_sigma_m"] = cam.noise_sigma_m;
  out["camera"] = {{"fx", cam.fx}, {"fy", cam.fy}, {"width", cam.width}, {"height", cam.height}};
  out["success_criterion"] =
      "converged and ADD-S < 2% of the diameter (planner/metrics.h); asymmetric shapes also rotation < 5 deg and "
      "translation < 1 cm";
  out["shapes"] = nlohmann::json::array();
  for (const auto& s : shapes)
    out["shapes"].push_back({{"name", s.name}, {"kind", s.kind}, {"symmetric", s.symmetric}});
  // the top-level keys: the gauss_1.5mm tier (the cases of earlier runs)
  if (stats.count("gauss_1.5mm")) {
    for (const auto& method : methods) out[method] = method_summary(stats["gauss_1.5mm"][method], method);
    const double md = Median(stats["gauss_1.5mm"]["default"].seconds),
                 ms = Median(stats["gauss_1.5mm"]["sac-ia"].seconds);
    out["speed_ratio_sacia_over_default"] = md > 0 ? ms / md : 0.0;
  }
  out["cases"] = base_cases;
  nlohmann::json jt = nlohmann::json::object();
  for (const Tier& tier : tiers) {
    nlohmann::json t = {{"about", tier.about}};
    for (const auto& method : methods) t[method] = method_summary(stats[tier.name][method], method);
    const double md = Median(stats[tier.name]["default"].seconds), ms = Median(stats[tier.name]["sac-ia"].seconds);
    t["speed_ratio_sacia_over_default"] = md > 0 ? ms / md : 0.0;
    if (stats[tier.name].count("prerejective"))
      t["speed_ratio_prerejective_over_default"] = md > 0 ? Median(stats[tier.name]["prerejective"].seconds) / md : 0.0;
    const auto& vis = visible[tier.name];
    t["visible_fraction"] = {{"median", Median(vis)},
                             {"min", vis.empty() ? 0.0 : *std::min_element(vis.begin(), vis.end())},
                             {"max", vis.empty() ? 0.0 : *std::max_element(vis.begin(), vis.end())}};
    if (precision.count(tier.name))
      t["extract"] = {{"not_found", not_found[tier.name]},
                      {"median_precision", Median(precision[tier.name])},
                      {"median_recall", Median(recall[tier.name])}};
    if (tier.name != "gauss_1.5mm") t["cases"] = tier_cases[tier.name];
    jt[tier.name] = t;
  }
  out["tiers"] = jt;
  nlohmann::json cal = {{"about",
                         "AlignResult::confidence against the success criterion on every case of the run (all "
                         "tiers); the model was fitted on training shapes and seeds, not these"}};
  for (const auto& method : methods) cal[method] = Calibration(calibration[method]);
  out["calibration"] = cal;
  out["model_features"] = {
      {"about",
       "each shape's features are precomputed once (PrecomputeModelFeatures, planner/feature_cache.h) at the model's "
       "voxel and the next 3 coarser rungs of the ladder, and not in the cases' seconds; a case at a still coarser "
       "voxel computes its rung inside its seconds (model_features_computed per tier and method); median_seconds: "
       "the model's own rung"},
      {"rungs_precomputed", kPrecomputedRungs},
      {"shapes_computed", model_feature_seconds.size()},
      {"median_seconds", Median(model_feature_seconds)}};
  out["load_average_1min"] = {{"start", load_start}, {"end", LoadAverage()}};
  return out;
}

const bool kAlignRegistered = RegisterBenchStage(
    "align",
    "default alignment vs the paper's SAC-IA on partial views in tiers: Gaussian 1.5/2.5/3 mm, Kinect V2, low "
    "coverage, clutter + extract (success, time, confidence calibration); GRASPSIM_BENCH_TIERS=a,b selects tiers "
    "(docs/alignment.md)",
    RunAlignBench);

}  // namespace
}  // namespace graspsim::bench
