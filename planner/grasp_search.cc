#include "planner/grasp_search.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>
#include <thread>

#include "base/clock.h"
#include "base/error.h"
#include "base/format.h"
#include "planner/neighbours.h"
#include "planner/normals.h"
#include "planner/orient_normals.h"

namespace graspsim {

namespace {

using base::Clock;
using base::SecondsSince;

// The cloud in double precision with unit normals, and the candidate tests.
// Both searches build this the same way and call the same Candidate/Cosine,
// so their arithmetic is identical bit for bit.
struct Prepared {
  std::vector<Eigen::Vector3d> p;
  std::vector<Eigen::Vector3d> n;
  double r2 = 0.0;
  double min2 = 0.0;  // 0: no minimum
  double max2 = 0.0;  // 0: no maximum
  bool inward = false;
};

void CheckSearchable(const base::PointCloud& cloud) {
  if (cloud.empty()) throw base::InputError("cloud", "is empty");
  if (cloud.normals.size() != cloud.size()) throw base::InputError("cloud", "has no normals (one per point needed)");
  for (size_t i = 0; i < cloud.size(); ++i) {
    if (!cloud.points[i].allFinite()) throw base::InputError("cloud", "point " + std::to_string(i) + " is not finite");
    if (!cloud.normals[i].allFinite() || cloud.normals[i].squaredNorm() < 1e-12f)
      throw base::InputError("cloud", "normal " + std::to_string(i) + " is not finite or zero");
  }
}

// the unit normal in double, as both searches compute it
inline Eigen::Vector3d UnitNormal(const Eigen::Vector3f& nf) {
  const Eigen::Vector3d n = nf.cast<double>();
  return n / n.norm();
}

Prepared Prepare(const base::PointCloud& cloud, double radius_m, const PairSearchOptions& o, bool arrays = true) {
  Prepared P;
  if (arrays) {
    P.p.resize(cloud.size());
    P.n.resize(cloud.size());
    for (size_t i = 0; i < cloud.size(); ++i) {
      P.p[i] = cloud.points[i].cast<double>();
      P.n[i] = UnitNormal(cloud.normals[i]);
    }
  }
  P.r2 = radius_m * radius_m;
  P.min2 = o.min_width_m > 0 ? o.min_width_m * o.min_width_m : 0.0;
  P.max2 = o.max_width_m > 0 ? o.max_width_m * o.max_width_m : 0.0;
  P.inward = o.inward_only;
  return P;
}

// whether q is a candidate for the line through pi along ni
inline bool Candidate(const Prepared& P, const Eigen::Vector3d& pi, const Eigen::Vector3d& ni,
                      const Eigen::Vector3d& q) {
  const double vx = q.x() - pi.x();
  const double vy = q.y() - pi.y();
  const double vz = q.z() - pi.z();
  const double s = vx * ni.x() + vy * ni.y() + vz * ni.z();
  const double vv = vx * vx + vy * vy + vz * vz;
  if (vv - s * s > P.r2) return false;
  if (P.inward && !(s < 0.0)) return false;
  if (vv < P.min2) return false;
  if (P.max2 > 0.0 && vv > P.max2) return false;
  return true;
}

inline double Cosine(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return a.x() * b.x() + a.y() * b.y() + a.z() * b.z();
}

// the strict order of candidates: smaller cosine, then smaller index
inline bool Better(double c, int j, double best_c, int best_j) { return c < best_c || (c == best_c && j < best_j); }

double ResolveResolution(const base::PointCloud& cloud, double resolution_m) {
  if (resolution_m > 0.0) return resolution_m;
  const double res = MeanNearestNeighbourSpacing(cloud);
  if (!(res > 0.0)) throw base::InputError("cloud", "resolution is zero (fewer than two distinct points)");
  return res;
}

void CheckOptions(const PairSearchOptions& o) {
  if (!(o.radius_factor > 0.0) || !std::isfinite(o.radius_factor))
    throw base::InputError("search", "radius factor must be positive, got " + base::FormatG(o.radius_factor));
  if (!(o.min_width_m >= 0.0) || !(o.max_width_m >= 0.0))
    throw base::InputError("search", "width limits must be non-negative");
}

// best pair over the per-point results: smallest cosine, then smallest i
void Reduce(PairSearchResult& r) {
  for (size_t i = 0; i < r.partner.size(); ++i) {
    if (r.partner[i] < 0) continue;
    if (r.best_p < 0 || r.cos_angle[i] < r.best_cos) {
      r.best_p = static_cast<int>(i);
      r.best_t = r.partner[i];
      r.best_cos = r.cos_angle[i];
    }
  }
  r.best_angle_rad = r.best_p >= 0 ? PairAngle(r.best_cos) : 0.0;
}

PairSearchResult Reference(const base::PointCloud& cloud, double resolution_m, const std::vector<int>* queries,
                           const PairSearchOptions& options) {
  const auto t0 = Clock::now();
  CheckSearchable(cloud);
  CheckOptions(options);
  PairSearchResult r;
  r.resolution_m = ResolveResolution(cloud, resolution_m);
  r.radius_m = options.radius_factor * r.resolution_m;
  const Prepared P = Prepare(cloud, r.radius_m, options);
  const int n = static_cast<int>(cloud.size());
  r.partner.assign(n, -1);
  r.cos_angle.assign(n, 2.0);

  // every query point against every other point
  auto query = [&](int i) {
    double best_c = 2.0;
    int best_j = -1;
    for (int j = 0; j < n; ++j) {
      if (j == i) continue;
      if (!Candidate(P, P.p[i], P.n[i], P.p[j])) continue;
      const double c = Cosine(P.n[i], P.n[j]);
      if (Better(c, j, best_c, best_j)) {
        best_c = c;
        best_j = j;
      }
    }
    r.partner[i] = best_j;
    r.cos_angle[i] = best_j >= 0 ? best_c : 2.0;
    r.pairs_tested += static_cast<uint64_t>(n - 1);
  };
  if (queries) {
    for (int i : *queries) {
      if (i < 0 || i >= n) throw base::InputError("search", "query index " + std::to_string(i) + " out of range");
      query(i);
    }
  } else {
    for (int i = 0; i < n; ++i) query(i);
  }
  Reduce(r);
  r.seconds = SecondsSince(t0);
  return r;
}

// A bounding-volume hierarchy over the points (a kd-tree with tight boxes):
// median splits on the longest axis, leaves of up to kLeaf points. Each inner
// node stores, for both children, the box of their points and the box of
// their unit normals in float, rounded outward (so still bounds), so a visit
// tests both children from one node. Points are stored in leaf order (float
// positions, exact; unit normals in double, as the reference computes them).
constexpr int kLeaf = 32;
// queries walking the tree together: consecutive points in leaf order
constexpr int kPacket = 64;

struct Box {
  double lo[3], hi[3];
  double nlo[3], nhi[3];
};

struct Node {
  float lo[2][3], hi[2][3];    // children's point boxes
  float nlo[2][3], nhi[2][3];  // children's normal boxes
  int child[2];                // inner node index, or -1 - leaf index
};

struct Leaf {
  int begin = 0, end = 0;
};

// a point in leaf order: 16 bytes, moved rather than indexed during the
// build, so the median splits read memory in order. Float coordinates are
// exact (the reference's doubles are casts of the cloud's floats), so
// pos() gives the reference's values bit for bit.
struct BuildPoint {
  float x[3];
  int id;
  Eigen::Vector3d pos() const { return {x[0], x[1], x[2]}; }
};

// Memory is kept small on purpose: first-touch page faults are a measurable
// part of a search on a fresh process (about 10 us per 4 KiB page on the CI
// virtual machines), so points stay in float and only the normals (which
// the reference normalises in double) are stored in double.
struct Tree {
  std::vector<Node> nodes;
  std::vector<Leaf> leaves;
  Box root;
  int root_ref = 0;                // as Node::child
  std::vector<BuildPoint> pts;     // leaf order
  std::vector<Eigen::Vector3d> n;  // unit normals, leaf order
};

float Down(double v) {
  float f = static_cast<float>(v);
  if (static_cast<double>(f) > v) f = std::nextafter(f, -std::numeric_limits<float>::infinity());
  return f;
}
float Up(double v) {
  float f = static_cast<float>(v);
  if (static_cast<double>(f) < v) f = std::nextafter(f, std::numeric_limits<float>::infinity());
  return f;
}

// Runs fn(0..tasks-1) on `threads` threads (tasks handed out in order).
template <typename Fn>
void ParallelFor(int tasks, int threads, const Fn& fn) {
  std::atomic<int> next{0};
  auto worker = [&] {
    for (int t = next.fetch_add(1); t < tasks; t = next.fetch_add(1)) fn(t);
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < std::min(threads, tasks); ++t) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();
}

// Splits points [begin, end) at the median of the longest axis of their box
// (ties by index: deterministic); returns the middle.
int SplitRange(std::vector<BuildPoint>& pts, int begin, int end) {
  float lo[3], hi[3];
  for (int a = 0; a < 3; ++a) lo[a] = hi[a] = pts[begin].x[a];
  for (int m = begin + 1; m < end; ++m)
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], pts[m].x[a]);
      hi[a] = std::max(hi[a], pts[m].x[a]);
    }
  int axis = 0;
  for (int a = 1; a < 3; ++a)
    if (hi[a] - lo[a] > hi[axis] - lo[axis]) axis = a;
  const int mid = begin + (end - begin) / 2;
  std::nth_element(pts.begin() + begin, pts.begin() + mid, pts.begin() + end,
                   [axis](const BuildPoint& x, const BuildPoint& y) {
                     return x.x[axis] < y.x[axis] || (x.x[axis] == y.x[axis] && x.id < y.id);
                   });
  return mid;
}

