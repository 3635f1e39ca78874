#include "planner/align.h"
#include "planner/align_internal.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <nlohmann/json.hpp>
#include <numeric>
#include <random>
#include <unordered_map>

#include "base/clock.h"
#include "base/error.h"
#include "base/pose.h"
#include "base/seed.h"
#include "planner/features.h"
#include "planner/metrics.h"
#include "planner/pcl_bridge.h"

namespace graspsim {

// The confidence model's coefficients (AlignConfidence): P = 1 / (1 + exp(-z)).
// Fitted by logistic regression (Newton's method, L2 1e-3, unweighted) on the
// TRAINING cases of `GRASPSIM_BENCH_TRAINING=1 graspsim bench align` (seed 1,
// --threads 2): 8 training shapes (t_box, t_tee, t_pent_prism, t_can,
// t_frustum, t_potato, t_corner, t_knob: none of the held-out ones) at
// training seeds, in all six tiers, 128 cases per method; the label is the
// bench's success criterion. default: z = c0 + c1 score + c2 gap (gap = (score
// - rival_score) / score in [0, 1]); 102 of 128 right, log-loss 0.185, Brier
// 0.064 on the training cases. Adding log(view_model_ratio) gained 0.004 in
// log-loss with a negative coefficient (not monotone as meant), so it is left
// out (c3 = 0). sac-ia: z = c0 + c1 score, cruder (one hypothesis, no rival):
// 61 of 128 right, log-loss 0.256, Brier 0.073.
constexpr double kDefaultConf[4] = {-9.984, 13.792, 7.901, 0.0};
constexpr double kSaciaConf[3] = {-9.33, 12.334, 0.0};

namespace {

using base::Clock;
using base::SecondsSince;

// run fn(i) for i in [0, n) on `threads` workers in fixed contiguous chunks;
// each i writes only its own slot, so results do not depend on the thread
// count. OpenMP, not std::thread: PCL's feature estimators leave an OpenMP
// team spinning on the other cores after each region, which would compete
// with threads of our own; handing the work to that team avoids it.
template <typename Fn>
void ParallelFor(size_t n, int threads, Fn fn) {
  const int workers = static_cast<int>(std::min<size_t>(std::max(1, threads), std::max<size_t>(1, n)));
  if (workers <= 1) {
    for (size_t i = 0; i < n; ++i) fn(i);
    return;
  }
  const long long count = static_cast<long long>(n);
#pragma omp parallel for num_threads(workers) schedule(static)
  for (long long i = 0; i < count; ++i) fn(static_cast<size_t>(i));
}

size_t CountFinite(const base::PointCloud& c) {
  size_t n = 0;
  for (const auto& p : c.points) n += p.allFinite() ? 1 : 0;
  return n;
}

Eigen::AlignedBox3d FiniteBounds(const base::PointCloud& c) {
  Eigen::AlignedBox3d box;
  for (const auto& p : c.points)
    if (p.allFinite()) box.extend(p.cast<double>());
  return box;
}

// nearest model point of a query (model frame) within a bounded radius: a
// dense grid of cells about the model's point spacing, each listing its
// points (CSR), searched ring by ring outwards from the query's cell; exact:
// the search stops when no unscanned cell can hold a nearer point
struct ModelIndex {
  const base::PointCloud& model;
  Eigen::Vector3f lo;
  float cell = 0.01f, inv = 100.f, reach = 0.01f;
  Eigen::Vector3i n = Eigen::Vector3i::Ones();
  std::vector<int> start, items;
  std::vector<Eigen::Vector3f> cell_points;  // the points in items' order: a cell's points side by side
  // per cell, the Chebyshev distance (in cells, capped) to the nearest cell
  // that holds a point: the rings a query there need not scan
  std::vector<uint8_t> empty_rings;
  // `reach_m`: the largest radius a query may ask for; `cell_m`: the cell side
  ModelIndex(const base::PointCloud& m, double reach_m, double cell_m)
      : model(m), cell(static_cast<float>(cell_m)), inv(1.f / cell), reach(static_cast<float>(reach_m)) {
    Eigen::AlignedBox3f box;
    for (const auto& p : m.points) box.extend(p);
    // a margin of the reach: a query outside the grid has no point within reach
    lo = box.min() - Eigen::Vector3f::Constant(reach + cell);
    n = (((box.max() - lo) * inv).array() + (reach * inv + 2.f)).cast<int>().max(1);
    const size_t cells = static_cast<size_t>(n.x()) * n.y() * n.z();
    std::vector<int> count(cells + 1, 0), slot(m.size());
    for (size_t i = 0; i < m.size(); ++i) ++count[slot[i] = CellOf(m.points[i])];
    start.assign(cells + 1, 0);
    for (size_t c = 0; c < cells; ++c) start[c + 1] = start[c] + count[c];
    items.resize(m.size());
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (size_t i = 0; i < m.size(); ++i) items[fill[slot[i]]++] = static_cast<int>(i);
    cell_points.resize(m.size());
    for (size_t e = 0; e < items.size(); ++e) cell_points[e] = m.points[items[e]];

    // grow the occupied cells by one cell in every direction (a separable
    // dilation: along x, then y, then z), once per ring up to one past the
    // farthest ring a query scans
    const int cap = std::min(250, static_cast<int>(std::ceil(reach * inv)) + 1);
    empty_rings.assign(cells, static_cast<uint8_t>(cap));
    std::vector<uint8_t> mask(cells), next(cells);
    for (size_t c = 0; c < cells; ++c) mask[c] = count[c] > 0;
    const size_t nx = static_cast<size_t>(n.x()), ny = static_cast<size_t>(n.y()), nz = static_cast<size_t>(n.z());
    // out = in | in shifted by +-`step` within runs of `len` steps (rows, columns or planes)
    auto dilate = [&](size_t step, size_t len) {
      for (size_t c = 0; c < cells; ++c) next[c] = mask[c];
      const size_t block = step * len;
      for (size_t b0 = 0; b0 < cells; b0 += block)
        for (size_t i = 0; i < len; ++i) {
          uint8_t* out = next.data() + b0 + i * step;
          if (i > 0) {
            const uint8_t* prev = mask.data() + b0 + (i - 1) * step;
            for (size_t j = 0; j < step; ++j) out[j] |= prev[j];
          }
          if (i + 1 < len) {
            const uint8_t* after = mask.data() + b0 + (i + 1) * step;
            for (size_t j = 0; j < step; ++j) out[j] |= after[j];
          }
        }
      mask.swap(next);
    };
    for (int k = 0; k < cap; ++k) {
      for (size_t c = 0; c < cells; ++c)
        empty_rings[c] = mask[c] ? std::min<uint8_t>(empty_rings[c], static_cast<uint8_t>(k)) : empty_rings[c];
      dilate(1, nx);
      dilate(nx, ny);
      dilate(nx * ny, nz);
    }
  }
  int CellOf(const Eigen::Vector3f& p) const {
    const Eigen::Vector3i c = ((p - lo) * inv).array().floor().cast<int>();
    return (c.z() * n.y() + c.y()) * n.x() + c.x();
  }
  // squared distance and index of the nearest point within `radius` (<= the
  // reach; index -1 and +inf when there is none)
  std::pair<float, int> Nearest(const Eigen::Vector3f& q, float radius) const {
    constexpr float kInf = std::numeric_limits<float>::infinity();
    std::pair<float, int> best{kInf, -1};
    const Eigen::Vector3f g = (q - lo) * inv;
    const Eigen::Vector3i c = g.array().floor().cast<int>();
    if (!q.allFinite() || (c.array() < 0).any() || (c.array() >= n.array()).any()) return best;
    radius = std::min(radius, reach);
    const float r2 = radius * radius;
    const Eigen::Vector3f f = g - c.cast<float>();  // position in the cell, [0, 1)
    // distance (in cells) from q to the cells at offset d along one axis
    auto gap = [](float fa, int d) {
      return d < 0 ? fa + static_cast<float>(-d - 1) : d > 0 ? 1.f - fa + (d - 1) : 0.f;
    };
    auto scan_cell = [&](int k, float gap2) {
      if (gap2 >= best.first || gap2 > r2) return;
      for (int e = start[k]; e < start[k + 1]; ++e) {
        const float d2 = (cell_points[e] - q).squaredNorm();
        if (d2 < best.first) best = {d2, items[e]};
      }
    };
    auto scan = [&](int x, int y, int z, int dx, int dy, int dz) {
      const float gx = gap(f.x(), dx), gy = gap(f.y(), dy), gz = gap(f.z(), dz);
      scan_cell((z * n.y() + y) * n.x() + x, (gx * gx + gy * gy + gz * gz) * cell * cell);
    };
    const int rings = static_cast<int>(std::ceil(radius * inv));
    // rings nearer than the nearest occupied cell hold nothing
    const int k0 = empty_rings[(c.z() * n.y() + c.y()) * n.x() + c.x()];
    if (k0 > rings) return best;
    int from = k0;
    if (k0 <= 1) {
      // the common case, rings 0 and 1 at once: the 27 cells around q's,
      // each axis' gap squared once (the same sums as scan's)
      float g2[3][3];
      for (int a = 0; a < 3; ++a) {
        const float lo_gap = f[a], hi_gap = 1.f - f[a];
        g2[a][0] = lo_gap * lo_gap;
        g2[a][1] = 0.f;
        g2[a][2] = hi_gap * hi_gap;
      }
      const bool inner = (c.array() >= 1).all() && (c.array() < n.array() - 1).all();
      scan_cell((c.z() * n.y() + c.y()) * n.x() + c.x(), 0.f);  // q's own cell first, as ring 0
      for (int dz = -1; dz <= 1; ++dz) {
        const int z = c.z() + dz;
        if (!inner && (z < 0 || z >= n.z())) continue;
        for (int dy = -1; dy <= 1; ++dy) {
          const int y = c.y() + dy;
          if (!inner && (y < 0 || y >= n.y())) continue;
          const int row = (z * n.y() + y) * n.x();
          for (int dx = -1; dx <= 1; ++dx) {
            const int x = c.x() + dx;
            if ((dx | dy | dz) == 0 || (!inner && (x < 0 || x >= n.x()))) continue;
            scan_cell(row + x, (g2[0][dx + 1] + g2[1][dy + 1] + g2[2][dz + 1]) * cell * cell);
          }
        }
      }
      from = 2;
    }
    for (int k = from; k <= rings; ++k) {
      // every cell of ring k is at least (k - 1) cells from q
      const float bound = static_cast<float>(std::max(0, k - 1)) * cell;
      if (bound * bound >= std::min(best.first, r2) && k > 0) break;
      for (int dz = -k; dz <= k; ++dz) {
        const int z = c.z() + dz;
        if (z < 0 || z >= n.z()) continue;
        for (int dy = -k; dy <= k; ++dy) {
          const int y = c.y() + dy;
          if (y < 0 || y >= n.y()) continue;
          const bool face = std::abs(dz) == k || std::abs(dy) == k;
          for (int dx = -k; dx <= k; dx += face ? 1 : std::max(1, 2 * k)) {
            const int x = c.x() + dx;
            if (x < 0 || x >= n.x()) continue;
            scan(x, y, z, dx, dy, dz);
          }
        }
      }
    }
    if (best.first > r2) return {kInf, -1};
    return best;
  }
};

// a coarse depth map of the view (normalised image coordinates x/z, y/z):
// the nearest observed depth per cell, to tell when a placed model would
// stand in front of what the sensor saw
struct ViewDepthMap {
  double cell = 0.01;
  Eigen::Vector2d lo = Eigen::Vector2d::Zero();
  int w = 0, h = 0;
  std::vector<float> depth;   // +inf where nothing was seen
  std::vector<uint8_t> near;  // within kNear cells of a cell where something was seen
  static constexpr int kNear = 2;
  Eigen::Vector3f origin = Eigen::Vector3f::Zero();

