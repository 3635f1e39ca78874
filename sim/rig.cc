#include "sim/rig.h"

#include <pcl/features/normal_3d_omp.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/kdtree/kdtree_flann.h>

#include <chrono>
#include <cstdio>
#include <cmath>

#include "planner/error.h"
#include "planner/pcl_bridge.h"
#include "planner/pose.h"
#include "planner/seed.h"

namespace graspsim::sim {

namespace {

constexpr double kDeg = M_PI / 180.0;

// snap rotation entries that are 0 or ±1 up to rounding (cos 90° = 6e-17)
Eigen::Isometry3d Snapped(Eigen::Isometry3d X) {
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      double& e = X.linear()(r, c);
      if (std::abs(e) < 1e-15) e = 0.0;
      else if (std::abs(e - 1.0) < 1e-15) e = 1.0;
      else if (std::abs(e + 1.0) < 1e-15) e = -1.0;
    }
  return X;
}

}  // namespace

std::array<Eigen::Isometry3d, 6> RigPoses_A(double s) {
  if (!(s > 0 && std::isfinite(s))) throw InputError("rig", "cube side must be positive");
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
  for (int i = 0; i < 6; ++i) X[i] = Snapped(PoseFromXyzRpy(xyz_rpy[i].first, xyz_rpy[i].second));
  return X;
}

Eigen::Isometry3d RigObjectPose_A(double s) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(0, 0, 0.5 * s);
  return X;
}

void ScanParams::Validate() const {
  if (!(cube_side_m > 0 && std::isfinite(cube_side_m))) throw InputError("scan", "cube side must be positive");
  if (!(noise_mm >= 0 && std::isfinite(noise_mm))) throw InputError("scan", "noise must be >= 0 mm");
  if (!(resolution_m >= 0 && std::isfinite(resolution_m))) throw InputError("scan", "resolution must be >= 0 m");
  if (resolution_m > 0 && resolution_m < 1e-4) throw InputError("scan", "resolution below 0.1 mm is not supported");
  if (!(normal_radius_m >= 0 && std::isfinite(normal_radius_m)))
    throw InputError("scan", "normal radius must be >= 0 m");
  if (frame != 'O' && frame != 'A') throw InputError("scan", "frame must be O or A");
  if (threads < 1) throw InputError("scan", "threads must be >= 1");
  sensor.Validate();
  if (0.5 * cube_side_m <= sensor.min_range_m || 0.5 * cube_side_m >= sensor.max_range_m)
    throw InputError("scan", "the cube centre (" + std::to_string(0.5 * cube_side_m) +
                                 " m from each sensor) is outside the sensor range");
}

ScanResult ScanMesh(const TriangleMesh& mesh_O, const ScanParams& params) {
  params.Validate();
  Renderer renderer(params.sensor.width, params.sensor.height);
  return ScanMesh(renderer, mesh_O, params);
}

