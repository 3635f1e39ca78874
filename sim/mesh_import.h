#pragma once
/// assimp's import of a mesh file, run in a child process with a budget of CPU time and memory, so
/// that a loader that crashes, aborts, loops or allocates without end on a malformed file becomes an
/// InputError naming the file, and the program (a batch, the Python module) goes on. assimp 5.2's
/// loaders for RAW, OpenGEX, FBX, COB, MD5, ASE, MDL and 3MF crash on some files (SIGSEGV, an
/// ai_assert's abort, heap corruption), and its COLLADA reader loops or asks for 12 GB on a
/// corrupted index list. LoadMesh (sim/mesh.h) imports through it.
#include <Eigen/Core>
#include <string>
#include <vector>

namespace graspsim::sim {

struct MeshImportBudget {
  double cpu_seconds = 0;   ///< CPU time of the import (RLIMIT_CPU); beyond it the import fails
  double memory_bytes = 0;  ///< address space of the importing process; 0: no limit
  /// false: import in this process (no budget; a crash takes the caller). Under AddressSanitizer a
  /// process with several threads imports in itself too (ASan's allocator is not fork-safe).
  bool isolate = true;
};

/// The budget for `file_bytes` bytes: 120 s of CPU time and 4 GiB + 4 x the file of memory, or
/// the environment's GRASPSIM_MESH_IMPORT_SECONDS and GRASPSIM_MESH_IMPORT_GIB (docs/limits.md).
/// No memory limit under AddressSanitizer (its shadow memory is address space).
MeshImportBudget DefaultMeshImportBudget(long long file_bytes);

struct ImportedTriangles {
  std::vector<Eigen::Vector3d> vertices;  ///< scaled to metres, every mesh's vertices as they are
  std::vector<Eigen::Vector3i> triangles;
};

/// Reads `path` with assimp (triangulated, node transforms applied, identical vertices joined,
/// the data structure validated), or `memory` with `memory_hint` as its extension when `memory`
/// is not empty; checks every vertex and normal is finite and within kMaxMeshCoordinateM after
/// `scale`, and every face index. Throws InputError naming `path` on any failure, including a
/// crash ("assimp crashed reading the file (signal 11, SIGSEGV)") and a budget spent.
ImportedTriangles ImportTriangles(const std::string& path, const std::string& memory, const std::string& memory_hint,
                                  const Eigen::Vector3d& scale, const MeshImportBudget& budget);

}  // namespace graspsim::sim
