#pragma once
/// Consistent outward orientation of surface normals for clouds that have no
/// single viewpoint (a fused model), usable on concave parts.
#include "planner/cloud.h"
#include "planner/neighbours.h"

namespace graspsim {

struct OrientParams {
  /// neighbours per point in the propagation graph
  int k = 10;
  /// threads of the neighbour search; the result does not depend on it
  int threads = 1;
  /// the k + 1 nearest points of every point of cloud.points (itself
  /// included; NeighbourIndex::Nearest), when the caller has them: the graph
  /// is built from them, leaving out the points whose normal is unusable
  /// (their neighbours' lists are then a little shorter); null: searched here
  const NeighbourLists* nearest = nullptr;
};

/// Orients cloud.normals outward in place, without a viewpoint:
///  1. a k-nearest-neighbour graph over the points with finite normals;
///  2. the orientation is propagated over its minimum spanning tree, as
///     Hoppe et al. 1992 (Kruskal's algorithm, ties by index), with edge cost
///     (1 - |n_i.n_j|) + max(|d.n_i|, |d.n_j|)/|d| (d the edge): the second
///     term keeps the tree off edges that jump across a thin wall, where the
///     normals are anti-parallel and the first term alone would be cheapest;
///  3. each connected component is then flipped as a whole if its points at
///     the six extremes (min/max x, y, z) vote that its normals point inward
///     (an extreme point's outward normal has a positive component along the
///     direction of extremity).
/// Non-finite normals are left as they are. Deterministic. Returns the number
/// of normals flipped. Throws InputError when normals are missing.
size_t OrientNormalsOutward(base::PointCloud& cloud, const OrientParams& params = {});

/// Fraction of points whose normal has a positive dot product with the
/// reference normal (one per point); for tests and diagnostics.
double FractionAgreeing(const base::PointCloud& cloud, const std::vector<Eigen::Vector3f>& reference_normals);

}  // namespace graspsim
