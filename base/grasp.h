#pragma once
/// A grasp point pair (paper §4) and its mapping onto the hand: the thumb on
/// p, the four fingers together on t. All vectors are in the frame of the
/// cloud the grasp was planned on (the "frame" key of grasps.json, docs/design.md §8).
#include <Eigen/Geometry>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

namespace graspsim::base {

struct Grasp {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();         ///< thumb contact, m
  Eigen::Vector3d normal_p = Eigen::Vector3d::Zero();  ///< outward surface normal at p (unit)
  Eigen::Vector3d t = Eigen::Vector3d::Zero();         ///< finger contact, m
  Eigen::Vector3d normal_t = Eigen::Vector3d::Zero();  ///< outward surface normal at t (unit)
  double angle_rad = 0.0;                              ///< angle between the two normals (pi = exactly antipodal)
  double width_m = 0.0;                                ///< |t - p|
  /// unit approach axis (grasp frame z): perpendicular to p->t, pointing from
  /// the object towards free space; the palm waits on +z and comes in along -z
  Eigen::Vector3d approach = Eigen::Vector3d::UnitZ();
  /// grasp frame G in the cloud frame C: origin at the midpoint, x along p->t,
  /// z the approach axis towards free space (the palm moves along -z to reach G)
  Eigen::Isometry3d X_CG = Eigen::Isometry3d::Identity();
  double score = 0.0;  ///< higher is better
  int index_p = -1;    ///< point indices in the cloud (-1 when unknown)
  int index_t = -1;
};

/// The grasps file (grasps.json) as written by `plan` and read by `simulate`.
struct GraspSet {
  std::string frame = "O";  ///< frame F of every vector and pose in the file
  std::vector<Grasp> grasps;
  bool graspable = false;
  double resolution_m = 0.0;
  double seconds = 0.0;
  std::string mode;
  unsigned long long seed = 0;
  /// X_WF, the pose of frame F in the world W, when the file declares it (key
  /// "X_W" + frame, e.g. "X_WS"); `simulate` needs it for frames other than O and W
  std::optional<Eigen::Isometry3d> X_WF;
};

/// The grasp g_A (every vector and pose in frame A) expressed in frame B:
/// p_B = X_BA * p_A, directions rotated, X_BG = X_BA * X_AG.
Grasp TransformGrasp(const Grasp& g_A, const Eigen::Isometry3d& X_BA);

nlohmann::json GraspToJson(const Grasp& g);
nlohmann::json GraspSetToJson(const GraspSet& s);
/// Tolerances of the consistency check (docs/planning.md "Grasps files").
/// Lengths: kGraspLengthTolM + kGraspLengthTolRel * the length compared.
inline constexpr double kGraspLengthTolM = 1e-6;
inline constexpr double kGraspLengthTolRel = 1e-6;
/// |n| - 1 for normal_p, normal_t and approach
inline constexpr double kGraspUnitTol = 1e-3;
/// angle, rad, between an X_CG axis and the direction it must have
inline constexpr double kGraspAxisTolRad = 1e-3;
/// largest |coordinate| of p, t and the X_CG origin, m
inline constexpr double kGraspMaxCoordinateM = 1e4;

/// Empty when the grasp's fields agree, else what disagrees, e.g. "width_m 0.05
/// does not match |t - p| = 10 m". The checks, in order: p, t, the normals,
/// approach and X_CG finite and within kGraspMaxCoordinateM; the normals and
/// approach unit (kGraspUnitTol); width_m = |t - p| (length tolerance);
/// angle_rad finite in [0, pi]; X_CG rigid (1e-6), its origin the midpoint of p
/// and t (length tolerance of max(|p|, |t|)), its x axis along p->t (when p and
/// t are apart by more than the length tolerance) and its z axis along the
/// approach projected perpendicular to x (kGraspAxisTolRad each); approach not
/// parallel to p->t. Every grasp built with GraspFrame and width_m = |t - p|
/// passes, also after TransformGrasp by a rigid transform.
std::string GraspInconsistency(const Grasp& g);

/// Throws InputError naming `source` (and "grasps[i]" and the key where one is
/// to blame) when the document is not a consistent grasps file: missing keys,
/// wrong types (never a json.exception), values out of range, or a grasp whose
/// fields disagree (GraspInconsistency). Optional keys (frame, X_WF, mode,
/// graspable, resolution_m, seconds, seed, score, index_p, index_t) may be
/// absent or null, else must have their type. Values are kept as written (unit
/// vectors are checked, not renormalised), so a set read back from
/// GraspSetToJson equals the one written, bit for bit.
GraspSet GraspSetFromJson(const nlohmann::json& j, const std::string& source);

/// Grasp frame from a pair: origin at the midpoint, x along p->t, z along the
/// approach projected perpendicular to x. `approach` must not be parallel to p->t.
Eigen::Isometry3d GraspFrame(const Eigen::Vector3d& p, const Eigen::Vector3d& t, const Eigen::Vector3d& approach);

}  // namespace graspsim::base
