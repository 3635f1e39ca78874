#pragma once
// A thumb-against-fingers pinch grasp for physics tests: thumb on p, fingers on t,
// antipodal normals, the palm coming in along -approach.
#include <Eigen/Core>
#include <cmath>

#include "base/grasp.h"

namespace graspsim::testing {

inline base::Grasp PinchGrasp(const Eigen::Vector3d& p, const Eigen::Vector3d& t, const Eigen::Vector3d& approach) {
  base::Grasp g;
  g.p = p;
  g.t = t;
  g.normal_p = (p - t).normalized();
  g.normal_t = (t - p).normalized();
  g.angle_rad = M_PI;
  g.width_m = (t - p).norm();
  g.approach = approach;
  g.X_CG = base::GraspFrame(p, t, approach);
  return g;
}

}  // namespace graspsim::testing
