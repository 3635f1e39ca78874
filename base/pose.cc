#include "base/pose.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "base/error.h"

namespace graspsim::base {

Eigen::Matrix3d RotationFromRpy(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Isometry3d PoseFromXyzRpy(const Eigen::Vector3d& xyz, const Eigen::Vector3d& rpy) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = RotationFromRpy(rpy.x(), rpy.y(), rpy.z());
  X.translation() = xyz;
  return X;
}

Eigen::Vector3d RpyFromRotation(const Eigen::Matrix3d& R) {
  // R = Rz(y) Ry(p) Rx(r): R20 = -sin p.
  const double sp = std::clamp(-R(2, 0), -1.0, 1.0);
  const double pitch = std::asin(sp);
  double roll, yaw;
  if (std::abs(sp) < 1.0 - 1e-12) {
    roll = std::atan2(R(2, 1), R(2, 2));
    yaw = std::atan2(R(1, 0), R(0, 0));
  } else {
    // gimbal lock: put everything into yaw
    roll = 0.0;
    yaw = std::atan2(-R(0, 1), R(1, 1));
  }
  return {roll, pitch, yaw};
}

bool IsRigid(const Eigen::Isometry3d& X, double tol) {
  if (!X.matrix().allFinite()) return false;
  const Eigen::Matrix3d R = X.linear();
  if (((R.transpose() * R) - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > tol) return false;
  return std::abs(R.determinant() - 1.0) <= tol;
}

nlohmann::json VectorToJson(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

nlohmann::json MatrixToJson(const Eigen::Matrix3d& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2)});
  return rows;
}

nlohmann::json PoseToJson(const Eigen::Isometry3d& X) {
  nlohmann::json rows = nlohmann::json::array();
  const Eigen::Matrix4d M = X.matrix();
  for (int r = 0; r < 4; ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (int c = 0; c < 4; ++c) row.push_back(M(r, c));
    rows.push_back(row);
  }
  return rows;
}

Eigen::Isometry3d PoseFromJson(const nlohmann::json& j, const std::string& source) {
  if (!j.is_array() || j.size() != 4) throw InputError(source, "a pose must be a 4x4 row-major array");
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r) {
    if (!j[r].is_array() || j[r].size() != 4)
      throw InputError(source, "a pose must be a 4x4 row-major array (row " + std::to_string(r) + ")");
    for (int c = 0; c < 4; ++c) {
      if (!j[r][c].is_number())
        throw InputError(source, "pose entry [" + std::to_string(r) + "][" + std::to_string(c) + "] is not a number");
      M(r, c) = j[r][c].get<double>();
    }
  }
  if (!M.allFinite()) throw InputError(source, "pose has non-finite entries");
  if ((M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9)
    throw InputError(source, "pose's last row is not [0,0,0,1]");
  Eigen::Isometry3d X;
  X.matrix() = M;
  if (!IsRigid(X, 1e-6)) throw InputError(source, "pose's rotation is not orthonormal with det +1");
  return X;
}

Eigen::Isometry3d PoseFromCliString(const std::string& text, const std::string& source) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      size_t used = 0;
      const double d = std::stod(item, &used);
      if (used != item.size() && item.find_first_not_of(" \t", used) != std::string::npos)
        throw std::invalid_argument(item);
      if (!std::isfinite(d)) throw std::invalid_argument(item);
      v.push_back(d);
    } catch (const std::exception&) {
      throw InputError(source, "'" + text + "' is not x,y,z,roll,pitch,yaw (bad number '" + item + "')");
    }
  }
  if (v.size() != 6)
    throw InputError(
        source, "'" + text + "' is not x,y,z,roll,pitch,yaw (need 6 numbers, got " + std::to_string(v.size()) + ")");
  const double deg = M_PI / 180.0;
  return PoseFromXyzRpy({v[0], v[1], v[2]}, {v[3] * deg, v[4] * deg, v[5] * deg});
}

double RotationAngleBetween(const Eigen::Isometry3d& X_AB, const Eigen::Isometry3d& X_AC) {
  const Eigen::Matrix3d R = X_AB.linear().transpose() * X_AC.linear();
  const double c = std::clamp((R.trace() - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c);
}

}  // namespace graspsim::base
