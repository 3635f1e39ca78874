#include "sim/collision_shapes.h"

#include <BulletCollision/CollisionShapes/btConvexPolyhedron.h>
#include <LinearMath/btConvexHullComputer.h>

#include <Eigen/Geometry>

#include "base/clock.h"
#include "base/diagnostics.h"
#include "base/error.h"
#include "base/format.h"
#include "base/io.h"
#include "sim/bullet_internal.h"
#include "sim/decomposition_cache.h"
#include "sim/vhacd_internal.h"

#ifdef GRASPSIM_HAVE_HACD
#include <HACD/hacdHACD.h>
#endif

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <mutex>
#include <random>

namespace graspsim::sim {

namespace {

std::atomic<long> g_decompositions{0};
std::atomic<long> g_cache_hits{0};
std::atomic<long> g_computed{0};

using base::Clock;
using base::SecondsSince;

// Progress lines "decompose: ..." at most every 0.5 s (the first one at once).
class ProgressThrottle {
 public:
  explicit ProgressThrottle(base::Diagnostics* d) : d_(d) {}
  void Report(const std::string& message, bool force = false) {
    if (!d_) return;
    std::lock_guard<std::mutex> lock(mutex_);
    const auto now = Clock::now();
    if (!force && reported_ && now - last_ < std::chrono::milliseconds(500)) return;
    reported_ = true;
    last_ = now;
    d_->Progress("decompose", message);
  }

 private:
  base::Diagnostics* d_;
  std::mutex mutex_;
  Clock::time_point last_;
  bool reported_ = false;
};

// ---------------------------------------------------------------------------------------------
// Convex hulls as planes and faces (Bullet's btConvexHullComputer), for distances.

struct Hull {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::vector<int>> faces;   // counter-clockwise seen from outside
  std::vector<Eigen::Vector3d> normals;  // outward unit normals
  std::vector<double> offsets;           // n·x = offset on the face plane
  Eigen::AlignedBox3d box;
  double volume = 0.0;
  bool valid = false;

  // max over planes of the signed plane distance (<= 0 inside)
  double PlaneDistance(const Eigen::Vector3d& p) const {
    double d = -std::numeric_limits<double>::infinity();
    for (size_t f = 0; f < normals.size(); ++f) d = std::max(d, normals[f].dot(p) - offsets[f]);
    return d;
  }