// Orders points [begin, end) into leaves by median splits and records the
// structure in nodes/leaves; the boxes are filled in afterwards by FillBounds.
int BuildNode(std::vector<Node>& nodes, std::vector<Leaf>& leaves, std::vector<BuildPoint>& pts, int begin, int end) {
  if (end - begin <= kLeaf) {
    leaves.push_back({begin, end});
    return -static_cast<int>(leaves.size());
  }
  const int me = static_cast<int>(nodes.size());
  nodes.emplace_back();
  const int mid = SplitRange(pts, begin, end);
  const int c0 = BuildNode(nodes, leaves, pts, begin, mid);
  const int c1 = BuildNode(nodes, leaves, pts, mid, end);
  nodes[me].child[0] = c0;
  nodes[me].child[1] = c1;
  return me;
}

// A subtree built on its own below the top levels (in parallel with the
// others), then spliced in: its root goes to child[slot] of node `parent`
// (-1: it is the whole tree).
struct Part {
  int begin = 0, end = 0, parent = -1, slot = 0;
  std::vector<Node> nodes;
  std::vector<Leaf> leaves;
  int root = 0;
};

// The top `depth` levels, split serially; the ranges below become parts.
void BuildTop(Tree& T, int begin, int end, int depth, int parent, int slot, std::vector<Part>& parts) {
  if (depth == 0 || end - begin <= kLeaf) {
    Part p;
    p.begin = begin;
    p.end = end;
    p.parent = parent;
    p.slot = slot;
    parts.push_back(std::move(p));
    return;
  }
  const int me = static_cast<int>(T.nodes.size());
  T.nodes.emplace_back();
  if (parent >= 0)
    T.nodes[parent].child[slot] = me;
  else
    T.root_ref = me;
  const int mid = SplitRange(T.pts, begin, end);
  BuildTop(T, begin, mid, depth - 1, me, 0, parts);
  BuildTop(T, mid, end, depth - 1, me, 1, parts);
}

