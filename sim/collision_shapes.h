#pragma once
/// Collision geometry of object meshes: a convex hull for convex shapes, a
/// convex decomposition (Bullet's HACD extra) for concave ones. Points in the
/// mesh's frame, metres.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "sim/mesh.h"

namespace graspsim::sim {

struct DecompositionParams {
  double convex_ratio = 1.02;  ///< hull volume / mesh volume below this: the mesh is treated as convex
  int min_clusters = 2;        ///< HACD: fewest parts
  double concavity = 100.0;    ///< HACD: largest allowed concavity (HACD's normalised units)
  int max_vertices_per_part = 64;
};

struct ConvexDecomposition {
  std::vector<std::vector<Eigen::Vector3d>> parts;  ///< convex parts (point sets)
  double hull_volume_ratio = 1.0;                   ///< hull volume / mesh volume
  bool convex = true;
  std::string method;  ///< "hull", "hacd", or "hull (no HACD)"
};

/// Volume (m³) of the convex hull of the points.
double ConvexHullVolume(const std::vector<Eigen::Vector3d>& points);

/// One hull when the mesh is convex (within params.convex_ratio), else the HACD parts.
ConvexDecomposition DecomposeConvex(const TriangleMesh& mesh, double mesh_volume_m3,
                                    const DecompositionParams& params = {});

/// DecomposeConvex calls so far in this process (thread-safe; see GetCompileCounters).
long DecomposeConvexCount();

}  // namespace graspsim::sim