  // exact Euclidean distance from an outside point (0 inside)
  double OutsideDistance(const Eigen::Vector3d& p) const {
    double best = std::numeric_limits<double>::infinity();
    bool any = false;
    for (size_t f = 0; f < faces.size(); ++f) {
      const double s = normals[f].dot(p) - offsets[f];
      if (s <= 0) continue;
      any = true;
      const auto& loop = faces[f];
      const Eigen::Vector3d& n = normals[f];
      bool inside = true;
      for (size_t i = 0; i < loop.size() && inside; ++i) {
        const Eigen::Vector3d& a = vertices[loop[i]];
        const Eigen::Vector3d& b = vertices[loop[(i + 1) % loop.size()]];
        if (n.dot((b - a).cross(p - a)) < 0) inside = false;
      }
      if (inside) {
        best = std::min(best, s);
        continue;
      }
      for (size_t i = 0; i < loop.size(); ++i) {
        const Eigen::Vector3d& a = vertices[loop[i]];
        const Eigen::Vector3d& b = vertices[loop[(i + 1) % loop.size()]];
        const Eigen::Vector3d ab = b - a;
        const double l2 = ab.squaredNorm();
        const double t = l2 > 0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
        best = std::min(best, (a + t * ab - p).norm());
      }
    }
    return any ? best : 0.0;
  }
};

Hull MakeHull(const std::vector<Eigen::Vector3d>& points) {
  Hull h;
  if (points.size() < 4) return h;
  btConvexHullComputer c;
  std::vector<double> xyz(points.size() * 3);
  for (size_t i = 0; i < points.size(); ++i)
    for (int k = 0; k < 3; ++k) xyz[3 * i + k] = points[i][k];
  c.compute(xyz.data(), static_cast<int>(3 * sizeof(double)), static_cast<int>(points.size()), 0.0, 0.0);
  if (c.faces.size() < 4) return h;
  for (int i = 0; i < c.vertices.size(); ++i) h.vertices.push_back(ToEigen(c.vertices[i]));
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& v : h.vertices) centroid += v;
  centroid /= static_cast<double>(h.vertices.size());
  for (int f = 0; f < c.faces.size(); ++f) {
    std::vector<int> loop;
    const btConvexHullComputer::Edge* start = &c.edges[c.faces[f]];
    const btConvexHullComputer::Edge* e = start;
    do {
      loop.push_back(e->getSourceVertex());
      e = e->getNextEdgeOfFace();
    } while (e != start && loop.size() <= h.vertices.size());
    if (loop.size() < 3) continue;
    Eigen::Vector3d n = Eigen::Vector3d::Zero(), mid = Eigen::Vector3d::Zero();
    for (size_t i = 0; i < loop.size(); ++i) {  // Newell's normal
      const Eigen::Vector3d& a = h.vertices[loop[i]];
      const Eigen::Vector3d& b = h.vertices[loop[(i + 1) % loop.size()]];
      n += a.cross(b);
      mid += a;
    }
    mid /= static_cast<double>(loop.size());
    if (!(n.norm() > 0)) continue;
    n.normalize();
    if (n.dot(centroid - mid) > 0) {  // keep outward normals and loops counter-clockwise from outside
      n = -n;
      std::reverse(loop.begin(), loop.end());
    }
    h.normals.push_back(n);
    h.offsets.push_back(n.dot(mid));
    h.faces.push_back(std::move(loop));
  }
  for (const auto& v : h.vertices) h.box.extend(v);
  for (const auto& loop : h.faces) {
    const Eigen::Vector3d& a = h.vertices[loop[0]];
    for (size_t k = 1; k + 1 < loop.size(); ++k)
      h.volume += (a - centroid).dot((h.vertices[loop[k]] - centroid).cross(h.vertices[loop[k + 1]] - centroid)) / 6.0;
  }
  h.volume = std::abs(h.volume);
  const double size = h.box.diagonal().norm();
  h.valid = h.faces.size() >= 4 && h.volume > 1e-12 * size * size * size;
  return h;
}

class HullSet {
 public:
  explicit HullSet(const std::vector<std::vector<Eigen::Vector3d>>& parts) {
    for (const auto& p : parts) {
      Hull h = MakeHull(p);
      if (h.valid) hulls_.push_back(std::move(h));
    }
  }
  const std::vector<Hull>& hulls() const { return hulls_; }

  // signed distance to the union; `skip` excludes one hull
  double SignedDistance(const Eigen::Vector3d& p, int skip = -1) const {
    double inside = 0.0;
    for (size_t i = 0; i < hulls_.size(); ++i) {
      if (static_cast<int>(i) == skip || !hulls_[i].box.contains(p)) continue;
      const double d = hulls_[i].PlaneDistance(p);
      if (d <= 0) inside = std::min(inside, d);
    }
    if (inside < 0) return inside;
    std::vector<std::pair<double, int>> order;
    for (size_t i = 0; i < hulls_.size(); ++i)
      if (static_cast<int>(i) != skip) order.emplace_back(hulls_[i].box.exteriorDistance(p), static_cast<int>(i));
    std::sort(order.begin(), order.end());
    double best = std::numeric_limits<double>::infinity();
    for (const auto& [lb, i] : order) {
      if (lb >= best) break;
      best = std::min(best, hulls_[i].OutsideDistance(p));
    }
    return hulls_.empty() ? std::numeric_limits<double>::infinity() : best;
  }

