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

/// A hand as a btMultiBody; owns its shapes, colliders and constraints.
struct BulletHand {
  std::unique_ptr<btMultiBody> mb;
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<std::unique_ptr<btMultiBodyLinkCollider>> colliders;  ///< per body; null when no geometry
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
};

/// Builds the multibody with the palm at X_WH and all joints at zero; mesh
/// colliders are hulls of `hulls` (LoadHandMeshHulls of the same hand; no file
/// is read here). Every link collider gets the coefficient `friction` (Bullet
/// multiplies it with the other body's, FrictionModel). When `world` is given,
/// colliders and constraints are added to it (hand group); the caller removes
/// them before destruction (BulletHand's destructor does it when world is set).
std::unique_ptr<BulletHand> BuildBulletHand(const HandModel& hand, const HandMeshHulls& hulls,
                                            const Eigen::Isometry3d& X_WH, btMultiBodyDynamicsWorld* world,
                                            double margin_m, double friction);

/// Pose of body i (0 = base) frame B in the world, from the multibody state.
Eigen::Isometry3d BodyPoseW(const btMultiBody& mb, int body);

}  // namespace graspsim::sim
