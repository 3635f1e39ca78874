#pragma once
/// Collision geometry of object meshes: a convex hull for convex shapes, a
/// convex decomposition for concave ones (V-HACD 4 by default, Bullet's HACD
/// extra on request), with quality figures and a content cache
/// (sim/decomposition_cache.h). Points in the mesh's frame, metres.
/// docs/decomposition.md has the method, parameters, figures and cache.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "sim/mesh.h"

namespace graspsim::base {
class Diagnostics;  // base/diagnostics.h
}  // namespace graspsim::base

namespace graspsim::sim {

/// Work budgets of a decomposition (docs/limits.md). V-HACD's memory grows with its voxels (about
/// 80 bytes each: 5.2 GB were measured at 6.4e7), so its resolution stops at 1.6e7 (about 1.3 GB);
/// HACD is refused on meshes of more triangles than this (14.6 s at 10k, 541 s at 69k).
inline constexpr int kMaxVhacdResolution = 16000000;
inline constexpr int kMaxHacdTriangles = 20000;

/// Scene key `objects[].decomposition` / `obstacles[].decomposition`.
struct DecompositionParams {
  std::string method = "auto";     ///< "auto" (hull when convex, else vhacd), "vhacd", "hacd", "hull"
  double convex_ratio = 1.02;      ///< hull volume / mesh volume below this: treated as convex
  int max_parts = 32;              ///< vhacd: m_maxConvexHulls; hacd: not used
  int resolution = 100000;         ///< vhacd voxels (default chosen by measurement, docs/decomposition.md)
  double max_error_percent = 1.0;  ///< vhacd m_minimumVolumePercentErrorAllowed
  int max_vertices_per_part = 64;  ///< vhacd and hacd: vertices per convex part
  int min_clusters = 2;            ///< hacd: fewest parts
  double concavity = 100.0;        ///< hacd: largest allowed concavity (HACD's normalised units)
  std::string fill = "flood";      ///< vhacd interior fill: "flood" (closed meshes), "raycast" (small holes),
                                   ///< "surface" (hollow shell)
};

/// Canonical text of every field (doubles with 17 significant digits), used in
/// the cache key: equal params give equal text.
std::string ParamsKey(const DecompositionParams& params);

/// Throws InputError(source, "decomposition.<field> ...") for an unknown method
/// or fill, or a value out of range: convex_ratio in [1, 100], max_parts in
/// [1, 1024], resolution in [10000, kMaxVhacdResolution], max_error_percent in
/// (0, 100], max_vertices_per_part in [4, 4096], min_clusters in [1, 1024],
/// concavity > 0 (all finite).
void CheckDecompositionParams(const DecompositionParams& params, const std::string& source);

struct ConvexDecomposition {
  std::vector<std::vector<Eigen::Vector3d>> parts;  ///< convex parts (point sets)
  double hull_volume_ratio = 1.0;                   ///< volume of the mesh's single convex hull / mesh volume
  double parts_volume_ratio = 1.0;                  ///< total volume of the parts' hulls / mesh volume
  /// Largest distance (m) from a sample of the mesh surface (its vertices and
  /// area samples) to the union of the parts' hulls, 0 inside a hull: how much
  /// of the mesh the parts miss.
  double max_mesh_to_hulls_m = 0.0;
  /// Largest distance (m) from a sample of the hulls' outer surface (outside
  /// the mesh, not inside another hull) to the mesh surface: how far a hull
  /// bridges a gap or bulges out, i.e. where a finger would touch air.
  double max_hulls_to_mesh_m = 0.0;
  bool convex = true;  ///< hull_volume_ratio < params.convex_ratio
  /// "hull", "vhacd", "hacd", or "hull (no parts from vhacd)" / "hull (no parts from hacd)"
  std::string method;
  bool from_cache = false;       ///< read from the cache instead of computed
  double seconds = 0.0;          ///< wall time of this DecomposeConvex call (cache look-up included)
  double measure_seconds = 0.0;  ///< of which the quality figures took (0 from the cache)
};

/// Volume (m³) of the convex hull of the points.
double ConvexHullVolume(const std::vector<Eigen::Vector3d>& points);

/// The mesh's collision parts by params.method (see DecompositionParams) with
/// the quality figures. `mesh_volume_m3` is the (closed or surrogate) volume
/// the ratios refer to (<= 0: unknown, the ratios are 1 and `auto` takes the
/// hull). With a `cache_dir` (sim/decomposition_cache.h,
/// DefaultCacheDir()), an entry keyed by the mesh bytes, the volume and
/// ParamsKey is read when valid and written after a computation; "" = no
/// cache. A cache that cannot be used gives one warning and the result is
/// computed. Progress ("decompose") and warnings go to `diagnostics`.
/// Deterministic: the same mesh and params give bit-identical parts.
/// Throws InputError for invalid params (CheckDecompositionParams, source "decomposition").
ConvexDecomposition DecomposeConvex(const TriangleMesh& mesh, double mesh_volume_m3,
                                    const DecompositionParams& params = {}, const std::string& cache_dir = "",
                                    base::Diagnostics* diagnostics = nullptr);

/// DecomposeConvex calls so far in this process (thread-safe; see GetCompileCounters).
long DecomposeConvexCount();
/// DecomposeConvex calls answered from the cache.
long DecompositionCacheHits();
/// DecomposeConvex calls that computed the parts (hull, vhacd or hacd).
long DecompositionsComputed();

/// The quality figures of given parts for a mesh (fills parts_volume_ratio,
/// max_mesh_to_hulls_m and max_hulls_to_mesh_m of `into`; DecomposeConvex
/// calls it). Deterministic (fixed sample seeds).
void MeasureDecomposition(const TriangleMesh& mesh, double mesh_volume_m3, ConvexDecomposition& into);

/// Signed distance (m) from p to the union of the parts' convex hulls:
/// positive outside (exact Euclidean distance to the nearest hull), negative
/// inside (minus the depth below the nearest face of the deepest hull).
double SignedDistanceToParts(const std::vector<std::vector<Eigen::Vector3d>>& parts, const Eigen::Vector3d& p);

/// A closed, outward-oriented prism: the polygon `outline_xy` (counter-clockwise,
/// star-shaped about `kernel_xy`, metres) extruded along z over [-h/2, h/2];
/// each outline edge split into `segments_per_edge`, the side into `rows`, the
/// caps fanned from the kernel point. For concave test and benchmark parts
/// (an L, a gear) of a chosen triangle count: 2·E·s·(rows + 1) triangles.
TriangleMesh MakeExtrusion(const std::vector<Eigen::Vector2d>& outline_xy, const Eigen::Vector2d& kernel_xy,
                           double height_m, int segments_per_edge, int rows);

}  // namespace graspsim::sim
