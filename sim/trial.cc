#include "sim/trial.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "base/clock.h"
#include "base/enum_names.h"
#include "base/error.h"
#include "base/format.h"
#include "base/pose.h"
#include "sim/bullet_internal.h"
#include "sim/grasp_wrench.h"

namespace graspsim::sim {

namespace {

constexpr double kHullMargin = 0.001;  // m, convex hull margin (Bullet's default 4 cm would inflate objects)
constexpr double kShapeMargin = 0.001;
constexpr double kContactForceMin = 1e-4;  // N, a link "touches" above this normal force

constexpr std::pair<Outcome, const char*> kOutcomeNames[] = {
    {Outcome::kHeld, "held"},           {Outcome::kSlipped, "slipped"},
    {Outcome::kLost, "lost"},           {Outcome::kNoContact, "no_contact"},
    {Outcome::kCollision, "collision"}, {Outcome::kUnreachable, "unreachable"},
    {Outcome::kUnstable, "unstable"}};
constexpr std::pair<Phase, const char*> kPhaseNames[] = {
    {Phase::kNone, ""},       {Phase::kPreGrasp, "pre_grasp"}, {Phase::kApproach, "approach"},
    {Phase::kClose, "close"}, {Phase::kSettle, "settle"},      {Phase::kDisturb, "disturb"}};
constexpr std::pair<GraspType, const char*> kGraspTypeNames[] = {{GraspType::kFingers, "fingers"},
                                                                 {GraspType::kPinch, "pinch"}};

}  // namespace

const char* ToString(Outcome o) { return base::NameOf(kOutcomeNames, o); }
const char* ToString(Phase p) { return base::NameOf(kPhaseNames, p); }
std::optional<Outcome> OutcomeFromString(const std::string& name) { return base::ValueOf(kOutcomeNames, name); }
std::optional<Phase> PhaseFromString(const std::string& name) {
  return name.empty() ? std::nullopt : base::ValueOf(kPhaseNames, name);  // "" is no phase's name in JSON
}

const std::vector<std::string>& TimelinePhases() {
  static const std::vector<std::string> k = {"approach", "close", "settle", "disturb"};
  return k;
}

const char* ToString(GraspType type) { return base::NameOf(kGraspTypeNames, type); }

double PalmGap(const TriangleMesh& mesh_O, const Eigen::Isometry3d& X_OH, const Eigen::AlignedBox3d& palm_box_H) {
  if (palm_box_H.isEmpty()) return std::numeric_limits<double>::infinity();
  const Eigen::Isometry3d X_HO = X_OH.inverse();
  const Eigen::Vector2d lo = palm_box_H.min().head<2>(), hi = palm_box_H.max().head<2>();
  const double face = palm_box_H.max().z();
  double gap = std::numeric_limits<double>::infinity();
  std::vector<Eigen::Vector3d> poly, next;
  for (const auto& t : mesh_O.triangles) {
    poly = {X_HO * mesh_O.vertices[t[0]], X_HO * mesh_O.vertices[t[1]], X_HO * mesh_O.vertices[t[2]]};
    // clip the triangle to the palm's outline (Sutherland-Hodgman against x >= lo, x <= hi, y ...)
    for (int plane = 0; plane < 4 && !poly.empty(); ++plane) {
      const int axis = plane / 2;
      const double bound = plane % 2 ? hi[axis] : lo[axis], sign = plane % 2 ? -1.0 : 1.0;
      const auto inside = [&](const Eigen::Vector3d& p) { return sign * (p[axis] - bound) >= 0; };
      next.clear();
      for (size_t i = 0; i < poly.size(); ++i) {
        const Eigen::Vector3d &a = poly[i], &b = poly[(i + 1) % poly.size()];
        if (inside(a)) next.push_back(a);
        if (inside(a) != inside(b)) next.push_back(a + (b - a) * ((bound - a[axis]) / (b[axis] - a[axis])));
      }
      poly.swap(next);
    }
    for (const auto& p : poly) gap = std::min(gap, p.z() - face);
  }
  return gap;
}

GraspType ChooseGraspType(const WorldModel& world, const base::Grasp& grasp_O, const TrialParams& params) {
  const HandModel& hand = world.hand();
  if (!params.pinch || !hand.has_pinch() || (grasp_O.t - grasp_O.p).norm() > hand.pinch_max_width_m())
    return GraspType::kFingers;
  const double gap = PalmGap(world.target().mesh_O, grasp_O.X_CG * hand.X_PH(), hand.palm_box_H());
  return gap >= params.pinch_palm_gap_m ? GraspType::kPinch : GraspType::kFingers;
}

namespace {

// The Bullet world of one trial, built from the compiled model: owns every Bullet object; destroyed in
// reverse order.
class TrialWorld {
 public:
  TrialWorld(const WorldModel& model, const Eigen::Isometry3d& X_WH0, const TrialParams& params)
      : hand_(model.hand()), dt_(model.scene().world.time_step_s) {
    const WorldParams& wp = model.scene().world;
    dispatcher_ = std::make_unique<btCollisionDispatcher>(&config_);
    world_ = std::make_unique<btMultiBodyDynamicsWorld>(dispatcher_.get(), &broadphase_, &solver_, &config_);
    world_->setGravity(ToBt(wp.gravity));
    btContactSolverInfo& info = world_->getSolverInfo();
    info.m_numIterations = wp.solver_iterations;
    info.m_minimumSolverBatchSize = 1;
    info.m_leastSquaresResidualThreshold = params.solver_residual_threshold;

    // static obstacles first, then the target, the other objects and the hand (fixed insertion order)
    for (const auto& o : model.obstacles()) AddObstacle(o);
    object_model_ = &model.target();
    object_ = AddBody(*object_model_);
    for (size_t i = 0; i < model.objects().size(); ++i) {
      if (static_cast<int>(i) != model.scene().target_index) AddBody(model.objects()[i]);
    }
    hand_bt_ = BuildBulletHand(hand_, model.hand_hulls(), X_WH0, world_.get(), kShapeMargin, model.friction().hand);
    btMultiBody* mb = hand_bt_->mb.get();
    if (hand_bt_->colliders[0]) {
      mb->setBaseDynamicType(btCollisionObject::CF_KINEMATIC_OBJECT);
    }
    // names of the colliders for diagnostics
    for (size_t bi = 0; bi < hand_bt_->colliders.size(); ++bi) {
      if (hand_bt_->colliders[bi]) collider_body_[hand_bt_->colliders[bi].get()] = static_cast<int>(bi);
    }
  }