// Exact (double) bounds of the subtree `ref`, bottom-up; each inner node
// stores its children's point boxes grown by `grow` and their normal boxes,
// in float rounded outward (so still bounds).
Box FillBounds(Tree& T, int ref, double grow) {
  Box b;
  if (ref < 0) {
    const Leaf& lf = T.leaves[-1 - ref];
    for (int a = 0; a < 3; ++a) {
      b.lo[a] = b.nlo[a] = std::numeric_limits<double>::infinity();
      b.hi[a] = b.nhi[a] = -std::numeric_limits<double>::infinity();
    }
    for (int m = lf.begin; m < lf.end; ++m)
      for (int a = 0; a < 3; ++a) {
        b.lo[a] = std::min(b.lo[a], static_cast<double>(T.pts[m].x[a]));
        b.hi[a] = std::max(b.hi[a], static_cast<double>(T.pts[m].x[a]));
        b.nlo[a] = std::min(b.nlo[a], T.n[m][a]);
        b.nhi[a] = std::max(b.nhi[a], T.n[m][a]);
      }
    return b;
  }
  const Box k0 = FillBounds(T, T.nodes[ref].child[0], grow);
  const Box k1 = FillBounds(T, T.nodes[ref].child[1], grow);
  Node& nd = T.nodes[ref];
  const Box* kids[2] = {&k0, &k1};
  for (int c = 0; c < 2; ++c)
    for (int a = 0; a < 3; ++a) {
      nd.lo[c][a] = Down(kids[c]->lo[a] - grow);
      nd.hi[c][a] = Up(kids[c]->hi[a] + grow);
      nd.nlo[c][a] = Down(kids[c]->nlo[a]);
      nd.nhi[c][a] = Up(kids[c]->nhi[a]);
    }
  for (int a = 0; a < 3; ++a) {
    b.lo[a] = std::min(k0.lo[a], k1.lo[a]);
    b.hi[a] = std::max(k0.hi[a], k1.hi[a]);
    b.nlo[a] = std::min(k0.nlo[a], k1.nlo[a]);
    b.nhi[a] = std::max(k0.nhi[a], k1.nhi[a]);
  }
  return b;
}

// The tree over the cloud, its point boxes grown by `grow` (the lines' reach,
// so that a line-box test needs no widening). The top levels are split
// serially, the subtrees below them built on `threads` threads; the tree is
// the same for any thread count.
Tree BuildTree(const base::PointCloud& cloud, double grow, int threads) {
  constexpr int kTopDepth = 3;  // 8 subtrees
  Tree T;
  const int n = static_cast<int>(cloud.size());
  T.pts.resize(n);
  ParallelFor(2, threads, [&](int half) {
    for (int i = half ? n / 2 : 0; i < (half ? n : n / 2); ++i) {
      for (int a = 0; a < 3; ++a) T.pts[i].x[a] = cloud.points[i][a];
      T.pts[i].id = i;
    }
  });
  std::vector<Part> parts;
  BuildTop(T, 0, n, kTopDepth, -1, 0, parts);
  T.n.resize(n);
  ParallelFor(static_cast<int>(parts.size()), threads, [&](int k) {
    Part& p = parts[k];
    p.nodes.reserve(2 * (p.end - p.begin) / kLeaf + 2);
    p.leaves.reserve(2 * (p.end - p.begin) / kLeaf + 2);
    p.root = BuildNode(p.nodes, p.leaves, T.pts, p.begin, p.end);
    for (int m = p.begin; m < p.end; ++m) T.n[m] = UnitNormal(cloud.normals[T.pts[m].id]);
  });
  // splice the parts in order, renumbering their nodes and leaves
  for (Part& p : parts) {
    const int node_off = static_cast<int>(T.nodes.size());
    const int leaf_off = static_cast<int>(T.leaves.size());
    auto remap = [&](int ref) { return ref >= 0 ? ref + node_off : -1 - ((-1 - ref) + leaf_off); };
    for (Node nd : p.nodes) {
      nd.child[0] = remap(nd.child[0]);
      nd.child[1] = remap(nd.child[1]);
      T.nodes.push_back(nd);
    }
    T.leaves.insert(T.leaves.end(), p.leaves.begin(), p.leaves.end());
    if (p.parent >= 0)
      T.nodes[p.parent].child[p.slot] = remap(p.root);
    else
      T.root_ref = remap(p.root);
  }
  T.root = FillBounds(T, T.root_ref, grow);
  for (int a = 0; a < 3; ++a) {
    T.root.lo[a] -= grow;
    T.root.hi[a] += grow;
  }
  return T;
}

// The query's line p + s n, s in [s0, s1], and 1/n (its reach is in the
// tree's grown boxes).
struct Line {
  Eigen::Vector3d p, n, inv;
  double s0, s1;
  bool axis_parallel;  // some n[a] == 0
};

