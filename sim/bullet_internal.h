#pragma once
/// INTERNAL to graspsim_sim: Bullet types for the hand and bodies. Include only
/// from sim/*.cc (it pulls in Bullet, compiled with BT_USE_DOUBLE_PRECISION).
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyGearConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointLimitConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointMotor.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <btBulletDynamicsCommon.h>

#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

#include "sim/bullet_hand.h"
#include "sim/mesh.h"

namespace graspsim::sim {

inline btVector3 ToBt(const Eigen::Vector3d& v) { return btVector3(v.x(), v.y(), v.z()); }
inline Eigen::Vector3d ToEigen(const btVector3& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); }
btTransform ToBt(const Eigen::Isometry3d& X);
Eigen::Isometry3d ToEigen(const btTransform& T);
btMatrix3x3 ToBt(const Eigen::Matrix3d& R);

/// Collision filter groups.
enum CollisionGroup : int { kGroupHand = 1 << 6, kGroupObject = 1 << 7, kGroupStatic = 1 << 8 };

/// A convex hull shape with a small margin from points (optimised, polyhedral features).
std::unique_ptr<btConvexHullShape> MakeHullShape(const std::vector<Eigen::Vector3d>& points, double margin_m);

/// A hand in Bullet: one btMultiBody, or (split) one per branch of the palm. The palm is kinematic
/// (moved by the trial, not by contact), so the branches do not interact through it and one
/// multibody per branch gives the same motion with shorter Jacobians: each contact, motor and friction
/// row of the solver then spans a digit's coordinates instead of the whole hand's (docs/physics.md,
/// "Where a trial's time goes"). Owns its shapes, colliders and constraints. Bodies are HandModel's:
/// 0 the palm, b > 0 the link whose global link index is b - 1.
struct BulletHand {
  std::vector<std::unique_ptr<btMultiBody>> mbs;  ///< mbs[0]'s base is the palm
  struct Slot {
    btMultiBody* mb;
    int link;  ///< link index in mb; -1 for the palm (the base)
  };
  std::vector<Slot> slots;  ///< per body
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<std::unique_ptr<btMultiBodyLinkCollider>> colliders;  ///< per body; null when no geometry
  /// split: kinematic bases without geometry for the branches (and the palm when it has none); never in
  /// the world, they only make each base kinematic
  std::vector<std::unique_ptr<btMultiBodyLinkCollider>> base_markers;
  std::vector<std::unique_ptr<btMultiBodyConstraint>> constraints;  ///< joint limits and mimic gear constraints
  /// per body: collision shapes as plain data in the body frame B (for snapshots)
  struct Child {
    int body;
    UrdfGeometry::Type type;
    Eigen::Vector3d dims;
    Eigen::Isometry3d X_BC;
    std::string mesh_path;  ///< meshes only (dims = scale)
  };
  std::vector<Child> children;
  btMultiBodyDynamicsWorld* world = nullptr;
  ~BulletHand();

  // by global link index (body - 1)
  int num_links() const { return static_cast<int>(slots.size()) - 1; }
  btMultiBody& mb_of(int link) const { return *slots[link + 1].mb; }
  int local(int link) const { return slots[link + 1].link; }
  const btMultibodyLink& link(int link) const { return mb_of(link).getLink(local(link)); }
  int dof_count(int link) const { return this->link(link).m_dofCount; }
  double JointPos(int link) const { return mb_of(link).getJointPos(local(link)); }
  double JointVel(int link) const { return mb_of(link).getJointVel(local(link)); }
  void SetJointPos(int link, double q) { mb_of(link).setJointPos(local(link), q); }
  void AddJointTorque(int link, double tau) { mb_of(link).addJointTorque(local(link), tau); }
  /// the palm's pose (COM frame) and twist, on every base; then the colliders follow
  void SetBase(const btTransform& X_WB, const btVector3& v, const btVector3& w);
  /// Pose of body i (0 = the palm) frame B in the world, from the multibody state.
  Eigen::Isometry3d BodyPose(int body) const;
};

/// Builds the hand with the palm at X_WH and all joints at zero; mesh
/// colliders are hulls of `hulls` (LoadHandMeshHulls of the same hand; no file
/// is read here). Every link collider gets the coefficient `friction` (Bullet
/// multiplies it with the other body's, FrictionModel). When `world` is given,
/// colliders and constraints are added to it (hand group); the caller removes
/// them before destruction (BulletHand's destructor does it when world is set).
/// split: one multibody per branch of the palm with kinematic bases (the default of trials);
/// false: one multibody, its base kinematic only when the palm has collision geometry (the reference
/// path, TrialParams::split_hand).
std::unique_ptr<BulletHand> BuildBulletHand(const HandModel& hand, const HandMeshHulls& hulls,
                                            const Eigen::Isometry3d& X_WH, btMultiBodyDynamicsWorld* world,
                                            double margin_m, double friction, bool split = false);

}  // namespace graspsim::sim