  ~TrialWorld() {
    hand_bt_.reset();
    for (auto& b : bodies_) world_->removeRigidBody(b.get());
    for (auto& c : statics_) world_->removeCollisionObject(c.get());
  }

  btMultiBodyDynamicsWorld& world() { return *world_; }
  btMultiBody& mb() { return *hand_bt_->mb; }
  btRigidBody& object() { return *object_; }
  const btRigidBody& object() const { return *object_; }
  BulletHand& hand_bt() { return *hand_bt_; }
  const HandModel& hand() const { return hand_; }
  double dt() const { return dt_; }
  const BodyModel& object_model() const { return *object_model_; }

  /// body index of a hand collider, -1 when the object is not a hand collider
  int HandBodyOf(const btCollisionObject* o) const {
    const auto it = collider_body_.find(o);
    return it == collider_body_.end() ? -1 : it->second;
  }
  std::string NameOf(const btCollisionObject* o) const {
    const int b = HandBodyOf(o);
    if (b >= 0) return "hand link '" + hand_.urdf().links[hand_.bodies()[b].urdf_link].name + "'";
    const auto it = names_.find(o);
    return it == names_.end() ? "a body" : it->second;
  }

  Eigen::Isometry3d X_WO() const { return ToEigen(object_->getWorldTransform()) * object_model_->X_OB.inverse(); }
  Eigen::Isometry3d X_WH() const { return BodyPoseW(*hand_bt_->mb, 0) * hand_.bodies()[0].X_LB.inverse(); }

  /// drives the kinematic palm: pose at the start of the step and the velocity that reaches X_WH_next
  void DrivePalm(const Eigen::Isometry3d& X_WH_now, const Eigen::Isometry3d& X_WH_next) {
    const Eigen::Isometry3d& X_LB = hand_.bodies()[0].X_LB;
    const Eigen::Isometry3d X_WB0 = X_WH_now * X_LB, X_WB1 = X_WH_next * X_LB;
    btMultiBody& m = *hand_bt_->mb;
    m.setBaseWorldTransform(ToBt(X_WB0));
    m.setInterpolateBaseWorldTransform(ToBt(X_WB0));
    m.setBaseVel(ToBt(Eigen::Vector3d((X_WB1.translation() - X_WB0.translation()) / dt_)));
    const Eigen::AngleAxisd aa(X_WB1.linear() * X_WB0.linear().transpose());
    m.setBaseOmega(ToBt(Eigen::Vector3d(aa.axis() * aa.angle() / dt_)));
    btAlignedObjectArray<btQuaternion> q;
    btAlignedObjectArray<btVector3> v;
    m.updateCollisionObjectWorldTransforms(q, v);
  }

  void Step() { world_->stepSimulation(dt_, 0, dt_); }

 private:
  // one hull, or a compound of hulls (the children are kept in shapes_)
  std::unique_ptr<btCollisionShape> PartsShape(const std::vector<std::vector<Eigen::Vector3d>>& parts) {
    if (parts.size() == 1) return MakeHullShape(parts[0], kHullMargin);
    auto compound = std::make_unique<btCompoundShape>(false, static_cast<int>(parts.size()));
    for (const auto& part : parts) {
      auto h = MakeHullShape(part, kHullMargin);
      compound->addChildShape(btTransform::getIdentity(), h.get());
      shapes_.push_back(std::move(h));
    }
    return compound;
  }

  btRigidBody* AddBody(const BodyModel& b) {
    std::unique_ptr<btCollisionShape> shape = PartsShape(b.parts_B);
    btRigidBody::btRigidBodyConstructionInfo ci(b.mass_kg, nullptr, shape.get(), ToBt(b.inertia_B));
    ci.m_startWorldTransform = ToBt(b.X_WO * b.X_OB);
    ci.m_friction = b.friction;
    ci.m_restitution = 0.0;
    ci.m_linearDamping = 0.0;
    ci.m_angularDamping = 0.0;
    auto body = std::make_unique<btRigidBody>(ci);
    body->setActivationState(DISABLE_DEACTIVATION);
    body->setSleepingThresholds(0.0, 0.0);
    world_->addRigidBody(body.get(), kGroupObject, kGroupHand | kGroupObject | kGroupStatic);
    names_[body.get()] = "object '" + b.name + "'";
    btRigidBody* raw = body.get();
    shapes_.push_back(std::move(shape));
    bodies_.push_back(std::move(body));
    return raw;
  }