// Whether the line meets the box [lo, hi], already grown by the reach re
// (slab test; the rounding of the reciprocal is far inside re's relative
// margin).
template <typename T>
inline bool LineNearBox(const Line& L, const T* lo, const T* hi) {
  double s0 = L.s0, s1 = L.s1;
  for (int a = 0; a < 3; ++a) {
    const double l = static_cast<double>(lo[a]), h = static_cast<double>(hi[a]);
    if (L.axis_parallel && L.n[a] == 0.0) {
      if (L.p[a] < l || L.p[a] > h) return false;
      continue;
    }
    const double t0 = (l - L.p[a]) * L.inv[a], t1 = (h - L.p[a]) * L.inv[a];
    s0 = std::max(s0, std::min(t0, t1));
    s1 = std::min(s1, std::max(t0, t1));
  }
  return s0 <= s1;
}

// A lower bound of n.n_j over a normal box, computed in Cosine's order
// (rounding is monotone, so it never exceeds a computed Cosine).
template <typename T>
inline double CosineLowerBound(const Eigen::Vector3d& n, const T* nlo, const T* nhi) {
  const double x = std::min(n.x() * static_cast<double>(nlo[0]), n.x() * static_cast<double>(nhi[0]));
  const double y = std::min(n.y() * static_cast<double>(nlo[1]), n.y() * static_cast<double>(nhi[1]));
  const double z = std::min(n.z() * static_cast<double>(nlo[2]), n.z() * static_cast<double>(nhi[2]));
  return x + y + z;
}

// A packet of queries, consecutive in leaf order (neighbouring points, nearly
// the same lines), walks the tree together: a subtree is entered with the set of lines (a bit mask)
// whose cylinder of radius r can reach its box and whose best cosine its
// normals could still beat; each node's data is loaded once for them all.
// Every point the reference would accept for a line is tested with the
// reference's tests. Results go to best_j/best_c[k] for query k of the packet.
void QueryLeaf(const Tree& T, const Prepared& P, const Leaf& q, const PairSearchOptions& o, int* best_j, double* best_c,
               uint64_t& tested) {
  static_assert(kPacket <= 64, "query masks are 64-bit");
  const int nq = q.end - q.begin;
  Line L[kPacket];
  int qi[kPacket];
  uint64_t all = 0;
  for (int k = 0; k < nq; ++k) {
    const int i = T.pts[q.begin + k].id;
    qi[k] = i;
    best_j[k] = -1;
    best_c[k] = 2.0;
    Line& l = L[k];
    l.p = T.pts[q.begin + k].pos();
    l.n = T.n[q.begin + k];
    // parameter range of the closest point on the line: narrowed by the
    // width limit (|s| <= |v|) and the inward side (s < 0)
    l.s0 = -std::numeric_limits<double>::infinity();
    l.s1 = std::numeric_limits<double>::infinity();
    if (o.max_width_m > 0) {
      const double w = o.max_width_m * (1.0 + 1e-9) + 1e-12;
      l.s0 = -w;
      l.s1 = w;
    }
    if (o.inward_only) l.s1 = std::min(l.s1, 1e-12);
    l.axis_parallel = false;
    for (int a = 0; a < 3; ++a) {
      l.inv[a] = l.n[a] != 0.0 ? 1.0 / l.n[a] : 0.0;
      l.axis_parallel = l.axis_parallel || l.n[a] == 0.0;
    }
    if (LineNearBox(l, T.root.lo, T.root.hi)) all |= uint64_t{1} << k;
  }
  if (all == 0) return;

  // scan one leaf for the lines in `mask`, with the reference's tests
  auto scan = [&](int leaf, uint64_t mask) {
    const Leaf& lf = T.leaves[leaf];
    for (int m = lf.begin; m < lf.end; ++m) {
      const int j = T.pts[m].id;
      const Eigen::Vector3d pj = T.pts[m].pos();
      const Eigen::Vector3d& nj = T.n[m];
      for (uint64_t bits = mask; bits; bits &= bits - 1) {
        const int k = __builtin_ctzll(bits);
        ++tested;
        if (j == qi[k]) continue;
        if (!Candidate(P, L[k].p, L[k].n, pj)) continue;
        const double c = Cosine(L[k].n, nj);
        if (Better(c, j, best_c[k], best_j[k])) {
          best_c[k] = c;
          best_j[k] = j;
        }
      }
    }
  };
  if (T.root_ref < 0) {
    scan(-1 - T.root_ref, all);
    return;
  }

  // depth first; of two children, the one with the lower normal bound (more
  // promising: it can prune the other) first
  struct Item {
    int ref;
    uint64_t mask;
  };
  Item stack[128];
  int top = 0;
  stack[top++] = {T.root_ref, all};
  while (top > 0) {
    const Item it = stack[--top];
    if (it.ref < 0) {
      scan(-1 - it.ref, it.mask);
      continue;
    }
    const Node& nd = T.nodes[it.ref];
    Item pass[2];
    double key[2];
    int np = 0;
    for (int c = 0; c < 2; ++c) {
      uint64_t mc = 0;
      double kmin = std::numeric_limits<double>::infinity();
      for (uint64_t bits = it.mask; bits; bits &= bits - 1) {
        const int k = __builtin_ctzll(bits);
        const double bound = CosineLowerBound(L[k].n, nd.nlo[c], nd.nhi[c]);
        if (bound > best_c[k] + 1e-12) continue;
        if (!LineNearBox(L[k], nd.lo[c], nd.hi[c])) continue;
        mc |= uint64_t{1} << k;
        kmin = std::min(kmin, bound);
      }
      if (mc) {
        pass[np] = {nd.child[c], mc};
        key[np++] = kmin;
      }
    }
    if (np == 2 && key[1] > key[0]) std::swap(pass[0], pass[1]);
    for (int k = 0; k < np; ++k) stack[top++] = pass[k];
  }
}

}  // namespace

