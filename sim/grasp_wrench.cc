#include "sim/grasp_wrench.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "base/error.h"

// qhull (reentrant) last: its headers define short macros (True, False, boolT, ...)
#include <libqhull_r/qhull_ra.h>

namespace graspsim::sim {
namespace {

using Vector6d = Eigen::Matrix<double, 6, 1>;

constexpr const char* kSource = "grasp wrench";

bool Finite(const Eigen::Vector3d& v) { return v.allFinite(); }

std::string Where(size_t i) { return "contact " + std::to_string(i) + ": "; }

void Validate(const std::vector<WrenchContact>& contacts, const Eigen::Vector3d& com,
              const WrenchCheckOptions& options) {
  if (options.cone_edges < 3)
    throw base::InputError(kSource, "cone_edges must be at least 3, got " + std::to_string(options.cone_edges));
  if (!Finite(com)) throw base::InputError(kSource, "centre of mass is not finite");
  for (size_t i = 0; i < contacts.size(); ++i) {
    const WrenchContact& c = contacts[i];
    if (!Finite(c.p)) throw base::InputError(kSource, Where(i) + "point is not finite");
    if (!Finite(c.n)) throw base::InputError(kSource, Where(i) + "normal is not finite");
    if (!(c.n.norm() > 1e-12)) throw base::InputError(kSource, Where(i) + "normal has zero length");
    if (!Finite(c.tangent)) throw base::InputError(kSource, Where(i) + "tangent is not finite");
    if (!std::isfinite(c.mu) || c.mu < 0.0)
      throw base::InputError(kSource, Where(i) + "mu must be finite and >= 0, got " + std::to_string(c.mu));
    if (std::isnan(c.max_normal_n) || c.max_normal_n < 0.0)
      throw base::InputError(kSource,
                             Where(i) + "max_normal_n must be >= 0 (or +inf), got " + std::to_string(c.max_normal_n));
  }
}

// The k edges of contact c's linearised cone (unit normal component), in the header's basis.
std::vector<Eigen::Vector3d> ConeEdges(const WrenchContact& c, int k) {
  const Eigen::Vector3d n = c.n.normalized();
  Eigen::Vector3d t = c.tangent - c.tangent.dot(n) * n;
  if (!(t.norm() > 1e-9 * std::max(1.0, c.tangent.norm()))) {
    int axis = 0;
    for (int i = 1; i < 3; ++i)
      if (std::abs(n(i)) < std::abs(n(axis))) axis = i;
    const Eigen::Vector3d e = Eigen::Vector3d::Unit(axis);
    t = e - e.dot(n) * n;
  }
  const Eigen::Vector3d t1 = t.normalized(), t2 = n.cross(t1);
  std::vector<Eigen::Vector3d> edges(k);
  for (int j = 0; j < k; ++j) {
    const double a = 2.0 * M_PI * j / k;
    edges[j] = n + c.mu * (std::cos(a) * t1 + std::sin(a) * t2);
  }
  return edges;
}

// ---------------------------------------------------------------------------------------------
// qhull: the facets of the hull of points in 6-D; ε = min over facets of -offset.

enum class HullStatus { kOk, kFlat, kFailed };

// Runs qhull on `points` (6 × count, column-major); on success fills min_neg_offset with
// min over facets of -offset (facet normals are unit and point outwards).
HullStatus HullMinDistance(std::vector<double>& points, int count, const char* options, double* min_neg_offset,
                           std::string* message) {
  char* err_buf = nullptr;
  size_t err_size = 0;
  FILE* err = open_memstream(&err_buf, &err_size);  // qhull's messages stay here, never on stderr
  if (err == nullptr) {
    *message = "cannot open a memory stream for qhull's messages";
    return HullStatus::kFailed;
  }
  std::string cmd = std::string("qhull ") + options;
  qhT qh_qh;
  qhT* qh = &qh_qh;
  qh_zero(qh, err);
  const int code = qh_new_qhull(qh, 6, count, points.data(), False, cmd.data(), nullptr, err);
  HullStatus status = HullStatus::kOk;
  if (code == qh_ERRnone) {
    double best = std::numeric_limits<double>::infinity();
    facetT* facet;
    FORALLfacets {
      if (facet->upperdelaunay) continue;
      best = std::min(best, -facet->offset);
    }
    *min_neg_offset = best;
  } else {
    status = code == qh_ERRsingular ? HullStatus::kFlat : HullStatus::kFailed;
  }
  qh_freeqhull(qh, !qh_ALL);
  int curlong = 0, totlong = 0;
  qh_memfreeshort(qh, &curlong, &totlong);
  std::fclose(err);
  if (status == HullStatus::kFailed) {
    std::string text = err_buf ? std::string(err_buf, err_size) : std::string();
    const size_t eol = text.find('\n');
    *message = "qhull exit code " + std::to_string(code) + ": " + text.substr(0, eol);
  }
  std::free(err_buf);
  return status;
}

// ---------------------------------------------------------------------------------------------
// Dense simplex on a tableau: A x = b, b >= 0, x >= 0; lexicographic maximisation of several
// objectives. Dantzig's rule, with Bland's rule during long stretches of degenerate pivots (no
// cycling: Bland's rule cannot cycle from any basis, and a non-degenerate pivot strictly improves
// the objective). Deterministic. Problem data are expected to be of order 1 (the caller scales),
// and every program solved here is bounded: a column that looks improving but has no positive entry
// to pivot on is rounding (a reduced cost of 1e-9 on nearly parallel contacts), and it waits for the
// next pivot instead of ending the solve as "unbounded". When the rows that need artificials all
// have b = 0 (the wrench balance of ResistWrench and OriginStrictlyInside), the start is feasible and
// phase I only drives the artificials out. Before both, a parallel jaw's flat pads (several nearly
// coplanar points per pad) made 3.6 % of such programs stop ("did not terminate"); see
// tests/sim/grasp_wrench_test.cc, ParallelJawContactSetsAlwaysSolve.

class DenseSimplex {
 public:
  // unit_col[i] >= 0: a column of A equal to e_i (a slack) usable as row i's initial basic
  // variable; -1: row i gets an artificial variable.
  DenseSimplex(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const std::vector<int>& unit_col)
      : m_(static_cast<int>(A.rows())), n_(static_cast<int>(A.cols())) {
    int artificials = 0;
    for (int i = 0; i < m_; ++i)
      if (unit_col[i] < 0) ++artificials;
    cols_ = n_ + artificials;
    T_ = Eigen::MatrixXd::Zero(m_, cols_ + 1);
    T_.leftCols(n_) = A;
    T_.col(cols_) = b;
    r_ = Eigen::RowVectorXd::Zero(cols_ + 1);
    basis_.assign(m_, -1);
    allowed_.assign(cols_, true);
    int a = n_;
    for (int i = 0; i < m_; ++i) {
      if (unit_col[i] >= 0) {
        basis_[i] = unit_col[i];
      } else {
        T_(i, a) = 1.0;
        basis_[i] = a++;
      }
    }
  }

