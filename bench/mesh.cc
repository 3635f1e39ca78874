// bench mesh: mass properties of tessellated spheres against the analytic values, and the convex
// decomposition of concave parts (an L, a 24-tooth gear extruded at about 1k, 10k and 100k triangles,
// and a real mesh when Debian's assimp-testmodels is installed) by each method: the single hull,
// Bullet's HACD on the raw mesh (the baseline: it was the only method), HACD on a mesh simplified
// by vertex clustering, and V-HACD 4; first time and from the cache, with the quality figures
// (docs/decomposition.md). Times are given as ratios against the HACD baseline of the same run.
#include <unistd.h>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>

#include "base/clock.h"
#include "bench/bench.h"
#include "sim/collision_shapes.h"
#include "sim/decomposition_cache.h"
#include "sim/mesh.h"

namespace graspsim::bench {
namespace {

using base::Clock;
using base::SecondsSince;

nlohmann::json MassBench(const BenchContext& ctx) {
  nlohmann::json out = nlohmann::json::array();
  for (int sub : ctx.quick ? std::vector<int>{3, 5} : std::vector<int>{3, 5, 7}) {
    const sim::TriangleMesh m = sim::MakeIcosphere(0.1, sub);
    const auto t0 = Clock::now();
    const auto mp = sim::ComputeMassProperties(m, 1000.0);
    const double s = SecondsSince(t0);
    const double v_exact = 4.0 / 3.0 * M_PI * 1e-3;
    out.push_back({{"triangles", m.triangles.size()},
                   {"seconds", s},
                   {"volume_rel_error", mp ? std::abs(mp->volume_m3 - v_exact) / v_exact : -1.0}});
  }
  return out;
}

// an 8 cm gear (24 teeth, 2.5 cm thick): outline of 96 edges
sim::TriangleMesh Gear(int segments, int rows) {
  std::vector<Eigen::Vector2d> outline;
  const int teeth = 24;
  const double r_out = 0.04, r_in = 0.034;
  for (int t = 0; t < teeth; ++t) {
    const double a0 = 2 * M_PI * t / teeth, w = 2 * M_PI / teeth;
    for (const auto& [f, r] :
         std::vector<std::pair<double, double>>{{0.0, r_in}, {0.2, r_out}, {0.5, r_out}, {0.7, r_in}})
      outline.emplace_back(r * std::cos(a0 + f * w), r * std::sin(a0 + f * w));
  }
  return sim::MakeExtrusion(outline, Eigen::Vector2d::Zero(), 0.025, segments, rows);
}

// vertex clustering on a uniform grid of `cells` along the longest side: a cheap simplification
sim::TriangleMesh Simplify(const sim::TriangleMesh& m, int cells) {
  const Eigen::AlignedBox3d box = sim::Bounds(m);
  const double h = box.sizes().maxCoeff() / cells;
  std::map<std::array<long, 3>, int> index;
  std::vector<Eigen::Vector3d> sum;
  std::vector<int> count, remap(m.vertices.size());
  for (size_t i = 0; i < m.vertices.size(); ++i) {
    const Eigen::Vector3d q = (m.vertices[i] - box.min()) / h;
    const std::array<long, 3> c = {std::lround(q.x()), std::lround(q.y()), std::lround(q.z())};
    auto [it, fresh] = index.emplace(c, static_cast<int>(sum.size()));
    if (fresh) {
      sum.emplace_back(Eigen::Vector3d::Zero());
      count.push_back(0);
    }
    sum[it->second] += m.vertices[i];
    ++count[it->second];
    remap[i] = it->second;
  }
  sim::TriangleMesh out;
  for (size_t i = 0; i < sum.size(); ++i) out.vertices.push_back(sum[i] / count[i]);
  for (const auto& t : m.triangles) {
    const Eigen::Vector3i r(remap[t[0]], remap[t[1]], remap[t[2]]);
    if (r[0] != r[1] && r[1] != r[2] && r[0] != r[2]) out.triangles.push_back(r);
  }
  return out;
}

nlohmann::json Figures(const sim::ConvexDecomposition& d) {
  return {{"method_used", d.method},
          {"parts", d.parts.size()},
          {"parts_volume_ratio", d.parts_volume_ratio},
          {"max_mesh_to_hulls_mm", 1e3 * d.max_mesh_to_hulls_m},
          {"max_hulls_to_mesh_mm", 1e3 * d.max_hulls_to_mesh_m}};
}

bool SameParts(const sim::ConvexDecomposition& a, const sim::ConvexDecomposition& b) {
  if (a.parts.size() != b.parts.size()) return false;
  for (size_t i = 0; i < a.parts.size(); ++i)
    if (a.parts[i] != b.parts[i]) return false;
  return true;
}

struct Case {
  std::string name;
  sim::TriangleMesh mesh;
};

nlohmann::json DecompositionBench(const BenchContext& ctx, const std::string& cache_dir) {
  std::vector<Case> cases;
  {  // the L of tests/sim/collision_shapes_test.cc (80 mm arms, 20 mm wide and thick): one notch
    const double a = 0.08, w = 0.02;
    cases.push_back({"l_part_2k", sim::MakeExtrusion({{0, 0}, {a, 0}, {a, w}, {w, w}, {w, a}, {0, a}},
                                                     Eigen::Vector2d(w / 2, w / 2), w, 20, 6)});
  }
  cases.push_back({"gear_1k", Gear(1, 4)});
  if (!ctx.quick) cases.push_back({"gear_10k", Gear(5, 10)});
  if (!ctx.quick) cases.push_back({"gear_100k", Gear(16, 32)});
  if (!ctx.quick) cases.push_back({"gear_70k", Gear(12, 29)});           // the target size: default params only
  const std::string duck = "/usr/share/assimp/models/Collada/duck.dae";  // closed and concave (neck, tail)
  if (!ctx.quick && std::filesystem::exists(duck)) {
    sim::MeshLoadOptions lo;
    lo.scale = Eigen::Vector3d::Constant(0.1);  // 16.5 cm long
    try {
      sim::TriangleMesh m = sim::LoadMesh(duck, lo);
      if (sim::ComputeMassProperties(m, 1000.0)) cases.push_back({"assimp_duck", std::move(m)});
    } catch (const std::exception&) {
    }
  }
  nlohmann::json out = nlohmann::json::array();
  // HACD on the raw mesh is skipped when its time, scaled linearly from the largest mesh of the same
  // shape it ran on (it grows faster than that), would exceed 60 s
  std::map<std::string, std::pair<double, double>> hacd_runs;  // shape family -> (triangles, seconds)
  for (const Case& c : cases) {
    const auto mp = sim::ComputeMassProperties(c.mesh, 1000.0);
    if (!mp) continue;
    const double volume = mp->volume_m3;
    if (ctx.diagnostics)
      ctx.diagnostics->Progress("bench", c.name + ": " + std::to_string(c.mesh.triangles.size()) + " triangles");
    nlohmann::json row = {{"shape", c.name},
                          {"triangles", c.mesh.triangles.size()},
                          {"bounds_mm", 1e3 * sim::Bounds(c.mesh).sizes().maxCoeff()}};
    nlohmann::json methods = nlohmann::json::array();
    double baseline_s = -1.0;
    auto run = [&](const std::string& label, const sim::TriangleMesh& mesh, sim::DecompositionParams p,
                   bool measure_on_original) {
      const auto t0 = Clock::now();
      sim::ConvexDecomposition d = sim::DecomposeConvex(mesh, volume, p, cache_dir, ctx.diagnostics);
      const double first = SecondsSince(t0);
      if (measure_on_original) sim::MeasureDecomposition(c.mesh, volume, d);
      nlohmann::json j = {
          {"method", label}, {"params", sim::ParamsKey(p)}, {"first_s", first}, {"measure_s", d.measure_seconds}};
      j.update(Figures(d));
      j["hull_volume_ratio"] = d.hull_volume_ratio;
      const auto t1 = Clock::now();
      const sim::ConvexDecomposition again = sim::DecomposeConvex(mesh, volume, p, cache_dir, ctx.diagnostics);
      j["cached_s"] = SecondsSince(t1);
      j["cached_from_cache"] = again.from_cache;
      j["cached_identical"] = SameParts(d, again);
      methods.push_back(j);
      return first;
    };
    sim::DecompositionParams hull;
    hull.method = "hull";
    run("hull", c.mesh, hull, false);
    if (c.name == "gear_70k") {
      run("default", c.mesh, sim::DecompositionParams{}, false);
      row["methods"] = methods;
      out.push_back(row);
      continue;
    }
    sim::DecompositionParams hacd;
    hacd.method = "hacd";
    auto& [hacd_triangles, hacd_seconds] = hacd_runs[c.name.substr(0, c.name.rfind('_'))];
    const double predicted =
        hacd_triangles > 0 ? hacd_seconds * static_cast<double>(c.mesh.triangles.size()) / hacd_triangles : 0.0;
    if (ctx.quick && c.name != "gear_1k") {
      methods.push_back({{"method", "hacd_raw"}, {"skipped", "--quick (HACD took 16 s on this L)"}});
    } else if (predicted <= 60.0) {
      baseline_s = run("hacd_raw", c.mesh, hacd, false);
      if (static_cast<double>(c.mesh.triangles.size()) > hacd_triangles) {
        hacd_triangles = static_cast<double>(c.mesh.triangles.size());
        hacd_seconds = baseline_s;
      }
    } else {
      methods.push_back(
          {{"method", "hacd_raw"},
           {"skipped", "HACD took " + std::to_string(hacd_seconds) + " s on " +
                           std::to_string(static_cast<long>(hacd_triangles)) + " triangles: over 60 s expected"}});
    }
    const sim::TriangleMesh simple = Simplify(c.mesh, 24);
    {
      nlohmann::json note = {{"simplified_triangles", simple.triangles.size()}};
      const double s = run("hacd_simplified", simple, hacd, true);
      methods.back().update(note);
      methods.back()["figures_against"] = "original mesh";
      (void)s;
    }
    for (int res : ctx.quick ? std::vector<int>{100000} : std::vector<int>{20000, 100000, 400000}) {
      sim::DecompositionParams v;
      v.method = "vhacd";
      v.resolution = res;
      run("vhacd_" + std::to_string(res / 1000) + "k", c.mesh, v, false);
    }
    if (!ctx.quick) {  // more parts than the gear's 24 tooth gaps
      sim::DecompositionParams v;
      v.method = "vhacd";
      v.max_parts = 64;
      run("vhacd_100k_64parts", c.mesh, v, false);
    }
    // determinism: two computations without the cache
    {
      sim::DecompositionParams v;
      v.method = "vhacd";
      const auto a = sim::DecomposeConvex(c.mesh, volume, v);
      const auto b = sim::DecomposeConvex(c.mesh, volume, v);
      row["vhacd_repeat_identical"] = SameParts(a, b);
    }
    if (baseline_s > 0)
      for (auto& m : methods)
        if (m.contains("first_s")) {
          m["first_vs_hacd_raw"] = m["first_s"].get<double>() / baseline_s;
          m["cached_vs_hacd_raw"] = m["cached_s"].get<double>() / baseline_s;
        }
    row["mesh_volume_cm3"] = volume * 1e6;
    row["methods"] = methods;
    out.push_back(row);
  }
  return out;
}

nlohmann::json RunMeshBench(const BenchContext& ctx) {
  namespace fs = std::filesystem;
  const fs::path cache = fs::temp_directory_path() / ("graspsim-bench-decomp-" + std::to_string(::getpid()));
  fs::remove_all(cache);
  nlohmann::json out;
  out["mass_properties"] = MassBench(ctx);
  try {
    out["decomposition"] = DecompositionBench(ctx, cache.string());
  } catch (...) {
    fs::remove_all(cache);
    throw;
  }
  fs::remove_all(cache);
  out["decomposition_note"] =
      "hull/hacd/vhacd via DecomposeConvex; cached_s = second call (same mesh and params, fresh cache); "
      "hacd_simplified: vertex clustering (24 cells on the longest side) then HACD, figures against the original "
      "mesh; ratios against hacd_raw of the same run";
  return out;
}

const bool kMeshRegistered = RegisterBenchStage(
    "mesh", "mass properties of spheres; convex decomposition of concave parts by method", RunMeshBench);

}  // namespace
}  // namespace graspsim::bench
