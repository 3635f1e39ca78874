#pragma once
/// The six-sensor model-building rig of the paper (§2, Fig. 1, eq. 1-3): six
/// depth sensors A-F at the face centres of a cube, each looking at the cube
/// centre where the object sits. The rig captures the six views (sensing);
/// the scan stage (pipeline::Scan with planner/fuse.h) moves them into frame A (paper eq. 1), fuses them,
/// downsamples them on a voxel grid and gives them normals oriented towards
/// the sensor that saw each point.
#include <Eigen/Geometry>
#include <array>
#include <cstdint>

#include "base/cloud.h"
#include "sim/depth_sensor.h"
#include "sim/mesh.h"
#include "sim/render.h"

namespace graspsim::base {
class Diagnostics;  // base/diagnostics.h
}  // namespace graspsim::base

namespace graspsim::sim {

/// Sensor names, in the order of RigPoses_A.
constexpr std::array<char, 6> kRigSensorNames = {'A', 'B', 'C', 'D', 'E', 'F'};

/// X_AA..X_AF for a cube of side `cube_side_m`: sensor A at the origin looking
/// along +z, so the cube centre is at (0, 0, s/2) in A. Each pose is paper
/// eq. 1 (translation, then rotations about Z, Y, X):
///   A (0, 0, 0)        rpy (0, 0, 0)     looks +z
///   B (0, s/2, s/2)    rpy (90°, 0, 0)   looks -y   (paper eq. 3 for s = 1.6)
///   C (0, -s/2, s/2)   rpy (-90°, 0, 0)  looks +y
///   D (0, 0, s)        rpy (180°, 0, 0)  looks -z
///   E (s/2, 0, s/2)    rpy (0, -90°, 0)  looks -x
///   F (-s/2, 0, s/2)   rpy (0, 90°, 0)   looks +x
/// Rotation entries within 1e-15 of 0 or ±1 are snapped so that X_AB equals
/// eq. 3 exactly. Throws InputError for a non-positive side.
std::array<Eigen::Isometry3d, 6> RigPoses_A(double cube_side_m);

/// Pose of the object frame O in A: the cube centre, axes parallel to A.
Eigen::Isometry3d RigObjectPose_A(double cube_side_m);

struct ScanParams {
  double cube_side_m = 1.6;      ///< rig cube side, m (paper: 1.6)
  double noise_mm = 1.5;         ///< sensor z noise sigma, mm (overrides sensor.noise_mm)
  double resolution_m = 0.0025;  ///< voxel-grid leaf of the fused model, m; 0 keeps every point
  double normal_radius_m = 0.0;  ///< normal estimation radius, m; 0: 4 x resolution (at least 5 mm)
  uint64_t seed = 1;             ///< run seed; view i draws from StageSeed(seed, Stream::kRigView, i)
  char frame = 'O';              ///< frame of ScanResult::model: 'O' (object) or 'A' (sensor A, as the paper)
  int threads = 1;               ///< normal estimation threads; the result does not depend on it
  DepthSensorParams sensor;      ///< intrinsics and range of all six sensors (Kinect V2 by default)

  /// Throws InputError naming the offending field.
  void Validate() const;
};

struct ScanResult {
  base::PointCloud model;  ///< fused model in ScanParams::frame, points + unit normals (pipeline::Scan)
  std::array<base::PointCloud, 6> views_S;  ///< each sensor's raw view in its own frame
  std::array<size_t, 6> view_points{};  ///< points per view
  std::array<Eigen::Isometry3d, 6> X_A_sensor;  ///< X_AA..X_AF
  Eigen::Isometry3d X_AO = Eigen::Isometry3d::Identity();
  size_t fused_points = 0;            ///< before the voxel grid
  size_t dropped_without_normal = 0;  ///< points whose normal could not be estimated
  double seconds = 0.0;               ///< wall time
};

/// The rig's sensing half: the six raw views of a mesh given in its frame O,
/// placed at the cube centre (RigObjectPose_A), each in its sensor's frame.
/// Fills views_S, view_points, X_A_sensor and X_AO; the fused model is
/// perception (pipeline::Scan fuses the views with planner/fuse.h). Throws
/// InputError for a mesh without triangles, a mesh reaching closer to a sensor
/// than its minimum range (|coordinate| >= s/2 - min_range), or bad parameters.
/// With `diagnostics`, reports progress "scan: view 3/6 (C) ..." (at most
/// about four lines a second; the first and the last view always).
ScanResult CaptureRigViews(const TriangleMesh& mesh_O, const ScanParams& params,
                           base::Diagnostics* diagnostics = nullptr);
/// Same, reusing a renderer (its items are replaced by the mesh).
ScanResult CaptureRigViews(Renderer& renderer, const TriangleMesh& mesh_O, const ScanParams& params,
                           base::Diagnostics* diagnostics = nullptr);

/// The bundled object like the paper's (models/paper_object.stl): a box body
/// 160 x 100 x 80 mm centred at O with a bar handle on top: two 15 x 15 x
/// 35 mm posts centred at (±55, 0, 57.5) mm and a 130 x 20 x 15 mm grip bar
/// centred at (0, 0, 82.5) mm. The four boxes touch at faces but share no
/// vertex, each closed and outward oriented (48 triangles; the union is
/// closed, so mass properties are exact). Overall 160 x 100 x 130 mm, z from
/// -40 to +90 mm; the finger gap under the bar is 35 mm high.
TriangleMesh MakePaperObject();

}  // namespace graspsim::sim
