#include "sim/bullet_hand.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <iostream>
#include <stdexcept>

#include "base/error.h"
#include "base/format.h"
#include "sim/bullet_internal.h"

namespace graspsim::sim {

namespace {

constexpr double kClampMassKg = 1e-3;
constexpr double kClampInertia = 1e-8;

// principal frame of an inertia tensor: X_LB = X_LI * R (det +1), moments sorted as Eigen gives them.
void PrincipalFrame(const UrdfLink& l, Eigen::Isometry3d& X_LB, Eigen::Vector3d& moments) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(l.inertia_I);
  Eigen::Matrix3d R = es.eigenvectors();
  if (R.determinant() < 0) R.col(2) = -R.col(2);
  X_LB = l.X_LI;
  X_LB.linear() = l.X_LI.linear() * R;
  moments = es.eigenvalues();
}

btQuaternion ToBtQuat(const Eigen::Matrix3d& R) {
  const Eigen::Quaterniond q(R);
  return btQuaternion(q.x(), q.y(), q.z(), q.w());
}

}  // namespace

btTransform ToBt(const Eigen::Isometry3d& X) {
  return btTransform(ToBt(Eigen::Matrix3d(X.linear())), ToBt(Eigen::Vector3d(X.translation())));
}

btMatrix3x3 ToBt(const Eigen::Matrix3d& R) {
  return btMatrix3x3(R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2));
}

Eigen::Isometry3d ToEigen(const btTransform& T) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  const btMatrix3x3& B = T.getBasis();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) X.linear()(r, c) = B[r][c];
  X.translation() = ToEigen(T.getOrigin());
  return X;
}

std::unique_ptr<btConvexHullShape> MakeHullShape(const std::vector<Eigen::Vector3d>& points, double margin_m) {
  auto hull = std::make_unique<btConvexHullShape>();
  for (const auto& p : points) hull->addPoint(ToBt(p), false);
  hull->recalcLocalAabb();
  hull->optimizeConvexHull();
  hull->initializePolyhedralFeatures();
  hull->setMargin(margin_m);
  return hull;
}

HandModel HandModel::Load(const std::string& urdf_path) { return FromUrdf(LoadUrdf(urdf_path)); }

HandModel HandModel::FromUrdf(UrdfModel model) {
  HandModel h;
  h.urdf_ = std::move(model);
  h.warnings_ = h.urdf_.warnings;
  const UrdfModel& u = h.urdf_;
  h.body_of_link_.assign(u.links.size(), -1);
  h.finger_of_link_.assign(u.links.size(), -1);

  // simulated bodies: every link but frame-only leaves on fixed joints
  for (size_t li = 0; li < u.links.size(); ++li) {
    const UrdfLink& l = u.links[li];
    const bool frame_only = li > 0 && !l.has_inertial && l.collisions.empty() && l.child_joints.empty() &&
                            u.joints[l.parent_joint].type == UrdfJoint::kFixed;
    if (frame_only) continue;
    HandBody b;
    b.urdf_link = static_cast<int>(li);
    b.urdf_joint = l.parent_joint;
    if (l.parent_joint >= 0) b.parent_body = h.body_of_link_[u.joints[l.parent_joint].parent_link];
    if (l.has_inertial) {
      PrincipalFrame(l, b.X_LB, b.inertia_B);
      b.mass_kg = l.mass_kg;
    }
    // the articulated-body algorithm is singular for massless or inertia-free links
    if (!(b.mass_kg > 0.0) || !(b.inertia_B.minCoeff() > 0.0)) {
      b.clamped = true;
      b.mass_kg = std::max(b.mass_kg, kClampMassKg);
      b.inertia_B = b.inertia_B.cwiseMax(kClampInertia);
      h.warnings_.push_back(u.source + ": link '" + l.name + "' has no mass or a singular inertia; clamped to " +
                            base::FormatG(b.mass_kg) + " kg, " + base::FormatG(kClampInertia) + " kg m^2");
    }
    h.body_of_link_[li] = static_cast<int>(h.bodies_.size());
    h.bodies_.push_back(b);
  }
  // digits: by the description's chains, or by link-name prefix
  if (u.hand.present) {
    h.finger_names_.push_back(u.hand.thumb);
    for (const auto& f : u.hand.fingers) h.finger_names_.push_back(f);
    for (size_t li = 0; li < u.links.size(); ++li) h.finger_of_link_[li] = DigitOfLink(u.hand, u.links[li].name);
    const std::vector<double> q0(u.joints.size(), 0.0);
    const auto X_HL = UrdfLinkPoses(u, q0);
    const int g = u.LinkIndex(u.hand.grasp_frame);
    h.X_GH_ = X_HL[g].inverse();
    // the palm's collision geometry, bounded (boxes, cylinders, spheres; mesh bounds are not known here)
    for (const UrdfGeometry& c : u.links[0].collisions) {
      Eigen::Vector3d half = Eigen::Vector3d::Zero();
      if (c.type == UrdfGeometry::kBox) half = 0.5 * c.dims;
      if (c.type == UrdfGeometry::kCylinder) half = Eigen::Vector3d(c.dims.x(), c.dims.x(), 0.5 * c.dims.y());
      if (c.type == UrdfGeometry::kSphere) half = Eigen::Vector3d::Constant(c.dims.x());
      if (c.type == UrdfGeometry::kMesh) continue;
      for (int k = 0; k < 8; ++k) {
        const Eigen::Vector3d corner((k & 1 ? 1 : -1) * half.x(), (k & 2 ? 1 : -1) * half.y(),
                                     (k & 4 ? 1 : -1) * half.z());
        h.palm_box_H_.extend(c.X_LC * corner);
      }
    }
    if (u.hand.pinch.present) {
      h.X_PH_ = X_HL[u.LinkIndex(u.hand.pinch.grasp_frame)].inverse();
      for (const auto& name : u.hand.pinch.joints) h.pinch_joints_.push_back(u.JointIndex(name));
    }
  }
  return h;
}