  ViewDepthMap(const base::PointCloud& view, double voxel_m) {
    origin = view.sensor_origin;
    std::vector<double> zs;
    Eigen::AlignedBox2d box;
    for (const auto& p0 : view.points) {
      const Eigen::Vector3f p = p0 - origin;
      if (!(p.z() > 1e-6f)) continue;
      zs.push_back(p.z());
      box.extend(Eigen::Vector2d(p.x() / p.z(), p.y() / p.z()));
    }
    if (zs.empty()) return;
    std::nth_element(zs.begin(), zs.begin() + zs.size() / 2, zs.end());
    cell = voxel_m / std::max(1e-3, zs[zs.size() / 2]);
    lo = box.min() - Eigen::Vector2d::Constant((kNear + 1) * cell);
    w = std::min(2000, static_cast<int>((box.max().x() - lo.x()) / cell) + kNear + 2);
    h = std::min(2000, static_cast<int>((box.max().y() - lo.y()) / cell) + kNear + 2);
    depth.assign(static_cast<size_t>(w) * h, std::numeric_limits<float>::infinity());
    for (const auto& p0 : view.points) {
      const Eigen::Vector3f p = p0 - origin;
      if (!(p.z() > 1e-6f)) continue;
      const int c = Cell(p);
      if (c >= 0) depth[c] = std::min(depth[c], p.z());
    }
    near.assign(depth.size(), 0);
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        if (!std::isfinite(depth[v * w + u])) continue;
        for (int dv = -kNear; dv <= kNear; ++dv)
          for (int du = -kNear; du <= kNear; ++du) {
            const int uu = u + du, vv = v + dv;
            if (uu >= 0 && vv >= 0 && uu < w && vv < h) near[vv * w + uu] = 1;
          }
      }
  }
  int Cell(const Eigen::Vector3f& p) const {
    if (!(p.z() > 1e-6f) || w == 0) return -1;
    const int u = static_cast<int>(std::floor((p.x() / p.z() - lo.x()) / cell));
    const int v = static_cast<int>(std::floor((p.y() / p.z() - lo.y()) / cell));
    if (u < 0 || v < 0 || u >= w || v >= h) return -1;
    return v * w + u;
  }
};

struct Scored {
  Eigen::Isometry3d X_SM = Eigen::Isometry3d::Identity();
  double fitness = 0, rmse = 0, seen_through = 0, score = -1;
};

// everything the refinement and scoring need, built once per alignment
struct Problem {
  const FeatureCloud& model;  // M
  const FeatureCloud& view;   // S
  const ModelIndex& index;    // reach: the largest distance any query needs
  const ViewDepthMap& depth;
  const AlignParams& p;
  double voxel = 0.005;
  double diameter = 0.1;
};

// fitness, rmse and seen-through fraction of a pose; `stride` > 1 counts
// every stride-th view point only (the screening score of the refinement)
Scored Score(const Problem& pr, const Eigen::Isometry3d& X_SM, size_t stride = 1) {
  Scored s;
  s.X_SM = X_SM;
  const Eigen::Isometry3f X_MS = X_SM.inverse().cast<float>();
  const float inlier = static_cast<float>(pr.p.inlier_factor * pr.voxel);

  // view points explained by the placed model
  size_t inliers = 0, nv = 0;
  double sum2 = 0;
  const auto& V = pr.view.cloud.points;
  for (size_t i = 0; i < V.size(); i += stride, ++nv) {
    const auto [d2, j] = pr.index.Nearest(X_MS * V[i], inlier);
    if (j >= 0 && d2 <= inlier * inlier) {
      ++inliers;
      sum2 += d2;
    }
  }
  s.fitness = nv ? static_cast<double>(inliers) / nv : 0.0;
  s.rmse = inliers ? std::sqrt(sum2 / inliers) : 0.0;

  // model points the sensor should see, placed where it saw something farther
  // away ("seen through") or nothing at all next to what it saw ("missing");
  // points hidden by the model itself do not count
  const Eigen::Isometry3f X_SMf = X_SM.cast<float>();
  const float tol = static_cast<float>(2.0 * pr.voxel);
  const auto& D = pr.depth;
  std::vector<std::pair<int, float>> facing;
  facing.reserve(pr.model.cloud.size());
  std::vector<float> model_depth(D.depth.size(), std::numeric_limits<float>::infinity());
  for (size_t i = 0; i < pr.model.cloud.size(); ++i) {
    const Eigen::Vector3f p = X_SMf * pr.model.cloud.points[i] - D.origin;
    const Eigen::Vector3f n = X_SMf.linear() * pr.model.cloud.normals[i];
    const int c = D.Cell(p);
    if (c < 0) continue;
    if (n.dot(-p) > 0.f) model_depth[c] = std::min(model_depth[c], p.z());
    if (n.dot(-p) < 0.3f * p.norm()) continue;  // grazing or facing away
    facing.emplace_back(c, p.z());
  }
  size_t visible = 0, against = 0;
  for (const auto& [c, z] : facing) {
    if (z > model_depth[c] + tol) continue;  // behind another part of the model
    if (std::isfinite(D.depth[c])) {
      ++visible;
      if (z < D.depth[c] - tol) ++against;
    } else if (D.near[c]) {
      ++visible;
      ++against;
    }
  }
  s.seen_through = visible ? static_cast<double>(against) / visible : 0.0;
  s.score = s.fitness - s.seen_through;
  return s;
}

// point-to-plane ICP, view points (S) onto model points and normals (M);
// `stride` subsamples the view for speed. The correspondence distance
// shrinks over a schedule of `schedule` iterations, of which this call runs
// [first, last): a refinement can stop after a few and go on later
Eigen::Isometry3d RefineIcp(const Problem& pr, const Eigen::Isometry3d& X_SM0, int first, int last, int schedule,
                            size_t stride) {
  Eigen::Isometry3d X_MS = X_SM0.inverse();
  const double d0 = pr.p.icp_start_factor * pr.voxel, d1 = pr.p.icp_end_factor * pr.voxel;
  int quiet_steps = 0;
  for (int it = first; it < std::min(last, schedule); ++it) {
    const double frac = schedule > 1 ? static_cast<double>(it) / (schedule - 1) : 1.0;
    const double dmax = d0 * std::pow(d1 / d0, frac);
    const float dmax2 = static_cast<float>(dmax * dmax);

    // linearised point-to-plane normal equations in the model frame
    Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
    size_t used = 0;
    const Eigen::Isometry3f X_MSf = X_MS.cast<float>();
    for (size_t i = 0; i < pr.view.cloud.size(); i += stride) {
      const Eigen::Vector3f q = X_MSf * pr.view.cloud.points[i];
      const auto [d2, j] = pr.index.Nearest(q, static_cast<float>(dmax));
      if (j < 0 || d2 > dmax2) continue;
      const Eigen::Vector3d n = pr.model.cloud.normals[j].cast<double>();
      const Eigen::Vector3d qd = q.cast<double>();
      // down-weight view normals that disagree with the model's (other side, clutter)
      const Eigen::Vector3d nv = (X_MS.linear() * pr.view.cloud.normals[i].cast<double>());
      if (nv.dot(n) < 0.3) continue;
      const double r = (qd - pr.model.cloud.points[j].cast<double>()).dot(n);
      Eigen::Matrix<double, 6, 1> J;
      J.head<3>() = qd.cross(n);
      J.tail<3>() = n;
      A += J * J.transpose();
      b -= J * r;
      ++used;
    }
    if (used < 6) break;
    A.diagonal().array() += 1e-9 + 1e-6 * A.trace() / 6.0;
    const Eigen::Matrix<double, 6, 1> x = A.ldlt().solve(b);
    if (!x.allFinite()) break;

    // apply the small motion
    Eigen::Isometry3d D = Eigen::Isometry3d::Identity();
    const double angle = x.head<3>().norm();
    if (angle > 1e-12) D.linear() = Eigen::AngleAxisd(angle, x.head<3>() / angle).toRotationMatrix();
    D.translation() = x.tail<3>();
    X_MS = D * X_MS;
    quiet_steps = (angle < 1e-5 && x.tail<3>().norm() < 1e-6) ? quiet_steps + 1 : 0;
    if (quiet_steps >= 3 && frac > 0.5) break;
  }
  // re-orthonormalise
  Eigen::Isometry3d X_SM = X_MS.inverse();
  X_SM.linear() = Eigen::Quaterniond(X_SM.linear()).normalized().toRotationMatrix();
  return X_SM;
}

// ADD-S (planner/metrics.h) of placement a against placement b of the
// working model is above `limit`: decided on the model's own grid, where a
// point whose nearest lies past the grid's reach counts the reach (a lower
// bound); the full ADD-S only when that bound leaves it open
bool AddSAbove(const Problem& pr, const Eigen::Isometry3d& X_a, const Eigen::Isometry3d& X_b, double limit) {
  const auto& P = pr.model.cloud.points;
  if (P.empty()) return false;
  const Eigen::Isometry3f X_ba = (X_b.inverse() * X_a).cast<float>();
  const double total = limit * static_cast<double>(P.size());
  double sum = 0.0;
  bool clamped = false;
  for (const auto& p : P) {
    const auto [d2, j] = pr.index.Nearest(X_ba * p, pr.index.reach);
    clamped = clamped || j < 0;
    sum += j < 0 ? pr.index.reach : std::sqrt(static_cast<double>(d2));
    if (sum > total) return true;  // the bound alone is above
  }
  const double bound = sum / static_cast<double>(P.size());
  if (bound > limit || !clamped) return bound > limit;
  return AddS(pr.model.cloud, X_a, X_b) > limit;
}

bool Distinct(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, const Problem& pr) {
  return base::RotationAngleBetween(a, b) > pr.p.distinct_rotation_deg * M_PI / 180.0 ||
         (a.translation() - b.translation()).norm() > pr.p.distinct_translation_factor * pr.diameter;
}

}  // namespace

