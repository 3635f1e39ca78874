#pragma once
/// INTERNAL to graspsim_sim: V-HACD 4 behind a plain interface. VHACD.h itself
/// is included by vhacd_internal.cc only (it carries the implementation).
#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "sim/mesh.h"

namespace graspsim::sim {

struct VhacdOptions {
  int max_hulls = 32;
  int resolution = 100000;
  double max_error_percent = 1.0;
  int max_vertices_per_hull = 64;
  std::string fill = "flood";  ///< "flood", "raycast" or "surface"
};

/// Progress of the work: overall percent, stage name.
using VhacdProgress = std::function<void(double percent, const char* stage)>;

/// The convex hulls' vertices (mesh frame) for a triangle mesh; empty when
/// V-HACD produced none.
std::vector<std::vector<Eigen::Vector3d>> RunVhacd(const TriangleMesh& mesh, const VhacdOptions& options,
                                                   const VhacdProgress& progress);

/// "4.1": the header's VHACD_VERSION_MAJOR.MINOR (part of the cache key).
std::string VhacdVersion();

}  // namespace graspsim::sim
