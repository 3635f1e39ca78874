#include "sim/trial_world.h"

#include <algorithm>
#include <cmath>

#include "base/format.h"

namespace graspsim::sim {

namespace {

constexpr double kHullMargin = 0.001;  // m, convex hull margin (Bullet's default 4 cm would inflate objects)
constexpr double kShapeMargin = 0.001;

}  // namespace

TrialWorld::TrialWorld(const WorldModel& model, const Eigen::Isometry3d& X_WH0, const TrialParams& params)
    : hand_(model.hand()), dt_(model.scene().world.time_step_s / params.step_refinement) {
  const WorldParams& wp = model.scene().world;
  dispatcher_ = std::make_unique<btCollisionDispatcher>(&config_);
  world_ = std::make_unique<btMultiBodyDynamicsWorld>(dispatcher_.get(), &broadphase_, &solver_, &config_);
  world_->setGravity(ToBt(wp.gravity));
  btContactSolverInfo& info = world_->getSolverInfo();
  info.m_numIterations = wp.solver_iterations * params.step_refinement;
  info.m_minimumSolverBatchSize = 1;
  info.m_leastSquaresResidualThreshold = params.solver_residual_threshold;
  if (wp.warm_start) {
    // start each step's solve from the last step's impulses, the multibody contacts and motors
    // included (Bullet leaves those cold unless asked); the default (docs/physics.md, "Warm starting")
    info.m_solverMode |= SOLVER_USE_WARMSTARTING | SOLVER_USE_ARTICULATED_WARMSTARTING;
    info.m_warmstartingFactor = 1.0;
    info.m_articulatedWarmstartingFactor = 1.0;
  }  // else Bullet's defaults: rigid contacts warm-started at 0.85, the multibody's cold

  // static obstacles first, then the target, the other objects and the hand (fixed insertion order)
  for (const auto& o : model.obstacles()) AddObstacle(o);
  object_model_ = &model.target();
  object_ = AddBody(*object_model_);
  for (size_t i = 0; i < model.objects().size(); ++i) {
    if (static_cast<int>(i) != model.scene().target_index) AddBody(model.objects()[i]);
  }
  hand_bt_ = BuildBulletHand(hand_, model.hand_hulls(), X_WH0, world_.get(), kShapeMargin, model.friction().hand,
                             params.split_hand);
  // names of the colliders for diagnostics
  for (size_t bi = 0; bi < hand_bt_->colliders.size(); ++bi) {
    if (hand_bt_->colliders[bi]) collider_body_[hand_bt_->colliders[bi].get()] = static_cast<int>(bi);
  }
}

TrialWorld::~TrialWorld() {
  hand_bt_.reset();
  for (auto& b : bodies_) world_->removeRigidBody(b.get());
  for (auto& c : statics_) world_->removeCollisionObject(c.get());
}

int TrialWorld::HandBodyOf(const btCollisionObject* o) const {
  const auto it = collider_body_.find(o);
  return it == collider_body_.end() ? -1 : it->second;
}

std::string TrialWorld::NameOf(const btCollisionObject* o) const {
  const int b = HandBodyOf(o);
  if (b >= 0) return "hand link '" + hand_.urdf().links[hand_.bodies()[b].urdf_link].name + "'";
  const auto it = names_.find(o);
  return it == names_.end() ? "a body" : it->second;
}

void TrialWorld::DrivePalm(const Eigen::Isometry3d& X_WH_now, const Eigen::Isometry3d& X_WH_next) {
  const Eigen::Isometry3d& X_LB = hand_.bodies()[0].X_LB;
  const Eigen::Isometry3d X_WB0 = X_WH_now * X_LB, X_WB1 = X_WH_next * X_LB;
  const Eigen::AngleAxisd aa(X_WB1.linear() * X_WB0.linear().transpose());
  hand_bt_->SetBase(ToBt(X_WB0), ToBt(Eigen::Vector3d((X_WB1.translation() - X_WB0.translation()) / dt_)),
                    ToBt(Eigen::Vector3d(aa.axis() * aa.angle() / dt_)));
}

std::unique_ptr<btCollisionShape> TrialWorld::PartsShape(const std::vector<std::vector<Eigen::Vector3d>>& parts) {
  if (parts.size() == 1) return MakeHullShape(parts[0], kHullMargin);
  auto compound = std::make_unique<btCompoundShape>(true, static_cast<int>(parts.size()));
  for (const auto& part : parts) {
    auto h = MakeHullShape(part, kHullMargin);
    compound->addChildShape(btTransform::getIdentity(), h.get());
    shapes_.push_back(std::move(h));
  }
  return compound;
}

btRigidBody* TrialWorld::AddBody(const BodyModel& b) {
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

void TrialWorld::AddObstacle(const ObstacleModel& o) {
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
      X_WL[li] = tw.hand_bt().BodyPose(b) * hand.bodies()[b].X_LB.inverse();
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
    q.push_back(b > 0 ? tw.hand_bt().JointPos(b - 1) : 0.0);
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
    si.X_W = tw.hand_bt().BodyPose(c.body) * c.X_BC;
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
  const BulletHand& hb = tw.hand_bt();
  for (int i = 0; i < hb.num_links(); ++i) {
    // a fixed joint has no coordinate: Bullet's getJointVel would read the next link's, or past the
    // last velocity for a fixed link last in order (a published hand's fingertip: "exploded (8043)")
    if (hb.dof_count(i) == 0) continue;
    const double q = hb.JointPos(i), qd = hb.JointVel(i);
    const auto& name = tw.hand().urdf().links[tw.hand().bodies()[i + 1].urdf_link].name;
    if (!std::isfinite(q) || !std::isfinite(qd)) return "hand link '" + name + "' has a non-finite joint state";
    if (std::abs(qd) > 200.0) return "hand link '" + name + "' exploded (joint speed " + base::FormatG(qd, 4) + ")";
  }
  if (cs.deepest_m > p.unstable_penetration_m) {
    return "penetration " + base::FormatG(cs.deepest_m * 1000, 4) + " mm between " + cs.deepest_pair;
  }
  return "";
}

}  // namespace graspsim::sim