double PairAngle(double cos_angle) { return std::acos(std::min(1.0, std::max(-1.0, cos_angle))); }

PairSearchResult PaperReferenceSearch(const base::PointCloud& cloud, double resolution_m,
                                      const PairSearchOptions& options) {
  return Reference(cloud, resolution_m, nullptr, options);
}

PairSearchResult PaperReferenceSearchSubset(const base::PointCloud& cloud, double resolution_m,
                                            const std::vector<int>& queries, const PairSearchOptions& options) {
  return Reference(cloud, resolution_m, &queries, options);
}

PairSearchResult FastPairSearch(const base::PointCloud& cloud, double resolution_m, int threads,
                                const PairSearchOptions& options) {
  const auto t0 = Clock::now();
  CheckSearchable(cloud);
  CheckOptions(options);
  PairSearchResult r;
  r.resolution_m = ResolveResolution(cloud, resolution_m);
  r.radius_m = options.radius_factor * r.resolution_m;
  const Prepared P = Prepare(cloud, r.radius_m, options, /*arrays=*/false);
  const int n = static_cast<int>(cloud.size());
  r.partner.assign(n, -1);
  r.cos_angle.assign(n, 2.0);
  const int nt = std::max(1, std::min(threads, 64));
  const Tree tree = BuildTree(cloud, r.radius_m * (1.0 + 1e-6) + 1e-12, nt);

  // packets handed out in fixed chunks; each point's result depends on that
  // point only, so the output is the same for any thread count
  const int kChunk = 8;  // packets per hand-out
  const int packets = (n + kPacket - 1) / kPacket;
  std::atomic<int> next{0};
  std::atomic<uint64_t> tested{0};
  auto worker = [&] {
    uint64_t local = 0;
    int best_j[kPacket];
    double best_c[kPacket];
    for (;;) {
      const int begin = next.fetch_add(kChunk);
      if (begin >= packets) break;
      const int end = std::min(packets, begin + kChunk);
      for (int pk = begin; pk < end; ++pk) {
        const Leaf q{pk * kPacket, std::min(n, (pk + 1) * kPacket)};
        QueryLeaf(tree, P, q, options, best_j, best_c, local);
        for (int k = 0; k < q.end - q.begin; ++k) {
          const int i = tree.pts[q.begin + k].id;
          r.partner[i] = best_j[k];
          r.cos_angle[i] = best_j[k] >= 0 ? best_c[k] : 2.0;
        }
      }
    }
    tested += local;
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < nt; ++t) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();
  r.pairs_tested = tested.load();
  Reduce(r);
  r.seconds = SecondsSince(t0);
  return r;
}

}  // namespace graspsim

