#include "sim/rig.h"

#include <chrono>
#include <cmath>
#include <cstdio>

#include "base/clock.h"
#include "base/diagnostics.h"
#include "base/error.h"
#include "base/pose.h"
#include "base/seed.h"

namespace graspsim::sim {

namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kProgressInterval_s = 0.25;  // at most four progress lines a second

// snap rotation entries that are 0 or ±1 up to rounding (cos 90° = 6e-17)
Eigen::Isometry3d Snapped(Eigen::Isometry3d X) {
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      double& e = X.linear()(r, c);
      if (std::abs(e) < 1e-15)
        e = 0.0;
      else if (std::abs(e - 1.0) < 1e-15)
        e = 1.0;
      else if (std::abs(e + 1.0) < 1e-15)
        e = -1.0;
    }
  return X;
}

}  // namespace

std::array<Eigen::Isometry3d, 6> RigPoses_A(double s) {
  if (!(s > 0 && std::isfinite(s))) throw base::InputError("rig", "cube side must be positive");
  const double h = 0.5 * s;
  const std::array<std::pair<Eigen::Vector3d, Eigen::Vector3d>, 6> xyz_rpy = {{
      {{0, 0, 0}, {0, 0, 0}},
      {{0, h, h}, {90 * kDeg, 0, 0}},
      {{0, -h, h}, {-90 * kDeg, 0, 0}},
      {{0, 0, s}, {180 * kDeg, 0, 0}},
      {{h, 0, h}, {0, -90 * kDeg, 0}},
      {{-h, 0, h}, {0, 90 * kDeg, 0}},
  }};
  std::array<Eigen::Isometry3d, 6> X;
  for (int i = 0; i < 6; ++i) X[i] = Snapped(base::PoseFromXyzRpy(xyz_rpy[i].first, xyz_rpy[i].second));
  return X;
}

Eigen::Isometry3d RigObjectPose_A(double s) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(0, 0, 0.5 * s);
  return X;
}

void ScanParams::Validate() const {
  if (!(cube_side_m > 0 && std::isfinite(cube_side_m))) throw base::InputError("scan", "cube side must be positive");
  if (!(noise_mm >= 0 && std::isfinite(noise_mm))) throw base::InputError("scan", "noise must be >= 0 mm");
  if (!(resolution_m >= 0 && std::isfinite(resolution_m))) throw base::InputError("scan", "resolution must be >= 0 m");
  if (resolution_m > 0 && resolution_m < 1e-4)
    throw base::InputError("scan", "resolution below 0.1 mm is not supported");
  if (!(normal_radius_m >= 0 && std::isfinite(normal_radius_m)))
    throw base::InputError("scan", "normal radius must be >= 0 m");
  if (frame != 'O' && frame != 'A') throw base::InputError("scan", "frame must be O or A");
  if (threads < 1) throw base::InputError("scan", "threads must be >= 1");
  sensor.Validate();
  if (0.5 * cube_side_m <= sensor.min_range_m || 0.5 * cube_side_m >= sensor.max_range_m)
    throw base::InputError("scan", "the cube centre (" + std::to_string(0.5 * cube_side_m) +
                                       " m from each sensor) is outside the sensor range");
}

ScanResult CaptureRigViews(const TriangleMesh& mesh_O, const ScanParams& params, base::Diagnostics* diagnostics) {
  params.Validate();
  Renderer renderer(params.sensor.width, params.sensor.height);
  return CaptureRigViews(renderer, mesh_O, params, diagnostics);
}

ScanResult CaptureRigViews(Renderer& renderer, const TriangleMesh& mesh_O, const ScanParams& params,
                           base::Diagnostics* diagnostics) {
  params.Validate();
  if (mesh_O.triangles.empty()) throw base::InputError("scan", "mesh has no triangles");
  // every surface must be farther than the minimum range from every sensor. The object's origin
  // sits at the cube centre; a part whose file origin lies far from it (CAD exports often do) is
  // moved so that its bounding box is centred instead: X_AO says where O is, and the fused model is
  // in O either way.
  const Eigen::AlignedBox3d box_O = Bounds(mesh_O);
  auto reach_from = [&](const Eigen::Vector3d& c) {
    return std::max((box_O.min() - c).cwiseAbs().maxCoeff(), (box_O.max() - c).cwiseAbs().maxCoeff());
  };
  const double limit = 0.5 * params.cube_side_m - params.sensor.min_range_m;
  ScanResult result;
  result.X_A_sensor = RigPoses_A(params.cube_side_m);
  result.X_AO = RigObjectPose_A(params.cube_side_m);
  if (reach_from(Eigen::Vector3d::Zero()) >= limit) {
    const double centred = reach_from(box_O.center());
    if (centred >= limit) {
      char buf[200];
      std::snprintf(buf, sizeof buf,
                    "the part reaches %.3f m from its centre; with a %.2f m cube and %.2f m minimum range it must "
                    "stay within %.3f m (check --scale)",
                    centred, params.cube_side_m, params.sensor.min_range_m, limit);
      throw base::InputError("scan", buf);
    }
    result.X_AO.translation() -= result.X_AO.linear() * box_O.center();
    if (diagnostics) {
      char buf[240];
      std::snprintf(buf, sizeof buf,
                    "scan: the mesh's origin lies %.3f m from the centre of its bounding box; the rig scans the "
                    "part centred on its box (X_AO), and the model stays in the mesh's frame O",
                    box_O.center().norm());
      diagnostics->Warning(buf);
    }
  }
  renderer.AddMesh(mesh_O, result.X_AO, Eigen::Vector3f(0.7f, 0.7f, 0.7f), 0);
  DepthSensorParams sensor = params.sensor;
  sensor.noise_mm = params.noise_mm;

  // sensing: the six views, each in its sensor frame
  const auto t0 = base::Clock::now();
  double last_report_s = -1.0;
  for (int i = 0; i < 6; ++i) {
    const Eigen::Isometry3d& X_AS = result.X_A_sensor[i];
    result.views_S[i] = CaptureDepthView(
        renderer, X_AS, sensor, base::StageSeed(params.seed, base::Stream::kRigView, static_cast<uint64_t>(i)));
    result.view_points[i] = result.views_S[i].size();
    if (diagnostics != nullptr) {
      // the first and the last view, and in between at most four lines a second
      const double elapsed_s = base::SecondsSince(t0);
      if (i == 0 || i == 5 || elapsed_s - last_report_s >= kProgressInterval_s) {
        char line[160];
        std::snprintf(line, sizeof line, "view %d/6 (%c) done: %zu points, %.1f s", i + 1, kRigSensorNames[i],
                      result.view_points[i], elapsed_s);
        diagnostics->Progress("scan", line);
        last_report_s = elapsed_s;
      }
    }
  }
  return result;
}

TriangleMesh MakePaperObject() {
  // body, two posts and the grip bar: boxes that touch at faces but share no
  // vertex, so the welded STL stays closed and manifold (mm -> m)
  struct Part {
    Eigen::Vector3d size_mm, center_mm;
  };
  const Part parts[] = {
      {{160, 100, 80}, {0, 0, 0}},
      {{15, 15, 35}, {-55, 0, 57.5}},
      {{15, 15, 35}, {55, 0, 57.5}},
      {{130, 20, 15}, {0, 0, 82.5}},
  };
  TriangleMesh mesh;
  for (const Part& part : parts) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation() = 1e-3 * part.center_mm;
    AppendMesh(mesh, TransformMesh(MakeBox(1e-3 * part.size_mm), X));
  }
  return mesh;
}

}  // namespace graspsim::sim
