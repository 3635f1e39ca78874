#include "sim/urdf_model.h"

#include <console_bridge/console.h>
#include <tinyxml.h>

#include <urdf_parser/urdf_parser.h>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <optional>
#include <sstream>
#include <tuple>

#include "base/error.h"
#include "base/format.h"
#include "base/io.h"
#include "sim/mesh.h"
#include "sim/urdf_internal.h"

namespace graspsim::sim {

namespace fs = std::filesystem;

namespace {

std::string At(const std::string& path, int row) { return row > 0 ? path + ":" + std::to_string(row) : path; }

Eigen::Isometry3d ToIso(const urdf::Pose& p) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() =
      Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).normalized().toRotationMatrix();
  X.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  return X;
}

// package://pkg/rel: tried, in this order, as <dir>/rel and <dir>/pkg/rel for the URDF's folder, its
// parent and its grandparent, then as <dir>/pkg/rel and <dir>/rel for each folder of
// GRASPSIM_PACKAGE_PATH and then of ROS_PACKAGE_PATH (colon-separated; urdf/README.md). The first file
// that exists wins; none: the first candidate, which the caller reports as not found. file:// and
// relative paths are against the URDF's folder.
std::string ResolveMesh(const std::string& filename, const fs::path& urdf_dir) {
  std::string rel = filename;
  if (rel.rfind("file://", 0) == 0) rel = rel.substr(7);
  if (rel.rfind("package://", 0) == 0) {
    rel = rel.substr(10);
    const auto slash = rel.find('/');
    const std::string after = slash == std::string::npos ? rel : rel.substr(slash + 1);
    std::vector<fs::path> candidates;
    for (const fs::path& base : {urdf_dir, urdf_dir.parent_path(), urdf_dir.parent_path().parent_path()}) {
      candidates.push_back(base / after);
      candidates.push_back(base / rel);
    }
    for (const char* var : {"GRASPSIM_PACKAGE_PATH", "ROS_PACKAGE_PATH"}) {
      const char* value = std::getenv(var);
      if (!value) continue;
      std::istringstream in(value);
      for (std::string dir; std::getline(in, dir, ':');) {
        if (dir.empty()) continue;
        candidates.push_back(fs::path(dir) / rel);
        candidates.push_back(fs::path(dir) / after);
      }
    }
    for (const fs::path& c : candidates) {
      std::error_code ec;  // a name too long for the file system is "not found", not an exception
      if (fs::exists(c, ec)) return c.string();
    }
    return candidates.front().string();
  }
  const fs::path p(rel);
  return p.is_absolute() ? p.string() : (urdf_dir / p).string();
}

double ParseDouble(const TiXmlElement* e, const char* attr, const std::string& path, bool required, double def) {
  const char* v = e->Attribute(attr);
  if (!v) {
    if (required)
      throw base::InputError(At(path, e->Row()), std::string("<") + e->Value() + "> misses attribute '" + attr + "'");
    return def;
  }
  std::istringstream in(v);
  double d = 0.0;
  if (!(in >> d) || !std::isfinite(d)) {
    throw base::InputError(At(path, e->Row()), std::string("attribute ") + attr + "='" + v + "' is not a number");
  }
  return d;
}

std::vector<std::string> Words(const char* s) {
  std::vector<std::string> out;
  if (!s) return out;
  std::istringstream in(s);
  std::string w;
  while (in >> w) out.push_back(w);
  return out;
}

