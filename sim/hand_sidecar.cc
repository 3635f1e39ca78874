// A hand description beside an unmodified URDF (urdf/README.md, "A hand description beside the
// URDF"): a YAML file that names the URDF and says what graspsim's <graspsim> element would say, with
// digits given by their chains of links and frames given as poses on any link. Read into the same
// HandDescription, so that everything after loading is the same for both.
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "base/error.h"
#include "base/io.h"
#include "base/pose.h"
#include "sim/urdf_internal.h"
#include "sim/urdf_model.h"
#include "sim/yaml_check.h"

namespace graspsim::sim {

namespace fs = std::filesystem;

namespace {

struct Sidecar : YamlCheck {
  UrdfModel* model = nullptr;

  std::string Str(const YAML::Node& n, const std::string& what) const {
    if (!n || !n.IsScalar()) Fail(n, what + " must be a name");
    return n.Scalar();
  }
  YAML::Node Need(const YAML::Node& map, const YAML::Node& n, const std::string& key, const std::string& where) const {
    if (!n) Fail(map, where + " misses the key '" + key + "'");
    return n;
  }
  int Link(const YAML::Node& n, const std::string& what) const {
    const std::string name = Str(n, what);
    const int li = model->LinkIndex(name);
    if (li < 0) Fail(n, what + " names the link '" + name + "', which " + model->source + " does not have");
    return li;
  }
  int Joint(const YAML::Node& n, const std::string& what) const {
    const std::string name = Str(n, what);
    const int ji = model->JointIndex(name);
    if (ji < 0) Fail(n, what + " names the joint '" + name + "', which " + model->source + " does not have");
    return ji;
  }
  bool Bool(const YAML::Node& n, const std::string& what) const {
    if (n.IsScalar() && (n.Scalar() == "true" || n.Scalar() == "false")) return n.Scalar() == "true";
    Fail(n, what + " must be true or false");
  }
  // true when every joint from link li up to the root is fixed
  bool FixedToRoot(int li) const {
    for (int l = li; model->links[l].parent_joint >= 0;) {
      const UrdfJoint& j = model->joints[model->links[l].parent_joint];
      if (j.Moves()) return false;
      l = j.parent_link;
    }
    return true;
  }
  // a frame fixed to the palm: a link's name (a frame link already in the URDF), or
  // {link, xyz, rpy_deg}: a pose on that link, added to the model as a frame-only link `name`
  std::string Frame(const YAML::Node& n, const std::string& what, const std::string& name) const {
    int li = -1;
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    bool posed = false;
    if (n.IsScalar()) {
      li = Link(n, what);
    } else {
      Keys(n, what, {"link", "xyz", "rpy_deg"});
      li = Link(Need(n, n["link"], "link", what), what + ".link");
      Eigen::Vector3d xyz = Eigen::Vector3d::Zero(), rpy = Eigen::Vector3d::Zero();
      if (n["xyz"]) xyz = Vec3(n["xyz"], what + ".xyz");
      if (n["rpy_deg"]) rpy = Vec3(n["rpy_deg"], what + ".rpy_deg") * (M_PI / 180.0);
      if (!(xyz.cwiseAbs().maxCoeff() <= kMaxUrdfSizeM))
        Fail(n["xyz"], what + ".xyz is more than " + std::to_string(static_cast<int>(kMaxUrdfSizeM)) + " m away");
      X = base::PoseFromXyzRpy(xyz, rpy);
      posed = true;
    }
    if (!FixedToRoot(li))
      Fail(n, what + ": the link '" + model->links[li].name +
                  "' moves relative to the palm (a frame must be fixed to it through fixed joints)");
    if (!posed) return model->links[li].name;
    if (model->LinkIndex(name) >= 0) Fail(n, what + ": the URDF already has a link named '" + name + "'");
    UrdfLink frame;
    frame.name = name;
    frame.parent_joint = static_cast<int>(model->joints.size());
    UrdfJoint joint;
    joint.name = name + "_fixed";
    joint.type = UrdfJoint::kFixed;
    joint.parent_link = li;
    joint.child_link = static_cast<int>(model->links.size());
    joint.X_PC = X;
    model->links[li].child_joints.push_back(frame.parent_joint);
    model->joints.push_back(joint);
    model->links.push_back(frame);
    return name;
  }
  // a digit: {base, tip} (the chain from base down to tip), {links: [...]}, or {prefix} (every link
  // whose name starts with prefix + "_", the <graspsim> element's rule); `name` given or defaulted
  std::vector<std::string> Digit(const YAML::Node& n, const std::string& what, std::string& name) const {
    Keys(n, what, {"name", "base", "tip", "links", "prefix"});
    if (n["name"]) name = Str(n["name"], what + ".name");
    if (name.empty() && n["prefix"]) name = Str(n["prefix"], what + ".prefix");  // {prefix: ring} is the ring
    if (name.empty()) Fail(n, what + " misses the key 'name'");
    const int forms = (n["base"] || n["tip"] ? 1 : 0) + (n["links"] ? 1 : 0) + (n["prefix"] ? 1 : 0);
    if (forms != 1) Fail(n, what + " needs exactly one of: base and tip, links, prefix");
    std::vector<std::string> links;
    if (n["links"]) {
      if (!n["links"].IsSequence() || n["links"].size() == 0) Fail(n["links"], what + ".links must be a list of links");
      for (const auto& l : n["links"]) links.push_back(model->links[Link(l, what + ".links")].name);
    } else if (n["prefix"]) {
      const std::string prefix = Str(n["prefix"], what + ".prefix");
      for (const auto& l : model->links)
        if (l.name.rfind(prefix + "_", 0) == 0) links.push_back(l.name);
      if (links.empty()) Fail(n["prefix"], what + ": no link's name starts with '" + prefix + "_'");
    } else {
      const int base = Link(Need(n, n["base"], "base", what), what + ".base");
      const int tip = Link(Need(n, n["tip"], "tip", what), what + ".tip");
      std::vector<std::string> up;
      int l = tip;
      for (; l != base && model->links[l].parent_joint >= 0;
           l = model->joints[model->links[l].parent_joint].parent_link)
        up.push_back(model->links[l].name);
      if (l != base)
        Fail(n["tip"], what + ": the tip '" + model->links[tip].name + "' is not a descendant of the base '" +
                           model->links[base].name + "'");
      up.push_back(model->links[base].name);
      links.assign(up.rbegin(), up.rend());
    }
    return links;
  }
};

}  // namespace

UrdfModel LoadHandSidecar(const std::string& path) {
  const std::string text = base::ReadRegularFile(path, base::kMaxSceneInputBytes, "a hand description");
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw base::InputError(path + ":" + std::to_string(e.mark.line + 1), "malformed YAML: " + e.msg);
  }
  Sidecar c;
  c.path = path;
  c.dir = fs::path(path).parent_path();
  if (!root.IsMap()) c.Fail(root, "a hand description must be a mapping with urdf, palm, grasp_frame, ...");
  c.Keys(root, "the hand description",
         {"urdf", "palm", "grasp_frame", "max_opening_m", "thumb", "fingers", "joints", "pinch"});
  for (const char* key : {"urdf", "palm", "grasp_frame", "max_opening_m", "thumb", "fingers", "joints"})
    if (!root[key]) c.Fail(root, std::string("the hand description misses the key '") + key + "'");

