#include "sim/coulomb.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace graspsim::sim {

double CoulombPulseSlip(double amplitude, double a_c, double pulse_s) {
  const double A = std::abs(amplitude), ac = std::max(0.0, a_c);
  if (!(A > ac) || !(pulse_s > 0)) return 0.0;
  // the palm's acceleration per stretch, then rest (the last, open-ended stretch)
  const std::pair<double, double> stretches[] = {{A, pulse_s}, {-A, 2 * pulse_s}, {A, pulse_s}};
  const auto sgn = [](double v) { return v > 0 ? 1.0 : -1.0; };
  double x = 0.0, v = 0.0, largest = 0.0;  // object relative to the palm: position, velocity
  // one stretch of constant palm acceleration a_p and length T (T infinite: until the object sticks)
  const auto advance = [&](double a_p, double T) {
    while (T > 0) {
      if (v == 0.0) {
        if (std::abs(a_p) <= ac) return;  // sticks: moves with the palm for the rest of the stretch
        // breaks away: friction gives a_c along the palm's acceleration, the object falls behind
        const double r = ac * sgn(a_p) - a_p;
        if (!std::isfinite(T)) return;  // (a_p = 0 here never breaks away)
        x += 0.5 * r * T * T;
        v = r * T;
        T = 0;
      } else {
        const double r = -ac * sgn(v) - a_p;  // kinetic friction against the relative velocity
        if (r * v < 0) {
          const double t_stick = -v / r;
          if (t_stick <= T) {
            x += v * t_stick + 0.5 * r * t_stick * t_stick;
            v = 0.0;
            T -= t_stick;
            largest = std::max(largest, std::abs(x));
            continue;
          }
        }
        if (!std::isfinite(T)) return;  // at rest with r * v >= 0 only when a_c = 0: slides forever
        x += v * T + 0.5 * r * T * T;
        v += r * T;
        T = 0;
      }
      largest = std::max(largest, std::abs(x));
    }
  };
  for (const auto& [a_p, T] : stretches) advance(a_p, T);
  if (v != 0.0) {
    if (ac == 0.0) return std::numeric_limits<double>::infinity();
    advance(0.0, std::numeric_limits<double>::infinity());
  }
  return largest;
}

double CoulombPulseMargin(double a_c, double pulse_s, double tol_m) {
  const double ac = std::max(0.0, a_c);
  if (!(tol_m > 0) || !(pulse_s > 0)) return ac;
  // slip grows with the amplitude: bracket, then bisect
  double lo = ac, hi = std::max(2 * ac, tol_m / (pulse_s * pulse_s));
  while (CoulombPulseSlip(hi, ac, pulse_s) <= tol_m) {
    lo = hi;
    hi *= 2;
  }
  while (hi - lo > 1e-9 * hi) {
    const double mid = 0.5 * (lo + hi);
    (CoulombPulseSlip(mid, ac, pulse_s) <= tol_m ? lo : hi) = mid;
  }
  return lo;
}

CoulombLimit CoulombLimitOf(const WorldModel& world, const TrialResult& trial, const TrialParams& params) {
  CoulombLimit c;
  c.mass_kg = world.target().mass_kg;
  c.mu = world.friction().HandContact(world.target().friction);
  if (trial.after_close.valid) {
    double sum = 0.0;
    int n = 0;
    for (const auto& sc : trial.after_close.contacts) {
      if (sc.link < 0) continue;  // obstacles and other objects
      sum += sc.friction;
      ++n;
    }
    if (n > 0) c.mu = sum / n;
  }
  if (!trial.finger_forces_n.empty()) c.thumb_n = trial.finger_forces_n[0].second;
  for (size_t i = 1; i < trial.finger_forces_n.size(); ++i) c.fingers_n += trial.finger_forces_n[i].second;
  c.grip_n = std::min(c.thumb_n, c.fingers_n);
  c.min_disturb_n = trial.min_normal_force_n;
  const bool settled =
      trial.outcome == Outcome::kHeld || ((trial.outcome == Outcome::kSlipped || trial.outcome == Outcome::kLost) &&
                                          trial.failed_phase == Phase::kDisturb);
  c.valid = settled && c.grip_n > 0 && c.mass_kg > 0;
  if (!c.valid) return c;
  c.tangential_m_s2 = 2 * c.mu * c.grip_n / c.mass_kg;
  c.tangential_min_disturb_m_s2 = 2 * c.mu * c.min_disturb_n / c.mass_kg;
  c.one_face_m_s2 = c.mu * c.grip_n / c.mass_kg;
  c.one_face_with_slip_m_s2 = CoulombPulseMargin(c.one_face_m_s2, params.pulse_s, params.translation_tol_m);
  c.grip_axis_m_s2 = std::max(0.0, (c.grip_n - params.min_hold_force_n) / c.mass_kg);
  const bool tangential = c.one_face_with_slip_m_s2 <= c.grip_axis_m_s2;
  c.predicted_m_s2 = tangential ? c.one_face_with_slip_m_s2 : c.grip_axis_m_s2;
  c.binding = tangential ? "tangential" : "grip_axis";
  return c;
}

}  // namespace graspsim::sim