// <pinch grasp_frame max_width_m joints> with <pose width_m q/> rows; the joints are checked against
// the model once it is built (CheckPinch)
template <typename Rows>
HandPinch ParsePinch(const TiXmlElement* e, const std::string& path, const Rows& link_rows) {
  HandPinch pinch;
  pinch.present = true;
  pinch.row = e->Row();
  const char* frame = e->Attribute("grasp_frame");
  if (!frame) throw base::InputError(At(path, e->Row()), "<pinch> misses attribute 'grasp_frame'");
  pinch.grasp_frame = frame;
  if (!link_rows.count(pinch.grasp_frame))
    throw base::InputError(At(path, e->Row()), "<pinch> names a missing link '" + pinch.grasp_frame + "'");
  pinch.max_width_m = ParseDouble(e, "max_width_m", path, true, 0.0);
  if (!(pinch.max_width_m > 0.0)) throw base::InputError(At(path, e->Row()), "<pinch> max_width_m must be positive");
  pinch.joints = Words(e->Attribute("joints"));
  if (pinch.joints.empty()) throw base::InputError(At(path, e->Row()), "<pinch> names no joints (attribute 'joints')");
  for (const TiXmlElement* r = e->FirstChildElement(); r; r = r->NextSiblingElement()) {
    if (std::string(r->Value()) != "pose")
      throw base::InputError(At(path, r->Row()), std::string("unknown element <") + r->Value() + "> in <pinch>");
    const double w = ParseDouble(r, "width_m", path, true, 0.0);
    if (!(w >= 0.0)) throw base::InputError(At(path, r->Row()), "<pose> width_m must not be negative");
    if (!pinch.widths_m.empty() && !(w > pinch.widths_m.back()))
      throw base::InputError(At(path, r->Row()), "<pose> widths must increase from row to row");
    const auto words = Words(r->Attribute("q"));
    if (words.size() != pinch.joints.size()) {
      throw base::InputError(At(path, r->Row()), "<pose> has " + std::to_string(words.size()) +
                                                     " positions in 'q' for " + std::to_string(pinch.joints.size()) +
                                                     " pinch joints");
    }
    std::vector<double> q;
    for (const auto& word : words) {
      std::istringstream in(word);
      double v = 0.0;
      if (!(in >> v) || !in.eof() || !std::isfinite(v))
        throw base::InputError(At(path, r->Row()), "<pose> position '" + word + "' is not a number");
      q.push_back(v);
    }
    pinch.widths_m.push_back(w);
    pinch.q.push_back(std::move(q));
  }
  if (pinch.widths_m.size() < 2) throw base::InputError(At(path, e->Row()), "<pinch> needs at least two <pose> rows");
  if (pinch.max_width_m > pinch.widths_m.back()) {
    throw base::InputError(At(path, e->Row()), "<pinch> max_width_m exceeds the widest <pose> (" +
                                                   std::to_string(pinch.widths_m.back()) + " m)");
  }
  return pinch;
}

// the colour of each <visual> of a link, in file order
struct VisualColour {
  std::optional<Eigen::Vector3f> rgb;
  std::string name;
};
using VisualColours = std::map<std::string, std::vector<VisualColour>>;

// <color rgba="r g b a"> (components in [0, 1])
// `who` names the material in messages
Eigen::Vector3f ParseRgba(const TiXmlElement* c, const std::string& path, const std::string& who) {
  const char* text = c->Attribute("rgba");
  const auto words = Words(text);
  std::vector<float> v;
  for (const auto& word : words) {
    std::istringstream in(word);
    float x = 0.0f;
    if (!(in >> x) || !in.eof() || !std::isfinite(x) || x < 0.0f || x > 1.0f) break;
    v.push_back(x);
  }
  if (v.size() != 4 || words.size() != 4) {
    throw base::InputError(At(path, c->Row()),
                           who + " colour rgba='" + (text ? text : "") + "' is not four numbers in [0, 1]");
  }
  return Eigen::Vector3f(v[0], v[1], v[2]);
}

