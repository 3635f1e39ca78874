#include "pipeline/report_html.h"

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "base/io.h"
#include "base/pose.h"
#include "base/stats.h"
#include "base/version.h"
#include "sim/mesh.h"
#include "sim/scene_render.h"
#include "sim/trial.h"
#include "sim/urdf_model.h"

// the assets, generated from web/ and .deps/three by cmake/EmbedWeb.cmake
namespace graspsim::web {
extern const char page_html[];
extern const char report_css[];
extern const char report_js[];
extern const char three_js[];
extern const char orbit_controls_js[];
extern const char index_sort_js[];
extern const char index_sort_js_sha256[];
}  // namespace graspsim::web

namespace graspsim::pipeline {

namespace {

// coordinates in units of 0.1 mm (the page multiplies by data.unit_m)
constexpr double kUnitM = 1e-4;
long Q(double v_m) { return std::lround(v_m / kUnitM); }

double Round(double v, double step) { return std::round(v / step) * step; }

nlohmann::json Rgb(const Eigen::Vector3f& c) { return {Round(c.x(), 1e-3), Round(c.y(), 1e-3), Round(c.z(), 1e-3)}; }

nlohmann::json MeshJson(const sim::TriangleMesh& m) {
  nlohmann::json v = nlohmann::json::array(), f = nlohmann::json::array();
  for (const auto& p : m.vertices)
    for (int k = 0; k < 3; ++k) v.push_back(Q(p[k]));
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) f.push_back(t[k]);
  return {{"v", v}, {"f", f}};
}

nlohmann::json CloudJson(const base::PointCloud& c) {
  const size_t n = c.points.size();
  const size_t step = n <= kReportCloudCap ? 1 : (n + kReportCloudCap - 1) / kReportCloudCap;
  nlohmann::json p = nlohmann::json::array();
  size_t kept = 0;
  for (size_t i = 0; i < n; i += step) {
    const Eigen::Vector3f& q = c.points[i];
    if (!q.allFinite()) continue;
    for (int k = 0; k < 3; ++k) p.push_back(Q(q[k]));
    ++kept;
  }
  return {{"total", n}, {"step", step}, {"shown", kept}, {"p", p}};
}

nlohmann::json OriginJson(const Eigen::Isometry3d& X) {
  const Eigen::Vector3d rpy = base::RpyFromRotation(X.linear());
  return {{"xyz", base::VectorToJson(X.translation())}, {"rpy", base::VectorToJson(rpy)}};
}

const char* GeometryType(sim::UrdfGeometry::Type t) {
  switch (t) {
    case sim::UrdfGeometry::kBox:
      return "box";
    case sim::UrdfGeometry::kCylinder:
      return "cylinder";
    case sim::UrdfGeometry::kSphere:
      return "sphere";
    case sim::UrdfGeometry::kMesh:
      return "mesh";
  }
  return "?";
}

nlohmann::json GeometryJson(const sim::UrdfGeometry& g) {
  nlohmann::json j = {{"type", GeometryType(g.type)}, {"origin", OriginJson(g.X_LC)}};
  switch (g.type) {
    case sim::UrdfGeometry::kBox:
      j["size"] = base::VectorToJson(g.dims);
      break;
    case sim::UrdfGeometry::kCylinder:
      j["radius"] = g.dims.x();
      j["length"] = g.dims.y();
      break;
    case sim::UrdfGeometry::kSphere:
      j["radius"] = g.dims.x();
      break;
    case sim::UrdfGeometry::kMesh: {
      j["scale"] = base::VectorToJson(g.dims);
      j["file"] = std::filesystem::path(g.mesh_path).filename().string();
      sim::MeshLoadOptions lo;
      lo.scale = g.dims;
      try {
        j["mesh"] = MeshJson(sim::LoadMesh(g.mesh_path, lo));  // the hand's meshes were read when it loaded
      } catch (const std::exception&) {
        j["mesh"] = nullptr;
      }
      break;
    }
  }
  if (g.rgb) j["rgb"] = Rgb(*g.rgb);
  if (!g.material.empty()) j["material"] = g.material;
  return j;
}

nlohmann::json HandJson(const sim::UrdfModel& u) {
  nlohmann::json links = nlohmann::json::array(), joints = nlohmann::json::array();
  for (const auto& l : u.links) {
    nlohmann::json visuals = nlohmann::json::array(), collisions = nlohmann::json::array();
    for (const auto& g : l.visuals) visuals.push_back(GeometryJson(g));
    for (const auto& g : l.collisions) collisions.push_back(GeometryJson(g));
    links.push_back({{"name", l.name}, {"visuals", visuals}, {"collisions", collisions}});
  }
  for (const auto& jt : u.joints) {
    nlohmann::json j = {{"name", jt.name},
                        {"type", sim::ToString(jt.type)},
                        {"parent", u.links[jt.parent_link].name},
                        {"child", u.links[jt.child_link].name},
                        {"origin", OriginJson(jt.X_PC)},
                        {"axis", base::VectorToJson(jt.axis_C)}};
    if (jt.has_limits) j["limit"] = {{"lower", jt.lower}, {"upper", jt.upper}};
    if (jt.mimic_joint >= 0)
      j["mimic"] = {
          {"joint", u.joints[jt.mimic_joint].name}, {"multiplier", jt.mimic_multiplier}, {"offset", jt.mimic_offset}};
    joints.push_back(j);
  }
  return {{"name", u.name},
          {"urdf", std::filesystem::path(u.source).filename().string()},
          {"root", u.links.empty() ? "" : u.links.front().name},
          {"links", links},
          {"joints", joints}};
}

// the position of joint `j` that puts its child at X_WC given its parent at X_WP (the inverse of the
// joint's motion: a rotation about, or a translation along, axis_C after the origin X_PC)
double JointValue(const sim::UrdfJoint& j, const Eigen::Isometry3d& X_WP, const Eigen::Isometry3d& X_WC) {
  const Eigen::Isometry3d X_motion = j.X_PC.inverse() * X_WP.inverse() * X_WC;
  const Eigen::Vector3d a = j.axis_C.normalized();
  if (j.type == sim::UrdfJoint::kPrismatic) return a.dot(X_motion.translation());
  if (j.type == sim::UrdfJoint::kFixed) return 0.0;
  const Eigen::Matrix3d R = X_motion.linear();
  const Eigen::Vector3d vee(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
  return std::atan2(0.5 * a.dot(vee), 0.5 * (R.trace() - 1.0));
}

// a trial snapshot as the page's STATE (the schema of trials.json's `states`): joint positions
// recovered from the link poses of the hand's visual shapes
nlohmann::json StateJson(const sim::TrialSnapshot& s, const sim::UrdfModel& u) {
  if (!s.valid) return nullptr;
  const size_t n = u.links.size();
  std::vector<Eigen::Isometry3d> X_WL(n, Eigen::Isometry3d::Identity());
  std::vector<bool> from_shape(n, false);
  for (const auto& shape : s.hand_visuals) {
    if (shape.link < 0 || static_cast<size_t>(shape.link) >= n || from_shape[shape.link]) continue;
    const sim::UrdfLink& link = u.links[shape.link];
    if (link.visuals.empty()) continue;  // collision shapes carry their body's link, not their own
    X_WL[shape.link] = shape.X_W * link.visuals.front().X_LC.inverse();
    from_shape[shape.link] = true;
  }
  if (n > 0 && !from_shape[0]) X_WL[0] = s.X_WH;
  nlohmann::json joints = nlohmann::json::object();
  for (size_t li = 1; li < n; ++li) {
    const int ji = u.links[li].parent_joint;
    if (ji < 0) continue;
    const sim::UrdfJoint& j = u.joints[ji];
    if (!from_shape[li]) {
      X_WL[li] = X_WL[j.parent_link] * j.X_PC;  // a frame-only link or one without visuals: at q = 0
      if (j.Moves()) joints[j.name] = 0.0;
      continue;
    }
    if (j.Moves()) joints[j.name] = JointValue(j, X_WL[j.parent_link], X_WL[li]);
  }
  nlohmann::json contacts = nlohmann::json::array();
  for (const auto& c : s.contacts)
    contacts.push_back({{"body", c.body},
                        {"link", c.link >= 0 && static_cast<size_t>(c.link) < n ? nlohmann::json(u.links[c.link].name)
                                                                                : nlohmann::json(nullptr)},
                        {"p_W", base::VectorToJson(c.p_W)},
                        {"normal_force_n", c.normal_force_n}});
  return {{"t_s", s.time_s},
          {"X_WO", base::PoseToJson(s.X_WO)},
          {"X_WH", base::PoseToJson(s.X_WH)},
          {"joints", joints},
          {"contacts", contacts}};
}

// JSON text safe inside a <script> element: '<' only occurs in strings, where \u003c is the same
std::string ScriptSafe(const std::string& json_text) {
  std::string out;
  out.reserve(json_text.size() + 64);
  for (char c : json_text) {
    if (c == '<')
      out += "\\u003c";
    else
      out += c;
  }
  return out;
}

std::string HtmlEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

}  // namespace

nlohmann::json ReportPageData(const SnapshotInputs& in, const nlohmann::json& info) {
  const sim::WorldModel& world = *in.world;
  const sim::Scene& scene = world.scene();
  const sim::SceneDrawOptions colours{};
  nlohmann::json d;
  d["format"] = "graspsim report page 1";
  d["graspsim_version"] = base::kVersion;
  d["unit_m"] = kUnitM;
  d["cloud_cap"] = kReportCloudCap;
  d["info"] = info;
  d["scene_file"] = std::filesystem::path(scene.path).filename().string();
  d["part"] = scene.target().name;
  // the station as scene.png draws it: objects (target orange) and obstacles
  nlohmann::json meshes = nlohmann::json::array();
  for (size_t i = 0; i < world.objects().size(); ++i) {
    const sim::BodyModel& b = world.objects()[i];
    const bool target = static_cast<int>(i) == scene.target_index;
    nlohmann::json m = MeshJson(sim::DecimateForDisplay(b.mesh_O, kReportMeshTriangles));
    m["name"] = b.name;
    m["kind"] = target ? "target" : "object";
    m["rgb"] = Rgb(target ? colours.target_rgb : colours.object_rgb);
    m["X_W"] = base::PoseToJson(b.X_WO);
    meshes.push_back(m);
  }
  for (const auto& o : world.obstacles()) {
    nlohmann::json m = MeshJson(sim::DecimateForDisplay(o.mesh, kReportMeshTriangles));
    m["name"] = o.spec.name;
    m["kind"] = "obstacle";
    m["rgb"] = Rgb(colours.obstacle_rgb);
    m["X_W"] = base::PoseToJson(o.spec.X_W);
    meshes.push_back(m);
  }
  d["scene_meshes"] = meshes;
  d["target_index"] = scene.target_index;
  d["X_WO_true"] = base::PoseToJson(scene.target().X_WO);
  d["X_WS"] = base::PoseToJson(scene.work.X_WS);
  d["model_O"] = in.model_O ? CloudJson(*in.model_O) : nlohmann::json(nullptr);
  d["view_S"] = in.view_S && !in.view_S->empty() ? CloudJson(*in.view_S) : nlohmann::json(nullptr);
  d["X_WO_estimated"] = in.plan && in.plan->X_WO_estimated     ? base::PoseToJson(*in.plan->X_WO_estimated)
                        : in.align && in.align->X_WO_estimated ? base::PoseToJson(*in.align->X_WO_estimated)
                                                               : nlohmann::json(nullptr);
  // the grasp pairs in W, as grasps.png draws them
  nlohmann::json grasps = nlohmann::json::array();
  if (in.plan) {
    const Eigen::Isometry3d X_WF = in.plan->grasps.X_WF.value_or(Eigen::Isometry3d::Identity());
    for (size_t i = 0; i < in.plan->grasps.grasps.size(); ++i) {
      const base::Grasp g = base::TransformGrasp(in.plan->grasps.grasps[i], X_WF);
      grasps.push_back({{"index", i},
                        {"p", base::VectorToJson(g.p)},
                        {"normal_p", base::VectorToJson(g.normal_p)},
                        {"t", base::VectorToJson(g.t)},
                        {"normal_t", base::VectorToJson(g.normal_t)},
                        {"width_m", g.width_m},
                        {"angle_rad", g.angle_rad}});
    }
  }
  d["grasps_W"] = grasps;
  // the target's mesh is its scene_meshes entry (frame O, drawn at each trial's pose too)
  d["target_triangles"] = {{"mesh", world.target().mesh_O.triangles.size()},
                           {"shown", meshes[scene.target_index]["f"].size() / 3}};
  const sim::UrdfModel& urdf = world.hand().urdf();
  d["hand"] = HandJson(urdf);
  // each trial's end-of-close and after-disturbance states from its snapshots
  nlohmann::json states = nlohmann::json::array();
  if (in.simulate)
    for (const auto& r : in.simulate->trials)
      states.push_back({{"index", r.index},
                        {"closed", StateJson(r.after_close, urdf)},
                        {"disturbed", StateJson(r.after_disturb, urdf)},
                        {"struck", StateJson(r.struck, urdf)}});
  d["snapshot_states"] = states;
  // the first view: from where hand_closed.png looks at the shown trial (the best held, else the first)
  d["view_dir_W"] = nullptr;
  if (in.simulate && !in.simulate->trials.empty()) {
    const sim::TrialResult* shown = &in.simulate->trials.front();
    for (const auto& r : in.simulate->trials)
      if (r.index == in.simulate->best_held) shown = &r;
    const Eigen::Vector3d approach_W = shown->X_WH_grasp.linear() * world.hand().X_GH().inverse().linear().col(2);
    const Eigen::Vector3d side_W = scene.target().X_WO.linear() * (shown->grasp_O.t - shown->grasp_O.p).normalized();
    Eigen::Vector3d v = side_W.cross(approach_W) + 0.5 * approach_W - 0.3 * Eigen::Vector3d::UnitZ();
    if (v.norm() > 1e-9) {
      v.normalize();
      if (std::abs(v.z()) > 0.95) v = (v + 0.5 * Eigen::Vector3d::UnitX()).normalized();
      d["view_dir_W"] = base::VectorToJson(v);
    }
  }
  return d;
}

std::string ReportPageHtml(const nlohmann::json& data, const std::string& trials_json) {
  const std::string title = "graspsim report \u2014 " + data.value("scene_file", std::string()) + ", part " +
                            data.value("part", std::string());
  // one pass over the template: each @NAME@ replaced once, the inserted text never scanned again
  const std::string tpl = web::page_html;
  std::string out;
  out.reserve(tpl.size() + 4 * 1024 * 1024);
  size_t i = 0;
  while (i < tpl.size()) {
    const size_t at = tpl.find("@@", i);
    if (at == std::string::npos) {
      out.append(tpl, i, std::string::npos);
      break;
    }
    out.append(tpl, i, at - i);
    const size_t end = tpl.find("@@", at + 2);
    const std::string key = end == std::string::npos ? "" : tpl.substr(at + 2, end - at - 2);
    if (key == "TITLE")
      out += HtmlEscape(title);
    else if (key == "STYLE")
      out += web::report_css;
    else if (key == "THREE")
      out += web::three_js;
    else if (key == "ORBIT")
      out += web::orbit_controls_js;
    else if (key == "APP")
      out += web::report_js;
    else if (key == "DATA")
      out += ScriptSafe(data.dump());
    else if (key == "TRIALS")
      out += ScriptSafe(trials_json);
    else {
      out += "@@";
      i = at + 2;
      continue;
    }
    i = end + 2;
  }
  return out;
}

std::string WriteReportPage(const std::string& out_dir, const SnapshotInputs& in, const nlohmann::json& info) {
  const std::string trials_path = out_dir + "/trials.json";
  struct stat st {};
  std::string trials = "null";
  if (in.simulate && in.trials_json)
    trials = *in.trials_json;  // what the run wrote, from memory: the folder may have changed since
  else if (in.simulate && ::stat(trials_path.c_str(), &st) == 0)
    trials = base::ReadFileToString(trials_path);
  base::WriteFileAtomic(out_dir + "/report.html", ReportPageHtml(ReportPageData(in, info), trials));
  return "report.html";
}

std::string BatchIndexHtml(const std::string& out_dir, const std::vector<nlohmann::json>& items,
                           const std::vector<std::string>& item_dirs) {
  namespace fs = std::filesystem;
  const auto exists = [](const std::string& f) {
    struct stat st {};
    return ::stat(f.c_str(), &st) == 0;
  };
  // a path of the page's folder to `f`, with '/' separators (the page opens from file://)
  const auto href_of = [&out_dir](const std::string& f) {
    std::error_code ec;
    const fs::path rel = fs::relative(fs::path(f), fs::path(out_dir), ec);
    return ec || rel.empty() ? f : rel.generic_string();
  };
  struct Part {
    std::string name;
    int items = 0, trials = 0, held = 0;
    std::map<std::string, int> outcomes;
    std::string thumb, thumb_href, thumb_title;  // the best held item's hand picture
  };
  std::vector<Part> parts;
  std::string rows;
  int total_held = 0, total_trials = 0;
  for (size_t i = 0; i < items.size(); ++i) {
    const nlohmann::json& it = items[i];
    const std::string id = it.value("id", std::string());
    const std::string dir = i < item_dirs.size() ? item_dirs[i] : out_dir + "/items/" + id;
    int held = 0, trials = 0;
    const std::string part_name = it.value("part", std::string());
    auto pit = std::find_if(parts.begin(), parts.end(), [&](const Part& p) { return p.name == part_name; });
    if (pit == parts.end()) {
      Part fresh;
      fresh.name = part_name;
      pit = parts.insert(parts.end(), std::move(fresh));
    }
    Part& part = *pit;
    ++part.items;
    if (it.contains("trials") && it["trials"].is_array())
      for (const auto& t : it["trials"]) {
        ++trials;
        const std::string outcome = t.value("outcome", std::string());
        held += outcome == "held";
        ++part.outcomes[outcome];
      }
    part.trials += trials;
    part.held += held;
    total_held += held;
    total_trials += trials;
    const bool page = exists(dir + "/report.html");
    const std::string href = href_of(dir + (page ? "/report.html" : "/item.json"));
    if (held > 0 && part.thumb.empty() && exists(dir + "/hand_closed.png")) {
      part.thumb = href_of(dir + "/hand_closed.png");
      part.thumb_href = href;
      part.thumb_title = id + ": " + std::to_string(held) + " of " + std::to_string(trials) + " held";
    }
    char pose[160] = "";
    if (it.contains("xyz_m") && it.contains("rpy_deg"))
      std::snprintf(pose, sizeof pose, "#%d (%.3f, %.3f, %.3f m; %.1f, %.1f, %.1f&deg;)", it.value("pose", 0),
                    it["xyz_m"][0].get<double>(), it["xyz_m"][1].get<double>(), it["xyz_m"][2].get<double>(),
                    it["rpy_deg"][0].get<double>(), it["rpy_deg"][1].get<double>(), it["rpy_deg"][2].get<double>());
    const std::string verdict = it.value("verdict", std::string());
    char rate[32] = "";
    if (trials > 0) std::snprintf(rate, sizeof rate, "%.3f", static_cast<double>(held) / trials);
    rows += "<tr class=\"v-" + HtmlEscape(verdict) + "\"><td><a href=\"" + HtmlEscape(href) + "\">" + HtmlEscape(id) +
            "</a></td><td>" + HtmlEscape(part_name) + "</td><td data-v=\"" + std::to_string(it.value("pose", 0)) +
            "\">" + pose + "</td><td>" + std::to_string(it.value("seed", 0ull)) + "</td><td data-v=\"" + rate + "\">" +
            std::to_string(held) + " / " + std::to_string(trials) + "</td><td>" + HtmlEscape(verdict) + "</td><td>" +
            (page ? "report page" : "item.json") + "</td></tr>\n";
  }
  // per part: the held rate with its Wilson 95 % interval, the outcome counts, the best trial's picture
  std::string part_rows;
  for (const Part& p : parts) {
    const auto [lo, hi] = base::WilsonInterval(p.held, p.trials);
    char rate[96];
    std::snprintf(rate, sizeof rate, "%.2f [%.2f, %.2f]", p.trials ? static_cast<double>(p.held) / p.trials : 0.0, lo,
                  hi);
    std::string outcomes;
    for (const auto& [name, n] : p.outcomes)
      outcomes += (outcomes.empty() ? "" : ", ") + HtmlEscape(name) + " " + std::to_string(n);
    const std::string thumb = p.thumb.empty()
                                  ? std::string("&ndash;")
                                  : "<a href=\"" + HtmlEscape(p.thumb_href) + "\"><img src=\"" + HtmlEscape(p.thumb) +
                                        "\" width=\"160\" alt=\"" + HtmlEscape(p.thumb_title) + "\" title=\"" +
                                        HtmlEscape(p.thumb_title) + "\"></a>";
    part_rows += "<tr><td>" + HtmlEscape(p.name) + "</td><td>" + std::to_string(p.items) + "</td><td data-v=\"" +
                 std::to_string(p.trials ? static_cast<double>(p.held) / p.trials : 0.0) + "\">" +
                 std::to_string(p.held) + " / " + std::to_string(p.trials) + "</td><td data-v=\"" + std::to_string(lo) +
                 "\">" + rate + "</td><td>" + outcomes + "</td><td>" + thumb + "</td></tr>\n";
  }
  // a click on a column's head sorts the table by it (web/index_sort.js). The page's policy runs that
  // script alone (by its hash): no other script, no inline handler, no network; images are the
  // items' own pictures beside the page
  const std::string policy = std::string("default-src 'none'; script-src ") + web::index_sort_js_sha256 +
                             "; style-src 'unsafe-inline'; img-src 'self' file: data:; base-uri 'none'; "
                             "form-action 'none'";
  return "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n"
         "<meta http-equiv=\"Content-Security-Policy\" content=\"" +
         policy +
         "\">\n<title>graspsim batch</title>\n"
         "<style>body{font:14px system-ui,sans-serif;margin:1.5em;color:#223}table{border-collapse:collapse;"
         "margin-bottom:1.5em}td,th{padding:3px 10px;border-bottom:1px solid "
         "#ddd;text-align:left;vertical-align:middle}"
         "th{background:#eef;cursor:pointer}th:hover{background:#dde}"
         ".v-held td:nth-child(6){color:#17803d}.v-error td:nth-child(6){color:#b00}</style></head><body>\n"
         "<h1>graspsim batch</h1>\n<p>" +
         std::to_string(items.size()) + " items, " + std::to_string(total_held) + " of " +
         std::to_string(total_trials) +
         " trials held (results.csv, summary.json). Click a column's head to sort by it.</p>\n"
         "<h2>Parts</h2>\n<table id=\"parts\" class=\"sortable\">\n"
         "<thead><tr><th>part</th><th>items</th><th>held</th><th>held rate [95% interval]</th><th>outcomes</th>"
         "<th>best trial</th></tr></thead>\n<tbody>\n" +
         part_rows +
         "</tbody></table>\n<h2>Items</h2>\n<table id=\"items\" class=\"sortable\">\n"
         "<thead><tr><th>item</th><th>part</th><th>pose X_WO</th><th>seed</th><th>held</th><th>verdict</th>"
         "<th>link</th></tr></thead>\n<tbody>\n" +
         rows + "</tbody></table>\n<script>" + web::index_sort_js + "</script>\n</body></html>\n";
}

}  // namespace graspsim::pipeline