std::vector<double> HandModel::PinchPose(double width_m) const {
  const HandPinch& p = urdf_.hand.pinch;
  if (!p.present) return {};
  const auto& w = p.widths_m;
  if (!(width_m > w.front())) return p.q.front();
  if (width_m >= w.back()) return p.q.back();
  const size_t k = std::upper_bound(w.begin(), w.end(), width_m) - w.begin();  // w[k-1] <= width < w[k]
  const double s = (width_m - w[k - 1]) / (w[k] - w[k - 1]);
  std::vector<double> q(p.joints.size());
  for (size_t j = 0; j < q.size(); ++j) q[j] = (1 - s) * p.q[k - 1][j] + s * p.q[k][j];
  return q;
}

double HandModel::total_mass_kg() const {
  double m = 0.0;
  for (const auto& b : bodies_) m += b.mass_kg;
  return m;
}

BulletHand::~BulletHand() {
  if (world) {
    for (auto& c : constraints) world->removeMultiBodyConstraint(c.get());
    for (auto& c : colliders)
      if (c) world->removeCollisionObject(c.get());
    for (auto& m : mbs) world->removeMultiBody(m.get());
  }
}

void BulletHand::SetBase(const btTransform& X_WB, const btVector3& v, const btVector3& w) {
  btAlignedObjectArray<btQuaternion> q;
  btAlignedObjectArray<btVector3> m;
  for (auto& mb : mbs) {
    mb->setBaseWorldTransform(X_WB);
    mb->setInterpolateBaseWorldTransform(X_WB);
    mb->setBaseVel(v);
    mb->setBaseOmega(w);
    mb->updateCollisionObjectWorldTransforms(q, m);
  }
}

Eigen::Isometry3d BulletHand::BodyPose(int body) const {
  const Slot& s = slots[body];
  if (s.link < 0) return ToEigen(s.mb->getBaseWorldTransform());
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  btMatrix3x3 I;
  I.setIdentity();
  const btMatrix3x3 R = s.mb->localFrameToWorld(s.link, I);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) X.linear()(r, c) = R[r][c];
  X.translation() = ToEigen(s.mb->localPosToWorld(s.link, btVector3(0, 0, 0)));
  return X;
}