// structural checks with line numbers (urdfdom reports none), <graspsim>, and the visuals' colours.
HandDescription PreCheck(const std::string& xml, const std::string& path, VisualColours& visual_colours) {
  TiXmlDocument doc;
  doc.Parse(xml.c_str());
  if (doc.Error()) {
    throw base::InputError(At(path, doc.ErrorRow()), std::string("malformed XML: ") + doc.ErrorDesc());
  }
  const TiXmlElement* robot = doc.RootElement();
  if (!robot || std::string(robot->Value()) != "robot") throw base::InputError(path, "the root element is not <robot>");
  std::map<std::string, int> link_rows;
  for (const TiXmlElement* l = robot->FirstChildElement("link"); l; l = l->NextSiblingElement("link")) {
    const char* name = l->Attribute("name");
    if (!name) throw base::InputError(At(path, l->Row()), "<link> without a name");
    if (!link_rows.emplace(name, l->Row()).second) {
      throw base::InputError(At(path, l->Row()), std::string("duplicate link '") + name + "'");
    }
    // robot-level materials (a visual may name one) are read below; the visuals' own colours here
    std::vector<VisualColour>& colours = visual_colours[name];
    for (const TiXmlElement* v = l->FirstChildElement("visual"); v; v = v->NextSiblingElement("visual")) {
      VisualColour vc;
      if (const TiXmlElement* mat = v->FirstChildElement("material")) {
        if (const char* n = mat->Attribute("name")) vc.name = n;
        if (const TiXmlElement* c = mat->FirstChildElement("color"))
          vc.rgb = ParseRgba(c, path, std::string("link '") + name + "' visual material");
      }
      colours.push_back(vc);
    }
    if (const TiXmlElement* in = l->FirstChildElement("inertial")) {
      const TiXmlElement* m = in->FirstChildElement("mass");
      if (!m)
        throw base::InputError(At(path, in->Row()), std::string("link '") + name + "': <inertial> without <mass>");
      const double mass = ParseDouble(m, "value", path, true, 0.0);
      if (!(mass > 0.0)) {
        throw base::InputError(At(path, m->Row()), std::string("link '") + name + "' has mass " +
                                                       m->Attribute("value") + " kg (must be positive)");
      }
    }
  }
  // a visual's material named only: the robot-level <material> of that name gives the colour
  std::map<std::string, Eigen::Vector3f> named;
  for (const TiXmlElement* m = robot->FirstChildElement("material"); m; m = m->NextSiblingElement("material")) {
    const char* n = m->Attribute("name");
    const TiXmlElement* c = m->FirstChildElement("color");
    if (n && c) named[n] = ParseRgba(c, path, std::string("material '") + n + "'");
  }
  for (auto& [link, colours] : visual_colours) {
    for (auto& vc : colours) {
      if (vc.rgb || vc.name.empty()) continue;
      const auto it = named.find(vc.name);
      if (it != named.end()) vc.rgb = it->second;
    }
  }
  for (const TiXmlElement* j = robot->FirstChildElement("joint"); j; j = j->NextSiblingElement("joint")) {
    const char* name = j->Attribute("name");
    if (!name) throw base::InputError(At(path, j->Row()), "<joint> without a name");
    for (const char* tag : {"parent", "child"}) {
      const TiXmlElement* e = j->FirstChildElement(tag);
      const char* link = e ? e->Attribute("link") : nullptr;
      if (!link)
        throw base::InputError(At(path, j->Row()), std::string("joint '") + name + "' has no <" + tag + " link=...>");
      if (!link_rows.count(link)) {
        throw base::InputError(At(path, e->Row()),
                               std::string("joint '") + name + "' refers to a missing " + tag + " link '" + link + "'");
      }
    }
    const char* type = j->Attribute("type");
    const std::string t = type ? type : "";
    if (t == "floating" || t == "planar") {
      throw base::InputError(At(path, j->Row()), "joint '" + std::string(name) + "' has unsupported type '" + t + "'");
    }
  }
  // the hand description
  HandDescription hand;
  const TiXmlElement* g = robot->FirstChildElement("graspsim");
  if (!g) return hand;
  hand.present = true;
  const auto req = [&](const TiXmlElement* e, const char* a) {
    const char* v = e->Attribute(a);
    if (!v)
      throw base::InputError(At(path, e->Row()), std::string("<") + e->Value() + "> misses attribute '" + a + "'");
    return std::string(v);
  };
  hand.palm = req(g, "palm");
  hand.grasp_frame = req(g, "grasp_frame");
  hand.thumb = req(g, "thumb");
  hand.fingers = Words(g->Attribute("fingers"));
  hand.max_opening_m = ParseDouble(g, "max_opening_m", path, true, 0.0);
  if (!(hand.max_opening_m > 0.0)) throw base::InputError(At(path, g->Row()), "max_opening_m must be positive");
  for (const char* l : {hand.palm.c_str(), hand.grasp_frame.c_str()}) {
    if (!link_rows.count(l))
      throw base::InputError(At(path, g->Row()), std::string("<graspsim> names a missing link '") + l + "'");
  }
  for (const TiXmlElement* e = g->FirstChildElement(); e; e = e->NextSiblingElement()) {
    HandJointRole r;
    const std::string tag = e->Value();
    if (tag == "pinch") {
      if (hand.pinch.present) throw base::InputError(At(path, e->Row()), "a second <pinch> in <graspsim>");
      hand.pinch = ParsePinch(e, path, link_rows);
      continue;
    }
    if (tag != "close" && tag != "hold")
      throw base::InputError(At(path, e->Row()), "unknown element <" + tag + "> in <graspsim>");
    r.joint = req(e, "joint");
    r.close = tag == "close";
    r.open = ParseDouble(e, r.close ? "open" : "position", path, true, 0.0);
    const char* anvil = e->Attribute("anvil");
    r.anvil = anvil && std::string(anvil) == "true";
    hand.roles.push_back(r);
  }
  return hand;
}

