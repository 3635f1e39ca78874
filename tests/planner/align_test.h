#pragma once
// Shared by the alignment tests: test objects and their partial views.
#include <Eigen/Geometry>
#include <random>

#include "base/pose.h"
#include "planner/align_synth.h"
#include "sim/mesh.h"

namespace graspsim::testing {

inline sim::TriangleMesh MovedBox(const Eigen::Vector3d& size, const Eigen::Vector3d& at) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = at;
  return sim::TransformMesh(sim::MakeBox(size), X);
}

// an asymmetric part: a block with a post and a side tab, about 14 cm
inline sim::TriangleMesh AsymmetricPart() {
  sim::TriangleMesh m = sim::MakeBox({0.12, 0.07, 0.03});
  sim::AppendMesh(m, MovedBox({0.03, 0.03, 0.06}, {0.035, 0.01, 0.045}));
  sim::AppendMesh(m, MovedBox({0.03, 0.02, 0.02}, {-0.05, 0.045, 0.0}));
  return m;
}

struct Case {
  base::PointCloud model_M;  // dense surface samples with outward normals
  base::PointCloud view_S;
  Eigen::Isometry3d X_SM;
};

inline Case MakeCase(const sim::TriangleMesh& mesh, const Eigen::Isometry3d& X_SO, uint64_t seed,
                     double noise_m = 0.0015) {
  Case c;
  c.model_M = sim::SampleSurface(mesh, 20000, seed);
  std::mt19937_64 rng(seed);
  SyntheticCamera cam;
  cam.noise_sigma_m = noise_m;
  c.view_S = RenderSyntheticView(mesh.vertices, mesh.triangles, X_SO, cam, rng);
  c.X_SM = X_SO;
  return c;
}

inline Eigen::Isometry3d TestPose() {
  return base::PoseFromXyzRpy({0.03, -0.02, 0.9}, {30.0 * M_PI / 180, 25.0 * M_PI / 180, 40.0 * M_PI / 180});
}

// the rotation (deg) and translation (m) between two poses
inline double RotDeg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return base::RotationAngleBetween(a, b) * 180.0 / M_PI;
}
inline double TransM(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.translation() - b.translation()).norm();
}

}  // namespace graspsim::testing