namespace internal {

// Exact nearest descriptors by brute force: the squared distances of a block
// of 32 view descriptors to every model descriptor are |v|^2 + |m|^2 - 2 v.m,
// the products one matrix product. With a few hundred to a few thousand
// 33-bin histograms this beats a kd-tree, which in 33 dimensions visits most
// of its leaves anyway. The block's fixed 32 rows keep Eigen's product
// single-threaded: its own OpenMP team per call would cost many times the
// product on a busy machine. Each block is computed the same way whatever
// the thread count.
Matches MatchFeatures(const FeatureCloud& model, const FeatureCloud& view, int k, double ratio, int threads) {
  constexpr int kBlock = 32;
  using Block = Eigen::Matrix<float, kBlock, Eigen::Dynamic, Eigen::RowMajor>;
  const int nm = static_cast<int>(model.fpfh.size()), nv = static_cast<int>(view.fpfh.size());
  Matches out;
  out.candidates.resize(nv);
  if (nm == 0 || nv == 0) return out;
  const int blocks = (nv + kBlock - 1) / kBlock;
  // descriptors as columns; the view's padded with zeros to whole blocks
  Eigen::MatrixXf M(33, nm), V = Eigen::MatrixXf::Zero(33, blocks * kBlock);
  for (int j = 0; j < nm; ++j) M.col(j) = Eigen::Map<const Eigen::Matrix<float, 33, 1>>(model.fpfh[j].data());
  for (int i = 0; i < nv; ++i) V.col(i) = Eigen::Map<const Eigen::Matrix<float, 33, 1>>(view.fpfh[i].data());
  const Eigen::RowVectorXf mn = M.colwise().squaredNorm();
  k = std::max(1, std::min(k, nm));
  std::vector<std::array<float, 2>> best_d2(nv);
  // per block, the nearest view descriptor of every model descriptor
  std::vector<std::vector<std::pair<float, int>>> back(blocks);
  ParallelFor(static_cast<size_t>(blocks), threads, [&](size_t b) {
    const int v0 = static_cast<int>(b) * kBlock, rows = std::min(kBlock, nv - v0);
    const auto Vb = V.middleCols(v0, kBlock);
    Block D(kBlock, nm);
    D.noalias() = Vb.transpose() * M;
    const Eigen::Matrix<float, kBlock, 1> vn = Vb.colwise().squaredNorm().transpose();
    auto& bk = back[b];
    bk.assign(nm, {std::numeric_limits<float>::infinity(), -1});
    std::vector<std::pair<float, int>> near(k);
    for (int r = 0; r < rows; ++r) {
      const float* d = D.row(r).data();
      // the k nearest by insertion into a sorted list (ties: the lower index
      // first); most distances are rejected by one comparison
      int n = 0;
      float worst = std::numeric_limits<float>::infinity();
      for (int j = 0; j < nm; ++j) {
        const float x = vn[r] + mn[j] - 2.f * d[j];
        if (x < bk[j].first) bk[j] = {x, v0 + r};
        if (n == k && !(x < worst)) continue;
        int pos = n < k ? n++ : k - 1;
        while (pos > 0 && near[pos - 1].first > x) {
          near[pos] = near[pos - 1];
          --pos;
        }
        near[pos] = {x, j};
        if (n == k) worst = near[k - 1].first;
      }
      auto& cand = out.candidates[v0 + r];
      cand.resize(k);
      for (int q = 0; q < k; ++q) cand[q] = near[q].second;
      best_d2[v0 + r] = {std::max(0.f, near[0].first), k > 1 ? std::max(0.f, near[1].first) : 0.f};
    }
  });
  // the nearest view descriptor of each model descriptor over all blocks (in
  // block order: the lower index wins a tie)
  std::vector<std::pair<float, int>> nearest_view(nm, {std::numeric_limits<float>::infinity(), -1});
  for (const auto& bk : back)
    for (int j = 0; j < nm; ++j)
      if (bk[j].first < nearest_view[j].first) nearest_view[j] = bk[j];
  for (int i = 0; i < nv; ++i) {
    out.count += out.candidates[i].size();
    const float d0 = best_d2[i][0], d1 = best_d2[i][1];
    const bool by_ratio = k >= 2 && d1 > 0.f && std::sqrt(d0 / d1) < ratio;
    const bool mutual = nearest_view[out.candidates[i][0]].second == i;
    if (by_ratio || mutual) out.distinctive.push_back(i);
  }
  return out;
}

}  // namespace internal

