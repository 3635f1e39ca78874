// Six-sensor rig: paper eq. 3, geometry of the poses, scans of a sphere and a
// box, determinism, the bundled paper object.
#include "sim/rig.h"
#include "pipeline/scan.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "base/error.h"
#include "sim/mesh.h"

namespace graspsim::sim {
namespace {

// small, fast sensors for the scan tests: Kinect V2 optics at half resolution
ScanParams FastScan(double noise_mm) {
  ScanParams p;
  p.noise_mm = noise_mm;
  p.sensor.width = 256;
  p.sensor.height = 212;
  p.sensor.fx = p.sensor.fy = 365.5 / 2.0;
  p.resolution_m = 0.004;
  return p;
}

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("graspsim_rig_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(Rig, ReproducesPaperEquation3) {
  const auto X = RigPoses_A(1.6);
  Eigen::Matrix4d expected;
  expected << 1, 0, 0, 0, 0, 0, -1, 0.8, 0, 1, 0, 0.8, 0, 0, 0, 1;
  EXPECT_LT((X[1].matrix() - expected).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(X[1].matrix(), expected);  // exactly, after snapping
  EXPECT_EQ(X[0].matrix(), Eigen::Matrix4d::Identity());
}

TEST(Rig, OpticalAxesPassThroughTheCubeCentre) {
  for (double side : {1.6, 1.0, 2.4}) {
    const auto X = RigPoses_A(side);
    const Eigen::Vector3d centre_A = RigObjectPose_A(side).translation();
    EXPECT_LT((centre_A - Eigen::Vector3d(0, 0, side / 2)).norm(), 1e-15);
    for (int i = 0; i < 6; ++i) {
      // the centre in the sensor frame lies on +z at half the side
      const Eigen::Vector3d c_S = X[i].inverse() * centre_A;
      EXPECT_NEAR(c_S.x(), 0.0, 1e-12) << kRigSensorNames[i];
      EXPECT_NEAR(c_S.y(), 0.0, 1e-12) << kRigSensorNames[i];
      EXPECT_NEAR(c_S.z(), side / 2, 1e-12) << kRigSensorNames[i];
      // the sensor sits at a face centre: one coordinate at a face, the others at the centre
      const Eigen::Vector3d d = X[i].translation() - centre_A;
      EXPECT_NEAR(d.cwiseAbs().maxCoeff(), side / 2, 1e-12);
      EXPECT_NEAR(d.cwiseAbs().sum(), side / 2, 1e-12);
      EXPECT_NEAR(X[i].linear().determinant(), 1.0, 1e-12);
    }
    // six distinct faces
    for (int i = 0; i < 6; ++i)
      for (int j = i + 1; j < 6; ++j) EXPECT_GT((X[i].translation() - X[j].translation()).norm(), side / 2);
  }
}

TEST(Rig, PoseTimesInverseIsIdentity) {
  const auto X = RigPoses_A(1.6);
  const Eigen::Isometry3d X_BA = X[1].inverse();
  EXPECT_LT(((X[1] * X_BA).matrix() - Eigen::Matrix4d::Identity()).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT(((X_BA * X[1]).matrix() - Eigen::Matrix4d::Identity()).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(Rig, ScanOfSphereStaysOnTheSphereAndCoversAllSides) {
  const double r = 0.1, sigma = 1.5e-3;
  const ScanResult s = graspsim::pipeline::Scan(MakeIcosphere(r, 4), FastScan(1.5));
  ASSERT_GT(s.model.size(), 1000u);
  ASSERT_EQ(s.model.normals.size(), s.model.size());
  for (int i = 0; i < 6; ++i) EXPECT_GT(s.view_points[i], 1000u) << kRigSensorNames[i];
  bool covered[6] = {false, false, false, false, false, false};
  size_t outward = 0;
  for (size_t i = 0; i < s.model.size(); ++i) {
    const Eigen::Vector3d p = s.model.points[i].cast<double>();  // frame O: centred
    ASSERT_NEAR(p.norm(), r, 4 * sigma) << "point " << i;
    for (int axis = 0; axis < 3; ++axis) {
      if (p[axis] > 0.9 * r) covered[2 * axis] = true;
      if (p[axis] < -0.9 * r) covered[2 * axis + 1] = true;
    }
    EXPECT_NEAR(s.model.normals[i].norm(), 1.0f, 1e-5f);
    if (s.model.normals[i].cast<double>().dot(p.normalized()) > 0.9) ++outward;
  }
  for (int k = 0; k < 6; ++k) EXPECT_TRUE(covered[k]) << "direction " << k;
  // normals oriented towards the sensors, i.e. outwards
  EXPECT_GT(outward, s.model.size() * 99 / 100);
}

TEST(Rig, ScanOfBoxHasAllSixFacesAndNothingInside) {
  const Eigen::Vector3d size(0.2, 0.12, 0.08);
  const Eigen::Vector3d h = 0.5 * size;
  const double sigma = 1.5e-3;
  const ScanResult s = graspsim::pipeline::Scan(MakeBox(size), FastScan(1.5));
  ASSERT_GT(s.model.size(), 500u);
  int on_face[6] = {0, 0, 0, 0, 0, 0};
  std::vector<double> angles_deg;
  for (size_t i = 0; i < s.model.size(); ++i) {
    const Eigen::Vector3d p = s.model.points[i].cast<double>();
    // distance to the surface: outside the box by at most 4 sigma, inside by at
    // most 4 sigma (noise is on z, at most 4 sigma; along a ray up to 7° off the
    // axis that is 0.8 % more, hence the 0.1 mm)
    const Eigen::Vector3d q = p.cwiseAbs() - h;
    const double outside = q.cwiseMax(0.0).norm();
    const double inside = -q.maxCoeff();
    ASSERT_LT(outside, 4 * sigma + 1e-4) << "point " << i;
    ASSERT_LT(inside, 4 * sigma + 1e-4) << "point " << i << " is inside the box";
    int axis;
    q.maxCoeff(&axis);
    ++on_face[2 * axis + (p[axis] > 0 ? 0 : 1)];
    // normals away from the edges: along the face normal, pointing out
    Eigen::Vector3d sorted = q;
    std::sort(sorted.data(), sorted.data() + 3);
    if (sorted[1] < -0.015) {
      Eigen::Vector3d n_true = Eigen::Vector3d::Zero();
      n_true[axis] = p[axis] > 0 ? 1.0 : -1.0;
      angles_deg.push_back(std::acos(std::clamp(s.model.normals[i].cast<double>().dot(n_true), -1.0, 1.0)) * 180 /
                           M_PI);
    }
  }
  for (int f = 0; f < 6; ++f) EXPECT_GT(on_face[f], 30) << "face " << f;
  ASSERT_GT(angles_deg.size(), 200u);
  std::sort(angles_deg.begin(), angles_deg.end());
  const double median = angles_deg[angles_deg.size() / 2];
  const double p99 = angles_deg[angles_deg.size() * 99 / 100];
  std::printf("box normals: median %.2f deg, p99 %.2f deg, max %.2f deg over %zu points\n", median, p99,
              angles_deg.back(), angles_deg.size());
  EXPECT_LT(median, 3.0);
  EXPECT_LT(angles_deg.back(), 30.0);  // none flipped
}

TEST(Rig, FrameAIsFrameOMovedByX_AO) {
  ScanParams p = FastScan(1.0);
  const ScanResult o = graspsim::pipeline::Scan(MakeBox({0.1, 0.1, 0.1}), p);
  p.frame = 'A';
  const ScanResult a = graspsim::pipeline::Scan(MakeBox({0.1, 0.1, 0.1}), p);
  ASSERT_EQ(o.model.size(), a.model.size());
  for (size_t i = 0; i < o.model.size(); ++i)
    ASSERT_LT(((a.X_AO * o.model.points[i].cast<double>()) - a.model.points[i].cast<double>()).norm(), 1e-6);
  EXPECT_LT((a.X_AO.translation() - Eigen::Vector3d(0, 0, 0.8)).norm(), 1e-15);
}

TEST(Rig, SameSeedGivesByteIdenticalPcd) {
  ScanParams p = FastScan(1.5);
  p.seed = 77;
  const std::string a = TempPath("a.pcd"), b = TempPath("b.pcd"), c = TempPath("c.pcd");
  SaveCloud(a, graspsim::pipeline::Scan(MakeIcosphere(0.08, 3), p).model);
  p.threads = 2;  // the thread count does not matter
  SaveCloud(b, graspsim::pipeline::Scan(MakeIcosphere(0.08, 3), p).model);
  p.seed = 78;
  SaveCloud(c, graspsim::pipeline::Scan(MakeIcosphere(0.08, 3), p).model);
  const std::string sa = Slurp(a), sb = Slurp(b), sc = Slurp(c);
  EXPECT_GT(sa.size(), 1000u);
  EXPECT_EQ(sa, sb);
  EXPECT_NE(sa, sc);
  for (const auto& f : {a, b, c}) std::remove(f.c_str());
}

TEST(Rig, BadInputThrows) {
  EXPECT_THROW(graspsim::pipeline::Scan(TriangleMesh{}, FastScan(1.5)), base::InputError);
  ScanParams p = FastScan(1.5);
  p.cube_side_m = 0;
  EXPECT_THROW(graspsim::pipeline::Scan(MakeBox({0.1, 0.1, 0.1}), p), base::InputError);
  p = FastScan(1.5);
  p.cube_side_m = 0.6;  // centre 0.3 m away: closer than the 0.5 m minimum range
  EXPECT_THROW(graspsim::pipeline::Scan(MakeBox({0.1, 0.1, 0.1}), p), base::InputError);
  p = FastScan(1.5);
  p.frame = 'X';
  EXPECT_THROW(graspsim::pipeline::Scan(MakeBox({0.1, 0.1, 0.1}), p), base::InputError);
  EXPECT_THROW(RigPoses_A(-1), base::InputError);
  // too big for the rig: 0.35 m from the centre, closer than 0.5 m to a sensor
  EXPECT_THROW(graspsim::pipeline::Scan(MakeBox({0.7, 0.1, 0.1}), FastScan(1.5)), base::InputError);
}

TEST(PaperObject, BundledStlMatchesTheGenerator) {
  const TriangleMesh m = MakePaperObject();
  const std::string path = std::string(GRASPSIM_SOURCE_DIR) + "/models/paper_object.stl";
  // GRASPSIM_REGENERATE_MODELS=1 rewrites the committed file
  if (std::getenv("GRASPSIM_REGENERATE_MODELS") != nullptr) SaveMeshStl(path, m);
  const TriangleMesh loaded = LoadMesh(path);
  EXPECT_EQ(loaded.triangles.size(), m.triangles.size());
  const Eigen::AlignedBox3d box = Bounds(loaded);
  EXPECT_LT((box.min() - Eigen::Vector3d(-0.08, -0.05, -0.04)).norm(), 1e-6);
  EXPECT_LT((box.max() - Eigen::Vector3d(0.08, 0.05, 0.09)).norm(), 1e-6);
  // the welded file is still closed: mass properties are available from it
  const MeshCheck check = CheckMesh(loaded);
  EXPECT_TRUE(check.closed);
  EXPECT_TRUE(check.consistently_oriented);
  const auto mp = ComputeMassProperties(loaded, 1000.0);
  ASSERT_TRUE(mp.has_value());
  EXPECT_FALSE(mp->inward_oriented);
  const double v = 0.16 * 0.10 * 0.08 + 2 * 0.015 * 0.015 * 0.035 + 0.130 * 0.020 * 0.015;
  EXPECT_NEAR(mp->volume_m3, v, 1e-9);
}

}  // namespace
}  // namespace graspsim::sim
