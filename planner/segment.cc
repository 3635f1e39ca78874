#include "planner/segment.h"

#include <pcl/ModelCoefficients.h>
#include <pcl/filters/extract_indices.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/segmentation/region_growing.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <numeric>

#include "base/seed.h"
#include "planner/metrics.h"
#include "planner/neighbours.h"
#include "planner/normals.h"
#include "planner/pcl_bridge.h"

namespace graspsim {

namespace {

double Extent(const base::PointCloud& c, const std::vector<int>& idx) {
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e30f), hi = Eigen::Vector3f::Constant(-1e30f);
  for (int i : idx) {
    lo = lo.cwiseMin(c.points[i]);
    hi = hi.cwiseMax(c.points[i]);
  }
  return idx.empty() ? 0.0 : static_cast<double>((hi - lo).norm());
}

// the narrower in-plane side of a plane's inliers: their range along the
// second principal axis, m
double PlaneWidth(const base::PointCloud& c, const std::vector<int>& idx) {
  if (idx.size() < 3) return 0.0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int i : idx) mean += c.points[i].cast<double>();
  mean /= static_cast<double>(idx.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int i : idx) {
    const Eigen::Vector3d d = c.points[i].cast<double>() - mean;
    cov += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  const Eigen::Vector3d axis = es.eigenvectors().col(1);  // eigenvalues ascending: the middle one
  double lo = 1e30, hi = -1e30;
  for (int i : idx) {
    const double t = (c.points[i].cast<double>() - mean).dot(axis);
    lo = std::min(lo, t), hi = std::max(hi, t);
  }
  return hi - lo;
}

base::PointCloud Gather(const base::PointCloud& c, const std::vector<int>& idx) {
  base::PointCloud out;
  out.points.reserve(idx.size());
  for (int i : idx) out.points.push_back(c.points[i]);
  out.sensor_origin = c.sensor_origin;
  return out;
}

// Euclidean clusters of c.points[idx] (indices into c), min_points each
std::vector<std::vector<int>> Clusters(const base::PointCloud& c, const std::vector<int>& idx, double tolerance,
                                       size_t min_points) {
  std::vector<std::vector<int>> out;
  if (idx.size() < min_points || idx.empty()) return out;
  auto xyz = ToPclXyz(Gather(c, idx));
  auto tree = std::make_shared<pcl::search::KdTree<pcl::PointXYZ>>();
  tree->setInputCloud(xyz);
  pcl::EuclideanClusterExtraction<pcl::PointXYZ> ec;
  ec.setClusterTolerance(tolerance);
  ec.setMinClusterSize(static_cast<int>(std::max<size_t>(1, min_points)));
  ec.setMaxClusterSize(static_cast<int>(idx.size()));
  ec.setSearchMethod(tree);
  ec.setInputCloud(xyz);
  std::vector<pcl::PointIndices> cl;
  ec.extract(cl);
  for (const auto& k : cl) {
    std::vector<int> v;
    for (int i : k.indices) v.push_back(idx[i]);
    std::sort(v.begin(), v.end());
    out.push_back(std::move(v));
  }
  return out;
}

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int Find(int a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  }
  void Join(int a, int b) {
    a = Find(a), b = Find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

struct Splitter {
  const base::PointCloud& view;
  const SegmentParams& p;
  double limit_extent;  // the cluster test
  SegmentResult& r;

  Splitter(const base::PointCloud& v, const SegmentParams& params, double limit, SegmentResult& result)
      : view(v), p(params), limit_extent(limit), r(result) {}

  // a piece fits the model when its diameter is at most the model's (+ noise)
  bool PieceFits(const std::vector<int>& idx) const {
    if (p.model_diameter_m <= 0.0) return Extent(view, idx) <= limit_extent;
    const double limit = p.model_diameter_m + 2.0 * p.plane_distance_m;
    // the box's diagonal bounds the diameter from above, its longest side from below
    Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e30f), hi = Eigen::Vector3f::Constant(-1e30f);
    for (int i : idx) lo = lo.cwiseMin(view.points[i]), hi = hi.cwiseMax(view.points[i]);
    if (idx.empty() || (hi - lo).norm() <= limit) return true;
    if ((hi - lo).maxCoeff() > limit) return false;
    return Diameter(Gather(view, idx)) <= limit;
  }

  // removes long cylinders (bars) from `idx` (indices into view; normals of
  // the same points in n); returns what is left
  std::vector<int> RemoveBars(std::vector<int> idx, std::vector<Eigen::Vector3f> n) {
    std::vector<char> excluded(idx.size(), 0);  // inliers of short cylinders: not tried again
    for (int attempt = 0, removed = 0; attempt < p.max_bars + 2 && removed < p.max_bars; ++attempt) {
      std::vector<int> try_at;
      for (size_t k = 0; k < idx.size(); ++k)
        if (!excluded[k] && n[k].allFinite()) try_at.push_back(static_cast<int>(k));
      if (try_at.size() < p.min_cluster_points) break;
      auto xyz = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
      auto nrm = std::make_shared<pcl::PointCloud<pcl::Normal>>();
      for (int k : try_at) {
        const auto& q = view.points[idx[k]];
        xyz->push_back(pcl::PointXYZ(q.x(), q.y(), q.z()));
        nrm->push_back(pcl::Normal(n[k].x(), n[k].y(), n[k].z()));
      }
      pcl::SACSegmentationFromNormals<pcl::PointXYZ, pcl::Normal> seg;
      seg.setOptimizeCoefficients(true);
      seg.setModelType(pcl::SACMODEL_CYLINDER);
      seg.setMethodType(pcl::SAC_RANSAC);
      seg.setNormalDistanceWeight(0.02);
      seg.setMaxIterations(1000);
      seg.setDistanceThreshold(p.bar_distance_m);
      seg.setRadiusLimits(p.bar_min_radius_m, p.bar_max_radius_m);
      seg.setInputCloud(xyz);
      seg.setInputNormals(nrm);
      pcl::PointIndices inliers;
      pcl::ModelCoefficients co;
      seg.segment(inliers, co);
      if (inliers.indices.size() < p.min_cluster_points || co.values.size() < 7) break;
      const Eigen::Vector3f a0(co.values[0], co.values[1], co.values[2]);
      const Eigen::Vector3f dir = Eigen::Vector3f(co.values[3], co.values[4], co.values[5]).normalized();
      const float radius = co.values[6];
      // the longest run of inliers along the axis without a gap
      std::vector<float> t;
      for (int i : inliers.indices) t.push_back((xyz->points[i].getVector3fMap() - a0).dot(dir));
      std::sort(t.begin(), t.end());
      const float gap = static_cast<float>(2.0 * p.cluster_tolerance_m);
      float best_lo = t[0], best_hi = t[0], lo = t[0];
      for (size_t i = 1; i <= t.size(); ++i) {
        if (i == t.size() || t[i] - t[i - 1] > gap) {
          if (t[i - 1] - lo > best_hi - best_lo) best_lo = lo, best_hi = t[i - 1];
          if (i < t.size()) lo = t[i];
        }
      }
      if (best_hi - best_lo <= limit_extent) {
        // a short cylinder (maybe the part itself): not structure, try others
        for (int i : inliers.indices) excluded[try_at[i]] = 1;
        continue;
      }
      // a bar: every point within its radius + band over the run goes
      std::vector<int> keep_idx;
      std::vector<Eigen::Vector3f> keep_n;
      std::vector<char> keep_ex;
      for (size_t k = 0; k < idx.size(); ++k) {
        const Eigen::Vector3f d = view.points[idx[k]] - a0;
        const float along = d.dot(dir);
        const float off = (d - along * dir).norm();
        const bool on_bar = along >= best_lo - p.bar_distance_m && along <= best_hi + p.bar_distance_m &&
                            off <= radius + static_cast<float>(p.bar_distance_m);
        if (on_bar) continue;
        keep_idx.push_back(idx[k]);
        keep_n.push_back(n[k]);
        keep_ex.push_back(excluded[k]);
      }
      r.bar_points_removed += idx.size() - keep_idx.size();
      ++r.bars_removed;
      ++removed;
      idx = std::move(keep_idx);
      n = std::move(keep_n);
      excluded = std::move(keep_ex);
    }
    return idx;
  }

  // pieces of a cluster: smooth regions joined across convex creases; then
  // the greedy unions across concave ones that fit. Appends candidates.
  void ConvexPieces(const std::vector<int>& idx, std::vector<std::vector<int>>* candidates) {
    base::PointCloud c = Gather(view, idx);
    NormalParams np;
    np.radius_m = 4.0 * spacing;
    EstimateNormals(c, np);
    const std::vector<float> curv = SurfaceVariation(c, normal_radius, 1);
    auto xyz = ToPclXyz(c);
    auto nrm = std::make_shared<pcl::PointCloud<pcl::Normal>>();
    for (size_t i = 0; i < c.size(); ++i) {
      pcl::Normal q(c.normals[i].x(), c.normals[i].y(), c.normals[i].z());
      q.curvature = std::isfinite(curv[i]) ? curv[i] : 1.0f;
      nrm->push_back(q);
    }
    // region growing needs finite normals: the others join the nearest region below
    std::vector<int> finite;
    for (size_t i = 0; i < c.size(); ++i)
      if (c.normals[i].allFinite()) finite.push_back(static_cast<int>(i));
    auto fin = std::make_shared<pcl::Indices>(finite.begin(), finite.end());
    auto tree = std::make_shared<pcl::search::KdTree<pcl::PointXYZ>>();
    tree->setInputCloud(xyz);
    pcl::RegionGrowing<pcl::PointXYZ, pcl::Normal> rg;
    rg.setMinClusterSize(1);
    rg.setMaxClusterSize(static_cast<int>(c.size()));
    rg.setSearchMethod(tree);
    rg.setNumberOfNeighbours(16);
    rg.setInputCloud(xyz);
    rg.setIndices(fin);
    rg.setInputNormals(nrm);
    rg.setSmoothnessThreshold(static_cast<float>(p.region_angle_deg * M_PI / 180.0));
    rg.setCurvatureThreshold(static_cast<float>(p.region_curvature));
    std::vector<pcl::PointIndices> regions;
    rg.extract(regions);
    std::vector<int> label(c.size(), -1);
    for (size_t k = 0; k < regions.size(); ++k)
      for (int i : regions[k].indices) label[i] = static_cast<int>(k);
    const NeighbourIndex index(c.points);
    const NeighbourLists nb = index.Radius(1.5 * spacing, 1);
    // unlabelled points take the label of the nearest labelled neighbour, repeatedly
    for (bool changed = true; changed;) {
      changed = false;
      for (size_t i = 0; i < c.size(); ++i) {
        if (label[i] >= 0) continue;
        float best = 1e30f;
        int lab = -1;
        for (const int* j = nb.begin(i); j != nb.end(i); ++j)
          if (label[*j] >= 0 && (c.points[*j] - c.points[i]).squaredNorm() < best)
            best = (c.points[*j] - c.points[i]).squaredNorm(), lab = label[*j];
        if (lab >= 0) label[i] = lab, changed = true;
      }
    }
    // contacts between regions: convex (or flat) votes against concave ones
    std::map<std::pair<int, int>, std::pair<int, int>> contact;  // (a<b) -> (convex, all)
    for (size_t i = 0; i < c.size(); ++i)
      for (const int* jp = nb.begin(i); jp != nb.end(i); ++jp) {
        const size_t j = static_cast<size_t>(*jp);
        if (j <= i || label[i] < 0 || label[j] < 0 || label[i] == label[j]) continue;
        auto& v = contact[{std::min(label[i], label[j]), std::max(label[i], label[j])}];
        ++v.second;
        if (!c.normals[i].allFinite() || !c.normals[j].allFinite()) continue;
        const Eigen::Vector3f d = (c.points[i] - c.points[j]).normalized();
        if ((c.normals[i] - c.normals[j]).dot(d) > -static_cast<float>(p.concave_tolerance)) ++v.first;
      }
    // small regions (noise, crease points) would bridge anything: each joins
    // the large region it touches most; large regions join by the votes
    const size_t small = std::max<size_t>(3, p.min_cluster_points / 5);
    UnionFind uf(regions.size());
    std::vector<std::pair<int, int>> most(regions.size(), {-1, 0});  // small region -> (large one, contacts)
    for (const auto& [ab, v] : contact) {
      const bool sa = regions[ab.first].indices.size() < small, sb = regions[ab.second].indices.size() < small;
      if (sa && !sb && v.second > most[ab.first].second) most[ab.first] = {ab.second, v.second};
      if (sb && !sa && v.second > most[ab.second].second) most[ab.second] = {ab.first, v.second};
      if (!sa && !sb && 2 * v.first >= v.second)
        uf.Join(ab.first, ab.second);
    }
    for (size_t k = 0; k < regions.size(); ++k)
      if (most[k].first >= 0) uf.Join(static_cast<int>(k), most[k].first);
    std::map<int, std::vector<int>> by_root;
    for (size_t i = 0; i < c.size(); ++i)
      if (label[i] >= 0) by_root[uf.Find(label[i])].push_back(static_cast<int>(i));
    std::vector<std::vector<int>> pieces;  // indices into c
    std::vector<int> piece_of_root(regions.size(), -1);
    for (auto& [root, v] : by_root) {
      piece_of_root[root] = static_cast<int>(pieces.size());
      pieces.push_back(std::move(v));
    }
    r.pieces += pieces.size();
    for (const auto& q : pieces) {
      std::vector<int> v;
      for (int i : q) v.push_back(idx[i]);
      std::sort(v.begin(), v.end());
      atoms.push_back(std::move(v));
    }
    const size_t np_ = pieces.size();
    std::vector<std::vector<char>> adj(np_, std::vector<char>(np_, 0));
    for (const auto& [ab, v] : contact) {
      const int a = piece_of_root[uf.Find(ab.first)], b = piece_of_root[uf.Find(ab.second)];
      if (a != b) adj[a][b] = adj[b][a] = 1;
    }
    auto to_view = [&](const std::vector<int>& members) {
      std::vector<int> out;
      for (int m : members)
        for (int i : pieces[m]) out.push_back(idx[i]);
      std::sort(out.begin(), out.end());
      return out;
    };
    // greedy unions from every piece: add the adjacent piece with the most
    // points while the union still fits
    std::vector<int> order(np_);
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return pieces[a].size() > pieces[b].size(); });
    for (int seed : order) {
      if (pieces[seed].size() < p.min_cluster_points) break;  // (by size: the rest are smaller)
      std::vector<int> members = {seed};
      std::vector<char> in(np_, 0);
      in[seed] = 1;
      if (!PieceFits(to_view(members))) continue;
      for (;;) {
        bool grown = false;
        for (int cand : order) {  // by size, largest first
          if (in[cand]) continue;
          bool touches = false;
          for (int m : members) touches = touches || adj[m][cand];
          if (!touches) continue;
          members.push_back(cand);
          if (PieceFits(to_view(members))) {
            in[cand] = 1;
            grown = true;
            break;
          }
          members.pop_back();
        }
        if (!grown) break;
      }
      candidates->push_back(to_view(members));
    }
  }

  double normal_radius = 0.0;
  double spacing = 0.0;
  std::vector<std::vector<int>> atoms;  // pieces of split clusters and clusters that fit: unions of them

  // candidates (indices into view) cut out of a cluster too large for the model
  std::vector<std::vector<int>> Split(const std::vector<int>& cluster) {
    ++r.clusters_split;
    std::vector<std::vector<int>> out;
    base::PointCloud c = Gather(view, cluster);
    NormalParams np;
    spacing = MeanNearestNeighbourSpacing(c);
    normal_radius = std::max(0.015, 4.0 * spacing);
    np.radius_m = 4.0 * spacing;
    EstimateNormals(c, np);
    const std::vector<int> rest = RemoveBars(cluster, c.normals);
    for (const auto& sub : Clusters(view, rest, p.cluster_tolerance_m, p.min_cluster_points)) {
      if (PieceFits(sub)) {
        out.push_back(sub);
        atoms.push_back(sub);
      } else
        ConvexPieces(sub, &out);
    }
    return out;
  }
};

}  // namespace