  // Phase I; false when infeasible.
  bool FindFeasible() {
    if (cols_ > n_) {
      // artificials on rows with b = 0 (the caller's equality rows of a homogeneous system) are at
      // zero already: the start is feasible, and phase I's degenerate pivots on it are only rounding
      bool at_zero = true;
      for (int i = 0; i < m_; ++i)
        if (basis_[i] >= n_ && T_(i, cols_) > kFeasTol) at_zero = false;
      Eigen::VectorXd c = Eigen::VectorXd::Zero(cols_);
      c.tail(cols_ - n_).setConstant(-1.0);
      if (!at_zero) {
        if (!Maximise(c, false)) return false;
        if (-r_(cols_) < -kFeasTol) return false;
      }
      // drive artificials at zero level out of the basis
      for (int i = 0; i < m_; ++i) {
        if (basis_[i] < n_) continue;
        int best = -1;
        for (int j = 0; j < n_; ++j)
          if (std::abs(T_(i, j)) > kPivotTol && (best < 0 || std::abs(T_(i, j)) > std::abs(T_(i, best)))) best = j;
        if (best >= 0) Pivot(i, best);  // else: a redundant row; its artificial stays basic at 0
      }
      for (int j = n_; j < cols_; ++j) allowed_[j] = false;
    }
    return true;
  }