namespace graspsim {

namespace {

constexpr size_t kMinPlanPoints = 10;
constexpr double kPaperMinAngle = 3.12;
// EstimateNormals' default neighbourhood: 3 x the mean nearest-neighbour spacing
constexpr double kNormalRadiusFactor = 3.0;

// the working cloud: finite points with usable normals, and their indices
// in the caller's cloud
struct Working {
  base::PointCloud cloud;
  std::vector<int> original;
};

Working PrepareNormals(const base::PointCloud& in, double resolution_m, const NeighbourIndex* index,
                       const NeighbourLists* nearest, int threads, PlanStats& st) {
  Working w;
  w.cloud = in;
  if (in.has_normals()) {
    st.normals_orientation = "given";
  } else {
    // estimate (PCL), then orient outward
    NormalParams np;
    np.threads = threads;
    np.radius_m = kNormalRadiusFactor * resolution_m;  // EstimateNormals' default, already measured
    np.index = index;
    const bool per_point = in.viewpoints.size() == in.size();
    // an image of points is one sensor's view: integral-image normals
    // (EstimateNormals' organized path), facing the sensor; no MST
    const bool image = !per_point && base::IsOrganized(in);
    np.orientation = per_point || image ? NormalOrientation::kTowardsViewpoint : NormalOrientation::kAwayFromCentroid;
    auto t0 = Clock::now();
    EstimateNormals(w.cloud, np);
    st.normals_seconds = SecondsSince(t0);
    t0 = Clock::now();
    if (!per_point && !image) {
      OrientParams op;
      op.threads = threads;
      op.nearest = nearest;
      OrientNormalsOutward(w.cloud, op);
    }
    st.orient_seconds = per_point || image ? 0.0 : SecondsSince(t0);
    st.normals_estimated = true;
    st.normals_orientation = per_point ? "viewpoints" : image ? "image" : "mst";
  }
  // drop points whose estimated normal is undefined (too few neighbours)
  base::PointCloud kept;
  kept.sensor_origin = w.cloud.sensor_origin;
  for (size_t i = 0; i < w.cloud.size(); ++i) {
    const Eigen::Vector3f& n = w.cloud.normals[i];
    if (!n.allFinite() || n.squaredNorm() < 1e-12f || !w.cloud.points[i].allFinite()) continue;
    kept.points.push_back(w.cloud.points[i]);
    kept.normals.push_back(n);
    w.original.push_back(static_cast<int>(i));
  }
  w.cloud = std::move(kept);
  return w;
}

// Paper mode: the points on edges and vertices (surface variation above
// params.paper_max_curvature) have no surface normal for the paper's
// criterion; they leave the working cloud.
void LeaveOutEdges(Working& w, double radius_m, const PlanParams& params, PlanStats& st) {
  if (params.paper_max_curvature <= 0.0) return;
  const std::vector<float> sv = SurfaceVariation(w.cloud, radius_m, params.threads);
  Working kept;
  kept.cloud.sensor_origin = w.cloud.sensor_origin;
  for (size_t i = 0; i < w.cloud.size(); ++i) {
    if (!(sv[i] <= params.paper_max_curvature)) continue;
    kept.cloud.points.push_back(w.cloud.points[i]);
    kept.cloud.normals.push_back(w.cloud.normals[i]);
    kept.original.push_back(w.original[i]);
  }
  st.edge_points = w.cloud.size() - kept.cloud.size();
  w = std::move(kept);
}

// the output set of a plan before its grasps are added
base::GraspSet EmptyGraspSet(const PlanParams& params, double resolution_m) {
  base::GraspSet set;
  set.frame = params.frame;
  set.mode = params.mode;
  set.seed = params.seed;
  set.resolution_m = resolution_m;
  return set;
}

struct PairCandidate {
  int i = -1, j = -1;  // working indices
  double score = 0.0;
  Eigen::Vector3d mid, axis;
};

}  // namespace

void PlanParams::Validate() const {
  const std::string src = "plan";
  if (mode != "ranked" && mode != "paper")
    throw base::InputError(src, "mode must be 'ranked' or 'paper', got '" + mode + "'");
  if (search != "fast" && search != "reference")
    throw base::InputError(src, "search must be 'fast' or 'reference', got '" + search + "'");
  namespace f = plan_field;
  if (top < 1) throw base::InputError(f::kTop, "must be at least 1, got " + std::to_string(top));
  if (!std::isfinite(friction) || !(friction > 0.0))
    throw base::InputError(f::kFriction, "must be a positive number, got " + base::FormatG(friction));
  if (!std::isfinite(min_angle_rad) || min_angle_rad < 0.0 || min_angle_rad >= M_PI)
    throw base::InputError(f::kMinAngle, "must be in [0, pi) rad, got " + base::FormatG(min_angle_rad));
  if (!std::isfinite(max_width_m) || !(max_width_m > 0.0))
    throw base::InputError(f::kMaxWidth, "must be positive (the hand's opening, m), got " + base::FormatG(max_width_m));
  if (!std::isfinite(min_width_m) || min_width_m < 0.0)
    throw base::InputError(f::kMinWidth, "must be non-negative, got " + base::FormatG(min_width_m));
  if (min_width_m >= max_width_m)
    throw base::InputError(f::kMinWidth, base::FormatG(min_width_m) + " m must be below " + f::kMaxWidth +
                                             " (the hand's opening) " + base::FormatG(max_width_m) + " m");
  if (threads < 1) throw base::InputError(src, "threads must be at least 1");
  if (!std::isfinite(radius_factor) || !(radius_factor > 0.0))
    throw base::InputError(src, "radius factor must be positive, got " + base::FormatG(radius_factor));
  if (!(nms_distance_m >= 0.0) || !(nms_angle_rad >= 0.0))
    throw base::InputError(src, "NMS thresholds must be non-negative");
  if (approach_samples < 4) throw base::InputError(src, "approach samples must be at least 4");
  if (!(approach_corridor_m > 0.0)) throw base::InputError(src, "approach corridor must be positive");
  if (!std::isfinite(paper_max_curvature) || paper_max_curvature < 0.0)
    throw base::InputError(f::kMaxCurvature,
                           "must be a non-negative number, got " + base::FormatG(paper_max_curvature));
}

Eigen::Vector3d ChooseApproach(const base::PointCloud& cloud_C, const Eigen::Vector3d& p, const Eigen::Vector3d& t,
                               int samples, double corridor_m) {
  const Eigen::Vector3d x = (t - p).normalized();
  // an orthonormal basis (e1, e2) of the plane perpendicular to x
  int least = 0;
  for (int a = 1; a < 3; ++a)
    if (std::abs(x[a]) < std::abs(x[least])) least = a;
  const Eigen::Vector3d e1 = x.cross(Eigen::Vector3d::Unit(least)).normalized();
  const Eigen::Vector3d e2 = x.cross(e1);
  const Eigen::Vector3d mid = 0.5 * (p + t);

  // each point in the (e1, e2) plane, in bands of decreasing distance r from
  // the axis (a counting sort): a point adds at most r to an extent, so each
  // direction's scan stops at the first band whose points cannot raise it
  const size_t n = cloud_C.size();
  std::vector<Eigen::Vector2d> plane(n);
  std::vector<double> r(n);
  double r_max = 0.0;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d d = cloud_C.points[i].cast<double>() - mid;
    plane[i] = Eigen::Vector2d(d.dot(e1), d.dot(e2));
    r[i] = plane[i].norm();
    r_max = std::max(r_max, r[i]);
  }
  constexpr int kBands = 64;
  auto band_of = [&](double ri) {
    return r_max > 0.0 ? std::min(kBands - 1, static_cast<int>(kBands * (1.0 - ri / r_max))) : 0;
  };
  std::vector<int> band_start(kBands + 1, 0);
  for (size_t i = 0; i < n; ++i) ++band_start[band_of(r[i]) + 1];
  for (int b = 0; b < kBands; ++b) band_start[b + 1] += band_start[b];
  std::vector<Eigen::Vector2d> ab(n);
  {
    std::vector<int> fill(band_start.begin(), band_start.end() - 1);
    for (size_t i = 0; i < n; ++i) ab[fill[band_of(r[i])]++] = plane[i];
  }

