#include "sim/hand_check.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "base/format.h"
#include "base/pose.h"
#include "sim/urdf_model.h"

namespace graspsim::sim {

namespace {

// the volume of a link's primitive collisions (boxes, cylinders, spheres); 0 when it has a mesh or none
double PrimitiveVolume(const UrdfLink& l) {
  double v = 0.0;
  for (const UrdfGeometry& g : l.collisions) {
    if (g.type == UrdfGeometry::kMesh) return 0.0;
    if (g.type == UrdfGeometry::kBox) v += g.dims.prod();
    if (g.type == UrdfGeometry::kCylinder) v += M_PI * g.dims.x() * g.dims.x() * g.dims.y();
    if (g.type == UrdfGeometry::kSphere) v += 4.0 / 3.0 * M_PI * std::pow(g.dims.x(), 3);
  }
  return v;
}

}  // namespace

std::vector<double> HandPose(const HandModel& hand, bool closed) {
  const UrdfModel& u = hand.urdf();
  std::vector<double> q(u.joints.size(), 0.0);
  for (const HandJointRole& r : u.hand.roles) {
    const int ji = u.JointIndex(r.joint);
    if (ji < 0) continue;
    const UrdfJoint& j = u.joints[ji];
    q[ji] = r.open;
    if (closed && r.close) q[ji] = j.has_limits ? j.upper : r.open + 1.5;
  }
  return q;
}

HandCheck CheckHand(const HandModel& hand, const std::string& path) {
  HandCheck out;
  const UrdfModel& u = hand.urdf();
  nlohmann::json& j = out.report;
  j["hand"] = path;
  j["urdf"] = u.source;
  j["description"] = !u.hand.present               ? "none"
                     : IsHandDescriptionFile(path) ? "hand description file"
                                                   : "<graspsim> element";
  j["links"] = u.links.size();
  j["bodies"] = hand.bodies().size();
  j["total_mass_kg"] = hand.total_mass_kg();
  for (const auto& w : hand.warnings()) out.warnings.push_back(w);
  if (!u.hand.present) {
    out.problems.push_back(path +
                           " has no hand description (a <graspsim> element or a *.graspsim.yaml file naming it): "
                           "it loads, but no trial can run");
  }
  j["palm"] = u.links[0].name;

  // digits and their links and joints
  nlohmann::json digits = nlohmann::json::array();
  for (size_t d = 0; d < hand.finger_names().size(); ++d) {
    nlohmann::json links = nlohmann::json::array(), joints = nlohmann::json::array();
    for (size_t li = 0; li < u.links.size(); ++li) {
      if (hand.FingerOfLink(static_cast<int>(li)) != static_cast<int>(d)) continue;
      links.push_back(u.links[li].name);
      if (u.links[li].parent_joint >= 0 && u.joints[u.links[li].parent_joint].Moves())
        joints.push_back(u.joints[u.links[li].parent_joint].name);
    }
    const std::string& name = hand.finger_names()[d];
    if (links.empty())
      out.problems.push_back("the " + std::string(d == 0 ? "thumb" : "finger") + " '" + name + "' has no links");
    digits.push_back({{"name", name}, {"role", d == 0 ? "thumb" : "finger"}, {"links", links}, {"joints", joints}});
  }
  j["digits"] = digits;

  // joints: type, range, effort, role
  nlohmann::json joints = nlohmann::json::array();
  for (const UrdfJoint& uj : u.joints) {
    nlohmann::json e = {{"name", uj.name},
                        {"type", ToString(uj.type)},
                        {"parent", u.links[uj.parent_link].name},
                        {"child", u.links[uj.child_link].name}};
    if (uj.Moves()) {
      e["lower"] = uj.has_limits ? nlohmann::json(uj.lower) : nlohmann::json(nullptr);
      e["upper"] = uj.has_limits ? nlohmann::json(uj.upper) : nlohmann::json(nullptr);
      e["effort"] = uj.effort;
    }
    const int digit = hand.FingerOfLink(uj.child_link);
    e["digit"] = digit >= 0 ? nlohmann::json(hand.finger_names()[digit]) : nlohmann::json(nullptr);
    std::string role = uj.Moves() ? "free" : "fixed";
    if (uj.mimic_joint >= 0) {
      role = "mimic";
      e["mimics"] = u.joints[uj.mimic_joint].name;
      e["multiplier"] = uj.mimic_multiplier;
    }
    for (const HandJointRole& r : u.hand.roles) {
      if (r.joint != uj.name) continue;
      role = r.close ? (r.anvil ? "close (anvil)" : "close") : "hold";
      e[r.close ? "open" : "position"] = r.open;
      if (r.close) {
        const double range = uj.has_limits ? uj.upper - r.open : std::numeric_limits<double>::infinity();
        e["closing_range"] = std::isfinite(range) ? nlohmann::json(range) : nlohmann::json(nullptr);
        if (!(range > 1e-6))
          out.problems.push_back("the closing joint '" + uj.name + "' has no range to close through (open " +
                                 base::FormatG(r.open) + ", upper limit " + base::FormatG(uj.upper) + ")");
      }
    }
    e["role"] = role;
    joints.push_back(e);
  }
  j["joints"] = joints;

  // frames
  j["grasp_frame"] = {{"link", u.hand.grasp_frame}, {"X_HG", base::PoseToJson(hand.X_GH().inverse())}};
  j["pinch"] = hand.has_pinch()
                   ? nlohmann::json{{"frame", u.hand.pinch.grasp_frame},
                                    {"X_HP", base::PoseToJson(hand.X_PH().inverse())},
                                    {"max_width_m", hand.pinch_max_width_m()},
                                    {"joints", u.hand.pinch.joints},
                                    {"widths_m", {u.hand.pinch.widths_m.front(), u.hand.pinch.widths_m.back()}}}
                   : nlohmann::json(nullptr);

  // the closing motion: each digit's nearest approach to G from the pre-grasp to the closed hand (its
  // links' frames and collision centres, 21 poses), and the tips' separation at the pre-grasp
  if (u.hand.present) {
    const std::vector<double> q0 = HandPose(hand, false), q1 = HandPose(hand, true);
    const Eigen::Isometry3d X_HG = hand.X_GH().inverse();
    std::vector<double> nearest(hand.finger_names().size(), std::numeric_limits<double>::infinity());
    for (int s = 0; s <= 20; ++s) {
      std::vector<double> q(q0.size());
      for (size_t k = 0; k < q.size(); ++k) q[k] = q0[k] + (q1[k] - q0[k]) * s / 20.0;
      const auto X_HL = UrdfLinkPoses(u, q);
      for (size_t li = 0; li < u.links.size(); ++li) {
        const int d = hand.FingerOfLink(static_cast<int>(li));
        if (d < 0) continue;
        std::vector<Eigen::Vector3d> points{X_HL[li].translation()};
        for (const UrdfGeometry& g : u.links[li].collisions) points.push_back(X_HL[li] * g.X_LC.translation());
        for (const auto& p : points) nearest[d] = std::min(nearest[d], (p - X_HG.translation()).norm());
      }
    }
    nlohmann::json reach = nlohmann::json::object();
    double fingers = std::numeric_limits<double>::infinity();
    for (size_t d = 0; d < nearest.size(); ++d) {
      reach[hand.finger_names()[d]] = std::isfinite(nearest[d]) ? nlohmann::json(nearest[d]) : nlohmann::json(nullptr);
      if (d > 0) fingers = std::min(fingers, nearest[d]);
    }
    j["reach"] = {{"nearest_to_G_m", reach}, {"limit_m", hand.max_opening_m()}};
    // a grasp frame that neither the thumb nor any finger comes near while closing: no pair is reached
    for (const auto& [what, d] : {std::pair<std::string, double>{"the thumb", nearest[0]}, {"the fingers", fingers}}) {
      if (std::isfinite(d) && d > hand.max_opening_m())
        out.problems.push_back("the grasp frame '" + u.hand.grasp_frame + "' is out of reach: no link of " + what +
                               " comes closer than " + base::FormatG(1000 * d, 3) + " mm while closing (more than " +
                               "the opening, " + base::FormatG(1000 * hand.max_opening_m(), 3) + " mm)");
    }
    // the tips' separation at the pre-grasp: the last link of the thumb against each finger's
    const auto X_HL = UrdfLinkPoses(u, q0);
    std::vector<int> last(hand.finger_names().size(), -1);
    for (size_t li = 0; li < u.links.size(); ++li) {
      const int d = hand.FingerOfLink(static_cast<int>(li));
      if (d >= 0) last[d] = static_cast<int>(li);
    }
    // the pad: the centre of the last link's first collision shape (its frame's origin without one)
    const auto pad = [&](int li) {
      const UrdfLink& l = u.links[li];
      return Eigen::Vector3d(X_HL[li] * (l.collisions.empty() ? Eigen::Vector3d::Zero()
                                                              : Eigen::Vector3d(l.collisions[0].X_LC.translation())));
    };
    nlohmann::json open = nlohmann::json::object();
    for (size_t d = 1; d < last.size(); ++d)
      if (last[0] >= 0 && last[d] >= 0) open[hand.finger_names()[d]] = (pad(last[0]) - pad(last[d])).norm();
    j["opening"] = {
        {"max_opening_m", hand.max_opening_m()}, {"declared", true}, {"tip_separation_at_pregrasp_m", open}};
  }

  // masses and inertias, with what no rigid body or no hand material would have
  nlohmann::json masses = nlohmann::json::array();
  for (const HandBody& b : hand.bodies()) {
    const UrdfLink& l = u.links[b.urdf_link];
    std::vector<std::string> flags;
    if (b.clamped) flags.push_back("no mass or a singular inertia in the URDF: clamped");
    const Eigen::Vector3d I = b.inertia_B;
    if (!b.clamped && (I.x() + I.y() < I.z() * (1 - 1e-6) || I.y() + I.z() < I.x() * (1 - 1e-6) ||
                       I.x() + I.z() < I.y() * (1 - 1e-6)))
      flags.push_back("principal moments break the triangle inequality (no rigid body has them)");
    const double volume = PrimitiveVolume(l);
    if (!b.clamped && volume > 0) {
      const double density = b.mass_kg / volume;
      if (density < 50 || density > 25000)
        flags.push_back("density " + base::FormatG(density, 3) + " kg/m^3 of its collision shapes (no hand material)");
    }
    if (b.mass_kg > 5.0) flags.push_back("heavier than 5 kg");
    for (const auto& f : flags) out.warnings.push_back("link '" + l.name + "': " + f);
    masses.push_back({{"link", l.name},
                      {"mass_kg", b.mass_kg},
                      {"principal_inertia_kg_m2", base::VectorToJson(I)},
                      {"flags", flags}});
  }
  j["masses"] = masses;
  j["warnings"] = out.warnings;
  j["problems"] = out.problems;
  return out;
}

}  // namespace graspsim::sim
