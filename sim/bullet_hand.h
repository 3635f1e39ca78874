#pragma once
/// The hand model: a URDF loaded once into plain data for building Bullet
/// multibodies (the constant model; per-trial state lives in the world, as
/// MuJoCo's mjModel/mjData). Frames: H = palm (URDF root link), G = grasp
/// frame, L = a URDF link frame, B = a link's centre-of-mass principal-axis
/// frame (the frame Bullet simulates).
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "sim/urdf_model.h"

namespace graspsim::sim {

/// One simulated rigid body of a URDF model (the root or a link with a moving
/// or fixed joint); frame-only leaf links on fixed joints are not simulated.
struct HandBody {
  int urdf_link = -1;                                      ///< index into UrdfModel::links
  int urdf_joint = -1;                                     ///< joint to the parent (-1 for the root)
  int parent_body = -1;                                    ///< index into HandModel::bodies() (-1 for the root)
  Eigen::Isometry3d X_LB = Eigen::Isometry3d::Identity();  ///< principal COM frame in the link frame
  double mass_kg = 0.0;
  Eigen::Vector3d inertia_B = Eigen::Vector3d::Zero();  ///< principal moments, kg·m²
  bool clamped = false;  ///< mass/inertia were missing or zero and clamped (a warning was issued)
};

class HandModel {
 public:
  /// Loads a URDF (see LoadUrdf for the errors it throws). A URDF without a
  /// <graspsim> element still loads (for general use), but cannot run trials.
  static HandModel Load(const std::string& urdf_path);
  static HandModel FromUrdf(UrdfModel model);

  const UrdfModel& urdf() const { return urdf_; }
  /// bodies()[0] is the root (Bullet base); bodies()[i] is Bullet link i-1.
  const std::vector<HandBody>& bodies() const { return bodies_; }
  /// Body index of a URDF link, -1 for a frame-only link.
  int BodyOfLink(int urdf_link) const { return body_of_link_.at(urdf_link); }
  /// 0 for the thumb, 1.. for the fingers in <graspsim fingers> order, -1 for the palm and others.
  int FingerOfLink(int urdf_link) const { return finger_of_link_.at(urdf_link); }
  /// "thumb", then the fingers.
  const std::vector<std::string>& finger_names() const { return finger_names_; }
  /// Largest thumb-finger opening (m) at which the pads still oppose each
  /// other (urdf/README.md); the planner limits pair widths by it.
  double max_opening_m() const { return urdf_.hand.max_opening_m; }
  /// Palm frame H in the grasp frame G (fixed, from the URDF's grasp_frame link).
  const Eigen::Isometry3d& X_GH() const { return X_GH_; }
  bool has_hand_description() const { return urdf_.hand.present; }
  /// The hand has a fingertip pinch (<pinch> in <graspsim>) for pairs up to
  /// pinch_max_width_m() wide.
  bool has_pinch() const { return urdf_.hand.pinch.present; }
  double pinch_max_width_m() const { return urdf_.hand.pinch.max_width_m; }
  /// Palm frame H in the pinch frame P, where the fingertips meet (the pinch's
  /// counterpart of X_GH(); identity without a pinch).
  const Eigen::Isometry3d& X_PH() const { return X_PH_; }
  /// URDF joint indices of the pinch joints, in <pinch joints> order.
  const std::vector<int>& pinch_joints() const { return pinch_joints_; }
  /// Bounding box of the palm link's collision geometry in H (empty without
  /// any): the face at max z is the one the fingers close toward.
  const Eigen::AlignedBox3d& palm_box_H() const { return palm_box_H_; }
  /// Positions of the pinch joints that put the tips `width_m` apart: the
  /// <pose> table interpolated linearly, clamped to its first and last rows.
  std::vector<double> PinchPose(double width_m) const;
  /// Total mass of the simulated bodies, kg.
  double total_mass_kg() const;
  /// Warnings issued while loading: the URDF's (dropped visuals), then clamped masses.
  const std::vector<std::string>& warnings() const { return warnings_; }

 private:
  UrdfModel urdf_;
  std::vector<HandBody> bodies_;
  std::vector<int> body_of_link_;
  std::vector<int> finger_of_link_;
  std::vector<std::string> finger_names_;
  Eigen::Isometry3d X_GH_ = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_PH_ = Eigen::Isometry3d::Identity();
  std::vector<int> pinch_joints_;
  Eigen::AlignedBox3d palm_box_H_;
  std::vector<std::string> warnings_;
};

/// The convex-hull points of a hand's mesh collision geometry, loaded once
/// (LoadMesh with the URDF scale): points[urdf_link][k] for the link's k-th
/// <collision>, in its collision frame C, metres; empty for boxes, cylinders
/// and spheres. WorldModel::Compile loads them once per process, so that no
/// trial reads a mesh file.
struct HandMeshHulls {
  std::vector<std::vector<std::vector<Eigen::Vector3d>>> points;
};
/// Loads every mesh collision of `hand` (InputError naming the file when unusable).
HandMeshHulls LoadHandMeshHulls(const HandModel& hand);

/// Link frames L of every URDF link in the world, as the Bullet multibody
/// built from `hand` computes them with the palm at X_WH and joint positions
/// q (one per URDF joint, mimic entries ignored and derived from their
/// leaders). For tests of the URDF -> Bullet conversion.
std::vector<Eigen::Isometry3d> BulletLinkPoses(const HandModel& hand, const Eigen::Isometry3d& X_WH,
                                               const std::vector<double>& q);

/// Masses (kg) and principal inertias as carried into the Bullet multibody,
/// per body (for tests).
struct BulletBodyInertia {
  double mass_kg;
  Eigen::Vector3d inertia;
};
std::vector<BulletBodyInertia> BulletInertias(const HandModel& hand);

}  // namespace graspsim::sim
