#pragma once
/// Neighbour lists of every point of a cloud at once (PCL's FLANN kd-tree,
/// batch queries), for the estimators that need all of them: the resolution,
/// normals, surface variation, the orientation graph. One index serves them
/// all. No PCL in this header.
#include <Eigen/Core>
#include <memory>
#include <vector>

namespace graspsim {

/// One list of point indices per point, stored flat (compressed rows): list
/// i is indices[offsets[i]] .. indices[offsets[i + 1] - 1].
struct NeighbourLists {
  std::vector<size_t> offsets{0};
  std::vector<int> indices;

  size_t size() const { return offsets.size() - 1; }
  size_t count(size_t i) const { return offsets[i + 1] - offsets[i]; }
  const int* begin(size_t i) const { return indices.data() + offsets[i]; }
  const int* end(size_t i) const { return indices.data() + offsets[i + 1]; }
  std::vector<int> list(size_t i) const { return {begin(i), end(i)}; }
  bool operator==(const NeighbourLists& o) const { return offsets == o.offsets && indices == o.indices; }
};

/// A kd-tree over the finite points of a point list (indices refer to the
/// list). Queries run in `threads` contiguous chunks of one batch query each;
/// results do not depend on the thread count. Queries may not run
/// concurrently on one index.
class NeighbourIndex {
 public:
  explicit NeighbourIndex(const std::vector<Eigen::Vector3f>& points);
  ~NeighbourIndex();
  NeighbourIndex(const NeighbourIndex&) = delete;
  NeighbourIndex& operator=(const NeighbourIndex&) = delete;

  /// the number of points in the list (finite or not)
  size_t size() const;

  /// lists[i]: the points within `radius_m` of point i (itself included), in
  /// FLANN's order (unsorted, deterministic); empty for a non-finite point.
  NeighbourLists Radius(double radius_m, int threads) const;

  /// lists[i]: the k nearest points of point i (itself first unless it has
  /// duplicates), nearest first; empty for a non-finite point; fewer than k
  /// when there are fewer finite points. `spacing_m`, when given, receives
  /// the mean distance of the finite points to their nearest other point
  /// (MeanNearestNeighbourSpacing; needs k >= 2).
  NeighbourLists Nearest(int k, int threads, double* spacing_m = nullptr) const;

  /// The nearest indexed point (its index in the list) of each of other
  /// points, in one batch query; -1 for a non-finite query or an empty index.
  std::vector<int> NearestTo(const std::vector<Eigen::Vector3f>& queries) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// One-off queries through a NeighbourIndex built for them.
NeighbourLists RadiusNeighbours(const std::vector<Eigen::Vector3f>& points, double radius_m, int threads);
NeighbourLists NearestNeighbours(const std::vector<Eigen::Vector3f>& points, int k, int threads);

}  // namespace graspsim