 private:
  std::vector<Hull> hulls_;
};

// ---------------------------------------------------------------------------------------------
// The mesh's triangles in a uniform grid: nearest surface distance and inside (ray parity).

double PointTriangleDistance2(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                              const Eigen::Vector3d& c) {
  // Ericson, Real-Time Collision Detection 5.1.5
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return ap.squaredNorm();
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return bp.squaredNorm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (ap - d1 / (d1 - d3) * ab).squaredNorm();
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return cp.squaredNorm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (ap - d2 / (d2 - d6) * ac).squaredNorm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return (bp - (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b)).squaredNorm();
  const double denom = 1.0 / (va + vb + vc);
  const double v = vb * denom, w = vc * denom;
  return (ap - ab * v - ac * w).squaredNorm();
}

class TriangleGrid {
 public:
  explicit TriangleGrid(const TriangleMesh& mesh) : mesh_(mesh), stamp_(mesh.triangles.size(), 0) {
    Eigen::AlignedBox3d box;
    for (const auto& v : mesh.vertices) box.extend(v);
    const Eigen::Vector3d size = box.sizes().cwiseMax(1e-9 * std::max(box.sizes().maxCoeff(), 1e-9));
    const double target = std::clamp(static_cast<double>(mesh.triangles.size()), 64.0, 2.0e6);
    h_ = std::cbrt(size.prod() / target);
    h_ = std::max(h_, size.maxCoeff() / 200.0);
    for (int k = 0; k < 3; ++k) n_[k] = std::max(1, static_cast<int>(std::ceil(size[k] / h_)));
    origin_ = box.min();
    std::vector<int> count(static_cast<size_t>(n_[0]) * n_[1] * n_[2] + 1, 0);
    auto each_cell = [&](size_t t, auto&& fn) {
      Eigen::AlignedBox3d tb;
      for (int k = 0; k < 3; ++k) tb.extend(mesh.vertices[mesh.triangles[t][k]]);
      const Eigen::Vector3i lo = Cell(tb.min()), hi = Cell(tb.max());
      for (int i = lo[0]; i <= hi[0]; ++i)
        for (int j = lo[1]; j <= hi[1]; ++j)
          for (int k = lo[2]; k <= hi[2]; ++k) fn(Index(i, j, k));
    };
    for (size_t t = 0; t < mesh.triangles.size(); ++t) each_cell(t, [&](size_t c) { ++count[c + 1]; });
    for (size_t c = 1; c < count.size(); ++c) count[c] += count[c - 1];
    start_ = count;
    items_.resize(count.back());
    for (size_t t = 0; t < mesh.triangles.size(); ++t)
      each_cell(t, [&](size_t c) { items_[count[c]++] = static_cast<int>(t); });
  }

  // unsigned distance from p to the surface
  double Distance(const Eigen::Vector3d& p) {
    if (mesh_.triangles.empty()) return std::numeric_limits<double>::infinity();
    ++query_;
    const Eigen::Vector3i c = Cell(p);
    double best2 = std::numeric_limits<double>::infinity();
    for (int r = 0;; ++r) {
      for (int di = -r; di <= r; ++di)
        for (int dj = -r; dj <= r; ++dj) {
          const bool side = std::abs(di) == r || std::abs(dj) == r;
          for (int dk = -r; dk <= r; dk += side ? 1 : std::max(1, 2 * r))
            Visit(c + Eigen::Vector3i(di, dj, dk), p, best2);
        }
      // every cell not yet visited lies beyond a face of the cube of cells [c - r, c + r] that is inside the grid
      double lb = std::numeric_limits<double>::infinity();
      bool more = false;
      for (int k = 0; k < 3; ++k) {
        if (c[k] - r > 0) {
          more = true;
          lb = std::min(lb, p[k] - (origin_[k] + (c[k] - r) * h_));
        }
        if (c[k] + r < n_[k] - 1) {
          more = true;
          lb = std::min(lb, origin_[k] + (c[k] + r + 1) * h_ - p[k]);
        }
      }
      if (!more || (lb > 0 && lb * lb >= best2)) break;
    }
    return std::sqrt(best2);
  }

  // inside: majority of three ray-parity votes (rays along +x, +y, +z from p nudged by a tiny
  // irrational offset, so that a ray does not run exactly through the edges of a structured mesh)
  bool Inside(const Eigen::Vector3d& p) {
    const Eigen::Vector3d nudge = h_ * 1e-7 * Eigen::Vector3d(0.7548776662, 0.5698402910, 0.3183098862);
    int votes = 0;
    for (int axis = 0; axis < 3; ++axis) votes += InsideAlong(p + nudge, axis) ? 1 : 0;
    return votes >= 2;
  }