namespace {

using internal::Matches;

// occupancy of the model surface on a grid (model frame): a constant-time
// "is this point within about a voxel of the model?" for RANSAC votes
struct ModelGrid {
  Eigen::Vector3f lo;
  float inv = 1.f;
  Eigen::Vector3i n = Eigen::Vector3i::Zero();
  std::vector<uint8_t> occ;
  ModelGrid(const base::PointCloud& model, double cell) {
    Eigen::AlignedBox3f box;
    for (const auto& p : model.points) box.extend(p);
    lo = box.min() - Eigen::Vector3f::Constant(2 * cell);
    inv = static_cast<float>(1.0 / cell);
    n = (((box.max() - lo) * inv).array() + 3).cast<int>();
    occ.assign(static_cast<size_t>(n.x()) * n.y() * n.z(), 0);
    for (const auto& p : model.points) {
      const Eigen::Vector3i c = ((p - lo) * inv).array().floor().cast<int>();
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const Eigen::Vector3i q = c + Eigen::Vector3i(dx, dy, dz);
            if ((q.array() >= 0).all() && (q.array() < n.array()).all())
              occ[(size_t(q.z()) * n.y() + q.y()) * n.x() + q.x()] = 1;
          }
    }
  }
  bool Near(const Eigen::Vector3f& p) const {
    const Eigen::Vector3i c = ((p - lo) * inv).array().floor().cast<int>();
    if ((c.array() < 0).any() || (c.array() >= n.array()).any()) return false;
    return occ[(size_t(c.z()) * n.y() + c.y()) * n.x() + c.x()] != 0;
  }
};

