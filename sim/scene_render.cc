#include "sim/scene_render.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <mutex>

#include "base/enum_names.h"
#include "sim/mass_properties.h"

namespace graspsim::sim {

void AddSceneToRenderer(Renderer& r, const WorldModel& world, const SceneDrawOptions& opt,
                        const Eigen::Isometry3d* X_WO_target) {
  const Scene& scene = world.scene();
  if (opt.objects) {
    for (size_t i = 0; i < world.objects().size(); ++i) {
      const bool is_target = static_cast<int>(i) == scene.target_index;
      if (is_target && !opt.target) continue;
      const BodyModel& b = world.objects()[i];
      const Eigen::Isometry3d X_WO = is_target && X_WO_target ? *X_WO_target : b.X_WO;
      r.AddMesh(b.mesh_O, X_WO, is_target ? opt.target_rgb : opt.object_rgb, static_cast<int>(i));
    }
  }
  if (opt.obstacles) {
    // each obstacle in its own shade of the colour, so that a panel on a wall (the same normal, so the
    // same shading) reads as a solid of its own and not as an outline of edges
    const std::array<Eigen::Vector3f, 4> shades = {
        Eigen::Vector3f(1.0f, 1.0f, 1.0f), Eigen::Vector3f(0.8f, 0.84f, 0.94f), Eigen::Vector3f(0.96f, 0.88f, 0.76f),
        Eigen::Vector3f(0.78f, 0.78f, 0.78f)};
    for (size_t i = 0; i < world.obstacles().size(); ++i) {
      const ObstacleModel& o = world.obstacles()[i];
      const Eigen::Vector3f rgb = opt.obstacle_rgb.cwiseProduct(shades[i % shades.size()]);
      r.AddMesh(o.mesh, o.spec.X_W, rgb, kObstacleLabel0 + static_cast<int>(i));
    }
  }
}

namespace {
constexpr std::pair<HandGeometry, const char*> kHandGeometryNames[] = {{HandGeometry::kVisual, "visual"},
                                                                       {HandGeometry::kCollision, "collision"}};
}  // namespace

const char* ToString(HandGeometry g) { return base::NameOf(kHandGeometryNames, g); }
std::optional<HandGeometry> HandGeometryFromString(const std::string& name) {
  return base::ValueOf(kHandGeometryNames, name);
}

const std::vector<ShapeInstance>& HandShapesOf(const TrialSnapshot& s, HandGeometry g) {
  return g == HandGeometry::kVisual && !s.hand_visuals.empty() ? s.hand_visuals : s.hand_shapes;
}

namespace {

// a hand mesh, loaded once per (file, scale) in the process
const TriangleMesh& HandMesh(const std::string& path, const Eigen::Vector3d& scale) {
  static std::mutex mutex;
  static std::map<std::pair<std::string, std::array<double, 3>>, TriangleMesh> cache;
  const std::lock_guard<std::mutex> lock(mutex);
  const auto key = std::make_pair(path, std::array<double, 3>{scale.x(), scale.y(), scale.z()});
  auto it = cache.find(key);
  if (it == cache.end()) {
    MeshLoadOptions lo;
    lo.scale = scale;
    it = cache.emplace(key, LoadMesh(path, lo)).first;
  }
  return it->second;
}

}  // namespace

void AddHandShapes(Renderer& r, const std::vector<ShapeInstance>& shapes, const Eigen::Vector3f& rgb, int label) {
  // the same tessellation for every shape of a kind and size (cylinders fine enough to look round)
  for (const auto& s : shapes) {
    const Eigen::Vector3f& c = s.rgb ? *s.rgb : rgb;
    switch (s.type) {
      case ShapeInstance::kBox:
        r.AddMesh(MakeBox(s.dims), s.X_W, c, label);
        break;
      case ShapeInstance::kCylinder:
        r.AddMesh(MakeCylinder(s.dims.x(), s.dims.y(), 32), s.X_W, c, label);
        break;
      case ShapeInstance::kSphere:
        r.AddSphere(s.X_W.translation(), s.dims.x(), c, label);  // smooth shaded
        break;
      case ShapeInstance::kMesh:
        if (!s.mesh_path.empty()) r.AddMesh(HandMesh(s.mesh_path, s.dims), s.X_W, c, label);
        break;
    }
  }
}

void AddHandShapesByDigit(Renderer& r, const std::vector<ShapeInstance>& shapes,
                          const std::function<int(int)>& digit_of_link, const Eigen::Vector3f& palm_rgb,
                          const Eigen::Vector3f& thumb_rgb, const Eigen::Vector3f& finger_rgb, int label_base) {
  for (const auto& s : shapes) {
    const int digit = s.link >= 0 ? digit_of_link(s.link) : -1;
    const int group = digit < 0 ? 0 : digit == 0 ? 1 : 2;  // palm, thumb, fingers
    const Eigen::Vector3f& rgb = group == 0 ? palm_rgb : group == 1 ? thumb_rgb : finger_rgb;
    AddHandShapes(r, {s}, rgb, label_base >= 0 ? label_base + group : -1);
  }
}

Eigen::Vector3d ChooseHandView(Renderer& r, const Eigen::Vector3d& pair_W, const Eigen::Vector3d& first,
                               int thumb_label) {
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  const Eigen::AlignedBox3d box = r.Bounds();
  if (box.isEmpty() || pair_W.norm() < 1e-12 || first.norm() < 1e-12) return first;
  const Eigen::Vector3d x = pair_W.normalized();
  // the first direction's part across the pair axis, and the axis completing the plane about it
  Eigen::Vector3d a = first - first.dot(x) * x;
  if (a.norm() < 1e-6) a = x.unitOrthogonal();
  a.normalize();
  const Eigen::Vector3d b = x.cross(a);
  Eigen::Vector3d best = first;
  double best_score = 0.0;
  for (int k = 0; k < 36; ++k) {
    const double phi = (k % 12) * M_PI / 6.0, lean = (k / 12 == 0 ? 0.0 : k / 12 == 1 ? 0.6 : -0.6);
    Eigen::Vector3d d = (std::cos(phi) * a + std::sin(phi) * b + lean * x - 0.35 * up).normalized();
    if (std::abs(d.dot(up)) > 0.95) d = (d + 0.5 * up.unitOrthogonal()).normalized();
    const DepthFrame f = r.RenderDepthAndLabels(FramingCamera(box, 160, 120, d, up));
    // a contact's pixel counts four times a digit's: the picture is to show where each digit presses
    long thumb = 0, fingers = 0;
    for (const int l : f.labels) {
      thumb += (l == thumb_label) + 4 * (l == thumb_label + 2);
      fingers += (l == thumb_label + 1) + 4 * (l == thumb_label + 3);
    }
    const double score = static_cast<double>(std::min(thumb, fingers)) + 0.1 * static_cast<double>(thumb + fingers);
    if (score > best_score) best_score = score, best = d;
  }
  return best;
}

std::vector<ShapeInstance> HandShapesAt(const UrdfModel& urdf, const Eigen::Isometry3d& X_WH,
                                        const std::vector<double>& q, HandGeometry geometry) {
  const std::vector<Eigen::Isometry3d> X_HL = UrdfLinkPoses(urdf, q);
  std::vector<ShapeInstance> out;
  for (size_t li = 0; li < urdf.links.size(); ++li) {
    const UrdfLink& link = urdf.links[li];
    const bool visual = geometry == HandGeometry::kVisual && !link.visuals.empty();
    for (const UrdfGeometry& g : visual ? link.visuals : link.collisions)
      out.push_back(ShapeInstanceOf(g, X_WH * X_HL[li], static_cast<int>(li)));
  }
  return out;
}

std::vector<std::pair<std::string, Eigen::Vector3f>> HandMaterials(const std::vector<ShapeInstance>& shapes) {
  std::vector<std::pair<std::string, Eigen::Vector3f>> out;
  for (const auto& s : shapes) {
    if (!s.rgb) continue;
    const bool seen = std::any_of(out.begin(), out.end(), [&](const auto& m) { return m.second == *s.rgb; });
    if (!seen) out.emplace_back(s.material, *s.rgb);
  }
  return out;
}

namespace {

// the convex hull of a part's points as triangles (the hull Bullet builds from them)
TriangleMesh PartMesh(const std::vector<Eigen::Vector3d>& points_B, const Eigen::Isometry3d& X_OB) {
  TriangleMesh hull = ConvexHullMesh(points_B);
  for (auto& v : hull.vertices) v = X_OB * v;
  return hull;
}

void Blit(Image& into, const Image& panel, int u0, int v0) {
  for (int v = 0; v < panel.height; ++v)
    std::copy(panel.rgb.begin() + 3 * static_cast<size_t>(v) * panel.width,
              panel.rgb.begin() + 3 * static_cast<size_t>(v + 1) * panel.width,
              into.rgb.begin() + 3 * (static_cast<size_t>(v0 + v) * into.width + u0));
}

}  // namespace

Image RenderConvexParts(Renderer& renderer, const BodyModel& body, int w, int h) {
  // distinct hues for neighbouring parts (golden-angle steps)
  auto hue = [](size_t i) {
    const double t = std::fmod(0.61803398875 * static_cast<double>(i), 1.0) * 6.0;
    const int k = static_cast<int>(t);
    const float f = static_cast<float>(t - k), lo = 0.25f, hi = 0.9f, up = lo + (hi - lo) * f,
                down = hi - (hi - lo) * f;
    switch (k % 6) {
      case 0:
        return Eigen::Vector3f(hi, up, lo);
      case 1:
        return Eigen::Vector3f(down, hi, lo);
      case 2:
        return Eigen::Vector3f(lo, hi, up);
      case 3:
        return Eigen::Vector3f(lo, down, hi);
      case 4:
        return Eigen::Vector3f(up, lo, hi);
      default:
        return Eigen::Vector3f(hi, lo, down);
    }
  };
  const Eigen::AlignedBox3d box = Bounds(body.mesh_O);
  const Eigen::Vector3d dirs[2] = {Eigen::Vector3d(-1.0, 0.8, -0.6), Eigen::Vector3d(1.0, -0.8, 0.6)};
  Image out;
  out.width = 2 * w;
  out.height = 2 * h;
  out.rgb.assign(3 * static_cast<size_t>(out.width) * out.height, 255);
  for (int row = 0; row < 2; ++row) {
    renderer.Clear();
    renderer.SetBackground(Eigen::Vector3f(1, 1, 1));
    if (row == 0) {
      renderer.AddMesh(body.mesh_O, Eigen::Isometry3d::Identity(), Eigen::Vector3f(0.72f, 0.72f, 0.72f));
    } else {
      for (size_t i = 0; i < body.parts_B.size(); ++i) {
        const TriangleMesh part = PartMesh(body.parts_B[i], body.X_OB);
        if (!part.triangles.empty()) renderer.AddMesh(part, Eigen::Isometry3d::Identity(), hue(i));
      }
    }
    for (int col = 0; col < 2; ++col) {
      const Camera cam = FramingCamera(box, w, h, dirs[col]);
      Blit(out, renderer.RenderColor(cam), col * w, row * h);
    }
  }
  renderer.Clear();
  return out;
}

void AddTouchingClutterScene(Renderer& renderer, const TriangleMesh& mesh, const Eigen::Isometry3d& X_SO,
                             double wall_gap_m, bool clutter) {
  renderer.Clear();
  const Eigen::Vector3f grey(0.7f, 0.7f, 0.7f);
  renderer.AddMesh(mesh, X_SO, grey, 0);
  // extremes of the placed mesh: lowest in the image (max y), rightmost (max x), farthest (max z)
  Eigen::Vector3d low = X_SO * mesh.vertices[0], right = low;
  double far_z = low.z();
  for (const auto& v0 : mesh.vertices) {
    const Eigen::Vector3d v = X_SO * v0;
    if (v.y() > low.y()) low = v;
    if (v.x() > right.x()) right = v;
    far_z = std::max(far_z, v.z());
  }
  Eigen::Isometry3d X_wall = Eigen::Isometry3d::Identity();
  X_wall.translation() = Eigen::Vector3d(0, 0, far_z + wall_gap_m);
  renderer.AddMesh(MakeBox({4.0, 4.0, 0.04}), X_wall, grey, 1);
  if (!clutter) return;
  const double r = 0.016;
  Eigen::Isometry3d X_bar = Eigen::Isometry3d::Identity();
  X_bar.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  X_bar.translation() = Eigen::Vector3d(low.x(), low.y() + r - 0.001, low.z());
  renderer.AddMesh(MakeCylinder(r, 0.4, 32), X_bar, grey, 2);
  Eigen::Isometry3d X_box = Eigen::Isometry3d::Identity();
  X_box.linear() = Eigen::AngleAxisd(0.4, Eigen::Vector3d(0.3, 1, 0.2).normalized()).toRotationMatrix();
  X_box.translation() = Eigen::Vector3d(right.x() + 0.03 - 0.001, right.y(), right.z());
  renderer.AddMesh(MakeBox({0.06, 0.06, 0.06}), X_box, grey, 3);
}

}  // namespace graspsim::sim
