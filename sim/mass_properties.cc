#include "sim/mass_properties.h"

#include <LinearMath/btConvexHullComputer.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <unordered_map>

#include "base/format.h"

namespace graspsim::sim {

namespace {

uint64_t EdgeKey(int a, int b) {
  const uint64_t lo = static_cast<uint32_t>(std::min(a, b)), hi = static_cast<uint32_t>(std::max(a, b));
  return (hi << 32) | lo;
}

// undirected edge -> the triangles using it
std::unordered_map<uint64_t, std::vector<int>> EdgeTriangles(const TriangleMesh& mesh) {
  std::unordered_map<uint64_t, std::vector<int>> edges;
  edges.reserve(mesh.triangles.size() * 2);
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    const auto& t = mesh.triangles[i];
    for (int k = 0; k < 3; ++k) edges[EdgeKey(t[k], t[(k + 1) % 3])].push_back(static_cast<int>(i));
  }
  return edges;
}

// does triangle t traverse a->b (true) or b->a (false)?
bool Traverses(const Eigen::Vector3i& t, int a, int b) {
  for (int k = 0; k < 3; ++k)
    if (t[k] == a && t[(k + 1) % 3] == b) return true;
  return false;
}

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(size_t n) : parent(n) {
    for (size_t i = 0; i < n; ++i) parent[i] = static_cast<int>(i);
  }
  int Find(int a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  }
  void Join(int a, int b) {
    a = Find(a);
    b = Find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

double SignedVolume(const TriangleMesh& m, const std::vector<int>& tris) {
  double v = 0.0;
  for (int i : tris) {
    const auto& t = m.triangles[i];
    v += m.vertices[t[0]].dot(m.vertices[t[1]].cross(m.vertices[t[2]])) / 6.0;
  }
  return v;
}

// every hole closed by a fan from its loop's centroid; each shell then turned outward
TriangleMesh CapHoles(const TriangleMesh& mesh, size_t& holes) {
  TriangleMesh out = mesh;
  const auto edges = EdgeTriangles(mesh);
  // directed boundary edges a->b as their one triangle traverses them (sorted: deterministic)
  std::vector<std::pair<int, int>> boundary;
  for (const auto& [key, tris] : edges) {
    if (tris.size() != 1) continue;
    const int a = static_cast<int>(key & 0xffffffffu), b = static_cast<int>(key >> 32);
    if (Traverses(mesh.triangles[tris[0]], a, b))
      boundary.emplace_back(a, b);
    else
      boundary.emplace_back(b, a);
  }
  std::sort(boundary.begin(), boundary.end());
  UnionFind loops(mesh.vertices.size());
  for (const auto& [a, b] : boundary) loops.Join(a, b);
  std::unordered_map<int, int> centre_of;  // loop root -> index of its centroid vertex
  std::unordered_map<int, std::pair<Eigen::Vector3d, int>> sum;
  std::vector<char> counted(mesh.vertices.size(), 0);
  std::vector<int> roots;
  for (const auto& [a, b] : boundary) {
    for (int v : {a, b}) {
      if (counted[v]) continue;
      counted[v] = 1;
      const int r = loops.Find(v);
      auto it = sum.find(r);
      if (it == sum.end()) {
        sum.emplace(r, std::make_pair(mesh.vertices[v], 1));
        roots.push_back(r);
      } else {
        it->second.first += mesh.vertices[v];
        ++it->second.second;
      }
    }
  }
  std::sort(roots.begin(), roots.end());
  for (int r : roots) {
    centre_of[r] = static_cast<int>(out.vertices.size());
    out.vertices.push_back(sum[r].first / sum[r].second);
  }
  for (const auto& [a, b] : boundary) out.triangles.emplace_back(centre_of[loops.Find(a)], b, a);
  holes = roots.size();
  return out;
}

// each connected shell turned so that it encloses a positive volume
void OrientShellsOutward(TriangleMesh& m) {
  UnionFind shells(m.vertices.size());
  for (const auto& t : m.triangles) {
    shells.Join(t[0], t[1]);
    shells.Join(t[0], t[2]);
  }
  std::unordered_map<int, std::vector<int>> tris_of;
  for (size_t i = 0; i < m.triangles.size(); ++i)
    tris_of[shells.Find(m.triangles[i][0])].push_back(static_cast<int>(i));
  for (const auto& [root, tris] : tris_of) {
    if (SignedVolume(m, tris) >= 0) continue;
    for (int i : tris) std::swap(m.triangles[i][1], m.triangles[i][2]);
  }
}

}  // namespace

TriangleMesh ConvexHullMesh(const std::vector<Eigen::Vector3d>& points) {
  TriangleMesh out;
  if (points.size() < 4) return out;
  std::vector<double> coords;
  coords.reserve(points.size() * 3);
  for (const auto& p : points) coords.insert(coords.end(), {p.x(), p.y(), p.z()});
  btConvexHullComputer hull;
  if (hull.compute(coords.data(), 3 * sizeof(double), static_cast<int>(points.size()), 0, 0) < 0) return out;
  // the input points themselves: the computer's vertices carry its fixed-point rounding (~1e-4 of the volume)
  for (int i = 0; i < hull.vertices.size(); ++i) {
    const int k = i < hull.original_vertex_index.size() ? hull.original_vertex_index[i] : -1;
    const btVector3& v = hull.vertices[i];
    out.vertices.push_back(k >= 0 && k < static_cast<int>(points.size()) ? points[k]
                                                                         : Eigen::Vector3d(v.x(), v.y(), v.z()));
  }
  for (int f = 0; f < hull.faces.size(); ++f) {
    // each face is a loop of edges; fan it from its first vertex
    const btConvexHullComputer::Edge* first = &hull.edges[hull.faces[f]];
    std::vector<int> loop;
    const btConvexHullComputer::Edge* e = first;
    do {
      loop.push_back(e->getSourceVertex());
      e = e->getNextEdgeOfFace();
    } while (e != first && loop.size() <= static_cast<size_t>(hull.vertices.size()));
    for (size_t k = 1; k + 1 < loop.size(); ++k) out.triangles.emplace_back(loop[0], loop[k], loop[k + 1]);
  }
  if (!IntegrateMassProperties(out, 1.0)) return {};
  return out;
}

std::optional<TriangleMesh> OrientConsistently(const TriangleMesh& mesh, size_t* flipped) {
  TriangleMesh out = mesh;
  const auto edges = EdgeTriangles(mesh);
  const size_t n = mesh.triangles.size();
  std::vector<char> visited(n, 0);
  size_t flips = 0;
  for (size_t seed = 0; seed < n; ++seed) {
    if (visited[seed]) continue;
    visited[seed] = 1;
    std::deque<int> queue{static_cast<int>(seed)};
    while (!queue.empty()) {
      const int i = queue.front();
      queue.pop_front();
      const Eigen::Vector3i t = out.triangles[i];
      for (int k = 0; k < 3; ++k) {
        const int a = t[k], b = t[(k + 1) % 3];  // i traverses a->b; its neighbour must traverse b->a
        const auto& users = edges.at(EdgeKey(a, b));
        if (users.size() != 2) continue;  // boundary or non-manifold: no constraint
        const int j = users[0] == i ? users[1] : users[0];
        const bool agrees = Traverses(out.triangles[j], b, a);
        if (visited[j]) {
          if (!agrees) return std::nullopt;  // Möbius-like: no consistent orientation
          continue;
        }
        if (!agrees) {
          std::swap(out.triangles[j][1], out.triangles[j][2]);
          ++flips;
        }
        visited[j] = 1;
        queue.push_back(j);
      }
    }
  }
  if (flipped) *flipped = flips;
  return out;
}

std::optional<SolidModel> SolidFromMesh(const TriangleMesh& mesh, double density) {
  SolidModel s;
  const MeshCheck check = CheckMesh(mesh);
  s.boundary_edges = check.boundary_edges;
  s.shells = CountShells(mesh);
  const TriangleMesh hull = ConvexHullMesh(mesh.vertices);
  const auto hull_mp = IntegrateMassProperties(hull, density);
  s.hull_volume_m3 = hull_mp ? hull_mp->volume_m3 : 0.0;
  if (check.closed && check.consistently_oriented && s.shells == 1) {
    if (auto mp = ComputeMassProperties(mesh, density)) {
      s.mass = *mp;
      s.surrogate = "none";
      s.solid_mesh = mesh;
      return s;
    }
  }
  // a solid sane against the hull: positive and not above it (shells that overlap count twice)
  auto sane = [&](const std::optional<MassProperties>& mp) {
    return mp && mp->volume_m3 > 0 && mp->volume_m3 <= s.hull_volume_m3 * (1.0 + 1e-3);
  };
  std::optional<TriangleMesh> oriented = OrientConsistently(mesh, &s.flipped_triangles);
  if (oriented) {
    TriangleMesh solid = check.closed ? *oriented : CapHoles(*oriented, s.holes_capped);
    OrientShellsOutward(solid);
    const auto mp = IntegrateMassProperties(solid, density);
    if (sane(mp)) {
      s.mass = *mp;
      s.solid_mesh = std::move(solid);
      const double ratio = s.hull_volume_m3 > 0 ? mp->volume_m3 / s.hull_volume_m3 : 0.0;
      if (check.closed && check.consistently_oriented) {
        s.surrogate = "none";  // several closed shells, each turned outward
      } else if (check.closed) {
        s.surrogate = "reoriented";
        s.note = "mesh is closed but " + std::to_string(s.flipped_triangles) +
                 " triangles faced the wrong way; they were turned to agree with their neighbours";
      } else {
        s.surrogate = "capped";
        s.note = "mesh is not closed (" + std::to_string(check.boundary_edges) + " boundary edges in " +
                 std::to_string(s.holes_capped) + " holes); mass properties from the mesh with its holes capped (" +
                 base::FormatG(mp->volume_m3 * 1e6, 3) + " cm^3, " + base::FormatG(100.0 * ratio, 3) +
                 "% of its convex hull's volume)";
      }
      return s;
    }
  }
  if (!hull_mp) return std::nullopt;
  s.mass = *hull_mp;
  s.surrogate = "hull";
  s.solid_mesh = hull;
  std::string why = !oriented ? "its triangles cannot be oriented consistently"
                              : "capping its holes gives no sane volume (overlapping or self-intersecting shells)";
  s.note = std::string("mesh is not a closed solid (") + std::to_string(check.boundary_edges) + " boundary edges, " +
           std::to_string(check.nonmanifold_edges) + " non-manifold) and " + why +
           "; mass properties from its convex hull (" + base::FormatG(s.hull_volume_m3 * 1e6, 3) + " cm^3)";
  return s;
}

std::string InertiaProblem(const Eigen::Matrix3d& I) {
  if (!I.allFinite()) return "inertia has non-finite entries";
  const double scale = I.cwiseAbs().maxCoeff();
  if (!(scale > 0)) return "inertia is zero";
  if ((I - I.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale) return "inertia is not symmetric";
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(I);
  const Eigen::Vector3d m = es.eigenvalues();
  if (!(m.minCoeff() > 0))
    return "inertia is not positive definite (principal moments " + base::FormatG(m[0], 3) + ", " +
           base::FormatG(m[1], 3) + ", " + base::FormatG(m[2], 3) + ")";
  const double slack = 1e-6 * m.sum();
  for (int k = 0; k < 3; ++k)
    if (m[k] > m[(k + 1) % 3] + m[(k + 2) % 3] + slack)
      return "inertia violates the triangle inequality (principal moments " + base::FormatG(m[0], 3) + ", " +
             base::FormatG(m[1], 3) + ", " + base::FormatG(m[2], 3) + ": no rigid body has them)";
  return "";
}

}  // namespace graspsim::sim