  // Maximises c·x over the allowed columns (c has n_ entries, or cols_ in phase I). Afterwards,
  // columns whose entering would lower this objective are disallowed (lexicographic order).
  // False when unbounded or out of iterations.
  bool Maximise(const Eigen::VectorXd& c_in, bool lock = true) {
    Eigen::VectorXd c = Eigen::VectorXd::Zero(cols_);
    c.head(c_in.size()) = c_in;
    r_ = Eigen::RowVectorXd::Zero(cols_ + 1);
    r_.head(cols_) = c.transpose();
    for (int i = 0; i < m_; ++i) r_ -= c(basis_[i]) * T_.row(i);
    std::vector<bool> in_basis(cols_, false);
    // columns whose positive reduced cost has no positive entry to pivot on: in the bounded
    // programs this class solves that is rounding, not a ray; they sit out until the next pivot
    std::vector<bool> noise(cols_, false);
    int degenerate_run = 0;
    const int max_iterations = 50 * (m_ + cols_) + 1000;
    for (int it = 0; it < max_iterations; ++it) {
      std::fill(in_basis.begin(), in_basis.end(), false);
      for (int bcol : basis_) in_basis[bcol] = true;
      const bool bland = degenerate_run > 2 * m_ + 10;
      int q = -1;
      for (int j = 0; j < cols_; ++j) {
        if (!allowed_[j] || in_basis[j] || noise[j] || r_(j) <= kCostTol) continue;
        if (q < 0 || (!bland && r_(j) > r_(q))) q = j;
        if (bland) break;
      }
      if (q < 0) {
        if (lock)
          for (int j = 0; j < cols_; ++j)
            if (!in_basis[j] && r_(j) < -kCostTol) allowed_[j] = false;
        return true;
      }
      int p = -1;
      double theta = 0.0;
      for (int i = 0; i < m_; ++i) {
        if (T_(i, q) <= kPivotTol) continue;
        const double ratio = std::max(0.0, T_(i, cols_)) / T_(i, q);
        if (p < 0 || ratio < theta - 1e-12) {
          p = i;
          theta = ratio;
        } else if (ratio <= theta + 1e-12 && basis_[i] < basis_[p]) {
          p = i;  // ties: the smallest basic column leaves (Bland)
        }
      }
      if (p < 0) {
        noise[q] = true;
        continue;
      }
      degenerate_run = theta <= 1e-13 ? degenerate_run + 1 : 0;
      Pivot(p, q);
      std::fill(noise.begin(), noise.end(), false);
    }
    return false;
  }

  Eigen::VectorXd Solution() const {
    Eigen::VectorXd x = Eigen::VectorXd::Zero(n_);
    for (int i = 0; i < m_; ++i)
      if (basis_[i] < n_) x(basis_[i]) = std::max(0.0, T_(i, cols_));
    return x;
  }

 private:
  static constexpr double kPivotTol = 1e-9;
  static constexpr double kCostTol = 1e-10;
  static constexpr double kFeasTol = 1e-9;

  void Pivot(int p, int q) {
    T_.row(p) /= T_(p, q);
    for (int i = 0; i < m_; ++i) {
      if (i == p) continue;
      const double f = T_(i, q);
      if (f != 0.0) T_.row(i) -= f * T_.row(p);
      if (T_(i, cols_) < 0.0 && T_(i, cols_) > -1e-12) T_(i, cols_) = 0.0;
    }
    r_ -= r_(q) * T_.row(p);
    basis_[p] = q;
  }

