// bench prepare: what turning a real file into a body costs before any decomposition (bench mesh
// has that): tolerant welding of float32 copies against the exact-position weld (the baseline: it
// was the only weld), and the closed surrogate of an open shell (capping its holes) against the
// closed part's integrals, at about 1k, 10k and 100k triangles, with the quality figures (vertices
// left, boundary edges, volume error). Ratios against the baseline of the same run.
#include <chrono>
#include <cmath>

#include "base/clock.h"
#include "bench/bench.h"
#include "sim/mass_properties.h"
#include "sim/mesh.h"

namespace graspsim::bench {
namespace {

using base::Clock;
using base::SecondsSince;

// UV sphere as an exporter writes it: every triangle its own three corners, in float32, the seam
// column repeated at 2*pi; `hemisphere` leaves the equator open, unless `disk` closes it
sim::TriangleMesh SoupSphere(int rings, int segments, bool hemisphere, bool disk = false) {
  auto vertex = [&](int i, int j) {
    const double theta = M_PI * i / rings, phi = 2.0 * M_PI * j / segments;
    const Eigen::Vector3d p(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta));
    return Eigen::Vector3d((0.05 * p).cast<float>().cast<double>());
  };
  sim::TriangleMesh m;
  auto tri = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
    const int k = static_cast<int>(m.vertices.size());
    m.vertices.insert(m.vertices.end(), {a, b, c});
    m.triangles.emplace_back(k, k + 1, k + 2);
  };
  const int last = hemisphere ? rings / 2 : rings;
  for (int i = 0; i < last; ++i)
    for (int j = 0; j < segments; ++j) {
      if (i != 0) tri(vertex(i, j), vertex(i + 1, j), vertex(i, j + 1));
      if (i + 1 != rings) tri(vertex(i + 1, j), vertex(i + 1, j + 1), vertex(i, j + 1));
    }
  if (hemisphere && disk)
    for (int j = 0; j < segments; ++j) tri(Eigen::Vector3d::Zero(), vertex(last, j + 1), vertex(last, j));
  return m;
}

nlohmann::json RunPrepareBench(const BenchContext& ctx) {
  nlohmann::json weld = nlohmann::json::array(), surrogate = nlohmann::json::array();
  const std::vector<int> sizes = ctx.quick ? std::vector<int>{16, 48} : std::vector<int>{16, 48, 160};
  for (int n : sizes) {
    const int rings = n, segments = 2 * n;
    // welding: exact positions (baseline) against the tolerance of LoadMesh
    const sim::TriangleMesh soup = SoupSphere(rings, segments, false);
    if (ctx.diagnostics)
      ctx.diagnostics->Progress("bench prepare", std::to_string(soup.triangles.size()) + " triangles");
    sim::TriangleMesh exact = soup, tolerant = soup;
    auto t0 = Clock::now();
    sim::WeldVertices(exact, 0.0);
    const double exact_s = SecondsSince(t0);
    t0 = Clock::now();
    sim::WeldVertices(tolerant, sim::kWeldToleranceRelative * sim::Bounds(soup).diagonal().norm());
    const double tolerant_s = SecondsSince(t0);
    weld.push_back({{"triangles", soup.triangles.size()},
                    {"exact_s", exact_s},
                    {"tolerant_s", tolerant_s},
                    {"tolerant_over_exact", tolerant_s / std::max(exact_s, 1e-9)},
                    {"exact_vertices", exact.vertices.size()},
                    {"exact_boundary_edges", sim::CheckMesh(exact).boundary_edges},
                    {"tolerant_vertices", tolerant.vertices.size()},
                    {"tolerant_boundary_edges", sim::CheckMesh(tolerant).boundary_edges},
                    {"tolerant_closed", sim::CheckMesh(tolerant).closed}});
    // surrogate: the open hemisphere capped, against the closed hemisphere integrated directly
    sim::TriangleMesh open = SoupSphere(rings, segments, true);
    sim::WeldVertices(open, sim::kWeldToleranceRelative * sim::Bounds(open).diagonal().norm());
    sim::TriangleMesh closed = SoupSphere(rings, segments, true, true);  // the closed part, by construction
    sim::WeldVertices(closed, sim::kWeldToleranceRelative * sim::Bounds(closed).diagonal().norm());
    t0 = Clock::now();
    const auto direct = sim::ComputeMassProperties(closed, 1000.0);
    const double direct_s = SecondsSince(t0);
    t0 = Clock::now();
    const auto solid = sim::SolidFromMesh(open, 1000.0);
    const double solid_s = SecondsSince(t0);
    const double v_ref = direct ? direct->volume_m3 : 0.0;
    surrogate.push_back(
        {{"triangles", open.triangles.size()},
         {"integrals_s", direct_s},
         {"surrogate_s", solid_s},
         {"surrogate_over_integrals", solid_s / std::max(direct_s, 1e-9)},
         {"surrogate", solid ? solid->surrogate : "none"},
         {"volume_rel_error", solid && v_ref > 0 ? std::abs(solid->mass.volume_m3 - v_ref) / v_ref : -1.0},
         {"com_error_mm", solid && direct ? 1e3 * (solid->mass.com_O - direct->com_O).norm() : -1.0}});
  }
  return {{"weld", weld},
          {"surrogate", surrogate},
          {"note",
           "weld: a float32 triangle soup of a UV sphere (seam repeated), exact-position weld (the old LoadMesh) "
           "against the 1e-5-of-diagonal tolerance; surrogate: an open hemisphere shell, SolidFromMesh (orient, "
           "cap the hole, integrate) against the integrals of the closed hemisphere (the same shell with its "
           "equator disk, built closed)"}};
}

const bool kPrepareRegistered = RegisterBenchStage(
    "prepare", "welding float32 copies and the closed surrogate of an open shell at 1k, 10k, 100k triangles",
    RunPrepareBench);

}  // namespace
}  // namespace graspsim::bench
