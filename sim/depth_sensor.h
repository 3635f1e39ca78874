#pragma once
/// Virtual depth sensor (Kinect V2-like by default): renders the renderer's
/// scene from a sensor pose, back-projects every pixel with a surface in range
/// into the sensor's optical frame S (docs/design.md §2: +z view, +x right, +y
/// down) and adds seeded Gaussian axial noise.
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "base/cloud.h"
#include "sim/render.h"

namespace graspsim::sim {

/// Intrinsics, range and noise of a depth sensor. Defaults: Kinect V2 depth
/// camera (512x424, about 70.6° x 60° field of view).
struct DepthSensorParams {
  int width = 512;           ///< pixels
  int height = 424;          ///< pixels
  double fx = 365.5;         ///< focal length, pixels
  double fy = 365.5;         ///< focal length, pixels
  double cx = -1.0;          ///< principal point, pixels; negative: centre, (width-1)/2
  double cy = -1.0;          ///< principal point, pixels; negative: centre, (height-1)/2
  double min_range_m = 0.5;  ///< closer surfaces give no point (they still occlude)
  double max_range_m = 4.5;  ///< farther surfaces give no point
  double noise_mm = 1.5;     ///< sigma of the Gaussian noise on z (truncated at 4 sigma), mm; 0: exact

  /// Throws InputError naming the offending field.
  void Validate() const;
  /// The pinhole camera of this sensor at X_WS (near/far chosen so that depth
  /// reads back to about 0.01 mm at 4.5 m, far better nearer).
  Camera CameraAt(const Eigen::Isometry3d& X_WS) const;
};

/// A captured view: the cloud in frame S and, per point, the label of the
/// renderer item it came from (-1 for unlabelled items).
struct DepthView {
  PointCloud cloud;         ///< points p_S (m); viewpoints all zero, sensor_origin zero
  std::vector<int> labels;  ///< one per point
  std::vector<int> pixels;  ///< one per point: v * width + u
};

/// Renders the scene from X_WS and returns the view in the sensor frame S.
/// Pixels are visited row by row; each valid pixel's z gets N(0, noise)
/// truncated at ±4 sigma (values beyond are redrawn), from a std::mt19937_64
/// seeded with `seed` (the point moves along its pixel ray);
/// points whose noisy z is outside [min_range, max_range] are dropped. Equal
/// seeds give identical clouds.
DepthView CaptureDepthViewLabelled(Renderer& renderer, const Eigen::Isometry3d& X_WS, const DepthSensorParams& params,
                                   uint64_t seed);

/// As CaptureDepthViewLabelled, the cloud only.
PointCloud CaptureDepthView(Renderer& renderer, const Eigen::Isometry3d& X_WS, const DepthSensorParams& params,
                            uint64_t seed);

}  // namespace graspsim::sim
