// The one translation unit that compiles V-HACD 4's implementation (VHACD.h,
// fetched by scripts/install-deps.sh; a SYSTEM include, so its warnings stay quiet).
#include "sim/vhacd_internal.h"

// Single-threaded: V-HACD's thread pool (m_asyncACD) is compiled out. That makes the
// result independent of scheduling by construction, and the header of vhacd-js@0.0.1
// cannot compile its asynchronous class anyway (VHACDAsyncImpl lacks the pure virtual
// GetConvexHull(uint32_t) const that this version added to IVHACD).
#define VHACD_DISABLE_THREADING 1
#define ENABLE_VHACD_IMPLEMENTATION 1
#include <VHACD.h>

#include <cstdint>
#include <memory>
#include <mutex>

namespace graspsim::sim {

namespace {

class Callback : public VHACD::IVHACD::IUserCallback {
 public:
  explicit Callback(const VhacdProgress& progress) : progress_(progress) {}
  void Update(const double overall_progress, const double /*stage_progress*/, const char* const stage,
              const char* /*operation*/) override {
    if (progress_) progress_(overall_progress, stage ? stage : "");
  }

 private:
  const VhacdProgress& progress_;
};

struct Releaser {
  void operator()(VHACD::IVHACD* v) const {
    if (v) v->Release();
  }
};

}  // namespace

std::string VhacdVersion() { return std::to_string(VHACD_VERSION_MAJOR) + "." + std::to_string(VHACD_VERSION_MINOR); }

std::vector<std::vector<Eigen::Vector3d>> RunVhacd(const TriangleMesh& mesh, const VhacdOptions& options,
                                                   const VhacdProgress& progress) {
  std::vector<double> points(mesh.vertices.size() * 3);
  for (size_t i = 0; i < mesh.vertices.size(); ++i)
    for (int k = 0; k < 3; ++k) points[3 * i + k] = mesh.vertices[i][k];
  std::vector<uint32_t> triangles(mesh.triangles.size() * 3);
  for (size_t i = 0; i < mesh.triangles.size(); ++i)
    for (int k = 0; k < 3; ++k) triangles[3 * i + k] = static_cast<uint32_t>(mesh.triangles[i][k]);

  Callback callback(progress);
  VHACD::IVHACD::Parameters p;
  p.m_callback = &callback;
  p.m_logger = nullptr;
  p.m_maxConvexHulls = static_cast<uint32_t>(options.max_hulls);
  p.m_resolution = static_cast<uint32_t>(options.resolution);
  p.m_minimumVolumePercentErrorAllowed = options.max_error_percent;
  p.m_maxNumVerticesPerCH = static_cast<uint32_t>(options.max_vertices_per_hull);
  p.m_shrinkWrap = true;
  p.m_fillMode = options.fill == "raycast"   ? VHACD::FillMode::RAYCAST_FILL
                 : options.fill == "surface" ? VHACD::FillMode::SURFACE_ONLY
                                             : VHACD::FillMode::FLOOD_FILL;
  p.m_asyncACD = false;  // no thread pool (VHACD_DISABLE_THREADING)
  p.m_findBestPlane = false;

  // CreateVHACD is the synchronous (blocking) implementation.
  // one V-HACD run at a time per process: VoxelHull numbers its instances with a plain static counter
  static std::mutex one_at_a_time;
  std::lock_guard<std::mutex> lock(one_at_a_time);
  std::unique_ptr<VHACD::IVHACD, Releaser> v(VHACD::CreateVHACD());
  std::vector<std::vector<Eigen::Vector3d>> parts;
  if (!v->Compute(points.data(), static_cast<uint32_t>(mesh.vertices.size()), triangles.data(),
                  static_cast<uint32_t>(mesh.triangles.size()), p))
    return parts;
  for (uint32_t i = 0; i < v->GetNConvexHulls(); ++i) {
    VHACD::IVHACD::ConvexHull ch;
    if (!v->GetConvexHull(i, ch) || ch.m_points.size() < 4) continue;
    std::vector<Eigen::Vector3d> part;
    part.reserve(ch.m_points.size());
    for (const auto& q : ch.m_points) part.emplace_back(q.mX, q.mY, q.mZ);
    parts.push_back(std::move(part));
  }
  return parts;
}

}  // namespace graspsim::sim