 private:
  // parity of the crossings of the ray from p along +axis
  bool InsideAlong(const Eigen::Vector3d& p, int axis) {
    const int u = (axis + 1) % 3, v = (axis + 2) % 3;
    for (int k : {u, v})
      if (p[k] < origin_[k] || p[k] > origin_[k] + n_[k] * h_) return false;
    const Eigen::Vector3i c = Cell(p);
    ++query_;
    int crossings = 0;
    Eigen::Vector3i cell = c;
    for (int i = c[axis]; i < n_[axis]; ++i) {
      cell[axis] = i;
      const size_t index = Index(cell[0], cell[1], cell[2]);
      for (int q = start_[index]; q < start_[index + 1]; ++q) {
        const int t = items_[q];
        if (stamp_[t] == query_) continue;
        stamp_[t] = query_;
        const Eigen::Vector3d& a = mesh_.vertices[mesh_.triangles[t][0]];
        const Eigen::Vector3d& b = mesh_.vertices[mesh_.triangles[t][1]];
        const Eigen::Vector3d& d = mesh_.vertices[mesh_.triangles[t][2]];
        // 2D edge functions in the plane across the ray
        auto edge = [&](const Eigen::Vector3d& e0, const Eigen::Vector3d& e1) {
          return (e1[u] - e0[u]) * (p[v] - e0[v]) - (e1[v] - e0[v]) * (p[u] - e0[u]);
        };
        const double w0 = edge(b, d), w1 = edge(d, a), w2 = edge(a, b);
        const bool pos = w0 >= 0 && w1 >= 0 && w2 >= 0, neg = w0 <= 0 && w1 <= 0 && w2 <= 0;
        const double sum = w0 + w1 + w2;
        if ((!pos && !neg) || sum == 0) continue;
        const double x = (w0 * a[axis] + w1 * b[axis] + w2 * d[axis]) / sum;
        if (x > p[axis]) ++crossings;
      }
    }
    return crossings % 2 == 1;
  }

  Eigen::Vector3i Cell(const Eigen::Vector3d& p) const {
    Eigen::Vector3i c;
    for (int k = 0; k < 3; ++k) c[k] = std::clamp(static_cast<int>(std::floor((p[k] - origin_[k]) / h_)), 0, n_[k] - 1);
    return c;
  }
  size_t Index(int i, int j, int k) const { return (static_cast<size_t>(k) * n_[1] + j) * n_[0] + i; }
  void Visit(const Eigen::Vector3i& c, const Eigen::Vector3d& p, double& best2) {
    for (int k = 0; k < 3; ++k)
      if (c[k] < 0 || c[k] >= n_[k]) return;
    const size_t cell = Index(c[0], c[1], c[2]);
    for (int q = start_[cell]; q < start_[cell + 1]; ++q) {
      const int t = items_[q];
      if (stamp_[t] == query_) continue;
      stamp_[t] = query_;
      const auto& tri = mesh_.triangles[t];
      best2 = std::min(
          best2, PointTriangleDistance2(p, mesh_.vertices[tri[0]], mesh_.vertices[tri[1]], mesh_.vertices[tri[2]]));
    }
  }