ScanResult ScanMesh(Renderer& renderer, const TriangleMesh& mesh_O, const ScanParams& params) {
  const auto t0 = std::chrono::steady_clock::now();
  params.Validate();
  if (mesh_O.triangles.empty()) throw InputError("scan", "mesh has no triangles");
  // every surface must be farther than the minimum range from every sensor
  const Eigen::AlignedBox3d box_O = Bounds(mesh_O);
  const double reach = std::max(box_O.min().cwiseAbs().maxCoeff(), box_O.max().cwiseAbs().maxCoeff());
  const double limit = 0.5 * params.cube_side_m - params.sensor.min_range_m;
  if (reach >= limit) {
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "mesh reaches %.3f m from its origin; with a %.2f m cube and %.2f m minimum range it must stay "
                  "within %.3f m (check --scale)",
                  reach, params.cube_side_m, params.sensor.min_range_m, limit);
    throw InputError("scan", buf);
  }
  ScanResult result;
  result.X_A_sensor = RigPoses_A(params.cube_side_m);
  result.X_AO = RigObjectPose_A(params.cube_side_m);

  // the scene: the object alone at the cube centre, frame A as the world
  renderer.Clear();
  renderer.AddMesh(mesh_O, result.X_AO, Eigen::Vector3f(0.7f, 0.7f, 0.7f), 0);
  DepthSensorParams sensor = params.sensor;
  sensor.noise_mm = params.noise_mm;

  // six views, each moved into A with its sensor origin as the viewpoint
  PointCloud fused_A;
  for (int i = 0; i < 6; ++i) {
    const Eigen::Isometry3d& X_AS = result.X_A_sensor[i];
    result.views_S[i] = CaptureDepthView(renderer, X_AS, sensor, StageSeed(params.seed, Stream::kRigView, static_cast<uint64_t>(i)));
    result.view_points[i] = result.views_S[i].size();
    const Eigen::Vector3f origin_A = X_AS.translation().cast<float>();
    for (const auto& p_S : result.views_S[i].points) {
      fused_A.points.push_back((X_AS * p_S.cast<double>()).cast<float>());
      fused_A.viewpoints.push_back(origin_A);
    }
  }
  result.fused_points = fused_A.size();
  if (fused_A.size() < 3) throw InputError("scan", "the sensors saw almost nothing of the mesh (is it tiny or huge?)");

  // voxel grid (centroids), then each voxel's viewpoint from its nearest raw point
  QuietPcl();
  const auto raw = ToPclXyz(fused_A);
  pcl::PointCloud<pcl::PointXYZ>::Ptr down(new pcl::PointCloud<pcl::PointXYZ>);
  if (params.resolution_m > 0) {
    pcl::VoxelGrid<pcl::PointXYZ> grid;
    grid.setInputCloud(raw);
    const float leaf = static_cast<float>(params.resolution_m);
    grid.setLeafSize(leaf, leaf, leaf);
    grid.filter(*down);
  } else {
    *down = *raw;
  }
  pcl::KdTreeFLANN<pcl::PointXYZ> raw_tree;
  raw_tree.setInputCloud(raw);
  std::vector<Eigen::Vector3f> viewpoints(down->size());
  {
    std::vector<int> idx(1);
    std::vector<float> d2(1);
    for (size_t i = 0; i < down->size(); ++i) {
      raw_tree.nearestKSearch((*down)[i], 1, idx, d2);
      viewpoints[i] = fused_A.viewpoints[idx[0]];
    }
  }

  // normals by local plane fit, oriented towards the sensor that saw the point
  const double radius =
      params.normal_radius_m > 0 ? params.normal_radius_m : std::max(0.005, 4.0 * params.resolution_m);
  pcl::NormalEstimationOMP<pcl::PointXYZ, pcl::Normal> ne(params.threads);
  pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
  ne.setInputCloud(down);
  ne.setSearchMethod(tree);
  ne.setRadiusSearch(radius);
  pcl::PointCloud<pcl::Normal> normals;
  ne.compute(normals);

  PointCloud model_A;
  for (size_t i = 0; i < down->size(); ++i) {
    Eigen::Vector3f n(normals[i].normal_x, normals[i].normal_y, normals[i].normal_z);
    if (!n.allFinite() || n.norm() < 0.5f) {
      ++result.dropped_without_normal;
      continue;
    }
    const Eigen::Vector3f p = (*down)[i].getVector3fMap();
    if (n.dot(viewpoints[i] - p) < 0) n = -n;
    model_A.points.push_back(p);
    model_A.normals.push_back(n.normalized());
    model_A.viewpoints.push_back(viewpoints[i]);
  }
  model_A.sensor_origin = Eigen::Vector3f::Zero();

  // express in O unless the paper's frame A was asked for
  result.model = params.frame == 'A' ? std::move(model_A)
                                     : TransformCloud(model_A, result.X_AO.inverse(Eigen::Isometry).matrix());
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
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
