#include "planner/orient_normals.h"

#include <algorithm>
#include <cmath>

#include "base/error.h"
#include "planner/neighbours.h"

namespace graspsim {

namespace {

bool Usable(const base::PointCloud& c, size_t i) {
  return c.points[i].allFinite() && c.normals[i].allFinite() && c.normals[i].squaredNorm() > 1e-12f;
}

}  // namespace

size_t OrientNormalsOutward(base::PointCloud& cloud, const OrientParams& params) {
  if (cloud.normals.size() != cloud.size()) throw base::InputError("normals", "cloud has no normals to orient");
  const size_t n = cloud.size();
  if (n == 0) return 0;

  // the points with usable normals
  std::vector<int> ids;
  for (size_t i = 0; i < n; ++i)
    if (Usable(cloud, i)) ids.push_back(static_cast<int>(i));
  if (ids.size() < 2) return 0;
  std::vector<Eigen::Vector3f> pts(ids.size());
  for (size_t a = 0; a < ids.size(); ++a) pts[a] = cloud.points[ids[a]];

  // symmetric k-nearest-neighbour graph (local indices), from one batch of
  // kd-tree queries
  const int k = std::max(2, std::min<int>(params.k, static_cast<int>(ids.size()) - 1));
  const bool given = params.nearest && params.nearest->size() == n;
  const bool reuse = given && ids.size() == n;
  NeighbourLists searched;
  if (given && !reuse) {
    // the given lists in local indices, without the points whose normal is
    // unusable (those few lists are shorter than k + 1)
    std::vector<int> local(n, -1);
    for (size_t a = 0; a < ids.size(); ++a) local[ids[a]] = static_cast<int>(a);
    searched.offsets.assign(ids.size() + 1, 0);
    for (size_t a = 0; a < ids.size(); ++a) {
      for (const int* it = params.nearest->begin(ids[a]); it != params.nearest->end(ids[a]); ++it)
        if (local[*it] >= 0) searched.indices.push_back(local[*it]);
      searched.offsets[a + 1] = searched.indices.size();
    }
  } else if (!reuse) {
    searched = NearestNeighbours(pts, k + 1, params.threads);
  }
  const NeighbourLists& knn = reuse ? *params.nearest : searched;
  // the first k + 1 of a list (longer lists may be given)
  auto near = [&](int a) { return std::make_pair(knn.begin(a), knn.begin(a) + std::min<size_t>(knn.count(a), k + 1)); };
  // the graph's edges, each once (a < b): the k nearest of a, and those of
  // b's k nearest not already among a's
  const int m = static_cast<int>(ids.size());
  std::vector<Eigen::Vector3d> unit(ids.size());
  for (size_t a = 0; a < ids.size(); ++a) unit[a] = cloud.normals[ids[a]].cast<double>().normalized();
  auto cost = [&](int a, int b) {
    const Eigen::Vector3d& na = unit[a];
    const Eigen::Vector3d& nb = unit[b];
    const Eigen::Vector3d d = (pts[b] - pts[a]).cast<double>();
    const double len = d.norm();
    // symmetric (either end's normal may be the one the edge leaves along)
    const double across = len > 0 ? std::max(std::abs(d.dot(na)), std::abs(d.dot(nb))) / len : 0.0;
    return (1.0 - std::abs(na.dot(nb))) + across;
  };
  struct Edge {
    double cost;
    int a, b;
  };
  auto before = [](const Edge& x, const Edge& y) {
    if (x.cost != y.cost) return x.cost < y.cost;
    if (x.a != y.a) return x.a < y.a;
    return x.b < y.b;
  };
  // each chunk of nodes lists and sorts its edges (in parallel); the sorted
  // chunks are then merged. (cost, a, b) is a strict total order, so the
  // result is the same for any number of chunks.
  const int chunks = std::max(1, std::min(params.threads, m / 4096 + 1));
  std::vector<std::vector<Edge>> part(chunks);
#pragma omp parallel for num_threads(chunks) schedule(static)
  for (int c = 0; c < chunks; ++c) {
    const int a_begin = static_cast<int>(static_cast<long long>(m) * c / chunks);
    const int a_end = static_cast<int>(static_cast<long long>(m) * (c + 1) / chunks);
    std::vector<Edge>& edges = part[c];
    edges.reserve(static_cast<size_t>(a_end - a_begin) * k);
    for (int a = a_begin; a < a_end; ++a)
      for (auto [it, end] = near(a); it != end; ++it) {
        const int b = *it;
        if (b == a) continue;
        const auto [b_begin, b_end] = near(b);
        if (b < a && std::find(b_begin, b_end, a) != b_end) continue;  // listed from b
        const int lo = std::min(a, b), hi = std::max(a, b);
        edges.push_back({cost(lo, hi), lo, hi});
      }
    std::sort(edges.begin(), edges.end(), before);
  }
  // Kruskal's minimum spanning forest; ties broken by the nodes' indices
  // (deterministic). The same tree as Prim's; sorting the edge list once is
  // several times faster than Prim's heap of every node's edges.
  std::vector<Edge> edges = std::move(part[0]);
  for (int c = 1; c < chunks; ++c) {
    const size_t mid = edges.size();
    edges.insert(edges.end(), part[c].begin(), part[c].end());
    std::inplace_merge(edges.begin(), edges.begin() + mid, edges.end(), before);
  }
  std::vector<int> root(m);
  for (int a = 0; a < m; ++a) root[a] = a;
  auto find = [&](int a) {
    while (root[a] != a) a = root[a] = root[root[a]];
    return a;
  };
  std::vector<int> degree(m + 1, 0);
  std::vector<Edge> tree_edges;
  tree_edges.reserve(m);
  for (const Edge& e : edges) {
    const int ra = find(e.a), rb = find(e.b);
    if (ra == rb) continue;
    root[std::max(ra, rb)] = std::min(ra, rb);
    tree_edges.push_back(e);
    ++degree[e.a];
    ++degree[e.b];
  }
  // the forest as adjacency lists (compressed rows)
  std::vector<int> first(m + 1, 0);
  for (int a = 0; a < m; ++a) first[a + 1] = first[a] + degree[a];
  std::vector<int> fill(first.begin(), first.end() - 1), next(2 * tree_edges.size());
  for (const Edge& e : tree_edges) {
    next[fill[e.a]++] = e.b;
    next[fill[e.b]++] = e.a;
  }

  // each tree from its lowest-index node: children flipped to agree with
  // their parent
  size_t flipped = 0;
  std::vector<char> done(ids.size(), 0);
  for (int start = 0; start < m; ++start) {
    if (done[start]) continue;
    std::vector<int> component{start};
    done[start] = 1;
    for (size_t q = 0; q < component.size(); ++q) {
      const int node = component[q];
      const Eigen::Vector3f& np = cloud.normals[ids[node]];
      for (int e = first[node]; e < first[node + 1]; ++e) {
        const int child = next[e];
        if (done[child]) continue;
        done[child] = 1;
        Eigen::Vector3f& nc = cloud.normals[ids[child]];
        if (nc.dot(np) < 0.f) {
          nc = -nc;
          ++flipped;
        }
        component.push_back(child);
      }
    }

    // the component's extreme points vote on its global sign
    double vote = 0.0;
    for (int axis = 0; axis < 3; ++axis) {
      int lo = component[0], hi = component[0];
      for (int a : component) {
        const float v = cloud.points[ids[a]][axis];
        if (v < cloud.points[ids[lo]][axis]) lo = a;
        if (v > cloud.points[ids[hi]][axis]) hi = a;
      }
      vote += cloud.normals[ids[hi]][axis];
      vote -= cloud.normals[ids[lo]][axis];
    }
    if (vote < 0.0) {
      for (int a : component) cloud.normals[ids[a]] = -cloud.normals[ids[a]];
      flipped += component.size();
    }
  }
  return flipped;
}

double FractionAgreeing(const base::PointCloud& cloud, const std::vector<Eigen::Vector3f>& reference_normals) {
  if (cloud.normals.size() != reference_normals.size() || reference_normals.empty()) return 0.0;
  size_t agree = 0;
  for (size_t i = 0; i < reference_normals.size(); ++i)
    if (cloud.normals[i].dot(reference_normals[i]) > 0.f) ++agree;
  return static_cast<double>(agree) / static_cast<double>(reference_normals.size());
}

}  // namespace graspsim