  void AddObstacle(const ObstacleModel& o) {
    std::unique_ptr<btCollisionShape> shape;
    switch (o.spec.kind) {
      case SceneObstacle::kBox:
        shape = std::make_unique<btBoxShape>(ToBt(Eigen::Vector3d(0.5 * o.spec.box_size)));
        shape->setMargin(std::min(kShapeMargin, 0.25 * o.spec.box_size.minCoeff()));
        break;
      case SceneObstacle::kCylinder:
        shape = std::make_unique<btCylinderShapeZ>(btVector3(o.spec.radius_m, o.spec.radius_m, 0.5 * o.spec.length_m));
        shape->setMargin(kShapeMargin);
        break;
      case SceneObstacle::kMesh:
        shape = PartsShape(o.parts);
        break;
    }
    auto col = std::make_unique<btCollisionObject>();
    col->setCollisionShape(shape.get());
    col->setWorldTransform(ToBt(o.spec.X_W));
    col->setFriction(o.spec.friction);
    col->setCollisionFlags(col->getCollisionFlags() | btCollisionObject::CF_STATIC_OBJECT);
    world_->addCollisionObject(col.get(), kGroupStatic, kGroupHand | kGroupObject);
    names_[col.get()] = "obstacle '" + o.spec.name + "'";
    shapes_.push_back(std::move(shape));
    statics_.push_back(std::move(col));
  }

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
std::optional<ObjectContact> OnObject(const TrialWorld& tw, const ContactRef& c) {
  const btCollisionObject* obj = &tw.object();
  if (c.a != obj && c.b != obj) return std::nullopt;
  const bool obj_is_a = c.a == obj;
  const btManifoldPoint& pt = c.pt;
  const Eigen::Vector3d n = ToEigen(pt.m_normalWorldOnB);
  Eigen::Vector3d J = n * pt.m_appliedImpulse + ToEigen(pt.m_lateralFrictionDir1) * pt.m_appliedImpulseLateral1 +
                      ToEigen(pt.m_lateralFrictionDir2) * pt.m_appliedImpulseLateral2;
  if (!obj_is_a) J = -J;
  return ObjectContact{obj_is_a ? c.b : c.a, obj_is_a ? c.hand_b : c.hand_a,
                       ToEigen(obj_is_a ? pt.getPositionWorldOnA() : pt.getPositionWorldOnB()), J};
}

ContactSummary ReadContacts(TrialWorld& tw) {
  ContactSummary s;
  s.normal_by_body.assign(tw.hand().bodies().size(), 0.0);
  const Eigen::Vector3d com = ToEigen(tw.object().getCenterOfMassPosition());
  WalkContacts(tw, [&](const ContactRef& c) {
    if (c.depth_m() > s.deepest_m) {
      s.deepest_m = c.depth_m();
      s.deepest_pair = tw.NameOf(c.a) + " and " + tw.NameOf(c.b);
    }
    if (const auto oc = OnObject(tw, c)) {
      const Eigen::Vector3d f = oc->J_W / tw.dt();
      s.force_W += f;
      s.torque_W += (oc->p_W - com).cross(f);
      if (oc->hand_body >= 0) s.normal_by_body[oc->hand_body] += c.pt.m_appliedImpulse / tw.dt();
    }
    return false;
  });
  for (double f : s.normal_by_body) s.touching_links += f > kContactForceMin;
  return s;
}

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

struct JointDrive {
  int link;  // bullet link index
  int urdf_joint;
  HandJointRole role;
  double effort;
  std::unique_ptr<btMultiBodyJointMotor> motor;
  int pinch = -1;  // index into the hand's pinch joints, -1 when the pinch does not drive it
};

// the hand's visual shapes in W: each link's <visual>s at its frame L (a frame-only link's at its
// parent's frame and joint origin), or its collision shapes when it has no visual
std::vector<ShapeInstance> HandVisuals(TrialWorld& tw, const std::vector<ShapeInstance>& collisions) {
  const HandModel& hand = tw.hand();
  const UrdfModel& urdf = hand.urdf();
  std::vector<Eigen::Isometry3d> X_WL(urdf.links.size(), Eigen::Isometry3d::Identity());
  std::vector<bool> placed(urdf.links.size(), false);
  for (size_t li = 0; li < urdf.links.size(); ++li) {  // parents come before their children
    const int b = hand.BodyOfLink(static_cast<int>(li));
    if (b >= 0) {
      X_WL[li] = BodyPoseW(tw.mb(), b) * hand.bodies()[b].X_LB.inverse();
      placed[li] = true;
    } else if (const int j = urdf.links[li].parent_joint; j >= 0 && placed[urdf.joints[j].parent_link]) {
      X_WL[li] = X_WL[urdf.joints[j].parent_link] * urdf.joints[j].X_PC;
      placed[li] = true;
    }
  }
  std::vector<ShapeInstance> out;
  for (size_t li = 0; li < urdf.links.size(); ++li) {
    const UrdfLink& link = urdf.links[li];
    if (link.visuals.empty()) {
      for (const auto& c : collisions)
        if (c.link == static_cast<int>(li)) out.push_back(c);
      continue;
    }
    if (!placed[li]) continue;
    for (const auto& v : link.visuals) out.push_back(ShapeInstanceOf(v, X_WL[li], static_cast<int>(li)));
  }
  return out;
}

// the positions of the hand's moving URDF joints, URDF order (0 for a joint without a simulated child)
std::vector<double> MovingJointPositions(TrialWorld& tw) {
  const HandModel& hand = tw.hand();
  const UrdfModel& u = hand.urdf();
  std::vector<double> q;
  for (const auto& j : u.joints) {
    if (!j.Moves()) continue;
    const int b = hand.BodyOfLink(j.child_link);
    q.push_back(b > 0 ? tw.mb().getJointPos(b - 1) : 0.0);
  }
  return q;
}

std::vector<std::string> MovingJointNames(const UrdfModel& u) {
  std::vector<std::string> names;
  for (const auto& j : u.joints)
    if (j.Moves()) names.push_back(j.name);
  return names;
}

// v rounded to 1e-6 (no negative zero): the timeline's numbers
double Micro(double v) {
  const double r = std::round(v * 1e6) / 1e6;
  return r == 0.0 ? 0.0 : r;
}

// x, y, z, qw, qx, qy, qz of X (unit quaternion with qw >= 0), rounded to 1e-6
void AppendPose(std::vector<double>& row, const Eigen::Isometry3d& X) {
  Eigen::Quaterniond q(X.linear());
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  for (int i = 0; i < 3; ++i) row.push_back(Micro(X.translation()[i]));
  for (const double c : {q.w(), q.x(), q.y(), q.z()}) row.push_back(Micro(c));
}

TrialSnapshot Snapshot(TrialWorld& tw, double t) {
  TrialSnapshot s;
  s.valid = true;
  s.time_s = t;
  s.X_WO = tw.X_WO();
  s.X_WH = tw.X_WH();
  for (const auto& c : tw.hand_bt().children) {
    ShapeInstance si;
    si.type = static_cast<ShapeInstance::Type>(c.type);
    si.dims = c.dims;
    si.X_W = BodyPoseW(tw.mb(), c.body) * c.X_BC;
    si.link = tw.hand().bodies()[c.body].urdf_link;
    si.mesh_path = c.mesh_path;
    s.hand_shapes.push_back(si);
  }
  s.hand_visuals = HandVisuals(tw, s.hand_shapes);
  WalkContacts(tw, [&](const ContactRef& c) {
    if (const auto oc = OnObject(tw, c)) {
      SnapshotContact sc;
      sc.body = tw.NameOf(oc->other);
      sc.link = oc->hand_body >= 0 ? tw.hand().bodies()[oc->hand_body].urdf_link : -1;
      if (sc.link >= 0) sc.link_name = tw.hand().urdf().links[sc.link].name;
      sc.n_W = (c.a == &tw.object() ? 1.0 : -1.0) * ToEigen(c.pt.m_normalWorldOnB);
      sc.p_W = oc->p_W;
      sc.normal_force_n = c.pt.m_appliedImpulse / tw.dt();
      sc.friction = c.pt.m_combinedFriction;
      s.contacts.push_back(sc);
    }
    return false;
  });
  const std::vector<std::string> names = MovingJointNames(tw.hand().urdf());
  const std::vector<double> q = MovingJointPositions(tw);
  for (size_t i = 0; i < names.size(); ++i) s.joints.emplace_back(names[i], q[i]);
  return s;
}

// health: non-finite or exploding state, naming the body
std::string CheckHealth(TrialWorld& tw, const TrialParams& p, const ContactSummary& cs) {
  const btRigidBody& o = tw.object();
  const Eigen::Vector3d x = ToEigen(o.getCenterOfMassPosition()), v = ToEigen(o.getLinearVelocity()),
                        w = ToEigen(o.getAngularVelocity());
  if (!x.allFinite() || !v.allFinite() || !w.allFinite())
    return "object '" + tw.object_model().name + "' has a non-finite state";
  if (v.norm() > p.max_speed_m_s || w.norm() > 50.0 * p.max_speed_m_s) {
    return "object '" + tw.object_model().name + "' exploded (speed " + base::FormatG(v.norm(), 4) + " m/s, " +
           base::FormatG(w.norm(), 4) + " rad/s)";
  }
  const btMultiBody& mb = tw.mb();
  for (int i = 0; i < mb.getNumLinks(); ++i) {
    const double q = mb.getJointPos(i), qd = mb.getJointVel(i);
    const auto& name = tw.hand().urdf().links[tw.hand().bodies()[i + 1].urdf_link].name;
    if (!std::isfinite(q) || !std::isfinite(qd)) return "hand link '" + name + "' has a non-finite joint state";
    if (std::abs(qd) > 200.0) return "hand link '" + name + "' exploded (joint speed " + base::FormatG(qd, 4) + ")";
  }
  if (cs.deepest_m > p.unstable_penetration_m) {
    return "penetration " + base::FormatG(cs.deepest_m * 1000, 4) + " mm between " + cs.deepest_pair;
  }
  return "";
}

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
  TrialState(const WorldModel& model, const base::Grasp& grasp_O, const TrialParams& params, TrialResult& r)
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
    }
  }
  ~TrialState() {
    if (tw_)
      for (auto& d : drives_) tw_->world().removeMultiBodyConstraint(d.motor.get());
  }
  TrialState(const TrialState&) = delete;
  TrialState& operator=(const TrialState&) = delete;

