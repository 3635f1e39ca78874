#include "base/grasp.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "base/error.h"
#include "base/pose.h"

namespace graspsim {

namespace {

nlohmann::json Vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

Eigen::Vector3d ReadVec(const nlohmann::json& g, const char* key, const std::string& where) {
  if (!g.contains(key)) throw InputError(where, std::string("missing key '") + key + "'");
  const auto& a = g.at(key);
  if (!a.is_array() || a.size() != 3 || !a[0].is_number() || !a[1].is_number() || !a[2].is_number())
    throw InputError(where, std::string("'") + key + "' must be an array of 3 numbers");
  Eigen::Vector3d v(a[0].get<double>(), a[1].get<double>(), a[2].get<double>());
  if (!v.allFinite()) throw InputError(where, std::string("'") + key + "' is not finite");
  return v;
}

double ReadNumber(const nlohmann::json& g, const char* key, const std::string& where) {
  if (!g.contains(key) || !g.at(key).is_number())
    throw InputError(where, std::string("missing or non-numeric key '") + key + "'");
  const double d = g.at(key).get<double>();
  if (!std::isfinite(d)) throw InputError(where, std::string("'") + key + "' is not finite");
  return d;
}

Eigen::Vector3d ReadUnit(const nlohmann::json& g, const char* key, const std::string& where) {
  const Eigen::Vector3d v = ReadVec(g, key, where);
  if (std::abs(v.norm() - 1.0) > 1e-3) throw InputError(where, std::string("'") + key + "' is not a unit vector");
  return v;
}

}  // namespace

Grasp TransformGrasp(const Grasp& g_A, const Eigen::Isometry3d& X_BA) {
  Grasp g = g_A;
  g.p = X_BA * g_A.p;
  g.t = X_BA * g_A.t;
  g.normal_p = X_BA.linear() * g_A.normal_p;
  g.normal_t = X_BA.linear() * g_A.normal_t;
  g.approach = X_BA.linear() * g_A.approach;
  g.X_CG = X_BA * g_A.X_CG;
  return g;
}

nlohmann::json GraspToJson(const Grasp& g) {
  nlohmann::json j;
  j["p"] = Vec(g.p);
  j["normal_p"] = Vec(g.normal_p);
  j["t"] = Vec(g.t);
  j["normal_t"] = Vec(g.normal_t);
  j["angle_rad"] = g.angle_rad;
  j["width_m"] = g.width_m;
  j["approach"] = Vec(g.approach);
  j["X_CG"] = PoseToJson(g.X_CG);
  j["score"] = g.score;
  j["index_p"] = g.index_p;
  j["index_t"] = g.index_t;
  return j;
}

nlohmann::json GraspSetToJson(const GraspSet& s) {
  nlohmann::json j;
  j["frame"] = s.frame;
  if (s.X_WF) j["X_W" + s.frame] = PoseToJson(*s.X_WF);
  j["mode"] = s.mode;
  j["graspable"] = s.graspable;
  j["resolution_m"] = s.resolution_m;
  j["seconds"] = s.seconds;
  j["seed"] = s.seed;
  j["grasps"] = nlohmann::json::array();
  for (const auto& g : s.grasps) j["grasps"].push_back(GraspToJson(g));
  return j;
}

GraspSet GraspSetFromJson(const nlohmann::json& j, const std::string& source) {
  if (!j.is_object()) throw InputError(source, "not a grasps file (expected a JSON object)");
  if (!j.contains("grasps") || !j.at("grasps").is_array())
    throw InputError(source, "not a grasps file (no 'grasps' array)");
  GraspSet s;
  if (j.contains("frame")) {
    if (!j.at("frame").is_string()) throw InputError(source, "'frame' must be a string");
    s.frame = j.at("frame").get<std::string>();
  }
  const std::string pose_key = "X_W" + s.frame;
  if (j.contains(pose_key)) s.X_WF = PoseFromJson(j.at(pose_key), source + ": " + pose_key);
  if (j.contains("graspable") && j.at("graspable").is_boolean()) s.graspable = j.at("graspable").get<bool>();
  if (j.contains("resolution_m") && j.at("resolution_m").is_number())
    s.resolution_m = j.at("resolution_m").get<double>();
  if (j.contains("mode") && j.at("mode").is_string()) s.mode = j.at("mode").get<std::string>();
  const auto& arr = j.at("grasps");
  for (size_t i = 0; i < arr.size(); ++i) {
    const std::string where = source + ": grasps[" + std::to_string(i) + "]";
    const auto& gj = arr[i];
    if (!gj.is_object()) throw InputError(where, "not an object");
    Grasp g;
    g.p = ReadVec(gj, "p", where);
    g.t = ReadVec(gj, "t", where);
    g.normal_p = ReadUnit(gj, "normal_p", where);
    g.normal_t = ReadUnit(gj, "normal_t", where);
    g.angle_rad = ReadNumber(gj, "angle_rad", where);
    g.width_m = ReadNumber(gj, "width_m", where);
    g.approach = ReadUnit(gj, "approach", where);
    if (!gj.contains("X_CG")) throw InputError(where, "missing key 'X_CG'");
    g.X_CG = PoseFromJson(gj.at("X_CG"), where + ".X_CG");
    g.score = gj.contains("score") ? ReadNumber(gj, "score", where) : 0.0;
    if (gj.contains("index_p") && gj.at("index_p").is_number_integer()) g.index_p = gj.at("index_p").get<int>();
    if (gj.contains("index_t") && gj.at("index_t").is_number_integer()) g.index_t = gj.at("index_t").get<int>();
    s.grasps.push_back(g);
  }
  return s;
}

Eigen::Isometry3d GraspFrame(const Eigen::Vector3d& p, const Eigen::Vector3d& t, const Eigen::Vector3d& approach) {
  const Eigen::Vector3d x = (t - p).normalized();
  Eigen::Vector3d z = approach - approach.dot(x) * x;
  z.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear().col(0) = x;
  X.linear().col(1) = y;
  X.linear().col(2) = z;
  X.translation() = 0.5 * (p + t);
  return X;
}

}  // namespace graspsim