// an origin (a joint's, a geometry's, an inertial's): finite, its offset within kMaxUrdfSizeM
void CheckOrigin(const Eigen::Isometry3d& X, const std::string& path, const std::string& what) {
  if (!X.matrix().allFinite()) throw base::InputError(path, what + " has an origin that is not finite");
  if (!(X.translation().cwiseAbs().maxCoeff() <= kMaxUrdfSizeM))
    throw base::InputError(
        path, what + " has an origin more than " + base::FormatG(kMaxUrdfSizeM) + " m away (docs/limits.md)");
}

// a <collision> or <visual> geometry; `what` names it in messages ("collision", "visual")
// A visual mesh that is missing or unreadable is not an error (physics never reads visuals; a
// published hand's copy often lacks them): with `dropped` given, its reason is put there and the
// caller drops the visual. Collision meshes (dropped null) stay errors.
UrdfGeometry ToGeometry(const urdf::Geometry& geometry, const urdf::Pose& origin, const std::string& path,
                        const fs::path& dir, const std::string& link, const char* what,
                        std::string* dropped = nullptr) {
  UrdfGeometry g;
  g.X_LC = ToIso(origin);
  switch (geometry.type) {
    case urdf::Geometry::BOX: {
      const auto& b = static_cast<const urdf::Box&>(geometry);
      g.type = UrdfGeometry::kBox;
      g.dims = Eigen::Vector3d(b.dim.x, b.dim.y, b.dim.z);
      break;
    }
    case urdf::Geometry::CYLINDER: {
      const auto& cy = static_cast<const urdf::Cylinder&>(geometry);
      g.type = UrdfGeometry::kCylinder;
      g.dims = Eigen::Vector3d(cy.radius, cy.length, 0.0);
      break;
    }
    case urdf::Geometry::SPHERE: {
      g.type = UrdfGeometry::kSphere;
      g.dims = Eigen::Vector3d(static_cast<const urdf::Sphere&>(geometry).radius, 0.0, 0.0);
      break;
    }
    case urdf::Geometry::MESH: {
      const auto& me = static_cast<const urdf::Mesh&>(geometry);
      g.type = UrdfGeometry::kMesh;
      g.dims = Eigen::Vector3d(me.scale.x, me.scale.y, me.scale.z);
      g.mesh_path = ResolveMesh(me.filename, dir);
      std::error_code ec;
      const fs::file_status st = fs::status(g.mesh_path, ec);
      std::string problem;
      if (fs::is_directory(st)) {
        problem = "link '" + link + "' " + what + " mesh '" + me.filename + "' is a directory (" + g.mesh_path + ")";
      } else if (!fs::exists(st)) {
        const bool package = me.filename.rfind("package://", 0) == 0;
        problem = "link '" + link + "' " + what + " mesh '" + me.filename + "' not found (looked for " + g.mesh_path +
                  (package ? " and the URDF's parent folders, then GRASPSIM_PACKAGE_PATH and ROS_PACKAGE_PATH" : "") +
                  ")";
      } else {
        // every file the URDF names is checked now, before any stage (a visual mesh is read only for
        // the pictures at the end of a run): readable, within the size cap, a format assimp reads
        try {
          CheckMeshFile(g.mesh_path);
        } catch (const base::InputError& e) {
          problem = "link '" + link + "' " + what + " mesh '" + me.filename + "': " + e.problem();
        }
      }
      if (!problem.empty()) {
        if (!dropped) throw base::InputError(path, problem);
        *dropped = problem;
        return g;
      }
      break;
    }
  }
  if (!(g.dims.cwiseAbs().maxCoeff() <= (g.type == UrdfGeometry::kMesh ? kMaxUrdfMeshScale : kMaxUrdfSizeM)))
    throw base::InputError(
        path, "link '" + link + "' has a " + what + " " +
                  (g.type == UrdfGeometry::kMesh ? "mesh scale above " + base::FormatG(kMaxUrdfMeshScale)
                                                 : "shape larger than " + base::FormatG(kMaxUrdfSizeM) + " m") +
                  " (docs/limits.md)");
  CheckOrigin(g.X_LC, path, "link '" + link + "' " + what);
  // visuals also need a cylinder's length and a mesh's scale positive (collisions keep their older rule)
  const bool visual = std::string(what) == "visual";
  if (!(g.dims.allFinite()) || (g.type != UrdfGeometry::kMesh && g.dims.maxCoeff() <= 0.0) ||
      (g.type == UrdfGeometry::kBox && g.dims.minCoeff() <= 0.0) ||
      (visual && g.type == UrdfGeometry::kCylinder && g.dims.head<2>().minCoeff() <= 0.0) ||
      (visual && g.type == UrdfGeometry::kMesh && g.dims.minCoeff() <= 0.0)) {
    throw base::InputError(path, "link '" + link + "' has a " + what + " shape with non-positive size");
  }
  return g;
}

