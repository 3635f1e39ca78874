#include "planner/fuse.h"

#include <algorithm>

#include "planner/features.h"
#include "planner/neighbours.h"
#include "planner/normals.h"

namespace graspsim {

FusedCloud FuseViews(const std::vector<PosedView>& views, const FuseParams& params) {
  FusedCloud out;
  // every view moved into A (paper eq. 1), its sensor origin as the viewpoint
  base::PointCloud fused_A;
  for (const auto& v : views) {
    const Eigen::Vector3f origin_A = v.X_AS.translation().cast<float>();
    for (const auto& p_S : v.cloud_S.points) {
      fused_A.points.push_back((v.X_AS * p_S.cast<double>()).cast<float>());
      fused_A.viewpoints.push_back(origin_A);
    }
  }
  out.fused_points = fused_A.size();
  if (fused_A.size() < 3) return out;

  // voxel grid (centroids); each voxel's viewpoint from its nearest raw point
  base::PointCloud down;
  if (params.resolution_m > 0) {
    base::PointCloud points_only;
    points_only.points = fused_A.points;
    down = VoxelDownsample(points_only, params.resolution_m);
    // one batch query (per-point KdTreeFLANN queries cost a futex round each)
    const std::vector<int> nearest = NeighbourIndex(points_only.points).NearestTo(down.points);
    down.viewpoints.resize(down.size());
    for (size_t i = 0; i < down.size(); ++i) down.viewpoints[i] = fused_A.viewpoints[nearest[i]];
  } else {
    down = fused_A;
  }

  // normals by local plane fit, oriented towards the sensor that saw the point
  NormalParams np;
  np.radius_m = params.normal_radius_m > 0 ? params.normal_radius_m : std::max(0.005, 4.0 * params.resolution_m);
  np.orientation = NormalOrientation::kTowardsViewpoint;
  np.threads = params.threads;
  EstimateNormals(down, np);
  for (size_t i = 0; i < down.size(); ++i) {
    const Eigen::Vector3f& n = down.normals[i];
    if (!n.allFinite() || n.norm() < 0.5f) {
      ++out.dropped_without_normal;
      continue;
    }
    out.model_A.points.push_back(down.points[i]);
    out.model_A.normals.push_back(n.normalized());
    out.model_A.viewpoints.push_back(down.viewpoints[i]);
  }
  out.model_A.sensor_origin = Eigen::Vector3f::Zero();
  return out;
}

}  // namespace graspsim