// the default coarse step: seeded RANSAC over the view; each sample takes
// three spread-out view points, the first matched to one of its FPFH
// candidates (a distinctive one half of the time), the others to the
// candidate whose distances to the earlier ones agree best (edge-length
// pre-rejection), then normal agreement; votes are view points that land on
// the model. Returns the distinct best-voted poses X_SM, best first.
std::vector<Eigen::Isometry3d> CoarseRansac(const Problem& pr, const Matches& mt, std::mt19937_64& rng,
                                            int* samples) {
  const auto& P = pr.p;
  const auto& V = pr.view.cloud;
  const auto& M = pr.model.cloud;
  const int nv = static_cast<int>(V.size());
  if (nv < 3 || mt.count == 0) return {};

  // the model's size sets the spread of a sample (the view may hold clutter)
  const float min_edge = static_cast<float>(std::max(2.0 * pr.voxel, 0.1 * pr.diameter));

  // sample s draws its random numbers from its own counter-based stream
  // (splitmix64 of seed and s), so that neither the thread count nor the
  // order of evaluation can change them, and nothing is stored per sample
  struct Draw {
    int a, b, c, cand;
    bool distinctive;
  };
  const uint64_t seed = rng();
  const int nd = static_cast<int>(mt.distinctive.size());
  auto draw = [&](size_t s) {
    uint64_t x = seed ^ (0x9E3779B97F4A7C15ull * (s + 1));
    auto next = [&x] {
      uint64_t z = (x += 0x9E3779B97F4A7C15ull);
      z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
      z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
      return z ^ (z >> 31);
    };
    // uniform in [0, n) by multiply-shift (n is small, the bias negligible)
    auto below = [&](int n) {
      return static_cast<int>((static_cast<unsigned __int128>(next()) * static_cast<unsigned>(n)) >> 64);
    };
    Draw d;
    d.distinctive = nd > 0 && (next() >> 63);
    d.a = d.distinctive ? mt.distinctive[below(nd)] : below(nv);
    d.b = below(nv);
    d.c = below(nv);
    d.cand = below(P.match_neighbours);
    return d;
  };

  // the votes' view subsample
  std::vector<int> probe;
  const int stride = std::max(1, nv / 200);
  for (int i = 0; i < nv; i += stride) probe.push_back(i);
  const ModelGrid grid(M, pr.voxel);

  const float sim = static_cast<float>(P.edge_similarity);
  const float edge_tol = static_cast<float>(pr.voxel);
  // the pose of sample s and its votes (0: rejected)
  auto evaluate = [&](size_t s, Eigen::Isometry3d& X_SM) -> int {
    const Draw d = draw(s);
    if (d.a == d.b || d.a == d.c || d.b == d.c) return 0;
    const Eigen::Vector3f &va = V.points[d.a], &vb = V.points[d.b], &vc = V.points[d.c];
    const float ab = (va - vb).norm(), ac = (va - vc).norm(), bc = (vb - vc).norm();
    if (ab < min_edge || ac < min_edge || bc < min_edge) return 0;
    if ((vb - va).cross(vc - va).norm() < 0.5f * min_edge * min_edge) return 0;  // nearly collinear
    const auto& ca = mt.candidates[d.a];
    if (ca.empty()) return 0;
    const int ma = d.distinctive ? ca[0] : ca[std::min<size_t>(d.cand, ca.size() - 1)];
    // edge lengths agree within the relative tolerance or a voxel (the
    // points are voxel centroids of two different grids)
    auto consistent = [&](float ev, float em) {
      return std::abs(ev - em) <= std::max(edge_tol, (1.f - sim) * std::max(ev, em));
    };
    auto normals_agree = [&](int vi, int mi, int vj, int mj) {
      return std::abs(V.normals[vi].dot(V.normals[vj]) - M.normals[mi].dot(M.normals[mj])) < 0.25f;
    };
    // b: the candidate most consistent with a
    int mb = -1;
    float best_b = 1e9f;
    for (int m : mt.candidates[d.b]) {
      const float em = (M.points[m] - M.points[ma]).norm();
      if (!consistent(ab, em) || !normals_agree(d.a, ma, d.b, m)) continue;
      if (std::abs(em - ab) < best_b) best_b = std::abs(em - ab), mb = m;
    }
    if (mb < 0) return 0;
    // c: the candidate most consistent with a and b
    int mc = -1;
    float best_c = 1e9f;
    for (int m : mt.candidates[d.c]) {
      const float ea = (M.points[m] - M.points[ma]).norm(), eb = (M.points[m] - M.points[mb]).norm();
      if (!consistent(ac, ea)) continue;
      if (!consistent(bc, eb)) continue;
      if (!normals_agree(d.a, ma, d.c, m) || !normals_agree(d.b, mb, d.c, m)) continue;
      const float err = std::abs(ea - ac) + std::abs(eb - bc);
      if (err < best_c) best_c = err, mc = m;
    }
    if (mc < 0) return 0;
    Eigen::Matrix3d src, dst;
    const int vi[3] = {d.a, d.b, d.c}, mi[3] = {ma, mb, mc};
    for (int k = 0; k < 3; ++k) {
      src.col(k) = M.points[mi[k]].cast<double>();
      dst.col(k) = V.points[vi[k]].cast<double>();
    }
    X_SM = Eigen::Isometry3d(Eigen::umeyama(src, dst, false));
    // the sampled normals must agree once placed
    for (int k = 0; k < 3; ++k)
      if ((X_SM.linear() * M.normals[mi[k]].cast<double>()).dot(V.normals[vi[k]].cast<double>()) < 0.5) return 0;
    // votes: probe points of the view that land on the model
    const Eigen::Isometry3f X_MS = X_SM.inverse().cast<float>();
    int count = 0;
    for (int i : probe) count += grid.Near(X_MS * V.points[i]) ? 1 : 0;
    return count;
  };

  // samples in blocks of ransac_block: after each block, stop once the best
  // pose so far lands ransac_stop_votes of the probes on the model (a clear
  // view; a cluttered or ambiguous one goes on to ransac_iterations). The
  // blocks are fixed, so the thread count cannot change where it stops.
  std::vector<int> votes(P.ransac_iterations, 0);
  size_t done = 0;
  int most = 0;
  while (done < votes.size()) {
    const size_t n = std::min<size_t>(static_cast<size_t>(P.ransac_block), votes.size() - done);
    ParallelFor(n, P.threads, [&](size_t k) {
      Eigen::Isometry3d X;
      votes[done + k] = evaluate(done + k, X);
    });
    most = std::max(most, *std::max_element(votes.begin() + done, votes.begin() + done + n));
    done += n;
    if (most >= P.ransac_stop_votes * static_cast<double>(probe.size())) break;
  }
  votes.resize(done);
  if (samples) *samples = static_cast<int>(done);

  // best voted first; keep distinct poses only
  std::vector<size_t> order;
  for (size_t s = 0; s < votes.size(); ++s)
    if (votes[s] > 0) order.push_back(s);
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return votes[a] > votes[b]; });
  std::vector<Eigen::Isometry3d> out;
  for (size_t o : order) {
    Eigen::Isometry3d X;
    evaluate(o, X);  // the same pose again: a sample is a pure function of (seed, s)
    bool fresh = true;
    for (const auto& Y : out) fresh = fresh && Distinct(X, Y, pr);
    if (fresh) out.push_back(X);
    if (static_cast<int>(out.size()) >= P.hypotheses) break;
  }
  return out;
}

// centroid and principal axes (columns, by decreasing variance) of a cloud
std::pair<Eigen::Vector3d, Eigen::Matrix3d> PrincipalAxes(const base::PointCloud& c) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : c.points) mean += p.cast<double>();
  mean /= std::max<size_t>(1, c.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : c.points) {
    const Eigen::Vector3d d = p.cast<double>() - mean;
    cov += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  Eigen::Matrix3d axes = es.eigenvectors().rowwise().reverse();  // decreasing
  return {mean, axes};
}

}  // namespace