Eigen::Matrix3d InertiaMatrix(const urdf::Inertial& in) {
  Eigen::Matrix3d I;
  I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
  return I;
}

}  // namespace

int UrdfModel::LinkIndex(const std::string& n) const {
  for (size_t i = 0; i < links.size(); ++i)
    if (links[i].name == n) return static_cast<int>(i);
  return -1;
}

int UrdfModel::JointIndex(const std::string& n) const {
  for (size_t i = 0; i < joints.size(); ++i)
    if (joints[i].name == n) return static_cast<int>(i);
  return -1;
}

bool IsHandDescriptionFile(const std::string& path) {
  const std::string ext = fs::path(path).extension().string();
  return ext == ".yaml" || ext == ".yml";
}

UrdfModel LoadUrdf(const std::string& path) {
  if (IsHandDescriptionFile(path)) return LoadHandSidecar(path);
  UrdfModel model = LoadUrdfXml(path);
  if (model.hand.present) CheckHandReferences(model, model.hand, path);
  return model;
}

UrdfModel LoadUrdfXml(const std::string& path) {
  const std::string xml = base::ReadRegularFile(path, base::kMaxSceneInputBytes, "a URDF file");
  VisualColours visual_colours;
  HandDescription hand = PreCheck(xml, path, visual_colours);

  // urdfdom does the real parse; its console messages are silenced (ours are one line).
  console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_NONE);
  const urdf::ModelInterfaceSharedPtr m = urdf::parseURDF(xml);
  if (!m)
    throw base::InputError(path,
                           "not a valid URDF (urdfdom rejected it: a cycle, several roots or a malformed element)");
  const urdf::LinkConstSharedPtr root = m->getRoot();
  if (!root) throw base::InputError(path, "URDF has no root link");
  if (m->links_.size() > static_cast<size_t>(kMaxUrdfLinks))
    throw base::InputError(path, "has " + std::to_string(m->links_.size()) + " links, more than " +
                                     std::to_string(kMaxUrdfLinks) + " (docs/limits.md)");

  UrdfModel model;
  model.name = m->getName();
  model.source = path;
  const fs::path dir = fs::path(path).parent_path();

  // depth-first walk from the root; children in joint-name order (urdfdom's map order)
  std::vector<std::pair<urdf::LinkConstSharedPtr, int>> stack{{root, -1}};
  while (!stack.empty()) {
    auto [l, parent_joint] = stack.back();
    stack.pop_back();
    UrdfLink link;
    link.name = l->name;
    link.parent_joint = parent_joint;
    if (l->inertial) {
      link.has_inertial = true;
      link.mass_kg = l->inertial->mass;
      if (!(link.mass_kg >= 0.0 && link.mass_kg <= kMaxUrdfLinkMassKg))
        throw base::InputError(path, "link '" + link.name + "' has a mass of " + base::FormatG(link.mass_kg) +
                                         " kg, outside 0 .. " + base::FormatG(kMaxUrdfLinkMassKg) +
                                         " kg (docs/limits.md)");
      link.X_LI = ToIso(l->inertial->origin);
      CheckOrigin(link.X_LI, path, "link '" + link.name + "' inertial");
      link.inertia_I = InertiaMatrix(*l->inertial);
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(link.inertia_I);
      const Eigen::Vector3d ev = es.eigenvalues();
      if (!(ev.minCoeff() >= 0.0) || !(ev.maxCoeff() > 0.0) || !link.inertia_I.allFinite()) {
        throw base::InputError(path,
                               "link '" + link.name + "' has an inertia tensor that is not positive semi-definite");
      }
    }
    for (const auto& c : l->collision_array) {
      if (!c || !c->geometry) continue;
      link.collisions.push_back(ToGeometry(*c->geometry, c->origin, path, dir, link.name, "collision"));
    }
    // visuals: colours from the XML (urdfdom resolves a named material only for the first visual)
    const auto colours = visual_colours.find(link.name);
    for (size_t k = 0; k < l->visual_array.size(); ++k) {
      const auto& v = l->visual_array[k];
      if (!v || !v->geometry) continue;
      std::string dropped;
      UrdfGeometry g = ToGeometry(*v->geometry, v->origin, path, dir, link.name, "visual", &dropped);
      if (!dropped.empty()) {
        model.warnings.push_back(path + ": " + dropped + "; the visual is dropped (pictures draw the link without it)");
        continue;
      }
      if (colours != visual_colours.end() && k < colours->second.size()) {
        g.rgb = colours->second[k].rgb;
        g.material = colours->second[k].name;
      }
      link.visuals.push_back(g);
    }
    const int link_index = static_cast<int>(model.links.size());
    model.links.push_back(link);
    if (parent_joint >= 0) model.joints[parent_joint].child_link = link_index;

    // children pushed in reverse so that the walk visits them in name order
    std::vector<urdf::JointSharedPtr> kids(l->child_joints.begin(), l->child_joints.end());
    std::sort(kids.begin(), kids.end(), [](const auto& a, const auto& b) { return a->name < b->name; });
    std::vector<std::pair<urdf::LinkConstSharedPtr, int>> pending;
    for (const auto& j : kids) {
      UrdfJoint joint;
      joint.name = j->name;
      switch (j->type) {
        case urdf::Joint::REVOLUTE:
          joint.type = UrdfJoint::kRevolute;
          break;
        case urdf::Joint::CONTINUOUS:
          joint.type = UrdfJoint::kContinuous;
          break;
        case urdf::Joint::PRISMATIC:
          joint.type = UrdfJoint::kPrismatic;
          break;
        case urdf::Joint::FIXED:
          joint.type = UrdfJoint::kFixed;
          break;
        default:
          throw base::InputError(path, "joint '" + j->name + "' has an unsupported type");
      }
      joint.parent_link = link_index;
      joint.X_PC = ToIso(j->parent_to_joint_origin_transform);
      CheckOrigin(joint.X_PC, path, "joint '" + j->name + "'");
      joint.axis_C = Eigen::Vector3d(j->axis.x, j->axis.y, j->axis.z);
      if (joint.Moves()) {
        // scaled by its largest component first: (1e300, 1e300, 0) is a direction, not an overflow
        const double largest = joint.axis_C.cwiseAbs().maxCoeff();
        if (!std::isfinite(largest))
          throw base::InputError(path, "joint '" + j->name + "' has an axis that is not finite");
        if (!(largest > 0.0)) throw base::InputError(path, "joint '" + j->name + "' has a zero axis");
        joint.axis_C /= largest;
        joint.axis_C.normalize();
      }
      if (j->limits) {
        joint.has_limits = joint.type == UrdfJoint::kRevolute || joint.type == UrdfJoint::kPrismatic;
        joint.lower = j->limits->lower;
        joint.upper = j->limits->upper;
        joint.effort = j->limits->effort;
        joint.velocity = j->limits->velocity;
        for (const auto& [value, name, cap] : {std::tuple{joint.effort, "effort", kMaxUrdfEffort},
                                               std::tuple{joint.velocity, "velocity", kMaxUrdfVelocity},
                                               std::tuple{std::abs(joint.lower), "lower", kMaxUrdfJointRange},
                                               std::tuple{std::abs(joint.upper), "upper", kMaxUrdfJointRange}})
          if (!(value >= 0.0 && value <= cap))
            throw base::InputError(path, "joint '" + j->name + "' has a " + name + " limit of " + base::FormatG(value) +
                                             ", outside 0 .. " + base::FormatG(cap) + " (docs/limits.md)");
        if (joint.has_limits && joint.lower > joint.upper) {
          throw base::InputError(path, "joint '" + j->name + "' has lower limit above upper limit");
        }
      }
      if (j->dynamics) {
        joint.damping = j->dynamics->damping;
        joint.friction = j->dynamics->friction;
      }
      const int joint_index = static_cast<int>(model.joints.size());
      model.joints.push_back(joint);
      model.links[link_index].child_joints.push_back(joint_index);
      pending.emplace_back(m->getLink(j->child_link_name), joint_index);
    }
    for (auto it = pending.rbegin(); it != pending.rend(); ++it) stack.push_back(*it);
  }
  // every link hangs from the root: urdfdom accepts a joint whose child is its own parent, and the
  // walk from the root would silently drop that link
  if (model.links.size() != m->links_.size()) {
    for (const auto& [name, link] : m->links_) {
      if (model.LinkIndex(name) >= 0) continue;
      const auto parent = link->parent_joint;
      throw base::InputError(path, "link '" + name + "' is not connected to the root link '" + model.links[0].name +
                                       "'" + (parent ? " (joint '" + parent->name + "' makes a cycle)" : ""));
    }
  }
  // joints[k] must feed links[k+1]: reorder joints to follow the link order
  {
    std::vector<int> new_of_old(model.joints.size());
    std::vector<UrdfJoint> ordered;
    for (size_t li = 1; li < model.links.size(); ++li) {
      const int old = model.links[li].parent_joint;
      new_of_old[old] = static_cast<int>(ordered.size());
      ordered.push_back(model.joints[old]);
    }
    for (auto& l : model.links) {
      if (l.parent_joint >= 0) l.parent_joint = new_of_old[l.parent_joint];
      for (int& c : l.child_joints) c = new_of_old[c];
    }
    model.joints = std::move(ordered);
  }
  // mimic leaders by name
  for (const auto& [name, j] : m->joints_) {
    if (!j->mimic) continue;
    const int self = model.JointIndex(name);
    const int leader = model.JointIndex(j->mimic->joint_name);
    if (leader < 0)
      throw base::InputError(path, "joint '" + name + "' mimics a missing joint '" + j->mimic->joint_name + "'");
    if (leader == self) throw base::InputError(path, "joint '" + name + "' mimics itself");
    // a fixed joint has no coordinate to couple (Bullet's gear needs one on both sides)
    if (!model.joints[self].Moves() || !model.joints[leader].Moves())
      throw base::InputError(
          path, "joint '" + name + "' " +
                    (model.joints[self].Moves() ? "mimics the fixed joint '" + j->mimic->joint_name + "'"
                                                : "is fixed and cannot mimic '" + j->mimic->joint_name + "'"));
    model.joints[self].mimic_joint = leader;
    model.joints[self].mimic_multiplier = j->mimic->multiplier;
    model.joints[self].mimic_offset = j->mimic->offset;
  }
  for (const auto& j : model.joints) {
    if (j.mimic_joint >= 0 && model.joints[j.mimic_joint].mimic_joint >= 0) {
      throw base::InputError(path,
                             "joint '" + j.name + "' mimics a joint that is itself a mimic (chains are not supported)");
    }
  }
  model.hand = hand;
  return model;
}