  const TriangleMesh& mesh_;
  Eigen::Vector3d origin_;
  double h_ = 1.0;
  int n_[3] = {1, 1, 1};
  std::vector<int> start_, items_;
  std::vector<uint32_t> stamp_;
  uint32_t query_ = 0;
};

double Uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// area-weighted samples of triangles (a, b, c)
template <typename TriFn>
std::vector<Eigen::Vector3d> SampleTriangles(size_t ntri, TriFn tri, size_t count, uint64_t seed) {
  std::vector<double> cum(ntri + 1, 0.0);
  for (size_t t = 0; t < ntri; ++t) {
    Eigen::Vector3d a, b, c;
    tri(t, a, b, c);
    cum[t + 1] = cum[t] + 0.5 * (b - a).cross(c - a).norm();
  }
  std::vector<Eigen::Vector3d> out;
  if (ntri == 0 || !(cum.back() > 0)) return out;
  std::mt19937_64 rng(seed);
  out.reserve(count);
  for (size_t s = 0; s < count; ++s) {
    const double x = Uniform(rng) * cum.back();
    size_t t = static_cast<size_t>(std::upper_bound(cum.begin(), cum.end(), x) - cum.begin());
    t = std::clamp<size_t>(t, 1, ntri) - 1;
    double u = Uniform(rng), v = Uniform(rng);
    if (u + v > 1) {
      u = 1 - u;
      v = 1 - v;
    }
    Eigen::Vector3d a, b, c;
    tri(t, a, b, c);
    out.push_back(a + u * (b - a) + v * (c - a));
  }
  return out;
}

constexpr size_t kMeshVertexSamples = 20000;  // at most this many mesh vertices (evenly strided)
constexpr size_t kMeshAreaSamples = 20000;
constexpr size_t kHullAreaSamples = 20000;

// ---------------------------------------------------------------------------------------------

#ifdef GRASPSIM_HAVE_HACD
thread_local ProgressThrottle* t_hacd_progress = nullptr;
bool HacdCallback(const char* msg, double progress, double /*concavity*/, size_t /*n_vertices*/) {
  if (t_hacd_progress) {
    std::string m = msg ? msg : "";
    while (!m.empty() && (m.back() == '\n' || m.back() == ' ')) m.pop_back();
    t_hacd_progress->Report("hacd " + base::FormatG(progress, 3) + "% " + m);
  }
  return true;
}

std::vector<std::vector<Eigen::Vector3d>> RunHacd(const TriangleMesh& mesh, const DecompositionParams& params,
                                                  ProgressThrottle& progress) {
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
  t_hacd_progress = &progress;
  h.SetCallBack(&HacdCallback);
  const bool ok = h.Compute();
  t_hacd_progress = nullptr;
  std::vector<std::vector<Eigen::Vector3d>> parts;
  if (!ok) return parts;
  for (size_t c = 0; c < h.GetNClusters(); ++c) {
    const size_t np = h.GetNPointsCH(c), nt = h.GetNTrianglesCH(c);
    std::vector<HACD::Vec3<HACD::Real>> cp(np);
    std::vector<HACD::Vec3<long>> ct(nt);
    if (!h.GetCH(c, cp.data(), ct.data()) || np < 4) continue;
    std::vector<Eigen::Vector3d> part;
    for (const auto& p : cp) part.emplace_back(p.X(), p.Y(), p.Z());
    parts.push_back(std::move(part));
  }
  return parts;
}
#endif

ConvexDecomposition Compute(const TriangleMesh& mesh, double mesh_volume_m3, const DecompositionParams& params,
                            base::Diagnostics* diagnostics) {
  ProgressThrottle progress(diagnostics);
  ConvexDecomposition out;
  out.hull_volume_ratio = mesh_volume_m3 > 0 ? ConvexHullVolume(mesh.vertices) / mesh_volume_m3 : 1.0;
  out.convex = out.hull_volume_ratio < params.convex_ratio;
  const std::string method = params.method == "auto" ? (out.convex ? "hull" : "vhacd") : params.method;
  const std::string size = std::to_string(mesh.triangles.size()) + " triangles";
  if (method == "vhacd") {
    progress.Report("vhacd on " + size + " (" + std::to_string(params.resolution) + " voxels)", true);
    VhacdOptions o;
    o.max_hulls = params.max_parts;
    o.resolution = params.resolution;
    o.max_error_percent = params.max_error_percent;
    o.max_vertices_per_hull = params.max_vertices_per_part;
    o.fill = params.fill;
    out.parts = RunVhacd(mesh, o, [&](double percent, const char* stage) {
      progress.Report("vhacd " + base::FormatG(percent, 3) + "% " + stage);
    });
    out.method = "vhacd";
  } else if (method == "hacd") {
    // HACD's time grows with the triangles, faster than linearly (14.6 s at 10k, 541 s at 69k,
    // docs/decomposition.md): beyond the cap it would run for many minutes
    if (mesh.triangles.size() > static_cast<size_t>(kMaxHacdTriangles))
      throw base::InputError("decomposition.method", "hacd on a mesh of " + size + ", more than " +
                                                         std::to_string(kMaxHacdTriangles) +
                                                         " (many minutes): use vhacd, or decimate the mesh");
    progress.Report("hacd on " + size, true);
#ifdef GRASPSIM_HAVE_HACD
    out.parts = RunHacd(mesh, params, progress);
#endif
    out.method = "hacd";
  }
  if (method == "hull") {
    out.parts.push_back(mesh.vertices);
    out.method = "hull";
  } else if (out.parts.empty()) {
    if (diagnostics)
      diagnostics->Warning("decomposition: " + method + " found no convex parts for a mesh of " + size +
                           "; using its convex hull");
    out.parts.push_back(mesh.vertices);
    out.method = "hull (no parts from " + method + ")";
  }
  progress.Report("measuring " + std::to_string(out.parts.size()) + " parts against the mesh", true);
  const auto t0 = Clock::now();
  MeasureDecomposition(mesh, mesh_volume_m3, out);
  out.measure_seconds = SecondsSince(t0);
  return out;
}

}  // namespace

