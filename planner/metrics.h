#pragma once
/// Pose-error and size metrics, one definition each, used by `run`, `align`
/// and `bench align`. Points are the finite points of a cloud in its frame M;
/// poses X_AM_* place M in a common frame A (p_A = X_AM * p_M). Distances are
/// in the cloud's units (metres), computed in double precision.
#include <Eigen/Geometry>
#include <vector>

#include "base/cloud.h"

namespace graspsim {

/// ADD (Hinterstoisser et al. 2012): mean over the model's points of
/// |X_AM_est * p - X_AM_true * p|. 0 for a cloud without finite points.
double Add(const base::PointCloud& model_M, const Eigen::Isometry3d& X_AM_est, const Eigen::Isometry3d& X_AM_true);

/// ADD-S: mean over the model's points p of the distance from X_AM_est * p to
/// the nearest point of the whole model placed by X_AM_true (exact nearest
/// neighbour, kd-tree). Zero for a pose that a symmetry of the sampled object
/// cannot tell apart from the true one. 0 for a cloud without finite points.
double AddS(const base::PointCloud& model_M, const Eigen::Isometry3d& X_AM_est, const Eigen::Isometry3d& X_AM_true);

/// Diameter: the largest distance between two finite points (exact; pruned
/// all-pairs search). 0 for fewer than two finite points.
double Diameter(const base::PointCloud& cloud);

/// Median: the middle value, the mean of the two middle values for an even
/// count; 0 for an empty list.
double Median(std::vector<double> values);

}  // namespace graspsim