void AlignParams::Validate() const {
  auto bad = [](const std::string& field, const std::string& why) {
    throw base::InputError("align", field + " " + why);
  };
  if (method != "default" && method != "sac-ia" && method != "prerejective")
    bad("method", "must be 'default' or 'sac-ia', not '" + method + "'");
  if (prerejective_iterations < 1) bad("prerejective_iterations", "must be >= 1");
  if (!(voxel_m >= 0.0) || !std::isfinite(voxel_m)) bad("voxel_m", "must be >= 0 (0: automatic)");
  if (threads < 1) bad("threads", "must be >= 1");
  if (!(normal_radius_factor > 0.5)) bad("normal_radius_factor", "must be > 0.5");
  if (!(feature_radius_factor > normal_radius_factor)) bad("feature_radius_factor", "must exceed normal_radius_factor");
  if (ransac_iterations < 1 || ransac_iterations > 10000000) bad("ransac_iterations", "must be in [1, 1e7]");
  if (ransac_block < 1) bad("ransac_block", "must be >= 1");
  if (!(ransac_stop_votes > 0.0)) bad("ransac_stop_votes", "must be > 0 (> 1: never stop early)");
  if (hypotheses < 1) bad("hypotheses", "must be >= 1");
  if (refine_points < 10) bad("refine_points", "must be >= 10");
  if (screen_points < 10) bad("screen_points", "must be >= 10");
  if (screen_iterations < 0) bad("screen_iterations", "must be >= 0");
  if (refine_best < 1) bad("refine_best", "must be >= 1");
  if (polish_iterations < 0) bad("polish_iterations", "must be >= 0");
  if (flip_hypotheses < 0) bad("flip_hypotheses", "must be >= 0");
  if (!(edge_similarity > 0.0 && edge_similarity < 1.0)) bad("edge_similarity", "must be in (0, 1)");
  if (match_neighbours < 1 || match_neighbours > 50) bad("match_neighbours", "must be in [1, 50]");
  if (!(ratio_test > 0.0 && ratio_test <= 1.0)) bad("ratio_test", "must be in (0, 1]");
  if (sacia_iterations < 1 || sacia_samples < 3 || sacia_k_correspondences < 1)
    bad("sacia_*", "need iterations >= 1, samples >= 3, k >= 1");
  if (!(sacia_min_sample_factor >= 0.0)) bad("sacia_min_sample_factor", "must be >= 0");
  if (!(sacia_max_correspondence_factor > 0.0)) bad("sacia_max_correspondence_factor", "must be > 0");
  if (!(sacia_icp_max_correspondence_factor > 0.0)) bad("sacia_icp_max_correspondence_factor", "must be > 0");
  if (!(sacia_icp_transformation_epsilon >= 0.0)) bad("sacia_icp_transformation_epsilon", "must be >= 0");
  if (!(sacia_icp_fitness_epsilon >= 0.0)) bad("sacia_icp_fitness_epsilon", "must be >= 0");
  if (icp_iterations < 0) bad("icp_iterations", "must be >= 0");
  if (!(icp_start_factor > 0.0 && icp_end_factor > 0.0)) bad("icp_*_factor", "must be > 0");
  if (!(inlier_factor > 0.0)) bad("inlier_factor", "must be > 0");
  if (!(min_fitness >= 0.0 && min_fitness <= 1.0)) bad("min_fitness", "must be in [0, 1]");
  if (!(ambiguity_ratio > 0.0 && ambiguity_ratio <= 1.0)) bad("ambiguity_ratio", "must be in (0, 1]");
  if (!(distinct_rotation_deg > 0.0) || !(distinct_translation_factor > 0.0)) bad("distinct_*", "must be > 0");
}

// the bounding-box diagonal of the finite points: the scale of a cloud for
// the working resolution and the scale check (not the object's diameter,
// planner/metrics.h)
static double BoxDiagonal(const base::PointCloud& cloud) {
  const auto box = FiniteBounds(cloud);
  return box.isEmpty() ? 0.0 : box.diagonal().norm();
}

// "the view is about 1000x the model's size: ..." naming the likely unit
// mismatch: the nearest of mm, cm, inch against m (in log scale)
static std::string ScaleMismatchMessage(double view_diag, double model_diag) {
  const double scale = view_diag / model_diag;
  struct Unit {
    double factor;
    const char* name;
  };
  const Unit units[] = {{1000.0, "mm"}, {100.0, "cm"}, {1.0 / 0.0254, "inches"}};
  const double big = scale >= 1.0 ? scale : 1.0 / scale;
  const Unit* best = &units[0];
  for (const auto& u : units)
    if (std::abs(std::log(big / u.factor)) < std::abs(std::log(big / best->factor))) best = &u;
  char buf[400];
  if (scale >= 1.0)
    std::snprintf(buf, sizeof buf,
                  "extent %.4g is %.3gx the model's %.4g m, about %.0fx: the view is probably in %s and the model in "
                  "m (scale the view by %.4g; align has no scale option)",
                  view_diag, scale, model_diag, best->factor, best->name, 1.0 / best->factor);
  else
    std::snprintf(buf, sizeof buf,
                  "extent %.4g m is 1/%.3g of the model's %.4g, about 1/%.0f: the model is probably in %s and the "
                  "view in m (scale the model by %.4g; align has no scale option)",
                  view_diag, 1.0 / scale, model_diag, best->factor, best->name, 1.0 / best->factor);
  return buf;
}

// the feature parameters of an alignment at working resolution `voxel`
static FeatureParams FeatureParamsAt(double voxel, const AlignParams& params) {
  FeatureParams fp;
  fp.voxel_m = voxel;
  fp.normal_radius_factor = params.normal_radius_factor;
  fp.feature_radius_factor = params.feature_radius_factor;
  fp.threads = params.threads;
  return fp;
}

CachedFeatures PrecomputeModelFeatures(const base::PointCloud& model_M, const AlignParams& params, int rungs,
                                       base::Diagnostics* diagnostics) {
  params.Validate();
  if (rungs < 1) throw base::InputError("rungs", "must be at least 1, got " + std::to_string(rungs));
  QuietPcl();
  const double model_diag = BoxDiagonal(model_M);
  if (!(model_diag > 1e-6)) throw base::InputError("model", "all points coincide");
  const double voxel = params.voxel_m > 0.0 ? params.voxel_m : model_diag / 30.0;
  const CachedFeatures first = ModelFeatures(model_M, FeatureParamsAt(voxel, params), params.model_cache, diagnostics);
  // the coarser rungs of AlignModelToView's ladder (steps of 2^(1/4)), the
  // resolutions of sparser views; only when the voxel is chosen per view
  if (params.voxel_m <= 0.0)
    for (int r = 1; r < rungs; ++r)
      ModelFeatures(model_M, FeatureParamsAt(voxel * std::exp2(r / 4.0), params), params.model_cache, diagnostics);
  return first;
}

size_t MinViewPoints(const AlignParams& params) {
  return static_cast<size_t>(std::ceil(M_PI * params.feature_radius_factor * params.feature_radius_factor));
}

// Confidence: P(pose right) = 1 / (1 + exp(-z)), z linear in the features
// below; the constants and how they were fitted: kDefaultConf, kSaciaConf.
double AlignConfidence(const std::string& method, double score, double rival_score, double view_model_ratio) {
  const double s = std::clamp(score, -1.0, 1.0);
  // gap to the best pose that places the model differently, relative to the score
  const double gap = s > 1e-9 ? std::clamp((s - std::max(0.0, rival_score)) / s, 0.0, 1.0) : 0.0;
  const double lv = std::log(std::max(1e-3, view_model_ratio));
  double z;
  if (method != "default")  // sac-ia (and the bench's prerejective): one hypothesis, no rival
    z = kSaciaConf[0] + kSaciaConf[1] * s + kSaciaConf[2] * lv;
  else
    z = kDefaultConf[0] + kDefaultConf[1] * s + kDefaultConf[2] * gap + kDefaultConf[3] * lv;
  return 1.0 / (1.0 + std::exp(-z));
}

