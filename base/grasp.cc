#include "base/grasp.h"
#include "base/format.h"

#include <cmath>
#include <cstdint>
#include <iomanip>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "base/error.h"
#include "base/io.h"
#include "base/pose.h"

namespace graspsim::base {

namespace {

std::string VecText(const Eigen::Vector3d& v) {
  return "(" + FormatG(v.x(), 9) + ", " + FormatG(v.y(), 9) + ", " + FormatG(v.z(), 9) + ")";
}

bool Present(const nlohmann::json& g, const char* key) { return g.contains(key) && !g.at(key).is_null(); }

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
  if (std::abs(v.norm() - 1.0) > kGraspUnitTol)
    throw InputError(where, std::string("'") + key + "' " + VecText(v) + " is not a unit vector (length " +
                                FormatG(v.norm(), 9) + ")");
  return v;
}

int ReadIndex(const nlohmann::json& g, const char* key, const std::string& where) {
  if (!Present(g, key)) return -1;
  const auto& v = g.at(key);
  if (v.is_number_unsigned()) {
    if (v.get<std::uint64_t>() <= static_cast<std::uint64_t>(std::numeric_limits<int>::max()))
      return static_cast<int>(v.get<std::uint64_t>());
  } else if (v.is_number_integer()) {
    const std::int64_t i = v.get<std::int64_t>();
    if (i >= -1 && i <= std::numeric_limits<int>::max()) return static_cast<int>(i);
  }
  throw InputError(where, std::string("'") + key + "' must be a point index (an integer from -1 to " +
                              std::to_string(std::numeric_limits<int>::max()) + "), not " + v.dump());
}

double LengthTol(double length) { return kGraspLengthTolM + kGraspLengthTolRel * length; }

double AngleBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

}  // namespace

std::string GraspInconsistency(const Grasp& g) {
  const struct {
    const char* name;
    const Eigen::Vector3d& v;
  } points[] = {{"p", g.p}, {"t", g.t}, {"X_CG origin", g.X_CG.translation()}};
  for (const auto& [name, v] : points) {
    if (!v.allFinite()) return std::string(name) + " is not finite";
    if (v.cwiseAbs().maxCoeff() > kGraspMaxCoordinateM)
      return std::string(name) + " " + VecText(v) + " is beyond the " + FormatG(kGraspMaxCoordinateM, 9) +
             " m from the frame's origin a grasps file may place a point";
  }
  const struct {
    const char* name;
    const Eigen::Vector3d& v;
  } units[] = {{"normal_p", g.normal_p}, {"normal_t", g.normal_t}, {"approach", g.approach}};
  for (const auto& [name, v] : units) {
    if (!v.allFinite()) return std::string(name) + " is not finite";
    if (std::abs(v.norm() - 1.0) > kGraspUnitTol)
      return std::string(name) + " " + VecText(v) + " is not a unit vector (length " + FormatG(v.norm(), 9) + ")";
  }
  const double len = (g.t - g.p).norm();
  if (!std::isfinite(g.width_m)) return "width_m is not finite";
  if (std::abs(g.width_m - len) > LengthTol(len))
    return "width_m " + FormatG(g.width_m, 9) + " does not match |t - p| = " + FormatG(len, 9) + " m";
  if (!std::isfinite(g.angle_rad) || g.angle_rad < 0.0 || g.angle_rad > M_PI + 1e-9)
    return "angle_rad " + FormatG(g.angle_rad, 9) + " is not an angle in [0, pi]";
  if (!IsRigid(g.X_CG, 1e-6)) return "X_CG is not a rigid transform";
  const Eigen::Vector3d mid = 0.5 * (g.p + g.t);
  const double off = (g.X_CG.translation() - mid).norm();
  if (off > LengthTol(std::max(g.p.norm(), g.t.norm())))
    return "X_CG origin " + VecText(g.X_CG.translation()) + " is " + FormatG(off, 9) + " m from the midpoint " +
           VecText(mid) + " of p and t";
  Eigen::Vector3d x = g.X_CG.linear().col(0);
  if (len > LengthTol(len)) {
    const Eigen::Vector3d u = (g.t - g.p) / len;
    const double a = AngleBetween(x, u);
    if (a > kGraspAxisTolRad)
      return "X_CG x axis " + VecText(x) + " does not point from p to t " + VecText(u) + " (" + FormatG(a, 9) +
             " rad apart)";
    x = u;
  }
  const Eigen::Vector3d a_perp = g.approach - g.approach.dot(x) * x;
  if (a_perp.norm() < 1e-3) return "approach " + VecText(g.approach) + " is parallel to p->t";
  const Eigen::Vector3d z = g.X_CG.linear().col(2);
  const double az = AngleBetween(z, a_perp);
  if (az > kGraspAxisTolRad)
    return "X_CG z axis " + VecText(z) + " is not the approach " + VecText(g.approach) + " (" + FormatG(az, 9) +
           " rad apart)";
  return "";
}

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
  j["p"] = VectorToJson(g.p);
  j["normal_p"] = VectorToJson(g.normal_p);
  j["t"] = VectorToJson(g.t);
  j["normal_t"] = VectorToJson(g.normal_t);
  j["angle_rad"] = g.angle_rad;
  j["width_m"] = g.width_m;
  j["approach"] = VectorToJson(g.approach);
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
  std::string where = source;
  try {
    if (Present(j, "frame")) {
      if (!j.at("frame").is_string()) throw InputError(source, "'frame' must be a string");
      s.frame = j.at("frame").get<std::string>();
      if (s.frame.empty()) throw InputError(source, "'frame' must not be empty");
    }
    const std::string pose_key = "X_W" + s.frame;
    if (Present(j, pose_key.c_str())) s.X_WF = PoseFromJson(j.at(pose_key), source + ": " + pose_key);
    if (Present(j, "graspable")) {
      if (!j.at("graspable").is_boolean()) throw InputError(source, "'graspable' must be true or false");
      s.graspable = j.at("graspable").get<bool>();
    }
    if (Present(j, "resolution_m")) {
      s.resolution_m = ReadNumber(j, "resolution_m", source);
      if (s.resolution_m < 0.0) throw InputError(source, "'resolution_m' must not be negative");
    }
    if (Present(j, "seconds")) s.seconds = ReadNumber(j, "seconds", source);
    if (Present(j, "mode")) {
      if (!j.at("mode").is_string()) throw InputError(source, "'mode' must be a string");
      s.mode = j.at("mode").get<std::string>();
    }
    if (Present(j, "seed")) {
      if (!j.at("seed").is_number_unsigned())
        throw InputError(source, "'seed' must be a non-negative integer below 2^64, not " + j.at("seed").dump());
      s.seed = j.at("seed").get<unsigned long long>();
    }
    const auto& arr = j.at("grasps");
    for (size_t i = 0; i < arr.size(); ++i) {
      where = source + ": grasps[" + std::to_string(i) + "]";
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
      g.score = Present(gj, "score") ? ReadNumber(gj, "score", where) : 0.0;
      g.index_p = ReadIndex(gj, "index_p", where);
      g.index_t = ReadIndex(gj, "index_t", where);
      const std::string why = GraspInconsistency(g);
      if (!why.empty()) throw InputError(where, why);
      s.grasps.push_back(g);
    }
  } catch (const nlohmann::json::exception& e) {
    // a type the checks above missed: still one line naming the file and grasp
    throw InputError(where, "wrong type: " + JsonExceptionText(e));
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

}  // namespace graspsim::base
