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

namespace graspsim::base {
class Diagnostics;  // base/diagnostics.h
}  // namespace graspsim::base

namespace graspsim::sim {

struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;   ///< p_O, metres
  std::vector<Eigen::Vector3i> triangles;  ///< indices into vertices, counter-clockwise seen from outside
};

/// Vertices closer than this fraction of the mesh's bounding-box diagonal are
/// welded into one (1e-5: 1 µm on a 10 cm part). Exporters write each face's
/// corners separately, often in float32 and from different computations, so
/// the copies of a vertex differ by rounding; welding them restores the
/// topology that closed-ness and mass properties depend on.
constexpr double kWeldToleranceRelative = 1e-5;

/// Largest |coordinate| of a mesh vertex, metres after the scale: 1 km. A station module is tens of metres; a
/// coordinate beyond this is a corrupt value or a wrong unit (a mesh in micrometres), and one such vertex would
/// make every other triangle look degenerate against the size of the bounding box. LoadMesh refuses it, naming
/// the vertex ("vertex 3 at 1e+37 m is beyond the 1000 m a mesh coordinate may be").
constexpr double kMaxMeshCoordinateM = 1000.0;

/// What loading did to the file's geometry (MeshLoadOptions::report).
struct MeshLoadReport {
  size_t file_vertices = 0;       ///< vertices as assimp delivered them (exact duplicates joined)
  size_t welded_vertices = 0;     ///< of those, merged into a nearby vertex by the tolerance
  double weld_tolerance_m = 0.0;  ///< the tolerance used, metres (after the scale)
  size_t file_triangles = 0;      ///< triangles in the file
  size_t dropped_triangles = 0;   ///< zero-area triangles (after welding) dropped
  /// what MeshLoadOptions::origin added to every vertex (m): zero for MeshOrigin::kFile
  Eigen::Vector3d shift_m = Eigen::Vector3d::Zero();
};

struct MeshImportBudget;

/// Where the loaded mesh's origin O is (scene key `origin`, `--origin` of inspect and prepare):
/// kFile keeps the file's; kBounds moves it to the centre of the mesh's bounding box and
/// kCentroid to the centre of its volume (of its surface when it is open). The file's origin is
/// a pose fact, not a unit problem: with kFile poses refer to it, wherever it lies.
enum class MeshOrigin { kFile, kBounds, kCentroid };
/// "file", "bbox", "centroid"
const char* MeshOriginName(MeshOrigin origin);
/// Throws InputError naming `where` for anything else.
MeshOrigin ParseMeshOrigin(const std::string& text, const std::string& where);

/// A part whose file origin lies farther than this from its bounding-box centre, as a fraction of
/// the box's half diagonal, gets a warning (check_scale) saying so and how to move it.
constexpr double kFarOriginRelative = 2.0;

struct MeshLoadOptions {
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();  ///< mesh units -> metres, per axis
  /// Weld tolerance as a fraction of the bounding-box diagonal.
  double weld_tolerance_relative = kWeldToleranceRelative;
  /// Receives the one warning for dropped zero-area triangles; none: not reported.
  base::Diagnostics* diagnostics = nullptr;
  /// Filled with what loading did, when given.
  MeshLoadReport* report = nullptr;
  /// Warn (to `diagnostics`) when the size suggests the units are not metres
  /// (ScaleAdvice): set for parts, not for obstacles such as walls.
  bool check_scale = false;
  /// Where O is (after the scale): the file's origin, or the mesh moved to put its bounding-box
  /// centre or its centroid there. MeshLoadReport::shift_m says by how much.
  MeshOrigin origin = MeshOrigin::kFile;
  /// The CPU time and memory assimp may use, in a child process (sim/mesh_import.h); none:
  /// DefaultMeshImportBudget of the file's size.
  const MeshImportBudget* import_budget = nullptr;
};

/// Loads every triangle of every mesh in the file, with node transforms
/// applied; welds vertices within the tolerance; drops triangles of zero
/// area (one warning naming the file and the count: the same for every
/// command); with check_scale, warns when the size looks like millimetres or inches. Throws InputError naming the file
/// when it is missing, a directory ("is a directory"), empty, unreadable by assimp, has non-finite coordinates or
/// normals, a coordinate beyond kMaxMeshCoordinateM after the scale, a scale that is not positive and finite, or no
/// triangle of non-zero area. assimp reads the file in a child process with a budget
/// (sim/mesh_import.h): a loader's crash, endless loop or runaway allocation is an InputError too.
TriangleMesh LoadMesh(const std::string& path, const MeshLoadOptions& options = {});

/// What can be known of a mesh file without reading it (a batch's check of every input before its
/// first item): InputError naming the file when it is missing, not a regular readable file, empty,
/// larger than base::kMaxMeshInputBytes, or of an extension no assimp loader reads.
void CheckMeshFile(const std::string& path);

/// Welds vertices within `tolerance_m` (first come is kept; deterministic),
/// and remaps the triangles. Returns the number of vertices merged.
size_t WeldVertices(TriangleMesh& mesh, double tolerance_m);

/// Drops vertices no triangle uses (points and lines in the file), keeping
/// the order of the others.
void RemoveUnusedVertices(TriangleMesh& mesh);

/// Removes zero-area triangles (DegenerateTriangles); returns how many.
size_t DropDegenerateTriangles(TriangleMesh& mesh);

/// Number of connected pieces (triangles sharing vertices).
size_t CountShells(const TriangleMesh& mesh);

/// A warning when the size suggests the mesh is not in metres: a part is between
/// about 1 mm and 2 m across. Empty when the size is plausible; else a sentence
/// naming the size and each unit that would give a plausible size, millimetres
/// first (the unit of most CAD files): 0.001, then 0.01 (centimetres), 0.0254 (inches).
std::string ScaleAdvice(const Eigen::AlignedBox3d& bounds_m);

/// A warning when the origin lies far from the part (farther from the bounding-box centre
/// than kFarOriginRelative half diagonals): what it is and how to move it. Empty otherwise.
std::string FarOriginNote(const Eigen::AlignedBox3d& bounds_m);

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

/// The same integrals without the topology check: the caller vouches that the
/// triangles bound a solid (every directed edge cancelled by its reverse).
/// A negative total volume is turned positive (inward_oriented); nullopt when
/// the volume is not positive.
std::optional<MassProperties> IntegrateMassProperties(const TriangleMesh& mesh, double density_kg_m3);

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
base::PointCloud SampleSurface(const TriangleMesh& mesh, size_t count, unsigned long long seed);

/// A lighter copy of `mesh` for display (not for physics): at most max_triangles triangles, by
/// vertex clustering. Vertices are snapped to the cells of a cubic grid over the bounds and each cell
/// becomes one vertex (the mean of its vertices); triangles whose corners fall into fewer than three
/// cells, and repeats, are dropped. The cell is the smallest (to 1 %, by bisection) that keeps the
/// count within max_triangles, so every vertex moves by at most a cell's diagonal. The mesh itself
/// when it has no more than max_triangles. Deterministic.
TriangleMesh DecimateForDisplay(const TriangleMesh& mesh, size_t max_triangles);

/// Binary STL, written atomically.
void SaveMeshStl(const std::string& path, const TriangleMesh& mesh);

}  // namespace graspsim::sim