AlignResult AlignModelToView(const base::PointCloud& model_M, const base::PointCloud& view_S, const AlignParams& params,
                             base::Diagnostics* diagnostics) {
  params.Validate();
  QuietPcl();
  const auto t_start = Clock::now();
  AlignResult res;
  res.method = params.method;
  res.seed = params.seed;
  res.threads = params.threads;

  // usable input: enough finite points at comparable scales
  constexpr size_t kMinPoints = 20;
  const size_t nm = CountFinite(model_M), nv = CountFinite(view_S);
  if (nm < kMinPoints)
    throw base::InputError("model", "has " + std::to_string(nm) + " finite points; at least " +
                                        std::to_string(kMinPoints) + " are needed");
  if (nv < MinViewPoints(params)) {
    char buf[300];
    std::snprintf(buf, sizeof buf,
                  "has %zu finite points; at least %zu are needed (one FPFH neighbourhood: a disc of the feature "
                  "radius, %g voxels)",
                  nv, MinViewPoints(params), params.feature_radius_factor);
    throw base::InputError("view", buf);
  }
  const double model_diag = BoxDiagonal(model_M), view_diag = BoxDiagonal(view_S);
  if (!(model_diag > 1e-6)) throw base::InputError("model", "all points coincide");
  if (!(view_diag > 1e-6)) throw base::InputError("view", "all points coincide");
  const double scale = view_diag / model_diag;
  if (scale > 50.0 || scale < 0.02) throw base::InputError("view", ScaleMismatchMessage(view_diag, model_diag));

  // working resolution
  double voxel = params.voxel_m;
  if (voxel <= 0.0) {
    voxel = model_diag / 30.0;
    // a view sparser than that sets it, rounded up to a rung of a ladder of
    // steps of 2^(1/4) from the model's voxel: views at about the same range
    // share a resolution, so the model's features computed for one serve the
    // others (planner/feature_cache.h); unless the rung leaves the view too
    // few points for one feature neighbourhood, where the unrounded voxel does not
    const double needed = 1.2 * MeanNearestNeighbourSpacing(view_S);
    if (needed > voxel) {
      const double rung = voxel * std::exp2(std::ceil(4.0 * std::log2(needed / voxel) - 1e-9) / 4.0);
      voxel = VoxelDownsample(view_S, rung).size() >= MinViewPoints(params) ? rung : needed;
    }
  }
  if (voxel > 0.25 * model_diag)
    throw base::InputError("align", "voxel " + std::to_string(voxel) + " m is too coarse for a model of " +
                                        std::to_string(model_diag) + " m");
  res.voxel_m = voxel;

  // features on both clouds
  const auto t_feat = Clock::now();
  const FeatureParams fp = FeatureParamsAt(voxel, params);
  // the model's side once per model and resolution (planner/feature_cache.h)
  const CachedFeatures cached = ModelFeatures(model_M, fp, params.model_cache, diagnostics);
  const FeatureCloud& model = *cached.features;
  res.model_features = FeatureSourceName(cached.source);
  res.seconds_model_features = cached.seconds;
  const FeatureCloud view = ComputeFeatures(view_S, FeatureRole::kView, fp);
  res.normal_radius_m = model.normal_radius_m;
  res.feature_radius_m = model.feature_radius_m;
  res.model_points = model.cloud.size();
  res.view_points = view.cloud.size();
  res.seconds_features = SecondsSince(t_feat);
  auto finish = [&](const std::string& msg) {
    res.message = msg;
    res.seconds = SecondsSince(t_start);
    return res;
  };
  res.view_model_ratio = model.cloud.empty() ? 0.0 : static_cast<double>(view.cloud.size()) / model.cloud.size();
  if (view.cloud.size() < MinViewPoints(params)) {
    char buf[300];
    std::snprintf(buf, sizeof buf,
                  "has %zu points at the working resolution (voxel %.3g mm); at least %zu are needed: one FPFH "
                  "neighbourhood, a disc of the %.3g mm feature radius",
                  view.cloud.size(), voxel * 1000.0, MinViewPoints(params), model.feature_radius_m * 1000.0);
    throw base::InputError("view", buf);
  }
  if (model.cloud.size() < 6)
    return finish("too few points with features at voxel " + std::to_string(voxel) + " m (model " +
                  std::to_string(model.cloud.size()) + ", view " + std::to_string(view.cloud.size()) + ")");

  const ModelIndex index(model.cloud,
                         voxel * std::max({params.icp_start_factor, params.icp_end_factor, params.inlier_factor, 1.0}),
                         voxel);
  const ViewDepthMap depth(view.cloud, voxel);
  Problem pr{model, view, index, depth, params, voxel, model_diag};

  Scored best;
  double runner = 0.0;  // the best score of a distinct pose
  std::string note;
  if (params.method == "sac-ia" || params.method == "prerejective") {
    // The paper's method and nothing else: PCL's SAC-IA, then one PCL ICP of
    // the whole working view from its pose; the result is scored like the
    // default's so that `converged` means the same for both.
    const auto t_coarse = Clock::now();
    const Eigen::Matrix4f X_MS_coarse = params.method == "sac-ia"
                                            ? internal::SacIaCoarse(model, view, voxel, params, note)
                                            : internal::PrerejectiveCoarse(model, view, voxel, params);
    res.correspondences = view.cloud.size() * params.sacia_k_correspondences;
    res.seconds_coarse = SecondsSince(t_coarse);
    const auto t_refine = Clock::now();
    const Eigen::Matrix4f X_MS = internal::SacIaIcp(model, view, voxel, params, X_MS_coarse);
    res.X_SM_coarse = internal::RigidInverse(X_MS_coarse);
    best = Score(pr, internal::RigidInverse(X_MS));
    res.hypotheses_refined = 1;
    res.seconds_refine = SecondsSince(t_refine);
  } else {
    // coarse hypotheses
    const auto t_coarse = Clock::now();
    const Matches mt = internal::MatchFeatures(model, view, params.match_neighbours, params.ratio_test, params.threads);
    res.correspondences = mt.count;
    std::mt19937_64 rng(base::StageSeed(params.seed, base::Stream::kAlign));
    std::vector<Eigen::Isometry3d> hyps = CoarseRansac(pr, mt, rng, &res.ransac_samples);
    res.seconds_coarse = SecondsSince(t_coarse);
    if (hyps.empty()) return finish("no consistent FPFH correspondences found");

    // Refinement in two stages. Every hypothesis gets the first
    // screen_iterations of its ICP schedule on about screen_points view
    // points, scored on those; the refine_best best distinct ones go on with
    // the rest of the schedule on about refine_points and get the full score.
    // The chosen pose is then polished on the whole view.
    const auto t_refine = Clock::now();
    const size_t nw = view.cloud.size();
    // strides that leave at most about that many points
    auto stride_for = [nw](int points) {
      return std::max<size_t>(1, (nw + static_cast<size_t>(points) - 1) / static_cast<size_t>(points));
    };
    const size_t stride = stride_for(params.refine_points), screen_stride = stride_for(params.screen_points);
    std::vector<Scored> scored;                 // fully refined ...
    std::vector<Eigen::Isometry3d> coarse_of;   // ... and the coarse pose each came from
    int screened_count = 0;
    auto refine = [&](const std::vector<Eigen::Isometry3d>& poses, int schedule, int keep) {
      const int screen = std::min(params.screen_iterations, schedule);
      std::vector<Scored> screened(poses.size());
      ParallelFor(poses.size(), params.threads, [&](size_t h) {
        screened[h] = Score(pr, RefineIcp(pr, poses[h], 0, screen, schedule, screen_stride), screen_stride);
      });
      screened_count += static_cast<int>(poses.size());
      std::vector<size_t> order(poses.size());
      std::iota(order.begin(), order.end(), 0);
      std::stable_sort(order.begin(), order.end(),
                       [&](size_t x, size_t y) { return screened[x].score > screened[y].score; });
      std::vector<size_t> chosen;
      for (size_t o : order) {
        if (static_cast<int>(chosen.size()) >= keep) break;
        bool fresh = true;
        for (size_t c : chosen) fresh = fresh && Distinct(screened[o].X_SM, screened[c].X_SM, pr);
        for (const auto& r : scored) fresh = fresh && Distinct(screened[o].X_SM, r.X_SM, pr);
        if (fresh) chosen.push_back(o);
      }
      const size_t first = scored.size();
      scored.resize(first + chosen.size());
      ParallelFor(chosen.size(), params.threads, [&](size_t k) {
        scored[first + k] = Score(pr, RefineIcp(pr, screened[chosen[k]].X_SM, screen, schedule, schedule, stride));
      });
      for (size_t c : chosen) coarse_of.push_back(poses[c]);
    };
    refine(hyps, params.icp_iterations, params.refine_best);
    auto ranking = [&] {
      std::vector<size_t> rank(scored.size());
      std::iota(rank.begin(), rank.end(), 0);
      std::stable_sort(rank.begin(), rank.end(), [&](size_t a, size_t b) { return scored[a].score > scored[b].score; });
      return rank;
    };
    std::vector<size_t> rank = ranking();

    // Flipped poses: the best refined poses turned by half and quarter turns
    // about the model's principal axes through its centroid. A view that sees
    // one or two faces of a part fits such a turn almost as well (the classic
    // failure on flat-faced and nearly symmetric parts), and the RANSAC votes
    // cannot tell them apart; the view-aware score can, once each is refined.
    if (params.flip_hypotheses > 0) {
      const auto [centre, axes] = PrincipalAxes(model.cloud);
      std::vector<Eigen::Isometry3d> flips;
      const int tops = std::min<int>(params.flip_hypotheses, static_cast<int>(rank.size()));
      for (int t = 0; t < tops; ++t)
        for (int a = 0; a < 3; ++a)
          for (double angle : {M_PI, 0.5 * M_PI, -0.5 * M_PI}) {
            Eigen::Isometry3d F = Eigen::Isometry3d::Identity();
            F.linear() = Eigen::AngleAxisd(angle, axes.col(a)).toRotationMatrix();
            F.translation() = centre - F.linear() * centre;
            const Eigen::Isometry3d X = scored[rank[t]].X_SM * F;
            bool fresh = true;
            for (const auto& s : scored) fresh = fresh && Distinct(X, s.X_SM, pr);
            if (fresh) flips.push_back(X);
          }
      refine(flips, params.icp_iterations / 2 + 1, std::max(1, params.refine_best / 2));
      rank = ranking();
    }
    best = scored[rank[0]];
    res.X_SM_coarse = coarse_of[rank[0]];
    if (stride > 1) {
      const Scored polished = Score(pr, RefineIcp(pr, best.X_SM, 0, params.polish_iterations,
                                                  params.polish_iterations, 1));
      if (polished.score >= best.score - 1e-9) best = polished;
    }
    res.hypotheses_refined = screened_count;

    // the runner-up: the best pose distinct from the chosen one
    for (size_t r = 1; r < rank.size(); ++r)
      if (Distinct(scored[rank[r]].X_SM, best.X_SM, pr)) {
        runner = std::max(0.0, scored[rank[r]].score);
        break;
      }
    // the rival: the best distinct pose that also places the model
    // differently (ADD-S on the working model above 2% of its size), not one
    // the object's symmetry cannot tell apart
    for (size_t r = 1; r < rank.size(); ++r) {
      const Scored& c = scored[rank[r]];
      if (c.score <= 0.0) break;
      if (!Distinct(c.X_SM, best.X_SM, pr)) continue;
      if (!AddSAbove(pr, c.X_SM, best.X_SM, 0.02 * model_diag)) continue;
      res.rival_score = c.score;
      break;
    }
    res.seconds_refine = SecondsSince(t_refine);
  }

  res.X_SM = best.X_SM;
  res.fitness = best.fitness;
  res.rmse_m = best.rmse;
  res.seen_through = best.seen_through;
  res.score = best.score;
  res.runner_up_score = runner;
  res.converged = best.fitness >= params.min_fitness && best.score > 0.0;
  // sac-ia has one hypothesis and no runner-up (0 < ambiguity_ratio x a converged score): never ambiguous
  res.ambiguous = res.converged && runner >= params.ambiguity_ratio * best.score;
  res.confidence = AlignConfidence(params.method, res.score, res.rival_score, res.view_model_ratio);
  std::string msg =
      res.converged ? "aligned" : "no pose explains the view (fitness " + std::to_string(best.fitness) + ")";
  if (res.ambiguous)
    msg += "; ambiguous: a distinct pose scores " + std::to_string(runner) + " against " + std::to_string(best.score);
  if (!note.empty()) msg += "; " + note;
  return finish(msg);
}