  // the URDF, as published; its own <graspsim> element (if any) gives way to this file (urdf/README.md)
  const YAML::Node un = root["urdf"];
  const std::string rel = c.Str(un, "urdf");
  const fs::path urdf = fs::path(rel).is_absolute() ? fs::path(rel) : c.dir / rel;
  if (IsHandDescriptionFile(urdf.string())) c.Fail(un, "urdf must name a URDF file, not another description");
  std::error_code ec;
  if (!fs::is_regular_file(urdf, ec)) c.Fail(un, "urdf '" + rel + "' not found (looked for " + urdf.string() + ")");
  UrdfModel model = LoadUrdfXml(urdf.lexically_normal().string());
  c.model = &model;

  HandDescription hand;
  hand.present = true;
  hand.palm = model.links[c.Link(root["palm"], "palm")].name;
  if (hand.palm != model.links[0].name)
    c.Fail(root["palm"], "palm '" + hand.palm + "' is not the URDF's root link '" + model.links[0].name + "'");
  hand.grasp_frame = c.Frame(root["grasp_frame"], "grasp_frame", "graspsim_grasp_frame");
  hand.max_opening_m = c.Positive(root["max_opening_m"], "max_opening_m");

  // digits: the thumb, then the fingers in order; no link in two of them
  std::map<std::string, std::string> owner;  // link -> digit
  const auto add_digit = [&](const YAML::Node& n, const std::string& what, std::string name) {
    std::vector<std::string> links = c.Digit(n, what, name);
    for (const auto& l : links) {
      const auto [it, fresh] = owner.emplace(l, name);
      if (!fresh) c.Fail(n, what + ": the link '" + l + "' is also in the digit '" + it->second + "'");
    }
    for (const auto& d : hand.fingers)
      if (d == name) c.Fail(n, what + ": a second digit named '" + name + "'");
    if (name == hand.thumb) c.Fail(n, what + ": a second digit named '" + name + "'");
    hand.digit_links.push_back(links);
    return name;
  };
  hand.thumb = add_digit(root["thumb"], "thumb", "thumb");
  const YAML::Node fingers = root["fingers"];
  if (!fingers.IsSequence() || fingers.size() == 0)
    c.Fail(fingers, "fingers must list at least one finger to oppose the thumb");
  for (size_t f = 0; f < fingers.size(); ++f)
    hand.fingers.push_back(add_digit(fingers[f], "fingers[" + std::to_string(f) + "]", ""));

