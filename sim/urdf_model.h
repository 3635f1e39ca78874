#pragma once
/// URDF parsed into a plain model (urdfdom underneath): links, joints, frames,
/// inertias, collision and visual geometry, mimic couplings, and graspsim's
/// optional <graspsim> hand description. No Bullet or urdfdom types appear here.
/// Frames: L = a URDF link frame, I = its inertial frame, C = a collision (or
/// visual) geometry frame.
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

namespace graspsim::sim {

/// Bounds of a hand URDF, checked by LoadUrdf before any work (docs/limits.md): a hand is a few
/// dozen links of grams to kilograms within a metre; values far outside are a unit or typing error
/// and would only make the physics meaningless (a 1e300 kg palm "holds" anything).
inline constexpr int kMaxUrdfLinks = 256;
inline constexpr double kMaxUrdfLinkMassKg = 1000.0;  ///< each <inertial> mass, 0 .. this
inline constexpr double kMaxUrdfSizeM = 10.0;         ///< box, cylinder, sphere sizes; every origin's offset
inline constexpr double kMaxUrdfMeshScale = 1000.0;   ///< a mesh's <mesh scale> components
inline constexpr double kMaxUrdfEffort = 1.0e5;       ///< <limit effort>, N·m or N
inline constexpr double kMaxUrdfVelocity = 1.0e4;     ///< <limit velocity>, rad/s or m/s
inline constexpr double kMaxUrdfJointRange = 1.0e3;   ///< |<limit lower/upper>|, rad or m

struct UrdfGeometry {
  enum Type { kBox, kCylinder, kSphere, kMesh };
  Type type = kBox;
  /// box: full size (x, y, z); cylinder: (radius, length along z, 0); sphere: (radius, 0, 0); mesh: scale
  Eigen::Vector3d dims = Eigen::Vector3d::Zero();
  std::string mesh_path;  ///< resolved absolute or working-directory path (meshes only)
  Eigen::Isometry3d X_LC = Eigen::Isometry3d::Identity();  ///< geometry (collision or visual) frame in the link frame
  /// visuals only: the <material>'s <color> (rgb, alpha dropped), inline or from a named robot-level
  /// <material>; nullopt when the visual gives none (drawn in the picture's hand colour)
  std::optional<Eigen::Vector3f> rgb;
  std::string material;  ///< visuals only: the material's name ("" without one)
};

struct UrdfLink {
  std::string name;
  bool has_inertial = false;  ///< false: a frame-only link (no <inertial>)
  double mass_kg = 0.0;
  Eigen::Isometry3d X_LI = Eigen::Isometry3d::Identity();  ///< inertial frame (COM) in the link frame
  Eigen::Matrix3d inertia_I = Eigen::Matrix3d::Zero();     ///< kg·m² about the COM, axes of I
  std::vector<UrdfGeometry> collisions;
  /// what pictures draw (<visual> elements, in file order); physics never reads them. Empty: the link
  /// is drawn with its collisions (urdf/README.md, "Visual geometry")
  std::vector<UrdfGeometry> visuals;
  int parent_joint = -1;          ///< index into UrdfModel::joints, -1 for the root
  std::vector<int> child_joints;  ///< in joint-name order
};

struct UrdfJoint {
  enum Type { kRevolute, kContinuous, kPrismatic, kFixed };
  std::string name;
  Type type = kFixed;
  int parent_link = -1;
  int child_link = -1;
  /// child link frame in the parent link frame at q = 0 (the URDF <origin>)
  Eigen::Isometry3d X_PC = Eigen::Isometry3d::Identity();
  Eigen::Vector3d axis_C = Eigen::Vector3d::UnitX();  ///< unit axis in the child (= joint) frame
  bool has_limits = false;
  double lower = 0.0, upper = 0.0;  ///< rad or m
  double effort = 0.0;              ///< N·m or N (0: unlimited in the URDF)
  double velocity = 0.0;            ///< rad/s or m/s
  double damping = 0.0;             ///< N·m·s/rad or N·s/m
  double friction = 0.0;
  int mimic_joint = -1;  ///< leader joint: q = multiplier * q_leader + offset
  double mimic_multiplier = 1.0;
  double mimic_offset = 0.0;
  bool Moves() const { return type != kFixed; }
};

/// One joint of the <graspsim> hand description.
struct HandJointRole {
  std::string joint;
  bool close = false;  ///< true: a closing joint (driven toward its upper limit); false: held
  double open = 0.0;   ///< pre-grasp position (close) or held position (hold), rad or m
  bool anvil = false;  ///< closing joint that is position-held after stalling (the thumb)
};

/// The optional <pinch> element of <graspsim>: a fingertip pinch for narrow
/// pairs, closed along a table of joint positions by pair width (urdf/README.md).
struct HandPinch {
  bool present = false;
  std::string grasp_frame;             ///< frame-only link P fixed to the palm: where the tips meet
  double max_width_m = 0.0;            ///< pairs up to this width are pinched
  std::vector<std::string> joints;     ///< closing joints the pinch drives (thumb and fingers)
  std::vector<double> widths_m;        ///< tip separation of each pose, strictly increasing
  std::vector<std::vector<double>> q;  ///< q[k][j]: position of joints[j] at widths_m[k], rad or m
  int row = 0;                         ///< line of <pinch> in the URDF (for messages)
};

/// The optional <graspsim> element of a hand URDF (see urdf/README.md).
struct HandDescription {
  bool present = false;
  std::string palm;         ///< base link (frame H)
  std::string grasp_frame;  ///< frame-only link G fixed to the palm
  double max_opening_m = 0.0;
  std::string thumb;  ///< the thumb's name; without digit_links its link-name prefix ("thumb" -> "thumb_*")
  std::vector<std::string> fingers;  ///< the opposing fingers' names (link-name prefixes without digit_links)
  /// each digit's links, the thumb first, then the fingers in order (a hand description file's
  /// chains); empty: digits are found by link-name prefix
  std::vector<std::vector<std::string>> digit_links;
  std::vector<HandJointRole> roles;
  HandPinch pinch;
};

struct UrdfModel {
  std::string name;
  std::string source;             ///< the file it came from
  std::vector<UrdfLink> links;    ///< depth-first from the root, children in joint-name order
  std::vector<UrdfJoint> joints;  ///< joints[k] has child link links[k + 1]
  HandDescription hand;
  /// what was accepted with a warning while loading: visuals whose mesh is missing or unreadable,
  /// dropped (one line each, naming the file and the link)
  std::vector<std::string> warnings;
  int LinkIndex(const std::string& name) const;   ///< -1 when absent
  int JointIndex(const std::string& name) const;  ///< -1 when absent
};

/// True for a hand description file beside a URDF (the extension .yaml or .yml), which LoadUrdf
/// reads through the URDF it names.
bool IsHandDescriptionFile(const std::string& path);

/// Parses a URDF file, or a hand description file (.yaml or .yml: a sidecar naming an unmodified
/// URDF, urdf/README.md) into the same model. Throws InputError naming the file (and line where
/// known) for malformed XML, a joint naming a missing link, a link with zero
/// or negative mass or non-positive-definite inertia, a missing mesh file or a
/// non-positive size of a collision or visual shape (one line naming the link),
/// unsupported joint types (floating, planar), or a malformed <graspsim> block; and for a value
/// beyond the bounds above (kMaxUrdf*), an axis that is zero or not finite, a link not connected to
/// the root (a joint cycle), or a collision mesh file that is missing or that sim::CheckMeshFile
/// refuses. A visual mesh in that state is dropped with a line in UrdfModel::warnings.
UrdfModel LoadUrdf(const std::string& path);

/// The URDF name of a joint type: "revolute", "continuous", "prismatic", "fixed".
const char* ToString(UrdfJoint::Type type);

/// The digit a link belongs to: 0 the thumb, 1.. the fingers in order, -1 none (the palm, frames).
/// By the description's digit_links when it has them, otherwise by link-name prefix.
int DigitOfLink(const HandDescription& hand, const std::string& link);

/// Link frames L in the root link frame for joint positions q (one per joint,
/// fixed joints ignored; mimic joints follow their leader, their own entry is
/// ignored). Computed from the joint origins and axes alone.
std::vector<Eigen::Isometry3d> UrdfLinkPoses(const UrdfModel& model, const std::vector<double>& q);

}  // namespace graspsim::sim
