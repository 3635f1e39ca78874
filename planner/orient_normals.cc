#include "planner/orient_normals.h"

#include <pcl/kdtree/kdtree_flann.h>

#include <algorithm>
#include <cmath>
#include <queue>
#include <tuple>

#include "base/error.h"
#include "planner/pcl_bridge.h"

namespace graspsim {

namespace {

bool Usable(const PointCloud& c, size_t i) {
  return c.points[i].allFinite() && c.normals[i].allFinite() && c.normals[i].squaredNorm() > 1e-12f;
}

}  // namespace

size_t OrientNormalsOutward(PointCloud& cloud, const OrientParams& params) {
  if (cloud.normals.size() != cloud.size()) throw InputError("normals", "cloud has no normals to orient");
  const size_t n = cloud.size();
  if (n == 0) return 0;
  QuietPcl();

  // the points with usable normals, and a kd-tree over them
  std::vector<int> ids;
  for (size_t i = 0; i < n; ++i)
    if (Usable(cloud, i)) ids.push_back(static_cast<int>(i));
  if (ids.size() < 2) return 0;
  auto xyz = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  xyz->resize(ids.size());
  for (size_t a = 0; a < ids.size(); ++a) (*xyz)[a].getVector3fMap() = cloud.points[ids[a]];
  xyz->width = static_cast<uint32_t>(ids.size());
  xyz->height = 1;
  xyz->is_dense = true;
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setSortedResults(true);
  tree.setInputCloud(xyz);

  // symmetric k-nearest-neighbour graph (local indices)
  const int k = std::max(2, std::min<int>(params.k, static_cast<int>(ids.size()) - 1));
  std::vector<std::vector<int>> adj(ids.size());
  std::vector<int> nn;
  std::vector<float> d2;
  for (size_t a = 0; a < ids.size(); ++a) {
    tree.nearestKSearch((*xyz)[a], k + 1, nn, d2);
    for (int b : nn) {
      if (b == static_cast<int>(a)) continue;
      adj[a].push_back(b);
      adj[b].push_back(static_cast<int>(a));
    }
  }
  for (auto& v : adj) {
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
  }

  auto cost = [&](int a, int b) {
    const Eigen::Vector3d na = cloud.normals[ids[a]].cast<double>().normalized();
    const Eigen::Vector3d nb = cloud.normals[ids[b]].cast<double>().normalized();
    const Eigen::Vector3d d = (cloud.points[ids[b]] - cloud.points[ids[a]]).cast<double>();
    const double len = d.norm();
    const double across = len > 0 ? std::abs(d.dot(na)) / len : 0.0;
    return (1.0 - std::abs(na.dot(nb))) + across;
  };

  // Prim's minimum spanning tree per connected component, flipping children
  // to agree with their parent; ties broken by the node index (deterministic)
  size_t flipped = 0;
  std::vector<char> done(ids.size(), 0);
  using Item = std::tuple<double, int, int>;  // cost, node, parent
  for (size_t start = 0; start < ids.size(); ++start) {
    if (done[start]) continue;
    std::vector<int> component;
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap;
    heap.emplace(0.0, static_cast<int>(start), -1);
    while (!heap.empty()) {
      const auto [c, node, parent] = heap.top();
      heap.pop();
      if (done[node]) continue;
      done[node] = 1;
      component.push_back(node);
      if (parent >= 0) {
        Eigen::Vector3f& nc = cloud.normals[ids[node]];
        if (nc.dot(cloud.normals[ids[parent]]) < 0.f) {
          nc = -nc;
          ++flipped;
        }
      }
      for (int b : adj[node])
        if (!done[b]) heap.emplace(cost(node, b), b, node);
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

double FractionAgreeing(const PointCloud& cloud, const std::vector<Eigen::Vector3f>& reference_normals) {
  if (cloud.normals.size() != reference_normals.size() || reference_normals.empty()) return 0.0;
  size_t agree = 0;
  for (size_t i = 0; i < reference_normals.size(); ++i)
    if (cloud.normals[i].dot(reference_normals[i]) > 0.f) ++agree;
  return static_cast<double>(agree) / static_cast<double>(reference_normals.size());
}

}  // namespace graspsim