long DecomposeConvexCount() { return g_decompositions.load(); }
long DecompositionCacheHits() { return g_cache_hits.load(); }
long DecompositionsComputed() { return g_computed.load(); }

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

std::string ParamsKey(const DecompositionParams& p) {
  return "method=" + p.method + ";convex_ratio=" + base::FormatG(p.convex_ratio, base::kRoundTripDigits) +
         ";max_parts=" + std::to_string(p.max_parts) + ";resolution=" + std::to_string(p.resolution) +
         ";max_error_percent=" + base::FormatG(p.max_error_percent, base::kRoundTripDigits) +
         ";max_vertices_per_part=" + std::to_string(p.max_vertices_per_part) +
         ";min_clusters=" + std::to_string(p.min_clusters) +
         ";concavity=" + base::FormatG(p.concavity, base::kRoundTripDigits) + ";fill=" + p.fill;
}

void CheckDecompositionParams(const DecompositionParams& p, const std::string& source) {
  auto bad = [&](const std::string& field, const std::string& rule, const std::string& got) {
    throw base::InputError(source, "decomposition." + field + " must be " + rule + ", got " + got);
  };
  if (p.method != "auto" && p.method != "vhacd" && p.method != "hacd" && p.method != "hull")
    bad("method", "one of auto, vhacd, hacd, hull", "'" + p.method + "'");
  if (p.fill != "flood" && p.fill != "raycast" && p.fill != "surface")
    bad("fill", "one of flood, raycast, surface", "'" + p.fill + "'");
  auto range_d = [&](const std::string& field, double v, double lo, double hi, bool open_lo) {
    if (!std::isfinite(v) || v > hi || v < lo || (open_lo && v == lo))
      bad(field, std::string("in ") + (open_lo ? "(" : "[") + base::FormatG(lo, 3) + ", " + base::FormatG(hi, 3) + "]",
          base::FormatG(v, base::kRoundTripDigits));
  };
  auto range_i = [&](const std::string& field, long v, long lo, long hi) {
    if (v < lo || v > hi) bad(field, "in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]", std::to_string(v));
  };
  range_d("convex_ratio", p.convex_ratio, 1.0, 100.0, false);
  range_i("max_parts", p.max_parts, 1, 1024);
  range_i("resolution", p.resolution, 10000, kMaxVhacdResolution);
  range_d("max_error_percent", p.max_error_percent, 0.0, 100.0, true);
  range_i("max_vertices_per_part", p.max_vertices_per_part, 4, 4096);
  range_i("min_clusters", p.min_clusters, 1, 1024);
  range_d("concavity", p.concavity, 0.0, std::numeric_limits<double>::max(), true);
}

