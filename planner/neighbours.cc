#include "planner/neighbours.h"

#include <pcl/search/flann_search.h>

#include <algorithm>
#include <cmath>

#include "planner/pcl_bridge.h"

namespace graspsim {

struct NeighbourIndex::Impl {
  size_t size = 0;
  pcl::PointCloud<pcl::PointXYZ>::Ptr xyz = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  std::vector<int> original;  // index in the list of each indexed point
  mutable pcl::search::FlannSearch<pcl::PointXYZ> tree{true};

  // query(queries, results, squared distances) over `threads` contiguous
  // chunks. One batch query per chunk: FLANN enters an OpenMP region per
  // call, which costs a futex system call (about 3 us per query on shared
  // VMs, more than a small search itself), so per-point queries are avoided.
  // The chunks run on OpenMP's team (PCL's estimators leave it spinning;
  // threads of our own would compete with it); FLANN's nested regions then
  // run serially.
  template <typename Query>
  NeighbourLists Batched(int threads, bool sorted, double* spacing, Query query) const {
    NeighbourLists out;
    out.offsets.assign(size + 1, 0);
    if (spacing) *spacing = 0.0;
    const int n = static_cast<int>(xyz->size());
    if (n == 0) return out;
    tree.setSortedResults(sorted);
    const int chunks = std::max(1, std::min(threads, n / 1024 + 1));
    std::vector<std::vector<pcl::Indices>> found(chunks);
    std::vector<double> nearest_other(spacing ? n : 0, 0.0);  // summed in order below
#pragma omp parallel for num_threads(chunks) schedule(static)
    for (int c = 0; c < chunks; ++c) {
      const int begin = static_cast<int>(static_cast<long long>(n) * c / chunks);
      const int end = static_cast<int>(static_cast<long long>(n) * (c + 1) / chunks);
      // the chunk's points as a cloud of their own: PCL 1.13's batch queries
      // with an index list size their query matrix by the whole cloud (and
      // read past their copy of the queries), so no index list is passed
      pcl::PointCloud<pcl::PointXYZ> queries;
      queries.assign(xyz->begin() + begin, xyz->begin() + end, end - begin);
      queries.is_dense = true;
      std::vector<std::vector<float>> d2;
      query(queries, found[c], d2);
      if (spacing)
        for (size_t a = 0; a < d2.size(); ++a)
          if (d2[a].size() >= 2) nearest_other[begin + a] = std::sqrt(static_cast<double>(d2[a][1]));
    }
    // flat lists in the order of the point list
    std::vector<const pcl::Indices*> of(size, nullptr);
    for (int c = 0; c < chunks; ++c) {
      const int begin = static_cast<int>(static_cast<long long>(n) * c / chunks);
      for (size_t a = 0; a < found[c].size(); ++a) of[original[begin + a]] = &found[c][a];
    }
    for (size_t i = 0; i < size; ++i) out.offsets[i + 1] = out.offsets[i] + (of[i] ? of[i]->size() : 0);
    out.indices.resize(out.offsets[size]);
    for (size_t i = 0; i < size; ++i)
      if (of[i]) {
        int* dst = out.indices.data() + out.offsets[i];
        for (const auto local : *of[i]) *dst++ = original[local];
      }
    if (spacing && n >= 2) {
      double sum = 0.0;  // in point order: the same sum for any thread count
      for (double v : nearest_other) sum += v;
      *spacing = sum / static_cast<double>(n);
    }
    return out;
  }
};

NeighbourIndex::NeighbourIndex(const std::vector<Eigen::Vector3f>& points) : impl_(std::make_unique<Impl>()) {
  QuietPcl();
  impl_->size = points.size();
  impl_->xyz->reserve(points.size());
  for (size_t i = 0; i < points.size(); ++i)
    if (points[i].allFinite()) {
      impl_->xyz->push_back(pcl::PointXYZ(points[i].x(), points[i].y(), points[i].z()));
      impl_->original.push_back(static_cast<int>(i));
    }
  impl_->xyz->width = static_cast<uint32_t>(impl_->xyz->size());
  impl_->xyz->height = 1;
  impl_->xyz->is_dense = true;
  if (!impl_->xyz->empty()) impl_->tree.setInputCloud(impl_->xyz);
}

NeighbourIndex::~NeighbourIndex() = default;

size_t NeighbourIndex::size() const { return impl_->size; }

NeighbourLists NeighbourIndex::Radius(double radius_m, int threads) const {
  return impl_->Batched(
      threads, /*sorted=*/false, nullptr,
      [&](const pcl::PointCloud<pcl::PointXYZ>& q, std::vector<pcl::Indices>& idx,
          std::vector<std::vector<float>>& d2) { impl_->tree.radiusSearch(q, pcl::Indices(), radius_m, idx, d2); });
}

NeighbourLists NeighbourIndex::Nearest(int k, int threads, double* spacing_m) const {
  const int kk = static_cast<int>(std::min<size_t>(std::max(1, k), impl_->xyz->size()));
  return impl_->Batched(
      threads, /*sorted=*/true, spacing_m,
      [&](const pcl::PointCloud<pcl::PointXYZ>& q, std::vector<pcl::Indices>& idx,
          std::vector<std::vector<float>>& d2) { impl_->tree.nearestKSearch(q, pcl::Indices(), kk, idx, d2); });
}

std::vector<int> NeighbourIndex::NearestTo(const std::vector<Eigen::Vector3f>& queries) const {
  std::vector<int> out(queries.size(), -1);
  if (impl_->xyz->empty()) return out;
  pcl::PointCloud<pcl::PointXYZ> q;
  std::vector<size_t> at;  // query of each finite point
  for (size_t i = 0; i < queries.size(); ++i)
    if (queries[i].allFinite()) {
      q.push_back(pcl::PointXYZ(queries[i].x(), queries[i].y(), queries[i].z()));
      at.push_back(i);
    }
  if (q.empty()) return out;
  q.is_dense = true;
  std::vector<pcl::Indices> idx;
  std::vector<std::vector<float>> d2;
  impl_->tree.setSortedResults(true);
  impl_->tree.nearestKSearch(q, pcl::Indices(), 1, idx, d2);
  for (size_t a = 0; a < at.size(); ++a)
    if (!idx[a].empty()) out[at[a]] = impl_->original[idx[a][0]];
  return out;
}

NeighbourLists RadiusNeighbours(const std::vector<Eigen::Vector3f>& points, double radius_m, int threads) {
  return NeighbourIndex(points).Radius(radius_m, threads);
}

NeighbourLists NearestNeighbours(const std::vector<Eigen::Vector3f>& points, int k, int threads) {
  return NeighbourIndex(points).Nearest(k, threads);
}

}  // namespace graspsim
