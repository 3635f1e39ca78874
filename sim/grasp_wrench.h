#pragma once
/// Analytic grasp checks from a contact set alone, without Bullet (issue 13): the Ferrari–Canny
/// ε (L1 grasp quality) and whether the contacts can resist a given external wrench.
///
/// Model: point contacts with Coulomb friction. Contact i pushes the object with a force
/// f_i = c_i (n_i + t_i), |t_i| <= mu_i, t_i ⟂ n_i, c_i >= 0 its normal force. The friction cone
/// is linearised into k = cone_edges edges
///   e_ij = n_i + mu_i (cos a_j t1_i + sin a_j t2_i),  a_j = 2 pi j / k,  j = 0..k-1,
/// each with unit normal component, so the linearised cone is inscribed in the true one (its
/// edges lie on the true cone; across a face it reaches mu cos(pi/k)). The tangent basis is
/// t1_i = the contact's `tangent` projected onto the plane ⟂ n_i and normalised, t2_i = n_i × t1_i;
/// with a zero `tangent`, t1_i comes from the coordinate axis least aligned with n_i (the first of
/// x, y, z with the smallest |n_i| component), so for n = ±x the edges start at +y, for n = ±y at
/// +x, for n = ±z at +x.
///
/// Bad input throws graspsim::InputError("grasp wrench", "<what is wrong>") (not
/// std::invalid_argument, as everywhere in graspsim): a NaN or infinite point, normal, tangent,
/// com, force or torque, a zero normal, mu < 0, max_normal_n < 0 or NaN, rho <= 0, cone_edges < 3.
/// Degenerate but finite input never throws: no contacts, coincident or collinear points, mu = 0
/// give ε = 0, and ResistWrench then balances at most what the contacts span (no contacts: only
/// the zero wrench).
#include <Eigen/Core>
#include <limits>
#include <vector>

namespace graspsim::sim {

/// One point contact on the object. All vectors in one fixed frame shared by the contacts and the
/// centre of mass (e.g. the world frame W or the object frame O).
struct WrenchContact {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();  ///< contact point on the object, m
  /// normal pointing INTO the object (the direction the contact pushes it); normalised here
  Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
  double mu = 0.5;  ///< Coulomb friction coefficient, >= 0
  /// bound on this contact's normal force c_i, N (>= 0; +inf: unbounded). Used by ResistWrench only.
  double max_normal_n = std::numeric_limits<double>::infinity();
  /// direction of the first cone edge's tangential part (any length; its component along n is
  /// dropped); zero or parallel to n: the default basis described above
  Eigen::Vector3d tangent = Eigen::Vector3d::Zero();
};

struct WrenchCheckOptions {
  int cone_edges = 8;  ///< k, edges per linearised friction cone (>= 3)
};

/// The Ferrari–Canny ε (L1): radius of the largest origin-centred ball inside the convex hull of
/// the primitive wrenches w_ij = [e_ij; (p_i - com) × e_ij / rho] (force in N per N of normal
/// force, torque about `com` divided by the characteristic length `rho` (m), so ε is in N per N
/// of total normal force). 0 when the origin is not strictly inside the hull (no force closure),
/// including flat hulls (fewer than 7 affinely independent wrenches). Invariant under a rigid
/// transform of all points, normals, tangents and com. Equivalently ε = min over unit
/// u = [f; tau / rho] of 1 / T(u), T(u) the least total normal force balancing u (ResistWrench's
/// total_normal_n with unbounded contacts). A small LP first tells force closure (no hull when
/// ε = 0); the hull (qhull) then costs time in its facets: about 15 ms at 8 contacts, 80 ms at 16,
/// 0.35 s at 32 (k = 8, contacts in general position; tens of thousands of facets).
double FerrariCannyEpsilon(const std::vector<WrenchContact>& contacts, const Eigen::Vector3d& com, double rho,
                           const WrenchCheckOptions& options = {});

/// Answer of ResistWrench for an external wrench w = (force, torque) acting on the object.
struct ResistResult {
  /// s == 1 (within 1e-9): contact forces in the linearised cones, each normal force within its
  /// bound, whose net wrench is exactly -w
  bool resisted = false;
  /// the largest s in [0, 1] such that s·w is balanced (1 when resisted; 0 when not even a small
  /// fraction of w can be balanced, e.g. a force pulling the object off one-sided contacts)
  double scale = 0.0;
  /// sum of the normal forces c_i of the solution, N: among the forces that balance scale·w, the
  /// ones of least total normal force (0 for a zero wrench)
  double total_normal_n = 0.0;
  /// per contact (same order), the force it applies to the object in that solution, N, same frame
  std::vector<Eigen::Vector3d> forces;
};

/// Can the contacts balance the external wrench (`force`, N; `torque`, N·m about `com`; same frame
/// as the contacts)? A linear program on the cone-edge coefficients (dense simplex, deterministic):
/// maximise s in [0, 1] subject to sum_ij lambda_ij w_ij = -s w, lambda >= 0,
/// sum_j lambda_ij <= max_normal_n_i; then, keeping s at its maximum, minimise sum lambda.
/// Meant for up to ~64 contacts × 8 edges.
ResistResult ResistWrench(const std::vector<WrenchContact>& contacts, const Eigen::Vector3d& com,
                          const Eigen::Vector3d& force, const Eigen::Vector3d& torque,
                          const WrenchCheckOptions& options = {});

}  // namespace graspsim::sim
