#include "sim/collision_shapes.h"

#include <BulletCollision/CollisionShapes/btConvexPolyhedron.h>

#include "sim/bullet_internal.h"

#ifdef GRASPSIM_HAVE_HACD
#include <HACD/hacdHACD.h>
#endif

#include <atomic>

namespace graspsim::sim {

namespace {
std::atomic<long> g_decompositions{0};
}  // namespace

long DecomposeConvexCount() { return g_decompositions.load(); }

double ConvexHullVolume(const std::vector<Eigen::Vector3d>& points) {
  if (points.size() < 4) return 0.0;
  auto hull = MakeHullShape(points, 0.0);
  const btConvexPolyhedron* poly = hull->getConvexPolyhedron();
  if (!poly) return 0.0;
  // signed tetrahedra from the first vertex of each (convex, planar) face
  double v = 0.0;
  for (int f = 0; f < poly->m_faces.size(); ++f) {
    const auto& idx = poly->m_faces[f].m_indices;
    if (idx.size() < 3) continue;
    const btVector3& a = poly->m_vertices[idx[0]];
    for (int k = 1; k + 1 < idx.size(); ++k) {
      v += a.dot(poly->m_vertices[idx[k]].cross(poly->m_vertices[idx[k + 1]])) / 6.0;
    }
  }
  return std::abs(v);
}

ConvexDecomposition DecomposeConvex(const TriangleMesh& mesh, double mesh_volume_m3,
                                    const DecompositionParams& params) {
  ++g_decompositions;
  ConvexDecomposition out;
  out.hull_volume_ratio = mesh_volume_m3 > 0 ? ConvexHullVolume(mesh.vertices) / mesh_volume_m3 : 1.0;
  out.convex = out.hull_volume_ratio < params.convex_ratio;
  if (out.convex) {
    out.parts.push_back(mesh.vertices);
    out.method = "hull";
    return out;
  }
#ifdef GRASPSIM_HAVE_HACD
  // HACD works on copies; results are deterministic for a given mesh
  std::vector<HACD::Vec3<HACD::Real>> pts(mesh.vertices.size());
  for (size_t i = 0; i < pts.size(); ++i)
    pts[i] = HACD::Vec3<HACD::Real>(mesh.vertices[i].x(), mesh.vertices[i].y(), mesh.vertices[i].z());
  std::vector<HACD::Vec3<long>> tris(mesh.triangles.size());
  for (size_t i = 0; i < tris.size(); ++i)
    tris[i] = HACD::Vec3<long>(mesh.triangles[i].x(), mesh.triangles[i].y(), mesh.triangles[i].z());
  HACD::HACD h;
  h.SetPoints(pts.data());
  h.SetNPoints(pts.size());
  h.SetTriangles(tris.data());
  h.SetNTriangles(tris.size());
  h.SetCompacityWeight(0.1);
  h.SetVolumeWeight(0.0);
  h.SetNClusters(static_cast<size_t>(params.min_clusters));
  h.SetNVerticesPerCH(static_cast<size_t>(params.max_vertices_per_part));
  h.SetConcavity(params.concavity);
  h.SetAddExtraDistPoints(true);  // sample the surface: with coarse meshes every vertex lies on the hull
  h.SetAddNeighboursDistPoints(false);
  h.SetAddFacesPoints(true);
  if (h.Compute()) {
    for (size_t c = 0; c < h.GetNClusters(); ++c) {
      const size_t np = h.GetNPointsCH(c), nt = h.GetNTrianglesCH(c);
      std::vector<HACD::Vec3<HACD::Real>> cp(np);
      std::vector<HACD::Vec3<long>> ct(nt);
      if (!h.GetCH(c, cp.data(), ct.data()) || np < 4) continue;
      std::vector<Eigen::Vector3d> part;
      for (const auto& p : cp) part.emplace_back(p.X(), p.Y(), p.Z());
      out.parts.push_back(std::move(part));
    }
  }
  if (!out.parts.empty()) {
    out.method = "hacd";
    return out;
  }
#endif
  out.parts.push_back(mesh.vertices);
  out.method = "hull (no HACD)";
  return out;
}

}  // namespace graspsim::sim
