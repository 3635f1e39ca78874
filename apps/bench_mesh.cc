// bench mesh: mass properties of a tessellated sphere against the analytic values.
#include <chrono>
#include <cmath>

#include "apps/bench.h"
#include "sim/mesh.h"

namespace graspsim::app {
namespace {

nlohmann::json RunMeshBench(const BenchContext& ctx) {
  nlohmann::json out = nlohmann::json::array();
  for (int sub : ctx.quick ? std::vector<int>{3, 5} : std::vector<int>{3, 5, 7}) {
    const sim::TriangleMesh m = sim::MakeIcosphere(0.1, sub);
    const auto t0 = std::chrono::steady_clock::now();
    const auto mp = sim::ComputeMassProperties(m, 1000.0);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double v_exact = 4.0 / 3.0 * M_PI * 1e-3;
    out.push_back({{"triangles", m.triangles.size()},
                   {"seconds", s},
                   {"volume_rel_error", mp ? std::abs(mp->volume_m3 - v_exact) / v_exact : -1.0}});
  }
  return out;
}

const bool kRegistered = RegisterBenchStage("mesh", "mass properties of tessellated spheres", RunMeshBench);

}  // namespace
}  // namespace graspsim::app
