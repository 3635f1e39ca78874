#include "sim/depth_sensor.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "base/error.h"

namespace graspsim::sim {

namespace {
constexpr double kNoiseTruncation = 4.0;  // in sigmas
}  // namespace

void DepthSensorParams::Validate() const {
  if (width < 1 || height < 1 || width > 8192 || height > 8192)
    throw InputError("depth sensor", "image size " + std::to_string(width) + "x" + std::to_string(height) +
                                         " is not within 1..8192 pixels per side");
  if (!(fx > 0 && fy > 0 && std::isfinite(fx) && std::isfinite(fy)))
    throw InputError("depth sensor", "focal lengths must be positive");
  if (!(std::isfinite(cx) && std::isfinite(cy))) throw InputError("depth sensor", "principal point must be finite");
  if (!(min_range_m > 0 && max_range_m > min_range_m && std::isfinite(max_range_m)))
    throw InputError("depth sensor", "range needs 0 < min_range < max_range");
  if (!(noise_mm >= 0 && std::isfinite(noise_mm))) throw InputError("depth sensor", "noise must be >= 0 mm");
}

Camera DepthSensorParams::CameraAt(const Eigen::Isometry3d& X_WS) const {
  Camera c;
  c.X_WC = X_WS;
  c.width = width;
  c.height = height;
  c.fx = fx;
  c.fy = fy;
  c.cx = cx < 0 ? 0.5 * (width - 1) : cx;
  c.cy = cy < 0 ? 0.5 * (height - 1) : cy;
  // 24-bit depth resolution is about z^2 / near * 2^-24: keep near large
  // enough, but below the minimum range so that close surfaces still occlude
  c.near_m = std::min(0.1, 0.5 * min_range_m);
  c.far_m = 1.25 * max_range_m + 0.1;
  return c;
}

DepthView CaptureDepthViewLabelled(Renderer& renderer, const Eigen::Isometry3d& X_WS, const DepthSensorParams& params,
                                   uint64_t seed) {
  params.Validate();
  const Camera camera = params.CameraAt(X_WS);
  const DepthFrame frame = renderer.RenderDepthAndLabels(camera);

  // back-project valid pixels in row-major order; the noise moves a point
  // along its pixel ray (z scaled, x/z and y/z kept)
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  const double sigma_m = 1e-3 * params.noise_mm;
  DepthView view;
  for (int v = 0; v < frame.height; ++v) {
    for (int u = 0; u < frame.width; ++u) {
      const size_t i = static_cast<size_t>(v) * frame.width + u;
      const float z_true = frame.depth_m[i];
      if (!std::isfinite(z_true)) continue;
      double z = z_true;
      if (sigma_m > 0) {
        // Gaussian truncated at 4 sigma (redrawn): filtered sensor depth has no gross outliers
        double e = noise(rng);
        while (std::abs(e) > kNoiseTruncation) e = noise(rng);
        z += sigma_m * e;
      }
      if (z < params.min_range_m || z > params.max_range_m) continue;
      view.cloud.points.emplace_back(static_cast<float>(z * (u - camera.cx) / camera.fx),
                                     static_cast<float>(z * (v - camera.cy) / camera.fy), static_cast<float>(z));
      view.labels.push_back(frame.labels[i]);
      view.pixels.push_back(static_cast<int>(i));
    }
  }
  view.cloud.viewpoints.assign(view.cloud.points.size(), Eigen::Vector3f::Zero());
  view.cloud.sensor_origin = Eigen::Vector3f::Zero();
  return view;
}

PointCloud CaptureDepthView(Renderer& renderer, const Eigen::Isometry3d& X_WS, const DepthSensorParams& params,
                            uint64_t seed) {
  return CaptureDepthViewLabelled(renderer, X_WS, params, seed).cloud;
}

}  // namespace graspsim::sim
