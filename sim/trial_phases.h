#pragma once
/// INTERNAL to graspsim_sim: the state of one trial and its phases (pre-grasp, approach, close,
/// settle, disturb, the DexGraspBench external force, the verdict). The protocols (trial_protocols.cc)
/// run the phases in their order. Include only from sim/*.cc (it pulls in Bullet).
#include <Eigen/Geometry>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "sim/trial.h"
#include "sim/trial_world.h"

namespace graspsim::sim {

struct JointDrive {
  int link;  // bullet link index
  int urdf_joint;
  HandJointRole role;
  double effort;
  std::unique_ptr<btMultiBodyJointMotor> motor;
  int pinch = -1;  // index into the hand's pinch joints, -1 when the pinch does not drive it
};

// How a trial ended before its verdict.
struct Ending {
  Outcome outcome;
  Phase phase;
  std::string detail;
};
// what a phase returns: nullopt to go on, else the ending
using PhaseResult = std::optional<Ending>;

// The state of one trial (the mjData half): its Bullet world built from the const model, the joint
// drives, the clock, the last contacts, and the result being filled. One member per phase.
class TrialState {
 public:
  TrialState(const WorldModel& model, const base::Grasp& grasp_O, const TrialParams& params, TrialResult& r);
  ~TrialState();
  TrialState(const TrialState&) = delete;
  TrialState& operator=(const TrialState&) = delete;

  double time_s() const { return t_; }

  // the timeline's last sample: the state after the last step, unless it was just sampled
  void FinishTimeline();

  // pre-grasp: reachable width; the world with the palm backed off along +z of G (towards free space),
  // fingers open; no hand contact deeper than penetration_tol_m
  PhaseResult PreGrasp();

  // approach: along -z of G to the grasp pose (quintic smooth step); the hand must not hit an obstacle,
  // nor push the floating object beyond the push tolerances (Pushed)
  PhaseResult Approach();

  // close: closing joints driven at close_speed with torque-limited motors. The motors of thumb and
  // fingers oppose each other through the object, so the joints never stall while both squeeze: close
  // ends `squeeze_s` after the thumb and a finger first touch (or at close_max_s); gate: thumb contact
  // plus at least one opposing finger
  PhaseResult Close();

  // hold + settle: the fingers press with a constant torque, the thumb (anvil) is held where it
  // stalled; hold still, average finger forces over the last steps, take the reference pose X_HO_ref
  PhaseResult Settle();

  // disturb: per axis of H, a bang-bang pulse, linear (x, y, z) then angular (about H's axes through G);
  // slip, wrench residuals, finger forces; lost when the object drifts off or loses all contact
  PhaseResult Disturb();

  // the DexGraspBench disturbance of one direction (0..5: -x, +x, -y, +y, -z, +z of W): the palm held
  // where it is, an external force of external_accel × mass on the object for external_force_s; the
  // object's translation and rotation from its initial pose (before the approach) decide
  TrialResult::Direction ExternalForce(int direction);
  bool unstable_phase() const { return unstable_phase_; }
  Ending UnstableEnding() const { return Unstable(Phase::kDisturb); }

  // verdict after a complete disturb
  // held: within the slip tolerances both from the end of settle and from the end of close, at least two
  // hand links touching at the end, and thumb and opposing fingers each above min_hold_force_n throughout
  Ending Verdict() const;

 private:
  // palm pose with the grasp frame backed off `depth_back` along +z of G
  Eigen::Isometry3d X_WH_at(double depth_back) const;

  // joint drives: closing joints velocity-driven, held joints position-driven; fingers open
  void AddDrives();

  // one step: joint damping and holding torques, palm drive, step, contacts, health; false when unstable
  bool Step(const Eigen::Isometry3d& X_now, const Eigen::Isometry3d& X_next,
            const std::vector<std::pair<int, double>>& torques);

  // one timeline row of the state after the last step (TrialTimeline::samples)
  void Sample();

  Ending Unstable(Phase phase) const { return Ending{Outcome::kUnstable, phase, unstable_}; }

  // pushed: a hand link touched the object on the approach (push_.link) and the object has moved beyond
  // the push tolerances from X_WO_start_; checked every step of the approach and of the close until
  // the grasp forms (the strike's momentum carries a floating part on)
  PhaseResult Pushed();

  // the largest normal force (N) a hand link can press with at p_W along n_W (into the object): over
  // the joints from the link to the palm, torque limit / the torque a unit force costs at that joint
  // (each joint on its own: an upper bound when several contacts share a joint)
  double NormalBound(int body, const Eigen::Vector3d& p_W, const Eigen::Vector3d& n_W) const;

  // the analytic check at the end of settle (AnalyticCheck)
  void Analyze();

  int FingerOfDrive(const JointDrive& d) const { return hand_.FingerOfLink(hand_.bodies()[d.link + 1].urdf_link); }

  // largest object motion in the palm frame since the end of close
  void SlipFromClose();

  // normal force per finger (thumb first) of the last contacts
  std::vector<double> FingerNormals() const;

  const WorldModel& model_;
  const HandModel& hand_;
  const TrialParams& params_;
  TrialResult& r_;
  const Eigen::Isometry3d X_WG_;  // grasp frame in W at the object's scene pose
  const double width_;            // the pair's width, m
  const bool pinch_;              // the grasp type is the fingertip pinch
  const Eigen::Isometry3d X_GH_;  // palm in the grasp frame: X_GH, or X_PH for the pinch
  // pinch pre-grasp: tip separation, the pair plus the clearance on each side
  const double pinch_open_m_ = width_ + 2 * params_.pinch_clearance_m;
  std::unique_ptr<TrialWorld> tw_;
  std::vector<JointDrive> drives_;
  double dt_ = 0.0;
  double t_ = 0.0;
  ContactSummary cs_;                         // contacts of the last step
  std::string unstable_;                      // the health problem of the last step
  std::vector<std::pair<int, double>> hold_;  // holding torques after the close (link, N·m)
  Eigen::Isometry3d X_HO_ref_ = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_HO_close_ = Eigen::Isometry3d::Identity();  // object in the palm at the end of close
  std::vector<double> close_forces_;                              // per finger at the end of close, N
  Eigen::Isometry3d X_WO_start_ = Eigen::Isometry3d::Identity();  // the object before the approach
  TrialResult::Push push_;                                        // the approach's first touch
  bool lost_ = false;
  bool lost_contact_ = false;                              // lost because no hand link touched for 50 ms
  Eigen::Vector3d ext_force_W_ = Eigen::Vector3d::Zero();  // external force on the object each step, N
  bool unstable_phase_ = false;                            // ExternalForce ended on an unstable state
  // the timeline (TrialParams::timeline_dt_s)
  const bool timeline_ = params_.record_snapshots && params_.timeline_dt_s > 0;
  int phase_ = 0;               // the timeline's phase index of the current phase
  long next_sample_k_ = 0;      // the next sample is due at next_sample_k_ * timeline_dt_s
  long last_sample_step_ = -1;  // r_.steps at the last sample
  bool sampled_ = false;
};

}  // namespace graspsim::sim
