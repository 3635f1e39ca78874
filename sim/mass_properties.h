#pragma once
/// The solid the simulator gives a mesh: mass, centre of mass and inertia of
/// a closed mesh by the divergence theorem, and for a mesh that is not closed
/// a documented closed surrogate (docs/meshes.md):
///   - "none": the mesh is closed and consistently oriented; it is the solid.
///   - "reoriented": closed, but some triangles faced the wrong way; they are
///     flipped to agree with their neighbours (exact).
///   - "capped": open (an exporter's missing face, a scan's holes); every hole
///     (a connected loop of boundary edges) is closed by a fan of triangles
///     from the loop's centroid. Exact for planar holes (a hemisphere shell, a
///     box missing a face), close for small curved ones.
///   - "hull": nothing above gives a sane solid (non-orientable, shells that
///     overlap beyond their hull, no volume): the convex hull of the vertices.
/// Scan, alignment and planning use the mesh itself; only physics uses this.
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "sim/mesh.h"

namespace graspsim::sim {

struct SolidModel {
  MassProperties mass;           ///< at the given density (kg/m³)
  std::string surrogate;         ///< "none", "reoriented", "capped" or "hull"
  double hull_volume_m3 = 0.0;   ///< the convex hull of the vertices
  size_t boundary_edges = 0;     ///< of the mesh as given
  size_t holes_capped = 0;       ///< boundary loops closed ("capped")
  size_t flipped_triangles = 0;  ///< turned to agree with their neighbours
  size_t shells = 0;             ///< connected pieces
  /// the closed surface the mass properties integrate (the mesh itself,
  /// reoriented, with its caps, or the hull): what the convex decomposition
  /// of a concave part is computed on
  TriangleMesh solid_mesh;
  /// empty for "none"; else one sentence: which surrogate and how its volume
  /// compares with the hull's (the warning the world model reports)
  std::string note;
};

/// The solid of `mesh` at `density_kg_m3`, using a surrogate when it is not
/// closed. Returns nullopt when not even the hull has a volume (a flat or
/// degenerate mesh).
std::optional<SolidModel> SolidFromMesh(const TriangleMesh& mesh, double density_kg_m3);

/// Convex hull of points as a closed, consistently oriented triangle mesh
/// (Bullet's btConvexHullComputer); empty when the points span no volume.
TriangleMesh ConvexHullMesh(const std::vector<Eigen::Vector3d>& points);

/// The mesh with its triangles turned to agree with their neighbours across
/// every edge shared by exactly two triangles. Returns nullopt when that is
/// impossible (a non-orientable surface); `flipped` receives the count.
std::optional<TriangleMesh> OrientConsistently(const TriangleMesh& mesh, size_t* flipped = nullptr);

/// Checks a user-given inertia about the centre of mass: symmetric,
/// positive definite and satisfying the triangle inequality of principal
/// moments (each at most the sum of the other two). Returns an empty string
/// when valid, else what is wrong.
std::string InertiaProblem(const Eigen::Matrix3d& inertia);

}  // namespace graspsim::sim
