#include "sim/trial_phases.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "base/format.h"
#include "base/pose.h"
#include "sim/grasp_wrench.h"

namespace graspsim::sim {

namespace {

// palm trajectory of the disturbance: per axis four quarters +a, -a, -a, +a (returns to rest)
double PulseDisp(double t, double tau, double a) {
  // displacement of a bang-bang profile starting at rest
  if (t <= 0) return 0.0;
  if (t >= 4 * tau) return 0.0;
  if (t < tau) return 0.5 * a * t * t;
  if (t < 3 * tau) {
    const double u = t - tau;
    return 0.5 * a * tau * tau + a * tau * u - 0.5 * a * u * u;
  }
  const double u = t - 3 * tau;
  return 0.5 * a * tau * tau + a * tau * 2 * tau - 0.5 * a * 4 * tau * tau - a * tau * u + 0.5 * a * u * u;
}

double PulseAccel(double t, double tau, double a) {
  if (t < 0 || t >= 4 * tau) return 0.0;
  return (t < tau || t >= 3 * tau) ? a : -a;
}

double SmoothStep(double s) {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * s * (10 - 15 * s + 6 * s * s);  // zero velocity and acceleration at both ends
}

}  // namespace

TrialState::TrialState(const WorldModel& model, const base::Grasp& grasp_O, const TrialParams& params, TrialResult& r)
    : model_(model),
      hand_(model.hand()),
      params_(params),
      r_(r),
      X_WG_(model.target().X_WO * grasp_O.X_CG),
      width_((grasp_O.t - grasp_O.p).norm()),
      pinch_(ChooseGraspType(model, grasp_O, params) == GraspType::kPinch),
      X_GH_(pinch_ ? hand_.X_PH() : hand_.X_GH()) {
  r_.grasp_O = grasp_O;
  r_.grasp_type = pinch_ ? GraspType::kPinch : GraspType::kFingers;
  r_.X_WH_grasp = X_WG_ * X_GH_;
  for (const auto& f : hand_.finger_names()) r_.finger_forces_n.emplace_back(f, 0.0);
  r_.states_recorded = params.record_snapshots;
  if (timeline_) {
    r_.timeline.dt_s = params.timeline_dt_s;
    r_.timeline.joint_names = MovingJointNames(hand_.urdf());
    r_.timeline.digit_names = hand_.finger_names();
  }
}

TrialState::~TrialState() {
  if (tw_)
    for (auto& d : drives_) tw_->world().removeMultiBodyConstraint(d.motor.get());
}

void TrialState::FinishTimeline() {
  if (timeline_ && tw_ && sampled_ && last_sample_step_ != r_.steps) Sample();
}

PhaseResult TrialState::PreGrasp() {
  if (width_ > hand_.max_opening_m()) {
    return Ending{Outcome::kUnreachable, Phase::kPreGrasp,
                  "pair width " + base::FormatG(width_, 4) + " m exceeds the hand's maximum opening " +
                      base::FormatG(hand_.max_opening_m(), 4) + " m"};
  }
  const Eigen::Isometry3d X_WH_pre = X_WH_at(params_.backoff_m);
  tw_ = std::make_unique<TrialWorld>(model_, X_WH_pre, params_);
  dt_ = tw_->dt();
  AddDrives();
  tw_->DrivePalm(X_WH_pre, X_WH_pre);
  tw_->world().performDiscreteCollisionDetection();
  std::optional<Ending> hit;
  WalkContacts(*tw_, [&](const ContactRef& c) {
    if (c.depth_m() > params_.penetration_tol_m && c.involves_hand()) {
      hit = Ending{Outcome::kCollision, Phase::kPreGrasp,
                   tw_->NameOf(c.a) + " penetrates " + tw_->NameOf(c.b) + " by " +
                       base::FormatG(c.depth_m() * 1000, 4) + " mm at the pre-grasp pose"};
      return true;
    }
    return false;
  });
  return hit;
}

PhaseResult TrialState::Approach() {
  phase_ = 0;
  if (timeline_) Sample();  // t = 0: the palm at the pre-grasp pose
  const int n_approach = std::max(1, static_cast<int>(std::lround(params_.approach_s / dt_)));
  // the object floats: where it was before the approach, and the first hand link to touch it
  X_WO_start_ = tw_->X_WO();
  const btCollisionObject* object = &tw_->object();
  for (int k = 0; k < n_approach; ++k) {
    const double s0 = SmoothStep(double(k) / n_approach), s1 = SmoothStep(double(k + 1) / n_approach);
    if (!Step(X_WH_at(params_.backoff_m * (1 - s0)), X_WH_at(params_.backoff_m * (1 - s1)), {}))
      return Unstable(Phase::kApproach);
    std::optional<Ending> hit;
    WalkContacts(*tw_, [&](const ContactRef& c) {
      if (!c.involves_hand()) return false;
      const btCollisionObject* other = c.hand_a >= 0 ? c.b : c.a;
      // a touch: a point at or inside contact, or one that took an impulse (a speculative contact)
      if (other == object && push_.link.empty() && (c.depth_m() >= 0.0 || c.pt.getAppliedImpulse() > 0.0)) {
        push_.link = tw_->NameOf(c.hand_a >= 0 ? c.a : c.b);
        push_.time_s = t_;
      }
      if (!other->isStaticObject() || !(c.depth_m() > params_.penetration_tol_m)) return false;
      hit = Ending{Outcome::kCollision, Phase::kApproach,
                   tw_->NameOf(c.a) + " hits " + tw_->NameOf(c.b) + " on the approach"};
      return true;
    });
    if (hit) return hit;
    if (auto pushed = Pushed()) return pushed;
  }
  return std::nullopt;
}

PhaseResult TrialState::Pushed() {
  if (push_.link.empty()) return std::nullopt;  // nothing touched the object on the approach
  const Eigen::Isometry3d X_WO = tw_->X_WO();
  push_.moved_m = (X_WO.translation() - X_WO_start_.translation()).norm();
  push_.moved_rad = base::RotationAngleBetween(X_WO_start_, X_WO);
  if (!(push_.moved_m > params_.push_translation_tol_m || push_.moved_rad > params_.push_rotation_tol_rad))
    return std::nullopt;
  push_.valid = true;
  r_.push = push_;
  if (params_.record_snapshots) r_.struck = Snapshot(*tw_, t_);
  const std::string when = phase_ == 0 ? "" : " (by t = " + base::FormatG(t_, 3) + " s, before the grasp formed)";
  return Ending{Outcome::kPushed, Phase::kApproach,
                push_.link + " struck the floating object at t = " + base::FormatG(push_.time_s, 3) +
                    " s on the approach and moved it " + base::FormatG(push_.moved_m * 1000, 3) + " mm, " +
                    base::FormatG(push_.moved_rad * 180 / M_PI, 3) + " deg" + when + " (the approach allows " +
                    base::FormatG(params_.push_translation_tol_m * 1000, 3) + " mm, " +
                    base::FormatG(params_.push_rotation_tol_rad * 180 / M_PI, 3) + " deg)"};
}

PhaseResult TrialState::Close() {
  phase_ = 1;
  BulletHand& hb = tw_->hand_bt();
  for (auto& d : drives_) {
    if (d.role.close && !pinch_) d.motor->setVelocityTarget(params_.close_speed, 1.0);
  }
  const int n_close_max = static_cast<int>(std::lround(params_.close_max_s / dt_));
  constexpr double kTouchN = 0.05;
  const int n_squeeze = std::max(1, static_cast<int>(std::lround(params_.squeeze_s / dt_)));
  int gate_step = -1, still = 0;
  const double t_close0 = t_;
  // the pinch: the commanded tip separation shrinks from the pre-grasp's to pinch_squeeze_m inside the
  // pair; the pinch joints follow the hand's table with position targets and velocity feed-forward
  const double w_end = std::max(width_ - params_.pinch_squeeze_m, 0.0);
  bool ramping = pinch_;
  for (auto& d : drives_) {
    if (d.pinch >= 0) d.motor->setMaxAppliedImpulse(d.effort * params_.pinch_close_fraction * dt_);
  }
  for (int k = 0; k < n_close_max; ++k) {
    if (pinch_) {
      const double w_now = std::max(w_end, pinch_open_m_ - params_.pinch_speed_m_s * k * dt_);
      const double w_next = std::max(w_end, pinch_open_m_ - params_.pinch_speed_m_s * (k + 1) * dt_);
      const auto q_now = hand_.PinchPose(w_now), q_next = hand_.PinchPose(w_next);
      for (auto& d : drives_) {
        if (d.pinch < 0) continue;
        d.motor->setPositionTarget(q_next[d.pinch], 0.2);
        d.motor->setVelocityTarget((q_next[d.pinch] - q_now[d.pinch]) / dt_, 1.0);
      }
      ramping = w_now > w_end;
    }
    if (!Step(r_.X_WH_grasp, r_.X_WH_grasp, {})) return Unstable(Phase::kClose);
    const auto f = FingerNormals();
    bool finger = false;
    for (size_t i = 1; i < f.size(); ++i) finger = finger || f[i] > kTouchN;
    if (gate_step < 0 && f[0] > kTouchN && finger) gate_step = k;
    // a strike on the approach whose push carries the object off before the grasp forms
    if (gate_step < 0)
      if (auto pushed = Pushed()) return pushed;
    if (gate_step >= 0 && k - gate_step >= n_squeeze) break;
    // early end: every closing joint has stopped (at its limit or blocked) without the gate
    bool moving = false;
    for (const auto& d : drives_) {
      if (d.role.close && std::abs(hb.JointVel(d.link)) > 0.05) moving = true;
    }
    still = moving ? 0 : still + 1;
    if (gate_step < 0 && !ramping && k * dt_ > 0.1 && still > 20 && params_.stop_early) break;
  }
  r_.close_seconds = t_ - t_close0;
  X_HO_close_ = r_.X_WH_grasp.inverse() * tw_->X_WO();
  close_forces_ = FingerNormals();
  if (params_.record_snapshots) r_.after_close = Snapshot(*tw_, t_);

  const auto f = FingerNormals();
  bool finger = false;
  for (size_t i = 1; i < f.size(); ++i) finger = finger || f[i] > kContactForceMin;
  if (!(f[0] > kContactForceMin) || !finger) {
    r_.contact_links = cs_.touching_links;
    return Ending{Outcome::kNoContact, Phase::kClose,
                  f[0] > kContactForceMin ? "no finger opposes the thumb" : "the thumb does not touch the object"};
  }
  return std::nullopt;
}

PhaseResult TrialState::Settle() {
  phase_ = 2;
  BulletHand& hb = tw_->hand_bt();
  // each finger's proximal closing joint (the smallest link index: links are depth-first) presses;
  // the thumb (anvil) and the finger's other closing joints are position-held where the close left them
  std::map<int, int> proximal;  // finger -> link
  for (const auto& d : drives_) {
    if (!d.role.close || d.role.anvil) continue;
    const int finger = FingerOfDrive(d);
    const auto it = proximal.find(finger);
    if (it == proximal.end() || d.link < it->second) proximal[finger] = d.link;
  }
  for (auto& d : drives_) {
    if (!d.role.close || (pinch_ && d.pinch < 0)) continue;  // not closing: stays where it is held
    if (d.role.anvil || (!params_.squeeze_all_joints && proximal[FingerOfDrive(d)] != d.link)) {
      d.motor->setPositionTarget(hb.JointPos(d.link), 0.2);
      d.motor->setVelocityTarget(0.0, 1.0);
      d.motor->setMaxAppliedImpulse(d.effort * params_.hold_scale * dt_);
    } else {
      d.motor->setMaxAppliedImpulse(0.0);
      hold_.emplace_back(d.link, params_.hold_fraction * params_.hold_scale * d.effort);
    }
  }
  const int n_settle = std::max(1, static_cast<int>(std::lround(params_.settle_s / dt_)));
  const int n_avg = std::min(n_settle, 20);
  std::vector<double> favg(hand_.finger_names().size(), 0.0);
  for (int k = 0; k < n_settle; ++k) {
    if (!Step(r_.X_WH_grasp, r_.X_WH_grasp, hold_)) return Unstable(Phase::kSettle);
    SlipFromClose();
    if (k >= n_settle - n_avg) {
      const auto f = FingerNormals();
      for (size_t i = 0; i < f.size(); ++i) favg[i] += f[i] / n_avg;
    }
  }
  for (size_t i = 0; i < favg.size(); ++i) r_.finger_forces_n[i].second = favg[i];
  X_HO_ref_ = r_.X_WH_grasp.inverse() * tw_->X_WO();
  if (params_.analytic && cs_.touching_links > 0) {
    // the analytic check is a second opinion: its linear program failing leaves it unchecked
    // (trials.json analytic: null), never the physics verdict undecided
    try {
      Analyze();
    } catch (const std::logic_error&) {
      r_.analytic = AnalyticCheck{};
    }
  }
  if (cs_.touching_links == 0) {
    double fingers = 0.0;
    for (size_t i = 1; i < close_forces_.size(); ++i) fingers += close_forces_[i];
    return Ending{Outcome::kLost, Phase::kSettle,
                  "the object left the hand while settling: it moved " +
                      base::FormatG(r_.max_slip_from_close_m * 1000, 4) + " mm, " +
                      base::FormatG(r_.max_slip_from_close_rad * 180 / M_PI, 4) +
                      " deg from where the close left it (thumb " + base::FormatG(close_forces_[0], 4) +
                      " N, fingers " + base::FormatG(fingers, 4) + " N at the end of close)"};
  }
  return std::nullopt;
}

PhaseResult TrialState::Disturb() {
  phase_ = 3;
  const double tau = params_.pulse_s;
  const int n_pulse = static_cast<int>(std::lround(4 * tau / dt_));
  const int n_quarter = n_pulse / 4;
  const BodyModel& obj = tw_->object_model();
  const double m = obj.mass_kg;
  const Eigen::Matrix3d R_WG = X_WG_.linear();
  double min_normal = std::numeric_limits<double>::infinity();
  int no_contact_steps = 0;
  const auto slip = [&]() {
    const Eigen::Isometry3d X_HO = tw_->X_WH().inverse() * tw_->X_WO();
    r_.max_slip_m = std::max(r_.max_slip_m, (X_HO.translation() - X_HO_ref_.translation()).norm());
    r_.max_slip_rad = std::max(r_.max_slip_rad, base::RotationAngleBetween(X_HO_ref_, X_HO));
  };
  const auto palm_at = [&](int axis, double s) {
    // palm pose at time s into the pulse of `axis` (0-2 linear, 3-5 angular)
    Eigen::Isometry3d X = r_.X_WH_grasp;
    if (axis < 3) {
      const double d = PulseDisp(s, tau, params_.linear_accel);
      X.pretranslate(R_WG.col(axis) * d);
    } else {
      const double th = PulseDisp(s, tau, params_.angular_accel);
      Eigen::Isometry3d Rot = Eigen::Isometry3d::Identity();
      Rot.linear() = Eigen::AngleAxisd(th, Eigen::Vector3d::Unit(axis - 3)).toRotationMatrix();
      X = X_WG_ * Rot * X_GH_;
    }
    return X;
  };
  std::vector<double> force_errs, torque_errs;
  for (int axis = 0; axis < 6 && !lost_; ++axis) {
    Eigen::Vector3d J_sum = Eigen::Vector3d::Zero();  // contact impulse over the current quarter
    for (int k = 0; k < n_pulse; ++k) {
      const double s0 = k * dt_, s1 = (k + 1) * dt_;
      if (!Step(palm_at(axis, s0), palm_at(axis, s1), hold_)) return Unstable(Phase::kDisturb);
      slip();
      SlipFromClose();
      // commanded acceleration (world) of this step
      const double acc = PulseAccel(s0 + 0.5 * dt_, tau, axis < 3 ? params_.linear_accel : params_.angular_accel);
      // wrench residual per constant-acceleration stretch (the middle stretch is two quarters long),
      // averaged over its steady part: the first quarter of each stretch (the transient) is skipped
      const int q_index = k / n_quarter;
      const int stretch_start = q_index == 0 ? 0 : (q_index <= 2 ? n_quarter : 3 * n_quarter);
      const int stretch_len = (q_index == 1 || q_index == 2 ? 2 : 1) * n_quarter;
      const int skip = stretch_len / 4;
      if (k - stretch_start >= skip) J_sum += (axis < 3 ? cs_.force_W : cs_.torque_W) * dt_;
      const bool end_of_stretch = (k + 1) % n_quarter == 0 && (q_index != 1);
      if (end_of_stretch) {
        const double len = (stretch_len - skip) * dt_;
        const Eigen::Vector3d mean = J_sum / len;
        if (axis < 3) {
          const Eigen::Vector3d want = m * acc * R_WG.col(axis);
          const double err = (mean - want).norm();
          r_.wrench.force_n = std::max(r_.wrench.force_n, err);
          if (m * params_.linear_accel > 0) {
            r_.wrench.force_rel = std::max(r_.wrench.force_rel, err / (m * params_.linear_accel));
            force_errs.push_back(err / (m * params_.linear_accel));
          }
        } else {
          const Eigen::Matrix3d R_WB = ToEigen(tw_->object().getWorldTransform()).linear();
          const Eigen::Matrix3d I_W = R_WB * obj.inertia_B.asDiagonal() * R_WB.transpose();
          const Eigen::Vector3d want = I_W * (acc * R_WG.col(axis - 3));
          const double err = (mean - want).norm();
          r_.wrench.torque_nm = std::max(r_.wrench.torque_nm, err);
          if (want.norm() > 0) {
            r_.wrench.torque_rel = std::max(r_.wrench.torque_rel, err / want.norm());
            torque_errs.push_back(err / want.norm());
          }
        }
        J_sum.setZero();
      }
      const auto f = FingerNormals();
      double fingers = 0.0;
      for (size_t i = 1; i < f.size(); ++i) fingers += f[i];
      min_normal = std::min(min_normal, std::min(f[0], fingers));
      no_contact_steps = cs_.touching_links == 0 ? no_contact_steps + 1 : 0;
      const Eigen::Isometry3d X_HO = tw_->X_WH().inverse() * tw_->X_WO();
      if ((X_HO.translation() - X_HO_ref_.translation()).norm() > params_.lost_distance_m ||
          no_contact_steps * dt_ > 0.05) {
        lost_ = true;
        lost_contact_ = no_contact_steps * dt_ > 0.05;
        if (params_.stop_early) break;
      }
    }
  }
  r_.min_normal_force_n = std::isfinite(min_normal) ? min_normal : 0.0;
  const auto median = [](std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  };
  r_.wrench.force_rel_median = median(force_errs);
  r_.wrench.torque_rel_median = median(torque_errs);
  r_.contact_links = cs_.touching_links;
  if (params_.record_snapshots) r_.after_disturb = Snapshot(*tw_, t_);
  return std::nullopt;
}

TrialResult::Direction TrialState::ExternalForce(int direction) {
  phase_ = 3;
  static const char* const kAxes[] = {"-x", "+x", "-y", "+y", "-z", "+z"};
  TrialResult::Direction d;
  d.axis = kAxes[direction];
  Eigen::Vector3d e = Eigen::Vector3d::Zero();
  e[direction / 2] = direction % 2 ? 1.0 : -1.0;
  ext_force_W_ = tw_->object_model().mass_kg * params_.external_accel * e;
  const Eigen::Isometry3d X_WO0 = model_.target().X_WO;
  const int n = std::max(1, static_cast<int>(std::lround(params_.external_force_s / dt_)));
  double min_normal = std::numeric_limits<double>::infinity();
  d.passed = true;
  for (int k = 0; k < n; ++k) {
    if (!Step(r_.X_WH_grasp, r_.X_WH_grasp, hold_)) {
      d.passed = false;
      unstable_phase_ = true;
      break;
    }
    const Eigen::Isometry3d X_WO = tw_->X_WO();
    d.slip_m = std::max(d.slip_m, (X_WO.translation() - X_WO0.translation()).norm());
    d.slip_rad = std::max(d.slip_rad, base::RotationAngleBetween(X_WO0, X_WO));
    const auto f = FingerNormals();
    double fingers = 0.0;
    for (size_t i = 1; i < f.size(); ++i) fingers += f[i];
    min_normal = std::min(min_normal, std::min(f[0], fingers));
    if (d.slip_m >= params_.external_translation_tol_m || d.slip_rad >= params_.external_rotation_tol_rad) {
      d.passed = false;
      if (params_.stop_early) break;
    }
  }
  ext_force_W_.setZero();
  r_.min_normal_force_n = std::isfinite(min_normal) ? min_normal : 0.0;
  r_.contact_links = cs_.touching_links;
  if (params_.record_snapshots) r_.after_disturb = Snapshot(*tw_, t_);
  return d;
}

Ending TrialState::Verdict() const {
  const bool slip_ok = r_.max_slip_m <= params_.translation_tol_m && r_.max_slip_rad <= params_.rotation_tol_rad;
  const bool slip_close_ok =
      r_.max_slip_from_close_m <= params_.translation_tol_m && r_.max_slip_from_close_rad <= params_.rotation_tol_rad;
  const bool grip_ok = r_.min_normal_force_n >= params_.min_hold_force_n;
  const bool carried = r_.wrench.force_rel <= params_.carry_residual;
  if (!lost_ && slip_ok && slip_close_ok && carried && grip_ok && r_.contact_links >= 2) {
    return Ending{Outcome::kHeld, Phase::kNone, ""};
  }
  const std::string slip = base::FormatG(r_.max_slip_m * 1000, 4) + " mm, " +
                           base::FormatG(r_.max_slip_rad * 180 / M_PI, 4) + " deg from the end of settle; " +
                           base::FormatG(r_.max_slip_from_close_m * 1000, 4) + " mm, " +
                           base::FormatG(r_.max_slip_from_close_rad * 180 / M_PI, 4) + " deg from the end of close";
  if (lost_ || r_.contact_links == 0) {
    return Ending{Outcome::kLost, Phase::kDisturb,
                  std::string(lost_contact_ || r_.contact_links == 0 ? "the hand lost all contact with the object"
                                                                     : "the object left the hand") +
                      " (slip " + slip + ")"};
  }
  if (!slip_ok || !slip_close_ok)
    return Ending{Outcome::kSlipped, Phase::kDisturb, "slip " + slip + " beyond tolerance"};
  if (!carried) {
    return Ending{Outcome::kSlipped, Phase::kDisturb,
                  "not carried: the contacts' mean force missed m·a by " + base::FormatG(100 * r_.wrench.force_rel, 3) +
                      " % on a stretch of the disturbance (held allows " +
                      base::FormatG(100 * params_.carry_residual, 3) + " %; slip " + slip + ")"};
  }
  if (!grip_ok) {
    return Ending{Outcome::kSlipped, Phase::kDisturb,
                  "no firm grip: the thumb or the opposing fingers fell to " + base::FormatG(r_.min_normal_force_n, 4) +
                      " N during the disturbance (held needs " + base::FormatG(params_.min_hold_force_n, 4) +
                      " N; slip " + slip + ")"};
  }
  return Ending{
      Outcome::kSlipped, Phase::kDisturb,
      "only " + std::to_string(r_.contact_links) + " hand link touches the object at the end (slip " + slip + ")"};
}

Eigen::Isometry3d TrialState::X_WH_at(double depth_back) const {
  Eigen::Isometry3d X_GGb = Eigen::Isometry3d::Identity();
  X_GGb.translation() = Eigen::Vector3d(0, 0, depth_back);
  return X_WG_ * X_GGb * X_GH_;
}

void TrialState::AddDrives() {
  BulletHand& hb = tw_->hand_bt();
  const UrdfModel& u = hand_.urdf();
  const std::vector<double> q_pinch = pinch_ ? hand_.PinchPose(pinch_open_m_) : std::vector<double>{};
  for (const auto& role : u.hand.roles) {
    JointDrive d;
    d.urdf_joint = u.JointIndex(role.joint);
    if (pinch_) {
      const auto& pj = hand_.pinch_joints();
      const auto it = std::find(pj.begin(), pj.end(), d.urdf_joint);
      if (it != pj.end()) d.pinch = static_cast<int>(it - pj.begin());
    }
    d.link = hand_.BodyOfLink(u.joints[d.urdf_joint].child_link) - 1;
    d.role = role;
    const double effort = u.joints[d.urdf_joint].effort > 0 ? u.joints[d.urdf_joint].effort : 1.0;
    d.effort = effort * params_.torque_scale;
    d.motor = std::make_unique<btMultiBodyJointMotor>(&hb.mb_of(d.link), hb.local(d.link), 0.0, d.effort * dt_);
    // the pinch: its joints start at the open pinch pose; closing joints it does not drive stay open
    const double q0 = d.pinch >= 0 ? q_pinch[d.pinch] : role.open;
    if (role.close && !pinch_) {
      d.motor->setVelocityTarget(0.0, 1.0);
    } else {
      d.motor->setPositionTarget(q0, 0.2);
      d.motor->setVelocityTarget(0.0, 1.0);
    }
    tw_->world().addMultiBodyConstraint(d.motor.get());
    hb.SetJointPos(d.link, q0);
    drives_.push_back(std::move(d));
  }
  // mimic followers start consistent with their leaders
  for (int i = 0; i < hb.num_links(); ++i) {
    const UrdfJoint& j = u.joints[hand_.bodies()[i + 1].urdf_joint];
    if (j.mimic_joint < 0) continue;
    const int leader = hand_.BodyOfLink(u.joints[j.mimic_joint].child_link) - 1;
    hb.SetJointPos(i, j.mimic_multiplier * hb.JointPos(leader) + j.mimic_offset);
  }
}

bool TrialState::Step(const Eigen::Isometry3d& X_now, const Eigen::Isometry3d& X_next,
                      const std::vector<std::pair<int, double>>& torques) {
  BulletHand& hb = tw_->hand_bt();
  const UrdfModel& u = hand_.urdf();
  for (int i = 0; i < hb.num_links(); ++i) {
    const double b = u.joints[hand_.bodies()[i + 1].urdf_joint].damping;
    // (a fixed joint has no coordinate to damp: Bullet would write another link's torque)
    if (b > 0 && hb.dof_count(i) > 0) hb.AddJointTorque(i, -b * hb.JointVel(i));
  }
  for (const auto& [link, tau] : torques) hb.AddJointTorque(link, tau);
  if (!ext_force_W_.isZero()) tw_->object().applyCentralForce(ToBt(ext_force_W_));
  tw_->DrivePalm(X_now, X_next);
  tw_->Step();
  t_ += dt_;
  ++r_.steps;
  cs_ = ReadContacts(*tw_);
  unstable_ = CheckHealth(*tw_, params_, cs_);
  if (timeline_ && t_ + 1e-9 * dt_ >= next_sample_k_ * params_.timeline_dt_s) Sample();
  return unstable_.empty();
}

void TrialState::Sample() {
  std::vector<double> row;
  row.reserve(16 + r_.timeline.joint_names.size() + r_.timeline.digit_names.size());
  row.push_back(Micro(t_));
  AppendPose(row, tw_->X_WO());
  AppendPose(row, tw_->X_WH());
  for (const double q : MovingJointPositions(*tw_)) row.push_back(Micro(q));
  for (const double f : FingerNormals()) row.push_back(Micro(f));
  row.push_back(phase_);
  r_.timeline.samples.push_back(std::move(row));
  sampled_ = true;
  last_sample_step_ = r_.steps;
  // the next sample at the first multiple of dt_s after now
  while (next_sample_k_ * params_.timeline_dt_s <= t_ + 1e-9 * dt_) ++next_sample_k_;
}

double TrialState::NormalBound(int body, const Eigen::Vector3d& p_W, const Eigen::Vector3d& n_W) const {
  const BulletHand& hb = tw_->hand_bt();
  double bound = std::numeric_limits<double>::infinity();
  for (int b = body; b > 0; b = hand_.bodies()[b].parent_body) {
    const int link = b - 1;
    const btMultibodyLink& L = hb.link(link);
    if (L.m_jointType != btMultibodyLink::eRevolute) continue;
    double limit = std::numeric_limits<double>::infinity();
    for (const auto& [l, tau] : hold_)
      if (l == link) limit = std::abs(tau);
    for (const auto& d : drives_)
      if (d.link == link && !std::isfinite(limit)) limit = d.effort * (d.role.close ? params_.hold_scale : 1.0);
    if (!std::isfinite(limit)) continue;  // a mimic follower: its torque is the gear constraint's
    const Eigen::Isometry3d X_WB = hb.BodyPose(b);
    const Eigen::Vector3d pivot = X_WB * Eigen::Vector3d(-ToEigen(L.m_dVector));
    const Eigen::Vector3d axis = X_WB.linear() * ToEigen(L.getAxisTop(0));
    const double per_newton = std::abs(axis.dot((p_W - pivot).cross(-n_W)));
    if (per_newton > 1e-9) bound = std::min(bound, limit / per_newton);
  }
  return bound;
}

void TrialState::Analyze() {
  AnalyticCheck& a = r_.analytic;
  std::vector<WrenchContact> contacts;
  std::vector<int> body_of;
  WalkContacts(*tw_, [&](const ContactRef& c) {
    const auto oc = OnObject(*tw_, c);
    if (!oc || oc->hand_body < 0 || c.pt.getDistance() > 0.0005) return false;
    const bool obj_is_a = c.a == &tw_->object();
    const Eigen::Vector3d n = (obj_is_a ? 1.0 : -1.0) * ToEigen(c.pt.m_normalWorldOnB);
    for (size_t k = 0; k < contacts.size(); ++k) {  // nearby points of one link: one contact
      if (body_of[k] == oc->hand_body && (contacts[k].p - oc->p_W).norm() < 0.001) return false;
    }
    WrenchContact w;
    w.p = oc->p_W;
    w.n = n;
    w.mu = c.pt.m_combinedFriction;
    w.max_normal_n = NormalBound(oc->hand_body, oc->p_W, n);
    contacts.push_back(w);
    body_of.push_back(oc->hand_body);
    return false;
  });
  const BodyModel& obj = tw_->object_model();
  const Eigen::Vector3d com = ToEigen(tw_->object().getCenterOfMassPosition());
  double rho = 0.0;
  for (const auto& part : obj.parts_B)
    for (const auto& v : part) rho = std::max(rho, v.norm());
  a.valid = true;
  a.contacts = static_cast<int>(contacts.size());
  a.rho_m = rho;
  for (const auto& c : contacts) a.bound_sum_n += c.max_normal_n;
  a.epsilon = rho > 0 ? FerrariCannyEpsilon(contacts, com, rho) : 0.0;
  // the disturbance wrenches the contacts must supply: m·a along the axes of G; for the rotations
  // about G's axes through its origin, I·alpha and m·(alpha × (com - origin of G))
  const Eigen::Matrix3d R_WG = X_WG_.linear();
  const Eigen::Matrix3d R_WB = ToEigen(tw_->object().getWorldTransform()).linear();
  const Eigen::Matrix3d I_W = R_WB * obj.inertia_B.asDiagonal() * R_WB.transpose();
  a.min_scale = 1.0;
  a.resists = true;
  static const char* const kNames[] = {"x", "y", "z", "rx", "ry", "rz"};
  for (int axis = 0; axis < 6; ++axis) {
    for (const double sign : {1.0, -1.0}) {
      Eigen::Vector3d f, tau;
      if (axis < 3) {
        f = obj.mass_kg * params_.linear_accel * sign * R_WG.col(axis);
        tau.setZero();
      } else {
        const Eigen::Vector3d alpha = params_.angular_accel * sign * R_WG.col(axis - 3);
        f = obj.mass_kg * alpha.cross(com - X_WG_.translation());
        tau = I_W * alpha;
      }
      const ResistResult rr = ResistWrench(contacts, com, -f, -tau);  // the inertial load on the object
      if (rr.scale < a.min_scale) {
        a.min_scale = rr.scale;
        a.weakest = std::string(sign > 0 ? "+" : "-") + kNames[axis];
      }
      a.resists = a.resists && rr.resisted;
    }
  }
}

void TrialState::SlipFromClose() {
  const Eigen::Isometry3d X_HO = tw_->X_WH().inverse() * tw_->X_WO();
  r_.max_slip_from_close_m =
      std::max(r_.max_slip_from_close_m, (X_HO.translation() - X_HO_close_.translation()).norm());
  r_.max_slip_from_close_rad = std::max(r_.max_slip_from_close_rad, base::RotationAngleBetween(X_HO_close_, X_HO));
}

std::vector<double> TrialState::FingerNormals() const {
  std::vector<double> f(hand_.finger_names().size(), 0.0);
  for (size_t b = 0; b < cs_.normal_by_body.size(); ++b) {
    const int fi = hand_.FingerOfLink(hand_.bodies()[b].urdf_link);
    if (fi >= 0) f[fi] += cs_.normal_by_body[b];
  }
  return f;
}

}  // namespace graspsim::sim