  // the direction along which the corridor's points extend least
  double best = std::numeric_limits<double>::infinity();
  Eigen::Vector3d best_z = e1;
  for (int s = 0; s < samples; ++s) {
    const double th = 2.0 * M_PI * s / samples;
    const double c = std::cos(th), sn = std::sin(th);
    double extent = 0.0;
    for (int b = 0; b < kBands; ++b) {
      // the band's points lie within r_max * (1 - b / kBands) of the axis
      // (with a margin for the rounding of band_of)
      if (r_max * (1.0 - static_cast<double>(b) / kBands) * (1.0 + 1e-9) <= extent) break;
      for (int k = band_start[b]; k < band_start[b + 1]; ++k) {
        const Eigen::Vector2d& v = ab[k];
        const double across = v.x() * sn - v.y() * c;  // along y = z x x
        if (std::abs(across) > corridor_m) continue;
        extent = std::max(extent, v.x() * c + v.y() * sn);
      }
    }
    if (extent < best) {
      best = extent;
      best_z = c * e1 + sn * e2;
    }
  }
  return best_z.normalized();
}

base::GraspSet PlanGrasps(const base::PointCloud& cloud_C, const PlanParams& params, PlanStats* stats_out) {
  const auto t0 = Clock::now();
  params.Validate();
  PlanStats st;
  st.points = cloud_C.size();

  // input checks
  if (cloud_C.empty()) throw base::InputError("cloud", "is empty");
  if (cloud_C.size() < kMinPlanPoints)
    throw base::InputError("cloud", "has " + std::to_string(cloud_C.size()) + " points; planning needs at least " +
                                        std::to_string(kMinPlanPoints));
  // an image of points without normals may have pixels without a return
  const bool image = base::IsOrganized(cloud_C) && !cloud_C.has_normals();
  for (size_t i = 0; i < cloud_C.size() && !image; ++i)
    if (!cloud_C.points[i].allFinite())
      throw base::InputError("cloud", "point " + std::to_string(i) + " is not finite (remove non-finite points first)");
  if (cloud_C.has_normals()) {
    if (cloud_C.normals.size() != cloud_C.size())
      throw base::InputError("cloud", "has a normal count unlike its point count");
    for (size_t i = 0; i < cloud_C.size(); ++i)
      if (!cloud_C.normals[i].allFinite() || cloud_C.normals[i].squaredNorm() < 1e-12f)
        throw base::InputError("cloud", "normal " + std::to_string(i) + " is not finite or zero");
  }
  // the resolution; when normals must be estimated, from the k-nearest lists
  // the MST orientation needs too, through one index that also serves the
  // normals' radius queries
  const auto t_res = Clock::now();
  std::unique_ptr<NeighbourIndex> index;
  NeighbourLists nearest;
  double res = 0.0;
  if (cloud_C.has_normals() || image) {
    res = MeanNearestNeighbourSpacing(cloud_C);  // (over the finite points)
  } else {
    index = std::make_unique<NeighbourIndex>(cloud_C.points);
    nearest = index->Nearest(OrientParams{}.k + 1, params.threads, &res);
  }
  st.resolution_seconds = SecondsSince(t_res);
  if (!(res > 0.0)) throw base::InputError("cloud", "resolution is zero (all points coincide)");

  // outward normals
  Working w = PrepareNormals(cloud_C, res, index.get(), &nearest, params.threads, st);
  if (w.cloud.size() < 2) throw base::InputError("cloud", "too few points with a defined normal");
  const bool paper = params.mode == "paper";
  if (paper) LeaveOutEdges(w, kNormalRadiusFactor * res, params, st);
  const base::PointCloud& C = w.cloud;
  const int n = static_cast<int>(C.size());
  if (n < 2) {  // paper mode, every point on an edge: nothing to search
    base::GraspSet none = EmptyGraspSet(params, res);
    st.verdict = "every point lies on an edge or a vertex (surface variation above " +
                 base::FormatG(params.paper_max_curvature) + ")";
    none.seconds = SecondsSince(t0);
    if (stats_out) *stats_out = st;
    return none;
  }

  // the pair search
  PairSearchOptions so;
  so.radius_factor = params.radius_factor;
  if (paper) {
    // a pair is two surface patches: p's neighbours within the normal radius share its normal estimate
    so.min_width_m = kNormalRadiusFactor * res;
  } else {
    so.min_width_m = params.min_width_m;
    so.max_width_m = params.max_width_m;
    so.inward_only = true;
  }
  const PairSearchResult sr =
      params.search == "reference" ? PaperReferenceSearch(C, res, so) : FastPairSearch(C, res, params.threads, so);
  st.radius_m = sr.radius_m;
  st.search_seconds = sr.seconds;
  st.best_angle_rad = sr.best_angle_rad;

  // acceptance: the friction cone, or the normals' angle
  const double min_angle = params.min_angle_rad > 0 ? params.min_angle_rad : (paper ? kPaperMinAngle : 0.0);
  const double cone = min_angle > 0 ? 0.0 : std::atan(params.friction);
  st.cone_half_angle_rad = cone;
  st.min_angle_rad = min_angle;

  // centre of mass estimate and object size for the score
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  Eigen::Vector3d lo = C.points[0].cast<double>(), hi = lo;
  for (const auto& q : C.points) {
    centroid += q.cast<double>();
    lo = lo.cwiseMin(q.cast<double>());
    hi = hi.cwiseMax(q.cast<double>());
  }
  centroid /= n;
  st.centroid_C = centroid;
  // a sanity figure for given normals: outward ones mostly point away from the centroid
  size_t away = 0;
  for (int i = 0; i < n; ++i)
    if ((C.points[i].cast<double>() - centroid).dot(C.normals[i].cast<double>()) > 0.0) ++away;
  st.away_from_centroid_fraction = static_cast<double>(away) / n;
  const double half_diag = std::max(1e-9, 0.5 * (hi - lo).norm());

  // accepted pairs with their scores
  std::vector<PairCandidate> cands;
  for (int i = 0; i < n; ++i) {
    const int j = sr.partner[i];
    if (j < 0) continue;
    ++st.pairs_found;
    if (paper && i != sr.best_p) continue;
    const Eigen::Vector3d p = C.points[i].cast<double>(), t = C.points[j].cast<double>();
    const Eigen::Vector3d np = C.normals[i].cast<double>().normalized(), nt = C.normals[j].cast<double>().normalized();
    const double width = (t - p).norm();
    if (!(width > 0.0)) continue;
    const Eigen::Vector3d u = (t - p) / width;
    const double alpha = PairAngle(sr.cos_angle[i]);
    double margin = 0.0;
    if (min_angle > 0) {
      if (!(alpha > min_angle)) continue;
      margin = (alpha - min_angle) / (M_PI - min_angle);
    } else {
      // the axis p->t inside both friction cones (inward normals -n)
      const double ang_p = std::acos(std::min(1.0, std::max(-1.0, -np.dot(u))));
      const double ang_t = std::acos(std::min(1.0, std::max(-1.0, nt.dot(u))));
      const double worst = std::max(ang_p, ang_t);
      if (!(worst <= cone)) continue;
      margin = 1.0 - worst / cone;
    }
    if (!paper && (width < params.min_width_m || width > params.max_width_m)) continue;
    // distance of the pair axis from the centre of mass
    const Eigen::Vector3d d = centroid - p;
    const double axis_dist = (d - d.dot(u) * u).norm();
    const double com_term = 1.0 - std::min(1.0, axis_dist / half_diag);
    PairCandidate c;
    c.i = i;
    c.j = j;
    c.score = 0.5 * margin + 0.5 * com_term;
    c.mid = 0.5 * (p + t);
    c.axis = u;
    cands.push_back(c);
  }
  st.pairs_accepted = cands.size();

  // rank, then non-maximum suppression on midpoint and (unsigned) axis
  std::sort(cands.begin(), cands.end(), [](const PairCandidate& a, const PairCandidate& b) {
    if (a.score != b.score) return a.score > b.score;
    if (a.i != b.i) return a.i < b.i;
    return a.j < b.j;
  });
  const double cos_nms = std::cos(params.nms_angle_rad);
  std::vector<PairCandidate> chosen;
  const size_t want = paper ? 1 : static_cast<size_t>(params.top);
  for (const auto& c : cands) {
    if (chosen.size() >= want) break;
    bool dup = false;
    for (const auto& s : chosen)
      if ((c.mid - s.mid).norm() < params.nms_distance_m && std::abs(c.axis.dot(s.axis)) >= cos_nms) {
        dup = true;
        break;
      }
    if (!dup) chosen.push_back(c);
  }

  // the grasps: frame, approach, thumb on p and fingers on t
  base::GraspSet out = EmptyGraspSet(params, res);
  const auto t_approach = Clock::now();
  // each grasp's approach scans the whole cloud: one task per grasp
  std::vector<Eigen::Vector3d> approach(chosen.size());
  ParallelFor(static_cast<int>(chosen.size()), params.threads, [&](int k) {
    approach[k] = ChooseApproach(C, C.points[chosen[k].i].cast<double>(), C.points[chosen[k].j].cast<double>(),
                                 params.approach_samples, params.approach_corridor_m);
  });
  for (size_t k = 0; k < chosen.size(); ++k) {
    const PairCandidate& c = chosen[k];
    base::Grasp g;
    g.p = C.points[c.i].cast<double>();
    g.t = C.points[c.j].cast<double>();
    g.normal_p = C.normals[c.i].cast<double>().normalized();
    g.normal_t = C.normals[c.j].cast<double>().normalized();
    g.angle_rad = PairAngle(sr.cos_angle[c.i]);
    g.width_m = (g.t - g.p).norm();
    g.approach = approach[k];
    g.X_CG = base::GraspFrame(g.p, g.t, g.approach);
    g.score = paper ? g.angle_rad : c.score;
    g.index_p = w.original[c.i];
    g.index_t = w.original[c.j];
    out.grasps.push_back(g);
  }
  st.approach_seconds = SecondsSince(t_approach);
  out.graspable = !out.grasps.empty();

  // one-line verdict
  std::ostringstream v;
  if (out.graspable) {
    v << out.grasps.size() << " grasp(s); best width " << out.grasps[0].width_m << " m, angle "
      << out.grasps[0].angle_rad << " rad";
  } else if (!sr.found()) {
    v << (paper ? "no point has a partner on its normal line"
                : "no antipodal pair within the hand's opening [" + base::FormatG(params.min_width_m) + ", " +
                      base::FormatG(params.max_width_m) + "] m");
  } else if (min_angle > 0) {
    v << "best pair angle " << sr.best_angle_rad << " rad is not above " << min_angle << " rad";
  } else {
    v << "no pair within the widths lies in the friction cone (mu " << params.friction << ", half-angle " << cone
      << " rad)";
  }
  st.verdict = v.str();
  out.seconds = SecondsSince(t0);
  if (stats_out) *stats_out = st;
  return out;
}

}  // namespace graspsim
