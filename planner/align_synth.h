#pragma once
/// Test and benchmark material for alignment: a simple depth camera that
/// renders a triangle mesh into a partial view, random object poses, and
/// (the pose-error metrics are planner/metrics.h). Used by tests/planner/align_test.cc and
/// `graspsim bench align` until the virtual sensor of the sensing stage is
/// wired in. The mesh is given as plain arrays so that the planner does not
/// depend on graspsim::sim.
#include <Eigen/Geometry>
#include <random>
#include <vector>

#include "planner/cloud.h"

namespace graspsim {

/// A Kinect-v2-like pinhole depth camera at the origin of S looking along +z
/// (x right, y down), with Gaussian noise along each viewing ray.
struct SyntheticCamera {
  double fx = 365.5, fy = 365.5;  ///< focal lengths, pixels
  double cx = 255.5, cy = 211.5;  ///< principal point, pixels
  int width = 512, height = 424;  ///< pixels
  double noise_sigma_m = 0.0015;  ///< standard deviation along the ray, m
  /// surfaces seen more obliquely than this (angle between ray and normal)
  /// return nothing, as on a real time-of-flight sensor
  double max_incidence_deg = 80.0;
  double min_range_m = 0.1;
};

/// The camera's view (frame S, sensor_origin 0, no normals) of a closed mesh
/// with outward (counter-clockwise) triangles given in its frame O and placed
/// at X_SO: one point per pixel whose ray hits the mesh first on a
/// front-facing triangle (a z-buffer, so concave parts hide each other).
base::PointCloud RenderSyntheticView(const std::vector<Eigen::Vector3d>& vertices_O,
                                     const std::vector<Eigen::Vector3i>& triangles, const Eigen::Isometry3d& X_SO,
                                     const SyntheticCamera& camera, std::mt19937_64& rng);

/// As RenderSyntheticView (the same points, the same draws from `rng`), but the
/// whole image: an organized cloud (base/cloud.h) of width x height points,
/// point v * width + u the return of pixel (u, v), NaN where there is none.
/// `true_normals_S`, when given, gets per pixel the outward normal (frame S) of
/// the triangle hit, NaN where there is no return.
base::PointCloud RenderSyntheticOrganizedView(const std::vector<Eigen::Vector3d>& vertices_O,
                                              const std::vector<Eigen::Vector3i>& triangles,
                                              const Eigen::Isometry3d& X_SO, const SyntheticCamera& camera,
                                              std::mt19937_64& rng,
                                              std::vector<Eigen::Vector3f>* true_normals_S = nullptr);

/// A rotation uniform on SO(3) and a position in front of the sensor:
/// z uniform in [min_range_m, max_range_m], x and y uniform in +-lateral_m.
Eigen::Isometry3d RandomObjectPose(std::mt19937_64& rng, double min_range_m = 0.8, double max_range_m = 1.2,
                                   double lateral_m = 0.1);

}  // namespace graspsim
