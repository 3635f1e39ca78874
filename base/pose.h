#pragma once
/// Poses in monogram notation (docs/design.md §2): X_AB is the pose of frame B in
/// frame A, so p_A = X_AB * p_B and X_AC = X_AB * X_BC. Units: metres, radians.
#include <Eigen/Geometry>
#include <nlohmann/json_fwd.hpp>
#include <string>

namespace graspsim::base {

/// Rotation R = Rz(yaw) * Ry(pitch) * Rx(roll), as URDF and paper eq. 1.
Eigen::Matrix3d RotationFromRpy(double roll_rad, double pitch_rad, double yaw_rad);

/// Pose from a translation and roll/pitch/yaw (radians), paper eq. 1:
/// translate, then rotate about Z, Y, X.
Eigen::Isometry3d PoseFromXyzRpy(const Eigen::Vector3d& xyz_m, const Eigen::Vector3d& rpy_rad);

/// Roll, pitch, yaw (radians) of a rotation, inverse of RotationFromRpy.
Eigen::Vector3d RpyFromRotation(const Eigen::Matrix3d& R);

/// True when the linear part is orthonormal with det +1 and all entries are
/// finite, within tol.
bool IsRigid(const Eigen::Isometry3d& X, double tol = 1e-6);

/// 4x4 row-major nested JSON array [[r00,r01,r02,x],...,[0,0,0,1]].
nlohmann::json PoseToJson(const Eigen::Isometry3d& X);
/// A vector as JSON [x, y, z].
nlohmann::json VectorToJson(const Eigen::Vector3d& v);
/// A 3x3 matrix as JSON rows [[m00, m01, m02], [m10, ...], [m20, ...]].
nlohmann::json MatrixToJson(const Eigen::Matrix3d& m);

/// Inverse of PoseToJson. Throws InputError naming `source` when the value is
/// not a 4x4 numeric array or not a rigid transform (tolerance 1e-6).
Eigen::Isometry3d PoseFromJson(const nlohmann::json& j, const std::string& source);

/// Parse "x,y,z,roll,pitch,yaw" (metres, degrees) as typed on the command line.
/// Throws InputError naming `source` on a malformed string.
Eigen::Isometry3d PoseFromCliString(const std::string& text, const std::string& source);

/// Rotation angle (radians, in [0, pi]) of X_AB^-1 * X_AC.
double RotationAngleBetween(const Eigen::Isometry3d& X_AB, const Eigen::Isometry3d& X_AC);

}  // namespace graspsim::base