  // joint roles: {close: joint, open: q, anvil: bool} or {hold: joint, position: q}
  const YAML::Node joints = root["joints"];
  if (!joints.IsSequence() || joints.size() == 0) c.Fail(joints, "joints must list the closing and held joints");
  for (size_t k = 0; k < joints.size(); ++k) {
    const YAML::Node n = joints[k];
    const std::string what = "joints[" + std::to_string(k) + "]";
    HandJointRole r;
    if (n.IsMap() && n["close"]) {
      c.Keys(n, what, {"close", "open", "anvil"});
      r.close = true;
      r.joint = model.joints[c.Joint(n["close"], what + ".close")].name;
      r.open = c.Num(c.Need(n, n["open"], "open", what), what + ".open");
      if (n["anvil"]) r.anvil = c.Bool(n["anvil"], what + ".anvil");
    } else if (n.IsMap() && n["hold"]) {
      c.Keys(n, what, {"hold", "position"});
      r.joint = model.joints[c.Joint(n["hold"], what + ".hold")].name;
      r.open = c.Num(c.Need(n, n["position"], "position", what), what + ".position");
    } else {
      c.Fail(n, what + " must be {close: JOINT, open: Q} or {hold: JOINT, position: Q}");
    }
    const UrdfJoint& j = model.joints[model.JointIndex(r.joint)];
    if (!j.Moves() || j.mimic_joint >= 0)
      c.Fail(n, what + ": the joint '" + r.joint + "' is " + (j.Moves() ? "a mimic (it follows its leader)" : "fixed"));
    for (const auto& other : hand.roles)
      if (other.joint == r.joint) c.Fail(n, what + ": the joint '" + r.joint + "' is listed twice");
    hand.roles.push_back(r);
  }

  // the fingertip pinch: {frame, max_width_m, joints: [...], poses: [{width_m, q: [...]}, ...]}
  if (const YAML::Node pn = root["pinch"]) {
    c.Keys(pn, "pinch", {"frame", "max_width_m", "joints", "poses"});
    for (const char* key : {"frame", "max_width_m", "joints", "poses"})
      if (!pn[key]) c.Fail(pn, std::string("pinch misses the key '") + key + "'");
    HandPinch& p = hand.pinch;
    p.present = true;
    p.row = pn.Mark().line + 1;
    p.grasp_frame = c.Frame(pn["frame"], "pinch.frame", "graspsim_pinch_frame");
    p.max_width_m = c.Positive(pn["max_width_m"], "pinch.max_width_m");
    const YAML::Node pj = pn["joints"];
    if (!pj.IsSequence() || pj.size() == 0) c.Fail(pj, "pinch.joints must list the closing joints the pinch drives");
    bool thumb = false, finger = false;
    for (const auto& jn : pj) {
      const UrdfJoint& j = model.joints[c.Joint(jn, "pinch.joints")];
      if (std::none_of(hand.roles.begin(), hand.roles.end(),
                       [&](const HandJointRole& r) { return r.joint == j.name && r.close; }))
        c.Fail(jn, "pinch.joints: '" + j.name + "' is not a closing joint of joints");
      const int digit = DigitOfLink(hand, model.links[j.child_link].name);
      thumb = thumb || digit == 0;
      finger = finger || digit > 0;
      p.joints.push_back(j.name);
    }
    if (!thumb) c.Fail(pj, "pinch.joints drive no joint of the thumb");
    if (!finger) c.Fail(pj, "pinch.joints drive no joint of a finger");
    const YAML::Node poses = pn["poses"];
    if (!poses.IsSequence() || poses.size() < 2) c.Fail(poses, "pinch.poses needs at least two poses");
    for (size_t k = 0; k < poses.size(); ++k) {
      const YAML::Node row = poses[k];
      const std::string what = "pinch.poses[" + std::to_string(k) + "]";
      c.Keys(row, what, {"width_m", "q"});
      const double w = c.Num(c.Need(row, row["width_m"], "width_m", what), what + ".width_m");
      if (!(w >= 0.0)) c.Fail(row["width_m"], what + ".width_m must not be negative");
      if (!p.widths_m.empty() && !(w > p.widths_m.back()))
        c.Fail(row["width_m"], what + ".width_m: the widths must increase from pose to pose");
      const YAML::Node qn = c.Need(row, row["q"], "q", what);
      if (!qn.IsSequence() || qn.size() != p.joints.size())
        c.Fail(qn, what + ".q must list " + std::to_string(p.joints.size()) + " positions, one per pinch joint");
      std::vector<double> q;
      for (size_t j = 0; j < qn.size(); ++j) {
        q.push_back(c.Num(qn[j], what + ".q"));
        const UrdfJoint& uj = model.joints[model.JointIndex(p.joints[j])];
        if (uj.type != UrdfJoint::kContinuous && (q[j] < uj.lower - 1e-9 || q[j] > uj.upper + 1e-9))
          c.Fail(qn[j], what + ".q: " + qn[j].Scalar() + " is outside the limits of '" + uj.name + "'");
      }
      p.widths_m.push_back(w);
      p.q.push_back(q);
    }
    if (p.max_width_m > p.widths_m.back())
      c.Fail(pn["max_width_m"],
             "pinch.max_width_m exceeds the widest pose (" + std::to_string(p.widths_m.back()) + " m)");
  }
  CheckHandReferences(model, hand, path);
  model.hand = hand;
  return model;
}

}  // namespace graspsim::sim