void MeasureDecomposition(const TriangleMesh& mesh, double mesh_volume_m3, ConvexDecomposition& into) {
  const HullSet hulls(into.parts);
  double parts_volume = 0.0;
  for (const auto& h : hulls.hulls()) parts_volume += h.volume;
  into.parts_volume_ratio = mesh_volume_m3 > 0 ? parts_volume / mesh_volume_m3 : 1.0;
  into.max_mesh_to_hulls_m = 0.0;
  into.max_hulls_to_mesh_m = 0.0;
  if (mesh.triangles.empty() || hulls.hulls().empty()) return;

  // mesh surface -> union of hulls: vertices (strided) and area samples
  const size_t stride = std::max<size_t>(1, (mesh.vertices.size() + kMeshVertexSamples - 1) / kMeshVertexSamples);
  double worst = 0.0;
  for (size_t i = 0; i < mesh.vertices.size(); i += stride)
    worst = std::max(worst, hulls.SignedDistance(mesh.vertices[i]));
  const auto mesh_tri = [&](size_t t, Eigen::Vector3d& a, Eigen::Vector3d& b, Eigen::Vector3d& c) {
    a = mesh.vertices[mesh.triangles[t][0]];
    b = mesh.vertices[mesh.triangles[t][1]];
    c = mesh.vertices[mesh.triangles[t][2]];
  };
  for (const auto& p : SampleTriangles(mesh.triangles.size(), mesh_tri, kMeshAreaSamples, 0x6d657368ull))
    worst = std::max(worst, hulls.SignedDistance(p));
  into.max_mesh_to_hulls_m = worst;

  // outer surface of the hulls (outside the mesh, not inside another hull) -> mesh surface
  struct HullTri {
    int hull;
    const Eigen::Vector3d *a, *b, *c;
  };
  std::vector<HullTri> tris;
  for (size_t i = 0; i < hulls.hulls().size(); ++i) {
    const Hull& h = hulls.hulls()[i];
    for (const auto& loop : h.faces)
      for (size_t k = 1; k + 1 < loop.size(); ++k)
        tris.push_back({static_cast<int>(i), &h.vertices[loop[0]], &h.vertices[loop[k]], &h.vertices[loop[k + 1]]});
  }
  // sample per triangle index so that the hull of each sample is known
  std::vector<double> cum(tris.size() + 1, 0.0);
  for (size_t t = 0; t < tris.size(); ++t)
    cum[t + 1] = cum[t] + 0.5 * (*tris[t].b - *tris[t].a).cross(*tris[t].c - *tris[t].a).norm();
  if (!(cum.back() > 0)) return;
  TriangleGrid grid(mesh);
  const double eps = 1e-9 * Bounds(mesh).diagonal().norm();
  std::mt19937_64 rng(0x68756c6cull);
  worst = 0.0;
  for (size_t s = 0; s < kHullAreaSamples; ++s) {
    const double x = Uniform(rng) * cum.back();
    size_t t = static_cast<size_t>(std::upper_bound(cum.begin(), cum.end(), x) - cum.begin());
    t = std::clamp<size_t>(t, 1, tris.size()) - 1;
    double u = Uniform(rng), v = Uniform(rng);
    if (u + v > 1) {
      u = 1 - u;
      v = 1 - v;
    }
    const HullTri& ht = tris[t];
    const Eigen::Vector3d p = *ht.a + u * (*ht.b - *ht.a) + v * (*ht.c - *ht.a);
    const double d = grid.Distance(p);
    if (d <= worst) continue;  // cannot raise the figure: skip the dearer tests
    if (grid.Inside(p)) continue;
    if (hulls.SignedDistance(p, ht.hull) < -eps) continue;
    worst = d;
  }
  into.max_hulls_to_mesh_m = worst;
}

double SignedDistanceToParts(const std::vector<std::vector<Eigen::Vector3d>>& parts, const Eigen::Vector3d& p) {
  return HullSet(parts).SignedDistance(p);
}

