#include "sim/depth_sensor.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>

#include "base/enum_names.h"
#include "base/error.h"

namespace graspsim::sim {

namespace {
constexpr double kNoiseTruncation = 4.0;  // in sigmas
// Kinect V2 model (docs/sensing.md): missing returns from kDropStart (some) to kDropAll (all)
constexpr double kDropStart = 70.0 * M_PI / 180.0;
constexpr double kDropAll = 85.0 * M_PI / 180.0;
// a depth jump to a neighbour of more than this fraction of z is a discontinuity
constexpr double kJumpFraction = 0.04;
constexpr double kIncidenceJumpFraction = 0.25;
constexpr double kFlyingChance = 0.5;
constexpr double kModelReferenceMm = 1.5;  // the model's sigma at z = 0, theta = 0: noise_mm scales it

// incidence angle of pixel (u, v) (0 when unknown): the normal from one-sided differences to the
// nearer-in-depth neighbour along u and along v, among those within kIncidenceJumpFraction of z
// (wider than a flying pixel's jump: a steep surface's neighbours differ by z tan(theta) / f)
double IncidenceAngle(const DepthFrame& f, const Camera& c, int u, int v) {
  auto point = [&](int uu, int vv) {
    const double z = f.depth_m[static_cast<size_t>(vv) * f.width + uu];
    return Eigen::Vector3d(z * (uu - c.cx) / c.fx, z * (vv - c.cy) / c.fy, z);
  };
  const double z = f.depth_m[static_cast<size_t>(v) * f.width + u];
  // the depth step to a neighbour (infinite when off the image, no surface or beyond the jump)
  auto step = [&](int uu, int vv) {
    if (uu < 0 || vv < 0 || uu >= f.width || vv >= f.height) return std::numeric_limits<double>::infinity();
    const float zn = f.depth_m[static_cast<size_t>(vv) * f.width + uu];
    const double d = std::abs(zn - z);
    return std::isfinite(zn) && d <= kIncidenceJumpFraction * z ? d : std::numeric_limits<double>::infinity();
  };
  auto tangent = [&](int du, int dv, Eigen::Vector3d& t) {
    const double ahead = step(u + du, v + dv), behind = step(u - du, v - dv);
    if (!std::isfinite(ahead) && !std::isfinite(behind)) return false;
    t = ahead <= behind ? point(u + du, v + dv) - point(u, v) : point(u, v) - point(u - du, v - dv);
    return true;
  };
  Eigen::Vector3d tu, tv;
  if (!tangent(1, 0, tu) || !tangent(0, 1, tv)) return 0.0;
  const Eigen::Vector3d n = tu.cross(tv);
  const Eigen::Vector3d ray = point(u, v);
  if (!(n.norm() > 0.0) || !(ray.norm() > 0.0)) return 0.0;
  return std::acos(std::min(1.0, std::abs(n.dot(ray)) / (n.norm() * ray.norm())));
}

// the farthest neighbour depth beyond a jump (NaN when none): a flying pixel's other surface
double FarSideDepth(const DepthFrame& f, int u, int v) {
  const double z = f.depth_m[static_cast<size_t>(v) * f.width + u];
  double far = std::numeric_limits<double>::quiet_NaN();
  const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
  for (int k = 0; k < 4; ++k) {
    const int uu = u + du[k], vv = v + dv[k];
    if (uu < 0 || vv < 0 || uu >= f.width || vv >= f.height) continue;
    const float zn = f.depth_m[static_cast<size_t>(vv) * f.width + uu];
    if (std::isfinite(zn) && zn - z > kJumpFraction * z && !(zn <= far)) far = zn;
  }
  return far;
}
}  // namespace

namespace {
constexpr std::pair<NoiseModel, const char*> kNoiseModelNames[] = {{NoiseModel::kGaussian, "gaussian"},
                                                                   {NoiseModel::kKinectV2, "kinect_v2"}};
}  // namespace

const char* ToString(NoiseModel model) { return base::NameOf(kNoiseModelNames, model); }

NoiseModel NoiseModelFromString(const std::string& name, const std::string& source) {
  if (const std::optional<NoiseModel> model = base::ValueOf(kNoiseModelNames, name)) return *model;
  throw base::InputError(source, "unknown noise model '" + name + "' (" + base::NameList(kNoiseModelNames) + ")");
}

double KinectV2AxialSigmaMm(double z_m, double theta_rad) {
  const double th = std::min(std::abs(theta_rad), 0.5 * M_PI - 1e-3);
  const double g = th * th / ((0.5 * M_PI - th) * (0.5 * M_PI - th));
  return 1.5 - 0.5 * z_m + 0.3 * z_m * z_m + 0.1 * std::pow(z_m, 1.5) * g;
}

void DepthSensorParams::Validate() const {
  if (width < 1 || height < 1 || width > 8192 || height > 8192)
    throw base::InputError("depth sensor", "image size " + std::to_string(width) + "x" + std::to_string(height) +
                                               " is not within 1..8192 pixels per side");
  if (!(fx > 0 && fy > 0 && std::isfinite(fx) && std::isfinite(fy)))
    throw base::InputError("depth sensor", "focal lengths must be positive");
  if (!(std::isfinite(cx) && std::isfinite(cy)))
    throw base::InputError("depth sensor", "principal point must be finite");
  if (!(min_range_m > 0 && max_range_m > min_range_m && std::isfinite(max_range_m)))
    throw base::InputError("depth sensor", "range needs 0 < min_range < max_range");
  if (!(noise_mm >= 0 && std::isfinite(noise_mm))) throw base::InputError("depth sensor", "noise must be >= 0 mm");
}

nlohmann::json DepthSensorParams::IntrinsicsJson() const {
  const Camera c = CameraAt(Eigen::Isometry3d::Identity());
  return {
      {"width", c.width},           {"height", c.height},        {"fx", c.fx}, {"fy", c.fy}, {"cx", c.cx}, {"cy", c.cy},
      {"min_range_m", min_range_m}, {"max_range_m", max_range_m}};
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
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const double sigma_m = 1e-3 * params.noise_mm;
  DepthView view;
  view.width = frame.width;
  view.height = frame.height;
  for (int v = 0; v < frame.height; ++v) {
    for (int u = 0; u < frame.width; ++u) {
      const size_t i = static_cast<size_t>(v) * frame.width + u;
      const float z_true = frame.depth_m[i];
      if (!std::isfinite(z_true)) continue;
      double z = z_true;
      double sigma = sigma_m;
      if (params.noise_model == NoiseModel::kKinectV2) {
        const double theta = IncidenceAngle(frame, camera, u, v);
        if (theta > kDropStart && uniform(rng) < (theta - kDropStart) / (kDropAll - kDropStart)) continue;
        const double far = FarSideDepth(frame, u, v);
        if (std::isfinite(far) && uniform(rng) < kFlyingChance) z += uniform(rng) * (far - z_true);
        sigma = sigma_m / kModelReferenceMm * KinectV2AxialSigmaMm(z_true, theta);
      }
      if (sigma > 0) {
        // Gaussian truncated at 4 sigma (redrawn): filtered sensor depth has no gross outliers
        double e = noise(rng);
        while (std::abs(e) > kNoiseTruncation) e = noise(rng);
        z += sigma * e;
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

base::PointCloud OrganizedCloud(const DepthView& view) {
  base::PointCloud out;
  out.width = static_cast<uint32_t>(std::max(0, view.width));
  out.height = static_cast<uint32_t>(std::max(0, view.height));
  out.points.assign(static_cast<size_t>(out.width) * out.height,
                    Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  for (size_t i = 0; i < view.cloud.size(); ++i)
    out.points.at(static_cast<size_t>(view.pixels.at(i))) = view.cloud.points[i];
  out.sensor_origin = view.cloud.sensor_origin;
  return out;
}

base::PointCloud CaptureDepthView(Renderer& renderer, const Eigen::Isometry3d& X_WS, const DepthSensorParams& params,
                                  uint64_t seed) {
  return CaptureDepthViewLabelled(renderer, X_WS, params, seed).cloud;
}

}  // namespace graspsim::sim
