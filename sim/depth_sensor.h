#pragma once
/// Virtual depth sensor (Kinect V2-like by default): renders the renderer's
/// scene from a sensor pose, back-projects every pixel with a surface in range
/// into the sensor's optical frame S (docs/design.md §2: +z view, +x right, +y
/// down) and adds seeded Gaussian axial noise.
#include <Eigen/Geometry>
#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "base/cloud.h"
#include "sim/render.h"

namespace graspsim::sim {

/// How a sensor's depth errs (docs/sensing.md, "Noise models").
///  - kGaussian: z + N(0, noise_mm), the same everywhere.
///  - kKinectV2: what a Kinect V2 time-of-flight camera does at 0.5-4.5 m:
///    axial noise growing with distance and with the surface's incidence angle
///    (KinectV2AxialSigmaMm, scaled by noise_mm / 1.5), returns missing on
///    grazing surfaces (none beyond 85 deg, fewer from 70 deg), and flying
///    pixels: half of the pixels on the near side of a depth jump return a
///    depth between the two surfaces.
enum class NoiseModel { kGaussian, kKinectV2 };

/// "gaussian" or "kinect_v2".
const char* ToString(NoiseModel model);
/// Throws InputError(source, ...) for an unknown name.
NoiseModel NoiseModelFromString(const std::string& name, const std::string& source);

/// Kinect V2 axial (depth) noise sigma, mm, at depth z (m) on a surface seen at
/// incidence angle theta (rad, 0 = facing the sensor): the fitted model of
/// Fankhauser et al., "Kinect v2 for Mobile Robot Navigation: Evaluation and
/// Modeling" (ICAR 2015): 1.5 - 0.5 z + 0.3 z^2 + 0.1 z^1.5 theta^2 / (pi/2 - theta)^2.
double KinectV2AxialSigmaMm(double z_m, double theta_rad);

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
  /// kKinectV2: noise_mm / 1.5 scales the model's axial sigma (0: exact depth,
  /// still with missing returns and flying pixels)
  NoiseModel noise_model = NoiseModel::kGaussian;

  /// Throws InputError naming the offending field.
  void Validate() const;
  /// The pinhole camera of this sensor at X_WS (near/far chosen so that depth
  /// reads back to about 0.01 mm at 4.5 m, far better nearer).
  Camera CameraAt(const Eigen::Isometry3d& X_WS) const;
  /// The outputs' "sensor" object: the camera's width, height, fx, fy, cx, cy (the principal point
  /// resolved) and min_range_m, max_range_m (scan's summary, view's, alignment.json's).
  nlohmann::json IntrinsicsJson() const;
};

/// A captured view: the cloud in frame S and, per point, the label of the
/// renderer item it came from (-1 for unlabelled items).
struct DepthView {
  base::PointCloud cloud;   ///< points p_S (m), the pixels with a return; viewpoints all zero, sensor_origin zero
  std::vector<int> labels;  ///< one per point
  std::vector<int> pixels;  ///< one per point: v * width + u
  int width = 0;            ///< the sensor's image, pixels
  int height = 0;
};

/// The view's whole frame as an organized cloud (base/cloud.h): width x height
/// points, point v * width + u the return of pixel (u, v) or NaN where the pixel
/// has none; sensor_origin zero, no viewpoints. The points with a return are
/// view.cloud's, in the same (row-major) order.
base::PointCloud OrganizedCloud(const DepthView& view);

/// Renders the scene from X_WS and returns the view in the sensor frame S.
/// Pixels are visited row by row; with kGaussian each valid pixel's z gets N(0, noise)
/// truncated at ±4 sigma (values beyond are redrawn), from a std::mt19937_64
/// seeded with `seed` (the point moves along its pixel ray);
/// points whose noisy z is outside [min_range, max_range] are dropped. Equal
/// seeds give identical clouds. kKinectV2 draws from the same stream, per pixel in
/// the same order: the flying-pixel and dropout choices, then the noise.
DepthView CaptureDepthViewLabelled(Renderer& renderer, const Eigen::Isometry3d& X_WS, const DepthSensorParams& params,
                                   uint64_t seed);

/// As CaptureDepthViewLabelled, the cloud only.
base::PointCloud CaptureDepthView(Renderer& renderer, const Eigen::Isometry3d& X_WS, const DepthSensorParams& params,
                                  uint64_t seed);

}  // namespace graspsim::sim
