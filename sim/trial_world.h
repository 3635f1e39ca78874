#pragma once
/// INTERNAL to graspsim_sim: the Bullet world of one trial (TrialWorld), built from the constant
/// WorldModel; the one walk over its contact manifolds and what the trial reads from it (the contacts
/// on the object, the snapshot, the health check). Include only from sim/*.cc (it pulls in Bullet).
#include <Eigen/Geometry>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sim/bullet_internal.h"
#include "sim/trial.h"

namespace graspsim::sim {

constexpr double kContactForceMin = 1e-4;  // N, a link "touches" above this normal force

// The Bullet world of one trial, built from the compiled model: owns every Bullet object; destroyed in
// reverse order.
class TrialWorld {
 public:
  TrialWorld(const WorldModel& model, const Eigen::Isometry3d& X_WH0, const TrialParams& params);

  ~TrialWorld();

  btMultiBodyDynamicsWorld& world() { return *world_; }
  btRigidBody& object() { return *object_; }
  const btRigidBody& object() const { return *object_; }
  BulletHand& hand_bt() { return *hand_bt_; }
  const HandModel& hand() const { return hand_; }
  double dt() const { return dt_; }
  const BodyModel& object_model() const { return *object_model_; }

  /// body index of a hand collider, -1 when the object is not a hand collider
  int HandBodyOf(const btCollisionObject* o) const;
  std::string NameOf(const btCollisionObject* o) const;

  Eigen::Isometry3d X_WO() const { return ToEigen(object_->getWorldTransform()) * object_model_->X_OB.inverse(); }
  Eigen::Isometry3d X_WH() const { return hand_bt_->BodyPose(0) * hand_.bodies()[0].X_LB.inverse(); }

  /// drives the kinematic palm: pose at the start of the step and the velocity that reaches X_WH_next
  void DrivePalm(const Eigen::Isometry3d& X_WH_now, const Eigen::Isometry3d& X_WH_next);

  void Step() { world_->stepSimulation(dt_, 0, dt_); }

 private:
  // one hull, or a compound of hulls (the children are kept in shapes_)
  std::unique_ptr<btCollisionShape> PartsShape(const std::vector<std::vector<Eigen::Vector3d>>& parts);

  btRigidBody* AddBody(const BodyModel& b);

  void AddObstacle(const ObstacleModel& o);

  const HandModel& hand_;
  double dt_;
  btDefaultCollisionConfiguration config_;
  std::unique_ptr<btCollisionDispatcher> dispatcher_;
  btDbvtBroadphase broadphase_;
  btMultiBodyConstraintSolver solver_;
  std::unique_ptr<btMultiBodyDynamicsWorld> world_;
  std::vector<std::unique_ptr<btCollisionShape>> shapes_;
  std::vector<std::unique_ptr<btRigidBody>> bodies_;
  std::vector<std::unique_ptr<btCollisionObject>> statics_;
  std::unique_ptr<BulletHand> hand_bt_;
  btRigidBody* object_ = nullptr;
  const BodyModel* object_model_ = nullptr;
  std::map<const btCollisionObject*, int> collider_body_;
  std::map<const btCollisionObject*, std::string> names_;
};

// One contact point as the walker hands it out: the manifold's two bodies, their hand body indices
// (-1 when not a hand link) and the point.
struct ContactRef {
  const btCollisionObject* a;
  const btCollisionObject* b;
  int hand_a, hand_b;
  const btManifoldPoint& pt;
  double depth_m() const { return -pt.getDistance(); }
  bool involves_hand() const { return hand_a >= 0 || hand_b >= 0; }
};

// The one walk over the contact manifolds of the last collision pass: calls f(ContactRef) for every
// point of every manifold, in the dispatcher's (deterministic) order; stops when f returns true.
template <class F>
bool WalkContacts(TrialWorld& tw, F&& f) {
  btDispatcher* d = tw.world().getDispatcher();
  for (int m = 0; m < d->getNumManifolds(); ++m) {
    const btPersistentManifold* man = d->getManifoldByIndexInternal(m);
    if (man->getNumContacts() == 0) continue;
    const btCollisionObject* a = man->getBody0();
    const btCollisionObject* b = man->getBody1();
    const int hand_a = tw.HandBodyOf(a), hand_b = tw.HandBodyOf(b);
    for (int p = 0; p < man->getNumContacts(); ++p) {
      if (f(ContactRef{a, b, hand_a, hand_b, man->getContactPoint(p)})) return true;
    }
  }
  return false;
}

// contacts on the object after a step
struct ContactSummary {
  Eigen::Vector3d force_W = Eigen::Vector3d::Zero();   // net contact force on the object, N
  Eigen::Vector3d torque_W = Eigen::Vector3d::Zero();  // about the object's COM, N·m
  std::vector<double> normal_by_body;                  // per hand body, N
  double deepest_m = 0.0;                              // largest penetration of any manifold
  std::string deepest_pair;
  int touching_links = 0;
};

// a contact point on the object: the other body, its hand body index (-1 when not a hand link) and the
// impulse on the object (m_normalWorldOnB points from B to A: the impulse pushes A along it)
struct ObjectContact {
  const btCollisionObject* other;
  int hand_body;
  Eigen::Vector3d p_W;
  Eigen::Vector3d J_W;
};
std::optional<ObjectContact> OnObject(const TrialWorld& tw, const ContactRef& c);

ContactSummary ReadContacts(TrialWorld& tw);

// the hand's visual shapes in W: each link's <visual>s at its frame L (a frame-only link's at its
// parent's frame and joint origin), or its collision shapes when it has no visual
std::vector<ShapeInstance> HandVisuals(TrialWorld& tw, const std::vector<ShapeInstance>& collisions);

// the positions of the hand's moving URDF joints, URDF order (0 for a joint without a simulated child)
std::vector<double> MovingJointPositions(TrialWorld& tw);

std::vector<std::string> MovingJointNames(const UrdfModel& u);

// v rounded to 1e-6 (no negative zero): the timeline's numbers
double Micro(double v);

// x, y, z, qw, qx, qy, qz of X (unit quaternion with qw >= 0), rounded to 1e-6
void AppendPose(std::vector<double>& row, const Eigen::Isometry3d& X);

TrialSnapshot Snapshot(TrialWorld& tw, double t);

// health: non-finite or exploding state, naming the body
std::string CheckHealth(TrialWorld& tw, const TrialParams& p, const ContactSummary& cs);

}  // namespace graspsim::sim