  double time_s() const { return t_; }

  // the timeline's last sample: the state after the last step, unless it was just sampled
  void FinishTimeline() {
    if (timeline_ && tw_ && sampled_ && last_sample_step_ != r_.steps) Sample();
  }

  // pre-grasp: reachable width; the world with the palm backed off along +z of G (towards free space),
  // fingers open; no hand contact deeper than penetration_tol_m
  PhaseResult PreGrasp() {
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

  // approach: along -z of G to the grasp pose (quintic smooth step); the hand must not hit an obstacle
  PhaseResult Approach() {
    phase_ = 0;
    if (timeline_) Sample();  // t = 0: the palm at the pre-grasp pose
    const int n_approach = std::max(1, static_cast<int>(std::lround(params_.approach_s / dt_)));
    for (int k = 0; k < n_approach; ++k) {
      const double s0 = SmoothStep(double(k) / n_approach), s1 = SmoothStep(double(k + 1) / n_approach);
      if (!Step(X_WH_at(params_.backoff_m * (1 - s0)), X_WH_at(params_.backoff_m * (1 - s1)), {}))
        return Unstable(Phase::kApproach);
      std::optional<Ending> hit;
      WalkContacts(*tw_, [&](const ContactRef& c) {
        const btCollisionObject* other = c.hand_a >= 0 ? c.b : c.a;
        if (!c.involves_hand() || !other->isStaticObject() || !(c.depth_m() > params_.penetration_tol_m)) return false;
        hit = Ending{Outcome::kCollision, Phase::kApproach,
                     tw_->NameOf(c.a) + " hits " + tw_->NameOf(c.b) + " on the approach"};
        return true;
      });
      if (hit) return hit;
    }
    return std::nullopt;
  }

  // close: closing joints driven at close_speed with torque-limited motors. The motors of thumb and
  // fingers oppose each other through the object, so the joints never stall while both squeeze: close
  // ends `squeeze_s` after the thumb and a finger first touch (or at close_max_s); gate: thumb contact
  // plus at least one opposing finger
  PhaseResult Close() {
    phase_ = 1;
    btMultiBody& mb = tw_->mb();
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
      if (gate_step >= 0 && k - gate_step >= n_squeeze) break;
      // early end: every closing joint has stopped (at its limit or blocked) without the gate
      bool moving = false;
      for (const auto& d : drives_) {
        if (d.role.close && std::abs(mb.getJointVel(d.link)) > 0.05) moving = true;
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

  // hold + settle: the fingers press with a constant torque, the thumb (anvil) is held where it
  // stalled; hold still, average finger forces over the last steps, take the reference pose X_HO_ref
  PhaseResult Settle() {
    phase_ = 2;
    btMultiBody& mb = tw_->mb();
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
        d.motor->setPositionTarget(mb.getJointPos(d.link), 0.2);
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
    if (params_.analytic && cs_.touching_links > 0) Analyze();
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

  // disturb: per axis of H, a bang-bang pulse, linear (x, y, z) then angular (about H's axes through G);
  // slip, wrench residuals, finger forces; lost when the object drifts off or loses all contact
  PhaseResult Disturb() {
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

  // the DexGraspBench disturbance of one direction (0..5: -x, +x, -y, +y, -z, +z of W): the palm held
  // where it is, an external force of external_accel × mass on the object for external_force_s; the
  // object's translation and rotation from its initial pose (before the approach) decide
  TrialResult::Direction ExternalForce(int direction) {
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
  bool unstable_phase() const { return unstable_phase_; }
  Ending UnstableEnding() const { return Unstable(Phase::kDisturb); }

  // verdict after a complete disturb
  // held: within the slip tolerances both from the end of settle and from the end of close, at least two
  // hand links touching at the end, and thumb and opposing fingers each above min_hold_force_n throughout
  Ending Verdict() const {
    const bool slip_ok = r_.max_slip_m <= params_.translation_tol_m && r_.max_slip_rad <= params_.rotation_tol_rad;
    const bool slip_close_ok =
        r_.max_slip_from_close_m <= params_.translation_tol_m && r_.max_slip_from_close_rad <= params_.rotation_tol_rad;
    const bool grip_ok = r_.min_normal_force_n >= params_.min_hold_force_n;
    if (!lost_ && slip_ok && slip_close_ok && grip_ok && r_.contact_links >= 2) {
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
    if (!grip_ok) {
      return Ending{Outcome::kSlipped, Phase::kDisturb,
                    "no firm grip: the thumb or the opposing fingers fell to " +
                        base::FormatG(r_.min_normal_force_n, 4) + " N during the disturbance (held needs " +
                        base::FormatG(params_.min_hold_force_n, 4) + " N; slip " + slip + ")"};
    }
    return Ending{
        Outcome::kSlipped, Phase::kDisturb,
        "only " + std::to_string(r_.contact_links) + " hand link touches the object at the end (slip " + slip + ")"};
  }

 private:
  // palm pose with the grasp frame backed off `depth_back` along +z of G
  Eigen::Isometry3d X_WH_at(double depth_back) const {
    Eigen::Isometry3d X_GGb = Eigen::Isometry3d::Identity();
    X_GGb.translation() = Eigen::Vector3d(0, 0, depth_back);
    return X_WG_ * X_GGb * X_GH_;
  }

  // joint drives: closing joints velocity-driven, held joints position-driven; fingers open
  void AddDrives() {
    btMultiBody& mb = tw_->mb();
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
      d.motor = std::make_unique<btMultiBodyJointMotor>(&mb, d.link, 0.0, d.effort * dt_);
      // the pinch: its joints start at the open pinch pose; closing joints it does not drive stay open
      const double q0 = d.pinch >= 0 ? q_pinch[d.pinch] : role.open;
      if (role.close && !pinch_) {
        d.motor->setVelocityTarget(0.0, 1.0);
      } else {
        d.motor->setPositionTarget(q0, 0.2);
        d.motor->setVelocityTarget(0.0, 1.0);
      }
      tw_->world().addMultiBodyConstraint(d.motor.get());
      mb.setJointPos(d.link, q0);
      drives_.push_back(std::move(d));
    }
    // mimic followers start consistent with their leaders
    for (int i = 0; i < mb.getNumLinks(); ++i) {
      const UrdfJoint& j = u.joints[hand_.bodies()[i + 1].urdf_joint];
      if (j.mimic_joint < 0) continue;
      const int leader = hand_.BodyOfLink(u.joints[j.mimic_joint].child_link) - 1;
      mb.setJointPos(i, j.mimic_multiplier * mb.getJointPos(leader) + j.mimic_offset);
    }
  }

  // one step: joint damping and holding torques, palm drive, step, contacts, health; false when unstable
  bool Step(const Eigen::Isometry3d& X_now, const Eigen::Isometry3d& X_next,
            const std::vector<std::pair<int, double>>& torques) {
    btMultiBody& mb = tw_->mb();
    const UrdfModel& u = hand_.urdf();
    for (int i = 0; i < mb.getNumLinks(); ++i) {
      const double b = u.joints[hand_.bodies()[i + 1].urdf_joint].damping;
      if (b > 0) mb.addJointTorque(i, -b * mb.getJointVel(i));
    }
    for (const auto& [link, tau] : torques) mb.addJointTorque(link, tau);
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

  // one timeline row of the state after the last step (TrialTimeline::samples)
  void Sample() {
    std::vector<double> row;
    row.reserve(16 + r_.timeline.joint_names.size());
    row.push_back(Micro(t_));
    AppendPose(row, tw_->X_WO());
    AppendPose(row, tw_->X_WH());
    for (const double q : MovingJointPositions(*tw_)) row.push_back(Micro(q));
    row.push_back(phase_);
    r_.timeline.samples.push_back(std::move(row));
    sampled_ = true;
    last_sample_step_ = r_.steps;
    // the next sample at the first multiple of dt_s after now
    while (next_sample_k_ * params_.timeline_dt_s <= t_ + 1e-9 * dt_) ++next_sample_k_;
  }

  Ending Unstable(Phase phase) const { return Ending{Outcome::kUnstable, phase, unstable_}; }

  // the largest normal force (N) a hand link can press with at p_W along n_W (into the object): over
  // the joints from the link to the palm, torque limit / the torque a unit force costs at that joint
  // (each joint on its own: an upper bound when several contacts share a joint)
  double NormalBound(int body, const Eigen::Vector3d& p_W, const Eigen::Vector3d& n_W) const {
    const btMultiBody& mb = tw_->mb();
    double bound = std::numeric_limits<double>::infinity();
    for (int b = body; b > 0; b = hand_.bodies()[b].parent_body) {
      const int link = b - 1;
      const btMultibodyLink& L = mb.getLink(link);
      if (L.m_jointType != btMultibodyLink::eRevolute) continue;
      double limit = std::numeric_limits<double>::infinity();
      for (const auto& [l, tau] : hold_)
        if (l == link) limit = std::abs(tau);
      for (const auto& d : drives_)
        if (d.link == link && !std::isfinite(limit)) limit = d.effort * (d.role.close ? params_.hold_scale : 1.0);
      if (!std::isfinite(limit)) continue;  // a mimic follower: its torque is the gear constraint's
      const Eigen::Isometry3d X_WB = BodyPoseW(mb, b);
      const Eigen::Vector3d pivot = X_WB * Eigen::Vector3d(-ToEigen(L.m_dVector));
      const Eigen::Vector3d axis = X_WB.linear() * ToEigen(L.getAxisTop(0));
      const double per_newton = std::abs(axis.dot((p_W - pivot).cross(-n_W)));
      if (per_newton > 1e-9) bound = std::min(bound, limit / per_newton);
    }
    return bound;
  }

  // the analytic check at the end of settle (AnalyticCheck)
  void Analyze() {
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

  int FingerOfDrive(const JointDrive& d) const { return hand_.FingerOfLink(hand_.bodies()[d.link + 1].urdf_link); }

  // largest object motion in the palm frame since the end of close
  void SlipFromClose() {
    const Eigen::Isometry3d X_HO = tw_->X_WH().inverse() * tw_->X_WO();
    r_.max_slip_from_close_m =
        std::max(r_.max_slip_from_close_m, (X_HO.translation() - X_HO_close_.translation()).norm());
    r_.max_slip_from_close_rad = std::max(r_.max_slip_from_close_rad, base::RotationAngleBetween(X_HO_close_, X_HO));
  }

  // normal force per finger (thumb first) of the last contacts
  std::vector<double> FingerNormals() const {
    std::vector<double> f(hand_.finger_names().size(), 0.0);
    for (size_t b = 0; b < cs_.normal_by_body.size(); ++b) {
      const int fi = hand_.FingerOfLink(hand_.bodies()[b].urdf_link);
      if (fi >= 0) f[fi] += cs_.normal_by_body[b];
    }
    return f;
  }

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

}  // namespace

namespace {

// The DexGraspBench protocol: per direction a fresh grasp (pre-grasp, approach, close, settle) and the
// external force; the first direction that fails ends the trial. The result keeps the first grasp's
// close snapshot and forces, the last direction's disturb snapshot, and the largest slip.
TrialResult RunDexGraspBench(const WorldModel& world, const base::Grasp& grasp_O, const TrialParams& params) {
  TrialResult r;
  double sim_seconds = 0.0;
  long steps = 0;
  std::optional<Ending> end;
  TrialParams later = params;
  later.analytic = false;  // the result keeps the first grasp's analytic check
  for (int direction = 0; direction < 6 && !end; ++direction) {
    TrialResult rd;
    double rd_time = 0.0;
    {
      TrialState s(world, grasp_O, direction == 0 ? params : later, rd);
      for (const auto phase : {&TrialState::PreGrasp, &TrialState::Approach, &TrialState::Close, &TrialState::Settle}) {
        if ((end = (s.*phase)())) break;
      }
      if (!end) {
        const TrialResult::Direction d = s.ExternalForce(direction);
        rd.directions.push_back(d);
        if (s.unstable_phase()) {
          end = s.UnstableEnding();
        } else if (!d.passed) {
          end = Ending{Outcome::kLost, Phase::kDisturb,
                       "DexGraspBench: pushed along " + d.axis + " with " +
                           base::FormatG(world.target().mass_kg * params.external_accel, 4) + " N the object moved " +
                           base::FormatG(d.slip_m * 1000, 4) + " mm, " + base::FormatG(d.slip_rad * 180 / M_PI, 4) +
                           " deg (limits " + base::FormatG(params.external_translation_tol_m * 1000, 4) + " mm, " +
                           base::FormatG(params.external_rotation_tol_rad * 180 / M_PI, 4) + " deg)"};
        }
      }
      rd_time = s.time_s();
      s.FinishTimeline();
    }
    // one timeline over the directions: each direction's samples after the earlier ones' time
    for (auto& row : rd.timeline.samples) row[0] = Micro(row[0] + sim_seconds);
    if (direction > 0)
      r.timeline.samples.insert(r.timeline.samples.end(), rd.timeline.samples.begin(), rd.timeline.samples.end());
    sim_seconds += rd_time;
    steps += rd.steps;
    if (direction == 0) {
      r = rd;
    } else {
      r.directions.insert(r.directions.end(), rd.directions.begin(), rd.directions.end());
      r.after_disturb = rd.after_disturb;
      r.min_normal_force_n = std::min(r.min_normal_force_n, rd.min_normal_force_n);
      r.contact_links = rd.contact_links;
      r.max_slip_from_close_m = std::max(r.max_slip_from_close_m, rd.max_slip_from_close_m);
      r.max_slip_from_close_rad = std::max(r.max_slip_from_close_rad, rd.max_slip_from_close_rad);
    }
  }
  for (const auto& d : r.directions) {
    r.max_slip_m = std::max(r.max_slip_m, d.slip_m);
    r.max_slip_rad = std::max(r.max_slip_rad, d.slip_rad);
  }
  if (!end) end = Ending{Outcome::kHeld, Phase::kNone, ""};
  r.outcome = end->outcome;
  r.failed_phase = end->phase;
  r.detail = end->detail;
  r.sim_seconds = sim_seconds;
  r.steps = steps;
  return r;
}

}  // namespace

TrialResult RunTrial(const WorldModel& world, const base::Grasp& grasp_O, const TrialParams& params) {
  const auto wall0 = base::Clock::now();
  params.Validate();
  if (params.protocol == Protocol::kDexGraspBench) {
    TrialResult r = RunDexGraspBench(world, grasp_O, params);
    r.wall_seconds = base::SecondsSince(wall0);
    return r;
  }
  TrialResult r;
  std::optional<Ending> end;
  {
    TrialState s(world, grasp_O, params, r);
    for (const auto phase : {&TrialState::PreGrasp, &TrialState::Approach, &TrialState::Close, &TrialState::Settle,
                             &TrialState::Disturb}) {
      if ((end = (s.*phase)())) break;
    }
    if (!end) end = s.Verdict();
    s.FinishTimeline();
    r.sim_seconds = s.time_s();
  }
  r.outcome = end->outcome;
  r.failed_phase = end->phase;
  r.detail = end->detail;
  r.wall_seconds = base::SecondsSince(wall0);
  return r;
}

std::vector<TrialResult> RunTrials(const WorldModel& world, const std::vector<base::Grasp>& grasps_O,
                                   const TrialParams& params, int threads, const TrialObserver& observer) {
  std::vector<TrialResult> out(grasps_O.size());
  std::atomic<size_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  // the observer's state, under report_mutex: which trials are done, how many,
  // and the first index not yet passed to on_trial_done
  std::mutex report_mutex;
  std::vector<char> done(grasps_O.size(), 0);
  size_t finished = 0, in_order = 0;
  bool observer_failed = false;
  const bool observed = observer.on_finished || observer.on_trial_done;
  const auto report = [&](size_t i) {
    std::lock_guard<std::mutex> lock(report_mutex);
    done[i] = 1;
    ++finished;
    if (observer_failed) return;
    try {
      if (observer.on_finished) observer.on_finished(finished, out[i]);
      for (; in_order < out.size() && done[in_order]; ++in_order)
        if (observer.on_trial_done) observer.on_trial_done(in_order, out[in_order]);
    } catch (...) {
      observer_failed = true;
      std::lock_guard<std::mutex> error_lock(error_mutex);
      if (!error) error = std::current_exception();
    }
  };
  const auto worker = [&] {
    for (size_t i = next++; i < grasps_O.size(); i = next++) {
      try {
        out[i] = RunTrial(world, grasps_O[i], params);
        out[i].index = static_cast<int>(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        continue;  // a failed trial is never reported, so neither is any trial after it in index order
      }
      if (observed) report(i);
    }
  };
  const int n = std::max(1, std::min<int>(threads, static_cast<int>(grasps_O.size())));
  std::vector<std::thread> pool;
  for (int k = 1; k < n; ++k) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);
  return out;
}

ShapeInstance ShapeInstanceOf(const UrdfGeometry& g, const Eigen::Isometry3d& X_WL, int link) {
  ShapeInstance si;
  si.type = static_cast<ShapeInstance::Type>(g.type);
  si.dims = g.dims;
  si.X_W = X_WL * g.X_LC;
  si.link = link;
  si.mesh_path = g.mesh_path;
  si.rgb = g.rgb;
  si.material = g.material;
  return si;
}

double HoldingMargin(const WorldModel& world, const base::Grasp& grasp_O, const TrialParams& params, double max_accel,
                     int iterations) {
  TrialParams p = params;
  p.record_snapshots = false;
  p.analytic = false;  // only the outcome of each trial is used
  const auto holds = [&](double a) {
    p.linear_accel = a;
    return RunTrial(world, grasp_O, p).outcome == Outcome::kHeld;
  };
  double lo = params.linear_accel;
  if (!holds(lo)) return 0.0;
  double hi = lo;
  // doubling until it fails (or max_accel holds)
  while (true) {
    hi = std::min(2 * hi, max_accel);
    if (!holds(hi)) break;
    lo = hi;
    if (hi >= max_accel) return max_accel;
  }
  for (int k = 0; k < iterations; ++k) {
    const double mid = 0.5 * (lo + hi);
    if (holds(mid))
      lo = mid;
    else
      hi = mid;
  }
  return lo;
}

nlohmann::json TrialToJson(const TrialResult& r, bool wall_time) {
  nlohmann::json j;
  j["index"] = r.index;
  j["grasp"] = base::GraspToJson(r.grasp_O);
  j["outcome"] = ToString(r.outcome);
  j["failed_phase"] =
      r.failed_phase == Phase::kNone ? nlohmann::json(nullptr) : nlohmann::json(ToString(r.failed_phase));
  j["detail"] = r.detail;
  j["max_slip_m"] = r.max_slip_m;
  j["max_slip_rad"] = r.max_slip_rad;
  j["max_slip_from_close_m"] = r.max_slip_from_close_m;
  j["max_slip_from_close_rad"] = r.max_slip_from_close_rad;
  nlohmann::json ff = nlohmann::json::object();
  for (const auto& [name, f] : r.finger_forces_n) ff[name] = f;
  j["finger_forces_n"] = ff;
  j["min_normal_force_n"] = r.min_normal_force_n;
  j["wrench_residual"] = {{"force_n", r.wrench.force_n},
                          {"force_rel", r.wrench.force_rel},
                          {"torque_nm", r.wrench.torque_nm},
                          {"torque_rel", r.wrench.torque_rel},
                          {"force_rel_median", r.wrench.force_rel_median},
                          {"torque_rel_median", r.wrench.torque_rel_median}};
  j["contact_links"] = r.contact_links;
  j["steps"] = r.steps;
  j["close_seconds"] = r.close_seconds;
  j["grasp_type"] = ToString(r.grasp_type);
  j["sim_seconds"] = r.sim_seconds;
  j["wall_seconds"] = wall_time ? nlohmann::json(r.wall_seconds) : nlohmann::json(nullptr);
  if (r.margin_m_s2) j["margin_m_s2"] = *r.margin_m_s2;
  j["X_WH_grasp"] = base::PoseToJson(r.X_WH_grasp);
  if (!r.directions.empty()) {
    nlohmann::json dirs = nlohmann::json::array();
    for (const auto& d : r.directions)
      dirs.push_back({{"axis", d.axis}, {"slip_m", d.slip_m}, {"slip_rad", d.slip_rad}, {"passed", d.passed}});
    j["directions"] = dirs;
  }
  if (r.analytic.valid) {
    j["analytic"] = {{"contacts", r.analytic.contacts},
                     {"epsilon", r.analytic.epsilon},
                     {"rho_m", r.analytic.rho_m},
                     {"resists_disturbance", r.analytic.resists},
                     {"min_scale", r.analytic.min_scale},
                     {"weakest", r.analytic.weakest},
                     {"bound_sum_n", r.analytic.bound_sum_n}};
  } else {
    j["analytic"] = nullptr;
  }
  // where everything was: the states at the end of close and after the disturbance, and the timeline
  const auto state = [](const TrialSnapshot& snap) -> nlohmann::json {
    if (!snap.valid) return nullptr;
    nlohmann::json joints = nlohmann::json::object();
    for (const auto& [name, q] : snap.joints) joints[name] = q;
    nlohmann::json contacts = nlohmann::json::array();
    for (const auto& c : snap.contacts)
      contacts.push_back({{"body", c.body},
                          {"link", c.link >= 0 ? nlohmann::json(c.link_name) : nlohmann::json(nullptr)},
                          {"p_W", {c.p_W.x(), c.p_W.y(), c.p_W.z()}},
                          {"n_W", {c.n_W.x(), c.n_W.y(), c.n_W.z()}},
                          {"normal_force_n", c.normal_force_n}});
    return {{"t_s", snap.time_s},
            {"X_WO", base::PoseToJson(snap.X_WO)},
            {"X_WH", base::PoseToJson(snap.X_WH)},
            {"joints", joints},
            {"contacts", contacts}};
  };
  j["states"] = r.states_recorded ? nlohmann::json{{"closed", state(r.after_close)},
                                                   {"disturbed", state(r.after_disturb)}}
                                  : nlohmann::json(nullptr);
  if (r.timeline.samples.empty()) {
    j["timeline"] = nullptr;
  } else {
    nlohmann::json samples = nlohmann::json::array();
    for (const auto& row : r.timeline.samples) {
      nlohmann::json a = nlohmann::json::array();
      for (size_t k = 0; k + 1 < row.size(); ++k) a.push_back(row[k]);
      a.push_back(static_cast<int>(row.back()));  // the phase index
      samples.push_back(std::move(a));
    }
    j["timeline"] = {{"dt_s", r.timeline.dt_s},
                     {"joint_names", r.timeline.joint_names},
                     {"phases", TimelinePhases()},
                     {"samples", std::move(samples)}};
  }
  return j;
}

}  // namespace graspsim::sim