HandMeshHulls LoadHandMeshHulls(const HandModel& hand) {
  const UrdfModel& u = hand.urdf();
  HandMeshHulls out;
  out.points.resize(u.links.size());
  for (size_t li = 0; li < u.links.size(); ++li) {
    const auto& collisions = u.links[li].collisions;
    out.points[li].resize(collisions.size());
    for (size_t k = 0; k < collisions.size(); ++k) {
      const UrdfGeometry& g = collisions[k];
      if (g.type != UrdfGeometry::kMesh) continue;
      MeshLoadOptions mo;
      mo.scale = g.dims;
      out.points[li][k] = LoadMesh(g.mesh_path, mo).vertices;
    }
  }
  return out;
}

std::unique_ptr<BulletHand> BuildBulletHand(const HandModel& hand, const HandMeshHulls& hulls,
                                            const Eigen::Isometry3d& X_WH, btMultiBodyDynamicsWorld* world,
                                            double margin_m, double friction, bool split) {
  const UrdfModel& u = hand.urdf();
  const auto& bodies = hand.bodies();
  auto out = std::make_unique<BulletHand>();
  const int n_bodies = static_cast<int>(bodies.size());
  const HandBody& root = bodies[0];
  // which multibody each body is in: 0 for all (one), or the palm alone in 0 and branch k (the
  // subtree of the palm's k-th child body) in k (split); a body's index in its multibody follows the
  // body order, so parents come before children
  std::vector<int> group(n_bodies, 0);
  int n_groups = 1;
  if (split) {
    for (int b = 1; b < n_bodies; ++b)
      group[b] = bodies[b].parent_body == 0 ? n_groups++ : group[bodies[b].parent_body];
  }
  std::vector<int> n_links_of(n_groups, 0);
  out->slots.resize(n_bodies);
  for (int b = 1; b < n_bodies; ++b) out->slots[b].link = n_links_of[group[b]]++;
  for (int g = 0; g < n_groups; ++g) {
    out->mbs.push_back(std::make_unique<btMultiBody>(n_links_of[g], root.mass_kg, ToBt(root.inertia_B), false, false));
    out->mbs.back()->setBaseWorldTransform(ToBt(X_WH * root.X_LB));
  }
  out->slots[0] = {out->mbs[0].get(), -1};
  for (int b = 1; b < n_bodies; ++b) out->slots[b].mb = out->mbs[group[b]].get();

  // links: parent COM frame -> pivot (child link frame L at q = 0) -> child COM frame
  for (int i = 1; i < n_bodies; ++i) {
    const HandBody& b = bodies[i];
    const UrdfJoint& j = u.joints[b.urdf_joint];
    const HandBody& p = bodies[b.parent_body];
    const Eigen::Isometry3d X_BpLc = p.X_LB.inverse() * j.X_PC;
    const Eigen::Matrix3d R_BcBp = (X_BpLc.linear() * b.X_LB.linear()).transpose();
    const btQuaternion rot = ToBtQuat(R_BcBp);
    const btVector3 parent_com_to_pivot = ToBt(Eigen::Vector3d(X_BpLc.translation()));
    const btVector3 pivot_to_com = ToBt(Eigen::Vector3d(b.X_LB.linear().transpose() * b.X_LB.translation()));
    const btVector3 axis = ToBt(Eigen::Vector3d(b.X_LB.linear().transpose() * j.axis_C));
    btMultiBody* mb = out->slots[i].mb;
    const int li = out->slots[i].link;
    const int parent = b.parent_body == 0 ? -1 : out->slots[b.parent_body].link;
    switch (j.type) {
      case UrdfJoint::kRevolute:
      case UrdfJoint::kContinuous:
        mb->setupRevolute(li, b.mass_kg, ToBt(b.inertia_B), parent, rot, axis, parent_com_to_pivot, pivot_to_com, true);
        break;
      case UrdfJoint::kPrismatic:
        mb->setupPrismatic(li, b.mass_kg, ToBt(b.inertia_B), parent, rot, axis, parent_com_to_pivot, pivot_to_com,
                           true);
        break;
      case UrdfJoint::kFixed:
        mb->setupFixed(li, b.mass_kg, ToBt(b.inertia_B), parent, rot, parent_com_to_pivot, pivot_to_com);
        break;
    }
    btMultibodyLink& link = mb->getLink(li);
    if (j.has_limits) {
      link.m_jointLowerLimit = j.lower;
      link.m_jointUpperLimit = j.upper;
    }
    link.m_jointMaxForce = j.effort;
    link.m_jointMaxVelocity = j.velocity;
    link.m_jointDamping = j.damping;
    link.m_jointFriction = j.friction;
  }
  for (auto& mb : out->mbs) {
    mb->finalizeMultiDof();
    // zero gravity: no artificial damping (btMultiBody defaults to 0.04)
    mb->setLinearDamping(0.0);
    mb->setAngularDamping(0.0);
    mb->setHasSelfCollision(false);
    mb->setUseGyroTerm(true);
    mb->setMaxCoordinateVelocity(100.0);
    mb->setCanSleep(false);
  }

  // colliders: one compound per body, children placed by X_BC = X_LB^-1 * X_LC
  out->colliders.resize(bodies.size());
  for (size_t bi = 0; bi < bodies.size(); ++bi) {
    const UrdfLink& l = u.links[bodies[bi].urdf_link];
    if (l.collisions.empty()) continue;
    auto compound = std::make_unique<btCompoundShape>(true, static_cast<int>(l.collisions.size()));
    for (size_t k = 0; k < l.collisions.size(); ++k) {
      const UrdfGeometry& g = l.collisions[k];
      const Eigen::Isometry3d X_BC = bodies[bi].X_LB.inverse() * g.X_LC;
      std::unique_ptr<btCollisionShape> shape;
      switch (g.type) {
        case UrdfGeometry::kBox:
          shape = std::make_unique<btBoxShape>(ToBt(Eigen::Vector3d(0.5 * g.dims)));
          shape->setMargin(std::min(margin_m, 0.25 * g.dims.minCoeff()));
          break;
        case UrdfGeometry::kCylinder:
          shape = std::make_unique<btCylinderShapeZ>(btVector3(g.dims.x(), g.dims.x(), 0.5 * g.dims.y()));
          shape->setMargin(std::min(margin_m, 0.25 * std::min(g.dims.x(), g.dims.y())));
          break;
        case UrdfGeometry::kSphere:
          shape = std::make_unique<btSphereShape>(g.dims.x());
          break;
        case UrdfGeometry::kMesh: {
          const auto& points = hulls.points.at(bodies[bi].urdf_link).at(k);
          if (points.empty()) throw std::logic_error("BuildBulletHand: no hull for mesh " + g.mesh_path);
          shape = MakeHullShape(points, margin_m);
          break;
        }
      }
      compound->addChildShape(ToBt(X_BC), shape.get());
      out->children.push_back({static_cast<int>(bi), g.type, g.dims, X_BC, g.mesh_path});
      out->shapes.push_back(std::move(shape));
    }
    const BulletHand::Slot& slot = out->slots[bi];
    auto col = std::make_unique<btMultiBodyLinkCollider>(slot.mb, slot.link);
    col->setCollisionShape(compound.get());
    col->setFriction(friction);
    col->setRollingFriction(0.0);
    col->setSpinningFriction(0.0);
    col->setRestitution(0.0);
    out->shapes.push_back(std::move(compound));
    if (bi == 0)
      slot.mb->setBaseCollider(col.get());
    else
      slot.mb->getLink(slot.link).m_collider = col.get();
    out->colliders[bi] = std::move(col);
  }
  if (split) {
    // every base kinematic: the palm is moved by the trial and takes no impulse, so the branches are
    // independent (a marker without shape where the base has no collider)
    for (auto& mb : out->mbs) {
      if (!mb->getBaseCollider()) {
        out->base_markers.push_back(std::make_unique<btMultiBodyLinkCollider>(mb.get(), -1));
        mb->setBaseCollider(out->base_markers.back().get());
      }
      mb->setBaseDynamicType(btCollisionObject::CF_KINEMATIC_OBJECT);
    }
  } else if (out->colliders[0]) {
    out->mbs[0]->setBaseDynamicType(btCollisionObject::CF_KINEMATIC_OBJECT);
  }

  // place the colliders at the initial pose
  btAlignedObjectArray<btQuaternion> scratch_q;
  btAlignedObjectArray<btVector3> scratch_m;
  for (auto& mb : out->mbs) mb->updateCollisionObjectWorldTransforms(scratch_q, scratch_m);

  if (world) {
    out->world = world;
    for (auto& mb : out->mbs) world->addMultiBody(mb.get());
    for (size_t bi = 0; bi < out->colliders.size(); ++bi) {
      if (out->colliders[bi])
        world->addCollisionObject(out->colliders[bi].get(), kGroupHand, kGroupObject | kGroupStatic);
    }
  }
  // joint limits (Bullet does not enforce m_jointLower/UpperLimit by itself)
  for (int i = 1; i < n_bodies; ++i) {
    const UrdfJoint& j = u.joints[bodies[i].urdf_joint];
    if (!j.has_limits || !j.Moves()) continue;
    auto lim =
        std::make_unique<btMultiBodyJointLimitConstraint>(out->slots[i].mb, out->slots[i].link, j.lower, j.upper);
    if (world) world->addMultiBodyConstraint(lim.get());
    out->constraints.push_back(std::move(lim));
  }
  // mimic joints as gear constraints: q_follower - m * q_leader = offset (across branches too)
  for (int i = 1; i < n_bodies; ++i) {
    const UrdfJoint& j = u.joints[bodies[i].urdf_joint];
    if (j.mimic_joint < 0) continue;
    const BulletHand::Slot& f = out->slots[i];
    const BulletHand::Slot& l = out->slots[hand.BodyOfLink(u.joints[j.mimic_joint].child_link)];
    btMatrix3x3 I;
    I.setIdentity();
    auto gear = std::make_unique<btMultiBodyGearConstraint>(f.mb, f.link, l.mb, l.link, btVector3(0, 0, 0),
                                                            btVector3(0, 0, 0), I, I);
    gear->setGearRatio(-j.mimic_multiplier);
    gear->setRelativePositionTarget(j.mimic_offset);
    gear->setErp(0.2);
    gear->setMaxAppliedImpulse(1e3);
    gear->finalizeMultiDof();
    if (world) world->addMultiBodyConstraint(gear.get());
    out->constraints.push_back(std::move(gear));
  }
  return out;
}