double CloudExtent(const base::PointCloud& cloud) {
  std::vector<int> idx;
  for (size_t i = 0; i < cloud.size(); ++i)
    if (cloud.points[i].allFinite()) idx.push_back(static_cast<int>(i));
  return Extent(cloud, idx);
}

SegmentResult ExtractObjectView(const base::PointCloud& view, const SegmentParams& p) {
  QuietPcl();
  SegmentResult r;
  // work on the finite points, remembering their indices in the input
  std::vector<int> alive;
  for (size_t i = 0; i < view.size(); ++i)
    if (view.points[i].allFinite()) alive.push_back(static_cast<int>(i));

  // remove large planes one by one (PCL's RANSAC draws with rand(): seed it)
  std::srand(static_cast<unsigned>(base::StageSeed(p.seed, base::Stream::kExtract)));
  for (int k = 0; k < p.max_planes && alive.size() >= p.min_plane_points; ++k) {
    base::PointCloud sub;
    sub.points.reserve(alive.size());
    for (int i : alive) sub.points.push_back(view.points[i]);
    auto xyz = ToPclXyz(sub);
    pcl::SACSegmentation<pcl::PointXYZ> seg;
    seg.setOptimizeCoefficients(true);
    seg.setModelType(pcl::SACMODEL_PLANE);
    seg.setMethodType(pcl::SAC_RANSAC);
    seg.setDistanceThreshold(p.plane_distance_m);
    seg.setMaxIterations(200);
    seg.setInputCloud(xyz);
    pcl::PointIndices inliers;
    pcl::ModelCoefficients coeffs;
    seg.segment(inliers, coeffs);
    if (inliers.indices.size() < p.min_plane_points) break;
    std::vector<int> plane_idx;
    for (int i : inliers.indices) plane_idx.push_back(alive[i]);
    // a small flat face of the object itself is not structure, nor a plane
    // through a long thin thing (a bar and the faces of what touches it):
    // structure spans min_plane_extent_m across as well as along
    if (Extent(view, plane_idx) < p.min_plane_extent_m) break;
    if (PlaneWidth(view, plane_idx) < p.min_plane_extent_m) break;
    std::vector<char> is_plane(alive.size(), 0);
    for (int i : inliers.indices) is_plane[i] = 1;
    std::vector<int> rest;
    for (size_t i = 0; i < alive.size(); ++i)
      if (!is_plane[i]) rest.push_back(alive[i]);
    r.plane_points_removed += alive.size() - rest.size();
    ++r.planes_removed;
    alive = std::move(rest);
  }
  if (alive.empty()) return r;

  // Euclidean clusters of what is left
  base::PointCloud sub;
  for (int i : alive) sub.points.push_back(view.points[i]);
  auto xyz = ToPclXyz(sub);
  auto tree = std::make_shared<pcl::search::KdTree<pcl::PointXYZ>>();
  tree->setInputCloud(xyz);
  pcl::EuclideanClusterExtraction<pcl::PointXYZ> ec;
  ec.setClusterTolerance(p.cluster_tolerance_m);
  ec.setMinClusterSize(static_cast<int>(p.min_cluster_points));
  ec.setMaxClusterSize(static_cast<int>(alive.size()));
  ec.setSearchMethod(tree);
  ec.setInputCloud(xyz);
  std::vector<pcl::PointIndices> clusters;
  ec.extract(clusters);
  r.clusters = clusters.size();
  if (clusters.empty()) return r;

  // choose: a cluster no larger than the model (a partial view is never
  // larger than the object, within noise), the most points among those; a
  // cluster too large is split (the part touching other things) and its
  // pieces that fit compete with the clusters
  const double limit = 1.2 * p.model_extent_m + 0.01;
  Splitter splitter(view, p, limit, r);
  std::vector<int> best;
  double best_key = -1.0;
  bool best_split = false;
  for (size_t c = 0; c < clusters.size(); ++c) {
    std::vector<int> idx;
    for (int i : clusters[c].indices) idx.push_back(alive[i]);
    const double extent = Extent(view, idx);
    const bool fits = (p.model_extent_m <= 0.0 || extent <= limit) &&
                      (p.model_diameter_m <= 0.0 || splitter.PieceFits(idx));
    std::vector<std::vector<int>> split;
    if (!fits && p.split_touching) split = splitter.Split(idx);
    for (auto& s : split) {
      const double key = 1e9 + static_cast<double>(s.size());
      if (s.size() >= p.min_cluster_points && key > best_key) best_key = key, best = std::move(s), best_split = true;
    }
    if (fits) splitter.atoms.push_back(idx);
    const double key = (fits ? 1e9 : 0.0) + static_cast<double>(idx.size());
    if (key > best_key) best_key = key, best = std::move(idx), best_split = false;
  }
  r.chosen_from_split = best_split;
  if (p.split_touching && !best.empty()) {
    // the part may be cut in two by what occludes it (a bar in front of it):
    // other pieces join the chosen one, largest first, while the union fits
    std::vector<char> taken(view.size(), 0);
    for (int i : best) taken[i] = 1;
    auto& atoms = splitter.atoms;
    std::stable_sort(atoms.begin(), atoms.end(),
                     [](const std::vector<int>& a, const std::vector<int>& b) { return a.size() > b.size(); });
    for (const auto& a : atoms) {
      if (a.size() < p.min_cluster_points) continue;
      bool overlaps = false;
      for (int i : a) overlaps = overlaps || taken[i];
      if (overlaps) continue;
      std::vector<int> joined = best;
      joined.insert(joined.end(), a.begin(), a.end());
      if (!splitter.PieceFits(joined)) continue;
      for (int i : a) taken[i] = 1;
      best = std::move(joined);
      ++r.pieces_joined;
    }
  }
  r.indices = std::move(best);
  std::sort(r.indices.begin(), r.indices.end());
  r.chosen_extent_m = Extent(view, r.indices);
  for (int i : r.indices) {
    r.object.points.push_back(view.points[i]);
    if (view.has_normals()) r.object.normals.push_back(view.normals[i]);
    if (!view.viewpoints.empty()) r.object.viewpoints.push_back(view.viewpoints[i]);
  }
  r.object.sensor_origin = view.sensor_origin;
  r.found = true;
  return r;
}

}  // namespace graspsim