nlohmann::json AlignResultToJson(const AlignResult& r) {
  nlohmann::json j;
  j["transform"] = base::PoseToJson(r.X_SM);
  j["coarse_transform"] = base::PoseToJson(r.X_SM_coarse);
  j["frame"] = "X_SM: model frame M into view (sensor) frame S";
  j["method"] = r.method;
  j["converged"] = r.converged;
  j["fitness"] = r.fitness;
  j["rmse_m"] = r.rmse_m;
  j["ambiguous"] = r.ambiguous;
  j["score"] = r.score;
  j["runner_up_score"] = r.runner_up_score;
  j["rival_score"] = r.rival_score;
  j["confidence"] = r.confidence;
  j["view_model_ratio"] = r.view_model_ratio;
  j["seconds"] = r.seconds;
  j["seconds_features"] = r.seconds_features;
  j["seconds_coarse"] = r.seconds_coarse;
  j["seconds_refine"] = r.seconds_refine;
  j["model_features"] = r.model_features;
  j["seconds_model_features"] = r.seconds_model_features;
  j["seed"] = r.seed;
  j["threads"] = r.threads;
  j["message"] = r.message;
  j["voxel_m"] = r.voxel_m;
  j["normal_radius_m"] = r.normal_radius_m;
  j["feature_radius_m"] = r.feature_radius_m;
  j["model_points"] = r.model_points;
  j["view_points"] = r.view_points;
  j["correspondences"] = r.correspondences;
  j["hypotheses_refined"] = r.hypotheses_refined;
  j["ransac_samples"] = r.ransac_samples;
  j["seen_through"] = r.seen_through;
  return j;
}

}  // namespace graspsim
