#include "sim/prisms.h"

#include <Eigen/Geometry>
#include <cmath>

namespace graspsim::sim {

PrismSpec BoxPrism(const std::string& name, const Eigen::Vector3d& size, double mass_kg) {
  const double x = 0.5 * size.x(), y = 0.5 * size.y();
  return PrismSpec{name, {{-x, -y}, {x, -y}, {x, y}, {-x, y}}, size.z(), mass_kg};
}

PrismSpec RegularPrism(const std::string& name, int sides, double radius_m, double length_m, double mass_kg) {
  PrismSpec p{name, {}, length_m, mass_kg};
  for (int k = 0; k < sides; ++k) {
    const double a = 2 * M_PI * k / sides;
    p.polygon.emplace_back(radius_m * std::cos(a), radius_m * std::sin(a));
  }
  return p;
}

TriangleMesh PrismMesh(const PrismSpec& prism) {
  TriangleMesh m;
  const int n = static_cast<int>(prism.polygon.size());
  const double h = 0.5 * prism.length_m;
  for (double z : {-h, h})
    for (const auto& v : prism.polygon) m.vertices.emplace_back(v.x(), v.y(), z);
  for (int k = 0; k < n; ++k) {
    const int a = k, b = (k + 1) % n;
    m.triangles.emplace_back(a, b, b + n);  // side faces, outward for a counter-clockwise polygon
    m.triangles.emplace_back(a, b + n, a + n);
  }
  for (int k = 1; k + 1 < n; ++k) {
    m.triangles.emplace_back(0, k + 1, k);          // bottom, facing -z
    m.triangles.emplace_back(n, n + k, n + k + 1);  // top, facing +z
  }
  return m;
}

namespace {
base::Grasp MakeGrasp(const Eigen::Vector3d& p, const Eigen::Vector3d& t, const Eigen::Vector3d& n_p,
                      const Eigen::Vector3d& approach) {
  base::Grasp g;
  g.p = p;
  g.t = t;
  g.normal_p = n_p;
  g.normal_t = -n_p;
  g.angle_rad = M_PI;
  g.width_m = (t - p).norm();
  g.approach = approach;
  g.X_CG = base::GraspFrame(p, t, approach);
  return g;
}
}  // namespace

std::vector<base::Grasp> PrismPinches(const PrismSpec& prism, double max_width_m) {
  std::vector<base::Grasp> out;
  const auto& P = prism.polygon;
  const int n = static_cast<int>(P.size());
  const auto normal = [&](int i) {
    const Eigen::Vector2d e = P[(i + 1) % n] - P[i];
    return Eigen::Vector2d(e.y(), -e.x()).normalized();  // outward for counter-clockwise
  };
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      const Eigen::Vector2d ni = normal(i), nj = normal(j);
      if (ni.dot(nj) > -1 + 1e-9) continue;  // not parallel and opposite
      const Eigen::Vector2d mid = 0.5 * (P[i] + P[(i + 1) % n]);
      const double width = (mid - P[j]).dot(ni);
      if (width > max_width_m) continue;
      const Eigen::Vector2d other = mid - width * ni;
      const Eigen::Vector3d n3(ni.x(), ni.y(), 0.0);
      const Eigen::Vector3d side = Eigen::Vector3d::UnitZ().cross(n3);
      const double h = 0.5 * prism.length_m;
      for (const Eigen::Vector3d& a : {Eigen::Vector3d(side), Eigen::Vector3d(-side)}) {
        out.push_back(MakeGrasp(Eigen::Vector3d(mid.x(), mid.y(), 0), Eigen::Vector3d(other.x(), other.y(), 0), n3, a));
      }
      if (h > 0.035) {
        const double z = h - 0.025;
        out.push_back(MakeGrasp(Eigen::Vector3d(mid.x(), mid.y(), z), Eigen::Vector3d(other.x(), other.y(), z), n3,
                                Eigen::Vector3d::UnitZ()));
      }
    }
  }
  return out;
}

Scene PrismScene(const Scene& base, const PrismSpec& prism, const std::string& stl_path) {
  SaveMeshStl(stl_path, PrismMesh(prism));
  Scene scene = base;
  scene.obstacles.clear();
  SceneObject o = scene.objects.at(scene.target_index);
  o.name = prism.name;
  o.mesh = stl_path;
  o.mass_kg = prism.mass_kg;
  o.density_kg_m3.reset();
  o.center_of_mass_O.reset();
  o.inertia_com_O.reset();
  o.friction = 0.5;
  o.target = true;
  scene.objects = {o};
  scene.target_index = 0;
  return scene;
}

std::vector<PrismSpec> StandardPrismSet() {
  return {BoxPrism("bar_50x30x120", {0.05, 0.03, 0.12}, 0.2), BoxPrism("bar_40x40x100", {0.04, 0.04, 0.10}, 0.2),
          BoxPrism("box_60", {0.06, 0.06, 0.06}, 0.2), BoxPrism("box_80x50x40", {0.08, 0.05, 0.04}, 0.3),
          RegularPrism("hex_r25_100", 6, 0.025, 0.10, 0.15), RegularPrism("hex_r35_80", 6, 0.035, 0.08, 0.3),
          BoxPrism("plate_90x20x70", {0.09, 0.02, 0.07}, 0.15),
          // narrow parts (handles and rods, 15-25 mm across): the fingertip pinch
          BoxPrism("rod_sq18_150", {0.018, 0.018, 0.15}, 0.1), BoxPrism("bar_25x15x150", {0.025, 0.015, 0.15}, 0.1),
          RegularPrism("hex_r12_150", 6, 0.012, 0.15, 0.1)};
}

base::Grasp ShiftedGrasp(const base::Grasp& g, double shift_m, double angle_rad) {
  const Eigen::Vector3d c = 0.5 * (g.p + g.t);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(angle_rad, g.approach.normalized()).toRotationMatrix();
  const Eigen::Vector3d d(0, 0, shift_m);
  base::Grasp s = g;
  s.p = c + R * (g.p - c) + d;
  s.t = c + R * (g.t - c) + d;
  s.normal_p = R * g.normal_p;
  s.normal_t = R * g.normal_t;
  s.X_CG = base::GraspFrame(s.p, s.t, s.approach);
  return s;
}

}  // namespace graspsim::sim
