#pragma once
/// Triangle meshes: loading through assimp (STL/OBJ/PLY/DAE/OFF/...),
/// validation, mass properties and simple generators. Units: metres after
/// the scale is applied; the mesh frame is the object frame O.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "base/cloud.h"

namespace graspsim {
class Diagnostics;
}  // namespace graspsim

namespace graspsim::sim {

struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;   ///< p_O, metres
  std::vector<Eigen::Vector3i> triangles;  ///< indices into vertices, counter-clockwise seen from outside
};

struct MeshLoadOptions {
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();  ///< mesh units -> metres, per axis
  /// Drop zero-area triangles (with a warning) instead of rejecting the file.
  bool allow_degenerate = false;
  /// Receives the warnings (dropped triangles); none: they are not reported.
  Diagnostics* diagnostics = nullptr;
};

/// Loads every triangle of every mesh in the file, with node transforms
/// applied, and welds vertices at identical positions. Throws InputError
/// naming the file when it is missing, empty, unreadable by assimp, has no
/// triangles, has non-finite coordinates or normals, or (unless allowed) has
/// zero-area triangles.
TriangleMesh LoadMesh(const std::string& path, const MeshLoadOptions& options = {});

/// LoadMesh calls so far in this process (thread-safe; see GetCompileCounters).
long MeshLoadCount();

/// Topology and geometry checks.
struct MeshCheck {
  size_t degenerate_triangles = 0;  ///< zero-area (relative to the mesh size)
  size_t boundary_edges = 0;        ///< edges used by one triangle
  size_t nonmanifold_edges = 0;     ///< edges used by more than two triangles
  size_t misoriented_edges = 0;     ///< manifold edges traversed the same way by both triangles
  bool closed = false;              ///< every edge used by exactly two triangles
  bool consistently_oriented = false;
};
MeshCheck CheckMesh(const TriangleMesh& mesh);

/// Indices of zero-area triangles (area below 1e-12 of the bounding box's
/// squared diagonal).
std::vector<size_t> DegenerateTriangles(const TriangleMesh& mesh);

struct MassProperties {
  double volume_m3 = 0.0;
  double mass_kg = 0.0;
  Eigen::Vector3d com_O = Eigen::Vector3d::Zero();        ///< centre of mass in frame O, m
  Eigen::Matrix3d inertia_com = Eigen::Matrix3d::Zero();  ///< kg·m², about the COM, axes of O
  bool inward_oriented = false;                           ///< the triangles faced inward (the sign was corrected)
};

/// Mass properties of a closed, consistently oriented mesh of uniform
/// density (kg/m³) by the divergence theorem (Eberly's polyhedral integrals).
/// Returns nullopt when the mesh is not closed or not consistently oriented:
/// a volume would then be meaningless.
std::optional<MassProperties> ComputeMassProperties(const TriangleMesh& mesh, double density_kg_m3);

double SurfaceArea(const TriangleMesh& mesh);
Eigen::AlignedBox3d Bounds(const TriangleMesh& mesh);

/// Closed, outward-oriented generators centred at the origin.
TriangleMesh MakeBox(const Eigen::Vector3d& size_m);
TriangleMesh MakeIcosphere(double radius_m, int subdivisions);
TriangleMesh MakeCylinder(double radius_m, double length_m, int segments);  ///< axis along z

/// Apply X_BA to every vertex (mesh in A -> mesh in B).
TriangleMesh TransformMesh(const TriangleMesh& mesh_A, const Eigen::Isometry3d& X_BA);
/// Concatenate meshes (indices shifted).
void AppendMesh(TriangleMesh& into, const TriangleMesh& more);

/// Area-weighted random samples of the surface with the triangles' normals
/// (outward for an outward-oriented mesh), in the mesh frame. Deterministic
/// for a given seed.
PointCloud SampleSurface(const TriangleMesh& mesh, size_t count, unsigned long long seed);

/// Binary STL, written atomically.
void SaveMeshStl(const std::string& path, const TriangleMesh& mesh);

}  // namespace graspsim::sim
