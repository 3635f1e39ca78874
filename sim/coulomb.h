#pragma once
/// The holding margin of a flat two-sided pinch against the Coulomb limit (docs/physics.md, "Holding
/// margin against the Coulomb limit"): a check of `simulate --margin` (sim::HoldingMargin) that does
/// not depend on Bullet. From a trial's record alone (the grip forces at the end of settle, the
/// friction coefficient Bullet applies, the target's mass) it gives the largest palm acceleration
/// the grasp can follow:
///   - tangential to the pinch faces (±y, ±z of the grasp frame G): two faces each carrying at most
///     μ F of friction, the Coulomb limit a_c = 2 μ F / m. Measured (docs/physics.md): the NUAA hand
///     holds about half of it, μ F / m, in both tangential directions (the DexGraspBench external
///     force test with the palm still gives the same): one face's friction. The model therefore
///     predicts with one face, and keeps the two-face limit for the comparison;
///   - along the grip axis (±x of G, thumb -> fingers): the fingers press with a constant torque and
///     the thumb is held in place, so when the palm accelerates towards the thumb side the fingers
///     alone must push the object and the thumb's force falls to F - m a; the verdict wants at least
///     TrialParams::min_hold_force_n there: a_x = (F - min_hold_force_n) / m. Friction plays no part.
/// HoldingMargin raises the linear acceleration of all three axes of G together (the angular
/// disturbance stays as it is), so the margin it finds is the smaller of the two. The tangential
/// limit is also given with the slip the verdict tolerates (CoulombPulseMargin): the palm's
/// bang-bang pulse may exceed the limit while the object's slip in the palm stays within
/// TrialParams::translation_tol_m.
///
/// Frames: G the grasp frame (x along p -> t, thumb on p; z the approach).
#include <string>

#include "sim/trial.h"
#include "sim/world_model.h"

namespace graspsim::sim {

/// The Coulomb model of one trial's pinch.
struct CoulombLimit {
  /// false when the trial did not reach the end of settle with the thumb and a finger pressing
  /// (nothing else below is meaningful then)
  bool valid = false;
  double mu = 0.0;       ///< friction of a hand link on the target (FrictionModel::HandContact, as Bullet)
  double mass_kg = 0.0;  ///< the target's mass in the world the trial ran in
  /// normal forces at the end of settle, mean of its last 20 steps (TrialResult::finger_forces_n): the
  /// thumb, and the sum of the fingers opposing it
  double thumb_n = 0.0, fingers_n = 0.0;
  double grip_n = 0.0;  ///< F = min(thumb_n, fingers_n)
  /// the smallest of thumb and fingers' force during the trial's disturbance (TrialResult::
  /// min_normal_force_n; at the trial's own linear_accel)
  double min_disturb_n = 0.0;
  double tangential_m_s2 = 0.0;  ///< the two-face Coulomb limit a_c = 2 μ F / m
  /// 2 μ min_disturb_n / m: the same from the weakest grip seen during the disturbance (a lower bound)
  double tangential_min_disturb_m_s2 = 0.0;
  double one_face_m_s2 = 0.0;  ///< μ F / m: one face's friction (what the hand is measured to hold)
  /// the largest bang-bang amplitude whose one-face Coulomb slip stays within the tolerance
  /// (CoulombPulseMargin(one_face_m_s2, pulse_s, translation_tol_m))
  double one_face_with_slip_m_s2 = 0.0;
  double grip_axis_m_s2 = 0.0;  ///< (F - min_hold_force_n) / m, at least 0
  /// min(one_face_with_slip_m_s2, grip_axis_m_s2): the margin HoldingMargin is expected to find
  double predicted_m_s2 = 0.0;
  std::string binding;  ///< "tangential" or "grip_axis": which of the two is predicted_m_s2 ("" when not valid)
};

/// The Coulomb model of `trial` (a graspsim-protocol trial of `world`'s target with `params`).
/// μ is world.friction().HandContact(world.target().friction); when the trial recorded its close
/// snapshot, the hand contacts' m_combinedFriction there (the coefficient Bullet used) is taken
/// instead (they agree; their mean).
CoulombLimit CoulombLimitOf(const WorldModel& world, const TrialResult& trial, const TrialParams& params);

/// The largest displacement (m) of an object in the palm along one axis over one disturbance pulse
/// of the palm (+A for pulse_s, -A for 2 pulse_s, +A for pulse_s, then rest until the object sticks),
/// when friction can give the object at most `a_c` (m/s²) of acceleration relative to nothing
/// (Coulomb, static = kinetic): exact piecewise solution. 0 when A <= a_c.
double CoulombPulseSlip(double amplitude_m_s2, double a_c_m_s2, double pulse_s);

/// The largest amplitude A (m/s²) with CoulombPulseSlip(A, a_c, pulse_s) <= tol_m (bisection to
/// 1e-9 relative); a_c when tol_m is 0.
double CoulombPulseMargin(double a_c_m_s2, double pulse_s, double tol_m);

}  // namespace graspsim::sim