  int m_, n_, cols_;
  Eigen::MatrixXd T_;
  Eigen::RowVectorXd r_;
  std::vector<int> basis_;
  std::vector<bool> allowed_;
};

// Force closure: the origin strictly inside the hull of the `count` 6-D points (column-major) iff
// they span R^6 and some convex combination with every weight >= t > 0 is the origin. LP in
// (mu_i >= 0, t >= 0) with lambda_i = mu_i + t: maximise t s.t. sum lambda_i w_i = 0,
// sum lambda_i = 1. Reports false for t below 1e-12 (within rounding of the boundary).
bool OriginStrictlyInside(const std::vector<double>& points, int count) {
  const Eigen::Map<const Eigen::MatrixXd> Wm(points.data(), 6, count);
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(Wm);
  const Eigen::VectorXd sv = svd.singularValues();
  if (!(sv(5) > 1e-12 * sv(0))) return false;  // flat: spans less than R^6
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(7, count + 1);
  A.topLeftCorner(6, count) = Wm;
  A.block<6, 1>(0, count) = Wm.rowwise().sum();
  A.row(6).head(count).setOnes();
  A(6, count) = count;
  Eigen::VectorXd b = Eigen::VectorXd::Zero(7);
  b(6) = 1.0;
  DenseSimplex lp(A, b, std::vector<int>(7, -1));
  if (!lp.FindFeasible()) return false;  // the origin is outside the hull
  Eigen::VectorXd c = Eigen::VectorXd::Zero(count + 1);
  c(count) = 1.0;
  if (!lp.Maximise(c)) return true;  // out of iterations: let the hull decide
  return lp.Solution()(count) * count > 1e-12;
}

}  // namespace

double FerrariCannyEpsilon(const std::vector<WrenchContact>& contacts, const Eigen::Vector3d& com, double rho,
                           const WrenchCheckOptions& options) {
  Validate(contacts, com, options);
  if (!std::isfinite(rho) || !(rho > 0.0))
    throw base::InputError(kSource, "rho must be finite and > 0, got " + std::to_string(rho));
  const int k = options.cone_edges;
  const int count = static_cast<int>(contacts.size()) * k;
  if (count < 7) return 0.0;  // 7 affinely independent points span 6-D at the least
  std::vector<double> points;
  points.reserve(static_cast<size_t>(count) * 6);
  for (const WrenchContact& c : contacts) {
    const Eigen::Vector3d r = c.p - com;
    for (const Eigen::Vector3d& e : ConeEdges(c, k)) {
      const Eigen::Vector3d tau = r.cross(e) / rho;
      points.insert(points.end(), {e.x(), e.y(), e.z(), tau.x(), tau.y(), tau.z()});
    }
  }
  // The hull costs time in its facets (tens of thousands at 32 contacts); a grasp without force
  // closure needs none of them, and a small LP tells it first.
  if (!OriginStrictlyInside(points, count)) return 0.0;
  double min_neg_offset = 0.0;
  std::string message;
  HullStatus status = HullMinDistance(points, count, "", &min_neg_offset, &message);
  if (status == HullStatus::kFailed) {
    // precision trouble (nearly degenerate input): joggle the input, as qhull recommends
    status = HullMinDistance(points, count, "QJ", &min_neg_offset, &message);
  }
  if (status == HullStatus::kFlat) return 0.0;
  if (status == HullStatus::kFailed) throw std::runtime_error("FerrariCannyEpsilon: " + message);
  return std::max(0.0, min_neg_offset);
}

ResistResult ResistWrench(const std::vector<WrenchContact>& contacts, const Eigen::Vector3d& com,
                          const Eigen::Vector3d& force, const Eigen::Vector3d& torque,
                          const WrenchCheckOptions& options) {
  Validate(contacts, com, options);
  if (!Finite(force) || !Finite(torque)) throw base::InputError(kSource, "external wrench is not finite");
  const int k = options.cone_edges;
  const int nc = static_cast<int>(contacts.size());
  ResistResult result;
  result.forces.assign(nc, Eigen::Vector3d::Zero());

  // Scaling: torque rows by 1/L (L the largest contact distance from com), forces by 1/W (W the
  // norm of the scaled external wrench), so that the tableau is of order 1.
  double L = 0.0;
  for (const WrenchContact& c : contacts) L = std::max(L, (c.p - com).norm());
  if (!(L > 1e-12)) L = 1.0;
  Vector6d w;
  w << force, torque / L;
  const double W = w.norm();
  if (W == 0.0) {
    result.resisted = true;
    result.scale = 1.0;
    return result;
  }
  w /= W;

  std::vector<std::vector<Eigen::Vector3d>> edges(nc);
  for (int i = 0; i < nc; ++i) edges[i] = ConeEdges(contacts[i], k);
  std::vector<int> bounded;
  for (int i = 0; i < nc; ++i)
    if (std::isfinite(contacts[i].max_normal_n)) bounded.push_back(i);

  // columns: lambda_ij (nc*k), s, slack per bounded contact, slack of s <= 1
  // rows: 6 wrench rows, one per bounded contact, s <= 1
  const int nl = nc * k, col_s = nl, col_slack0 = nl + 1;
  const int nb = static_cast<int>(bounded.size());
  const int cols = nl + 1 + nb + 1, rows = 6 + nb + 1;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(rows, cols);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(rows);
  std::vector<int> unit_col(rows, -1);
  for (int i = 0; i < nc; ++i) {
    const Eigen::Vector3d r = (contacts[i].p - com) / L;
    for (int j = 0; j < k; ++j) {
      const Eigen::Vector3d& e = edges[i][j];
      A.block<3, 1>(0, i * k + j) = e;
      A.block<3, 1>(3, i * k + j) = r.cross(e);
    }
  }
  A.block<6, 1>(0, col_s) = w;
  for (int bi = 0; bi < nb; ++bi) {
    const int i = bounded[bi], row = 6 + bi;
    A.block(row, i * k, 1, k).setOnes();
    A(row, col_slack0 + bi) = 1.0;
    b(row) = contacts[i].max_normal_n / W;
    unit_col[row] = col_slack0 + bi;
  }
  A(rows - 1, col_s) = 1.0;
  A(rows - 1, cols - 1) = 1.0;
  b(rows - 1) = 1.0;
  unit_col[rows - 1] = cols - 1;

  DenseSimplex lp(A, b, unit_col);
  if (!lp.FindFeasible()) throw std::logic_error("ResistWrench: the zero solution was not found feasible");
  Eigen::VectorXd c_scale = Eigen::VectorXd::Zero(cols);
  c_scale(col_s) = 1.0;
  Eigen::VectorXd c_force = Eigen::VectorXd::Zero(cols);
  c_force.head(nl).setConstant(-1.0);
  if (!lp.Maximise(c_scale) || !lp.Maximise(c_force))
    throw std::logic_error("ResistWrench: the linear program did not terminate");
  const Eigen::VectorXd x = lp.Solution();

  result.scale = std::clamp(x(col_s), 0.0, 1.0);
  result.resisted = result.scale >= 1.0 - 1e-9;
  if (result.resisted) result.scale = 1.0;
  double total = 0.0;
  for (int i = 0; i < nc; ++i)
    for (int j = 0; j < k; ++j) {
      const double lambda = x(i * k + j) * W;
      total += lambda;
      result.forces[i] += lambda * edges[i][j];
    }
  result.total_normal_n = total;
  return result;
}

}  // namespace graspsim::sim