ConvexDecomposition DecomposeConvex(const TriangleMesh& mesh, double mesh_volume_m3, const DecompositionParams& params,
                                    const std::string& cache_dir, base::Diagnostics* diagnostics) {
  const auto t0 = Clock::now();
  ++g_decompositions;
  CheckDecompositionParams(params, "decomposition");
  std::string entry;
  DecompositionKey key;
  if (!cache_dir.empty()) {
    key = MakeDecompositionKey(mesh, mesh_volume_m3, params);
    entry = DecompositionEntryPath(cache_dir, key);
    std::error_code ec;
    if (std::filesystem::is_regular_file(entry, ec)) {
      std::string why;
      std::optional<ConvexDecomposition> d;
      try {
        std::string params_key;
        d = DecodeDecompositionEntry(base::ReadFileToString(entry), key, &why, &params_key);
        if (d) {
          // the checksum only finds accidents: what the entry holds must fit this mesh
          const std::string misfit = CheckDecompositionEntry(*d, params_key, mesh, params);
          if (!misfit.empty()) {
            d.reset();
            why = "does not fit the mesh: " + misfit;
          }
        }
      } catch (const base::InputError& e) {
        why = e.problem();
      }
      if (d) {
        ++g_cache_hits;
        d->from_cache = true;
        d->seconds = SecondsSince(t0);
        return *d;
      }
      if (diagnostics) diagnostics->Warning(entry + ": cache entry ignored (" + why + "); decomposing again");
    }
  }
  ++g_computed;
  ConvexDecomposition out = Compute(mesh, mesh_volume_m3, params, diagnostics);
  if (!entry.empty()) {
    std::string why;
    std::error_code ec;
    std::filesystem::create_directories(cache_dir, ec);
    if (ec) {
      why = "cannot create the folder: " + ec.message();
    } else {
      try {
        base::WriteFileAtomic(entry, EncodeDecompositionEntry(key, ParamsKey(params), out));
      } catch (const base::InputError& e) {
        why = e.problem();
      }
    }
    if (!why.empty() && diagnostics) diagnostics->Warning(cache_dir + ": decomposition cache not used (" + why + ")");
  }
  out.seconds = SecondsSince(t0);
  return out;
}

TriangleMesh MakeExtrusion(const std::vector<Eigen::Vector2d>& outline_xy, const Eigen::Vector2d& kernel_xy,
                           double height_m, int segments_per_edge, int rows) {
  TriangleMesh m;
  std::vector<Eigen::Vector2d> ring;
  const int s = std::max(1, segments_per_edge), r = std::max(1, rows);
  for (size_t i = 0; i < outline_xy.size(); ++i) {
    const Eigen::Vector2d& a = outline_xy[i];
    const Eigen::Vector2d& b = outline_xy[(i + 1) % outline_xy.size()];
    for (int k = 0; k < s; ++k) ring.push_back(a + (b - a) * (static_cast<double>(k) / s));
  }
  const int n = static_cast<int>(ring.size());
  for (int row = 0; row <= r; ++row) {
    const double z = -0.5 * height_m + height_m * row / r;
    for (const auto& q : ring) m.vertices.emplace_back(q.x(), q.y(), z);
  }
  auto at = [&](int row, int i) { return row * n + (i % n); };
  for (int row = 0; row < r; ++row)
    for (int i = 0; i < n; ++i) {
      m.triangles.emplace_back(at(row, i), at(row, i + 1), at(row + 1, i + 1));
      m.triangles.emplace_back(at(row, i), at(row + 1, i + 1), at(row + 1, i));
    }
  const int bottom = static_cast<int>(m.vertices.size());
  m.vertices.emplace_back(kernel_xy.x(), kernel_xy.y(), -0.5 * height_m);
  const int top = bottom + 1;
  m.vertices.emplace_back(kernel_xy.x(), kernel_xy.y(), 0.5 * height_m);
  for (int i = 0; i < n; ++i) {
    m.triangles.emplace_back(bottom, at(0, i + 1), at(0, i));
    m.triangles.emplace_back(top, at(r, i), at(r, i + 1));
  }
  return m;
}

}  // namespace graspsim::sim