void CheckHandReferences(const UrdfModel& model, const HandDescription& hand, const std::string& path) {
  if (model.links[0].name != hand.palm) {
    throw base::InputError(path,
                           "<graspsim palm='" + hand.palm + "'> is not the root link '" + model.links[0].name + "'");
  }
  for (const auto& r : hand.roles) {
    const int ji = model.JointIndex(r.joint);
    if (ji < 0) throw base::InputError(path, "<graspsim> names a missing joint '" + r.joint + "'");
    if (!model.joints[ji].Moves() || model.joints[ji].mimic_joint >= 0) {
      throw base::InputError(path, "<graspsim> joint '" + r.joint + "' is fixed or a mimic");
    }
  }
  if (hand.pinch.present) {
    const std::string at = At(path, hand.pinch.row);
    bool thumb = false, finger = false;
    for (size_t j = 0; j < hand.pinch.joints.size(); ++j) {
      const std::string& name = hand.pinch.joints[j];
      const auto role = std::find_if(hand.roles.begin(), hand.roles.end(),
                                     [&](const HandJointRole& r) { return r.joint == name && r.close; });
      if (role == hand.roles.end()) throw base::InputError(at, "<pinch> joint '" + name + "' is not a <close> joint");
      const UrdfJoint& uj = model.joints[model.JointIndex(name)];
      for (const auto& q : hand.pinch.q) {
        if (uj.type != UrdfJoint::kContinuous && (q[j] < uj.lower - 1e-9 || q[j] > uj.upper + 1e-9))
          throw base::InputError(
              at, "<pinch> position " + std::to_string(q[j]) + " of '" + name + "' is outside its limits");
      }
      const int digit = DigitOfLink(hand, model.links[uj.child_link].name);
      if (digit == 0) thumb = true;
      if (digit > 0) finger = true;
    }
    if (!thumb) throw base::InputError(at, "<pinch> drives no joint of the thumb '" + hand.thumb + "'");
    if (!finger) throw base::InputError(at, "<pinch> drives no joint of a finger named in <graspsim fingers>");
  }
}