std::vector<Eigen::Isometry3d> BulletLinkPoses(const HandModel& hand, const Eigen::Isometry3d& X_WH,
                                               const std::vector<double>& q) {
  const UrdfModel& u = hand.urdf();
  auto bh = BuildBulletHand(hand, LoadHandMeshHulls(hand), X_WH, nullptr, 0.001, 0.5);
  const auto& bodies = hand.bodies();
  for (size_t i = 1; i < bodies.size(); ++i) {
    const UrdfJoint& j = u.joints[bodies[i].urdf_joint];
    if (!j.Moves()) continue;
    const double qi =
        j.mimic_joint >= 0 ? j.mimic_multiplier * q.at(j.mimic_joint) + j.mimic_offset : q.at(bodies[i].urdf_joint);
    bh->SetJointPos(static_cast<int>(i) - 1, qi);
  }
  std::vector<Eigen::Isometry3d> X_WL(u.links.size(), Eigen::Isometry3d::Identity());
  for (size_t i = 0; i < bodies.size(); ++i) {
    X_WL[bodies[i].urdf_link] = bh->BodyPose(static_cast<int>(i)) * bodies[i].X_LB.inverse();
  }
  // frame-only links follow their parent through the fixed joint origin
  for (size_t li = 1; li < u.links.size(); ++li) {
    if (hand.BodyOfLink(static_cast<int>(li)) >= 0) continue;
    const UrdfJoint& j = u.joints[u.links[li].parent_joint];
    X_WL[li] = X_WL[j.parent_link] * j.X_PC;
  }
  return X_WL;
}

std::vector<BulletBodyInertia> BulletInertias(const HandModel& hand) {
  auto bh = BuildBulletHand(hand, LoadHandMeshHulls(hand), Eigen::Isometry3d::Identity(), nullptr, 0.001, 0.5);
  std::vector<BulletBodyInertia> out;
  out.push_back({bh->mbs[0]->getBaseMass(), ToEigen(bh->mbs[0]->getBaseInertia())});
  for (int i = 0; i < bh->num_links(); ++i) {
    out.push_back({bh->mb_of(i).getLinkMass(bh->local(i)), ToEigen(bh->mb_of(i).getLinkInertia(bh->local(i)))});
  }
  return out;
}

}  // namespace graspsim::sim