const char* ToString(UrdfJoint::Type type) {
  switch (type) {
    case UrdfJoint::kRevolute:
      return "revolute";
    case UrdfJoint::kContinuous:
      return "continuous";
    case UrdfJoint::kPrismatic:
      return "prismatic";
    case UrdfJoint::kFixed:
      return "fixed";
  }
  return "?";
}

int DigitOfLink(const HandDescription& hand, const std::string& link) {
  if (!hand.digit_links.empty()) {
    for (size_t d = 0; d < hand.digit_links.size(); ++d)
      if (std::find(hand.digit_links[d].begin(), hand.digit_links[d].end(), link) != hand.digit_links[d].end())
        return static_cast<int>(d);
    return -1;
  }
  int digit = -1;  // by link-name prefix; a later name wins (as HandModel always did)
  if (link.rfind(hand.thumb + "_", 0) == 0) digit = 0;
  for (size_t f = 0; f < hand.fingers.size(); ++f)
    if (link.rfind(hand.fingers[f] + "_", 0) == 0) digit = static_cast<int>(f) + 1;
  return digit;
}

std::vector<Eigen::Isometry3d> UrdfLinkPoses(const UrdfModel& model, const std::vector<double>& q) {
  std::vector<Eigen::Isometry3d> X_RL(model.links.size(), Eigen::Isometry3d::Identity());
  for (size_t k = 0; k < model.joints.size(); ++k) {
    const UrdfJoint& j = model.joints[k];
    double qk = j.mimic_joint >= 0 ? j.mimic_multiplier * q.at(j.mimic_joint) + j.mimic_offset : q.at(k);
    Eigen::Isometry3d X_JC = Eigen::Isometry3d::Identity();
    if (j.type == UrdfJoint::kRevolute || j.type == UrdfJoint::kContinuous) {
      X_JC.linear() = Eigen::AngleAxisd(qk, j.axis_C).toRotationMatrix();
    } else if (j.type == UrdfJoint::kPrismatic) {
      X_JC.translation() = qk * j.axis_C;
    }
    X_RL[j.child_link] = X_RL[j.parent_link] * j.X_PC * X_JC;
  }
  return X_RL;
}

}  // namespace graspsim::sim
