// The hand's visual geometry: URDF <visual> parsed per link, carried in trial snapshots, drawn by
// the pictures inside the collision hand's silhouette; bad visuals give one line.
#include <gtest/gtest.h>

#include <unistd.h>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <tuple>

#include "base/error.h"
#include "base/grasp.h"
#include "sim/bullet_hand.h"
#include "sim/render.h"
#include "sim/scene.h"
#include "sim/scene_render.h"
#include "sim/trial.h"
#include "sim/urdf_model.h"
#include "sim/world_model.h"

namespace graspsim::sim {
namespace {

const std::string kHand = std::string(GRASPSIM_SOURCE_DIR) + "/urdf/nuaa_hand.urdf";

std::string WriteTemp(const std::string& name, const std::string& text) {
  const auto p =
      std::filesystem::temp_directory_path() / ("graspsim_visual_test_" + std::to_string(::getpid()) + "_" + name);
  std::ofstream(p) << text;
  return p.string();
}

// the box of a shape in the frame its pose is given in
Eigen::AlignedBox3d ShapeBox(UrdfGeometry::Type type, const Eigen::Vector3d& dims, const Eigen::Isometry3d& X) {
  Eigen::Vector3d half;
  switch (type) {
    case UrdfGeometry::kBox:
      half = dims / 2;
      break;
    case UrdfGeometry::kCylinder:
      half = Eigen::Vector3d(dims.x(), dims.x(), dims.y() / 2);
      break;
    default:
      half = Eigen::Vector3d::Constant(dims.x());
  }
  Eigen::AlignedBox3d out;
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d c((k & 1) ? half.x() : -half.x(), (k & 2) ? half.y() : -half.y(),
                            (k & 4) ? half.z() : -half.z());
    out.extend(X * c);
  }
  return out;
}

TEST(HandVisuals, NuaaHandHasRoundedDigitsPadsAndARoundedPalm) {
  const UrdfModel m = LoadUrdf(kHand);
  const auto visuals = [&](const std::string& link) { return m.links.at(m.LinkIndex(link)).visuals; };
  const auto count = [](const std::vector<UrdfGeometry>& v, UrdfGeometry::Type t) {
    return std::count_if(v.begin(), v.end(), [t](const UrdfGeometry& g) { return g.type == t; });
  };
  // palm: three crossed boxes, 12 edge cylinders, 8 corner spheres
  const auto palm = visuals("palm");
  EXPECT_EQ(palm.size(), 23u);
  EXPECT_EQ(count(palm, UrdfGeometry::kBox), 3);
  EXPECT_EQ(count(palm, UrdfGeometry::kCylinder), 12);
  EXPECT_EQ(count(palm, UrdfGeometry::kSphere), 8);
  for (const char* f : {"index", "middle", "ring", "little"}) {
    const std::string s(f);
    EXPECT_EQ(visuals(s + "_knuckle").size(), 1u) << f;  // the MCP knuckle sphere
    for (const char* p : {"_proximal", "_middle", "_distal"}) {
      const auto v = visuals(s + p);
      ASSERT_EQ(v.size(), 3u) << f << p;  // cylinder, sphere at the far joint or the tip, pad
      EXPECT_EQ(count(v, UrdfGeometry::kCylinder), 1);
      EXPECT_EQ(count(v, UrdfGeometry::kSphere), 1);
      EXPECT_EQ(count(v, UrdfGeometry::kBox), 1);
    }
  }
  EXPECT_EQ(visuals("thumb_metacarpal").size(), 1u);  // the thenar bulge
  EXPECT_EQ(visuals("thumb_proximal").size(), 5u);    // two cylinders and two spheres side by side, pad
  EXPECT_EQ(visuals("thumb_distal").size(), 5u);
  EXPECT_TRUE(visuals("grasp_frame").empty());

  // the index fingertip: a sphere of the finger's half thickness whose far end is the box's end
  const UrdfLink& tip = m.links.at(m.LinkIndex("index_distal"));
  const auto sphere = std::find_if(tip.visuals.begin(), tip.visuals.end(),
                                   [](const UrdfGeometry& g) { return g.type == UrdfGeometry::kSphere; });
  ASSERT_NE(sphere, tip.visuals.end());
  EXPECT_NEAR(sphere->dims.x(), 0.008, 1e-9);
  const Eigen::AlignedBox3d box = ShapeBox(tip.collisions[0].type, tip.collisions[0].dims, tip.collisions[0].X_LC);
  EXPECT_NEAR(sphere->X_LC.translation().x() + sphere->dims.x(), box.max().x(), 1e-9);
  // the pad: coloured, flush with the box's pad face (+z) and reaching the box's end
  const auto pad = std::find_if(tip.visuals.begin(), tip.visuals.end(),
                                [](const UrdfGeometry& g) { return g.type == UrdfGeometry::kBox; });
  ASSERT_NE(pad, tip.visuals.end());
  ASSERT_TRUE(pad->rgb.has_value());
  EXPECT_EQ(pad->material, "pads");
  const Eigen::AlignedBox3d pad_box = ShapeBox(pad->type, pad->dims, pad->X_LC);
  EXPECT_NEAR(pad_box.max().z(), box.max().z(), 1e-9);
  EXPECT_NEAR(pad_box.max().x(), box.max().x(), 1e-9);
  EXPECT_FALSE(sphere->rgb.has_value());  // the rest is drawn in the picture's hand colour

  // every visual of a phalanx or the palm lies inside its collision box; the spheres at the joints
  // may reach beyond its ends (into the next phalanx) by their radius
  for (const UrdfLink& l : m.links) {
    if (l.collisions.empty() || l.name == "thumb_metacarpal") continue;  // the thenar bulge: below
    const Eigen::AlignedBox3d b = ShapeBox(l.collisions[0].type, l.collisions[0].dims, l.collisions[0].X_LC);
    for (const UrdfGeometry& v : l.visuals) {
      const Eigen::AlignedBox3d vb = ShapeBox(v.type, v.dims, v.X_LC);
      const double along = v.type == UrdfGeometry::kSphere && l.name != "palm" ? v.dims.x() : 0.0;
      const double tol = 1e-6;  // rpy written with 6 digits: the cylinders turn by a few µrad
      EXPECT_GE(vb.min().x(), b.min().x() - along - tol) << l.name;
      EXPECT_LE(vb.max().x(), b.max().x() + along + tol) << l.name;
      for (int a : {1, 2}) {
        EXPECT_GE(vb.min()(a), b.min()(a) - tol) << l.name << " axis " << a;
        EXPECT_LE(vb.max()(a), b.max()(a) + tol) << l.name << " axis " << a;
      }
    }
  }
  // the thenar bulge sits on the thumb's MCP axis and is no thicker than the palm
  const UrdfLink& meta = m.links.at(m.LinkIndex("thumb_metacarpal"));
  ASSERT_EQ(meta.visuals[0].type, UrdfGeometry::kSphere);
  EXPECT_LE(2 * meta.visuals[0].dims.x(), 0.025);
  const UrdfJoint& mcp = m.joints.at(m.JointIndex("thumb_mcp_flex"));
  EXPECT_NEAR((meta.visuals[0].X_LC.translation() - mcp.X_PC.translation()).norm(), 0.0, 1e-9);
}

TEST(HandVisuals, NamedMaterialsAndLinksWithoutVisuals) {
  const std::string path = WriteTemp("named.urdf",
                                     "<robot name='x'><material name='red'><color rgba='1 0 0 1'/></material>"
                                     "<link name='a'><visual><geometry><sphere radius='0.01'/></geometry></visual>"
                                     "<visual><geometry><box size='0.1 0.1 0.1'/></geometry>"
                                     "<material name='red'/></visual>"
                                     "<visual><geometry><cylinder radius='0.01' length='0.1'/></geometry>"
                                     "<material name='g'><color rgba='0 0.5 0 1'/></material></visual>"
                                     "<collision><geometry><box size='0.1 0.1 0.1'/></geometry></collision></link>"
                                     "<link name='b'><collision><geometry><box size='0.1 0.1 0.1'/></geometry>"
                                     "</collision></link>"
                                     "<joint name='j' type='fixed'><parent link='a'/><child link='b'/></joint>"
                                     "</robot>");
  const UrdfModel m = LoadUrdf(path);
  const auto& v = m.links[0].visuals;
  ASSERT_EQ(v.size(), 3u);
  EXPECT_EQ(v[0].type, UrdfGeometry::kSphere);
  EXPECT_FALSE(v[0].rgb.has_value());
  ASSERT_TRUE(v[1].rgb.has_value());  // the robot-level material by name
  EXPECT_EQ(*v[1].rgb, Eigen::Vector3f(1, 0, 0));
  EXPECT_EQ(v[1].material, "red");
  ASSERT_TRUE(v[2].rgb.has_value());
  EXPECT_NEAR(v[2].rgb->y(), 0.5f, 1e-6);
  EXPECT_NEAR(v[2].dims.y(), 0.1, 1e-12);
  EXPECT_TRUE(m.links[1].visuals.empty());
  std::filesystem::remove(path);
}

// one line naming the file and the link
void ExpectOneLineError(const std::string& name, const std::string& link_xml, const std::string& what) {
  const std::string path = WriteTemp(name, "<robot name='x'><link name='finger'>" + link_xml + "</link></robot>");
  try {
    LoadUrdf(path);
    ADD_FAILURE() << name << ": no error";
  } catch (const base::InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find("link 'finger'"), std::string::npos) << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
  std::filesystem::remove(path);
}

TEST(HandVisuals, BrokenVisualsGiveOneLine) {
  ExpectOneLineError("sphere.urdf", "<visual><geometry><sphere radius='0'/></geometry></visual>",
                     "visual shape with non-positive size");
  ExpectOneLineError("box.urdf", "<visual><geometry><box size='0.1 -0.1 0.1'/></geometry></visual>",
                     "visual shape with non-positive size");
  ExpectOneLineError("cylinder.urdf", "<visual><geometry><cylinder radius='0.01' length='0'/></geometry></visual>",
                     "visual shape with non-positive size");
  ExpectOneLineError("scale.urdf",
                     "<visual><geometry><mesh filename='" + std::string(GRASPSIM_SOURCE_DIR) +
                         "/models/box_6cm.stl' scale='1 0 1'/></geometry></visual>",
                     "visual shape with non-positive size");
  ExpectOneLineError("rgba.urdf",
                     "<visual><geometry><sphere radius='0.01'/></geometry>"
                     "<material name='m'><color rgba='1 0 2'/></material></visual>",
                     "visual material colour");
}

// a visual mesh that is missing, or a file that is no mesh (the URDF itself), is dropped with one
// warning line naming the URDF and the link (tests/sim/published_urdf_test.cc runs such a hand)
TEST(HandVisuals, MissingOrUnreadableVisualMeshesAreDroppedWithAWarning) {
  for (const auto& [name, file, what] :
       {std::tuple<std::string, std::string, std::string>{"mesh.urdf", "nope_visual.stl",
                                                          "visual mesh 'nope_visual.stl' not found"},
        {"not_mesh.urdf", kHand, "visual mesh '" + kHand + "': '.urdf' is not a mesh format graspsim reads"}}) {
    const std::string path = WriteTemp(name, "<robot name='x'><link name='finger'><visual><geometry><mesh filename='" +
                                                 file + "'/></geometry></visual></link></robot>");
    const UrdfModel m = LoadUrdf(path);
    EXPECT_TRUE(m.links[0].visuals.empty()) << name;
    ASSERT_EQ(m.warnings.size(), 1u) << name;
    EXPECT_NE(m.warnings[0].find(path + ": link 'finger' " + what), std::string::npos) << m.warnings[0];
    EXPECT_EQ(m.warnings[0].find('\n'), std::string::npos) << m.warnings[0];
    std::filesystem::remove(path);
  }
}

// a trial of the pinch-test box: its snapshots carry the visuals
struct Fixture {
  Scene scene = LoadScene(std::string(GRASPSIM_SOURCE_DIR) + "/scenes/pinch_test.yaml");
  std::shared_ptr<const WorldModel> world = WorldModel::Compile(scene);
  TrialResult trial = [this] {
    base::Grasp g;
    g.p = Eigen::Vector3d(-0.03, 0, 0);
    g.t = Eigen::Vector3d(0.03, 0, 0);
    g.normal_p = -Eigen::Vector3d::UnitX();
    g.normal_t = Eigen::Vector3d::UnitX();
    g.angle_rad = M_PI;
    g.width_m = 0.06;
    g.approach = Eigen::Vector3d::UnitZ();
    g.X_CG = base::GraspFrame(g.p, g.t, g.approach);
    TrialParams p = scene.trial;
    p.approach_s = 0.1;
    p.settle_s = 0.1;
    p.pulse_s = 0.05;
    p.analytic = false;
    return RunTrial(*world, g, p);
  }();
};

const Fixture& F() {
  static const Fixture f;
  return f;
}

TEST(HandVisuals, SnapshotsCarryTheVisualsAtTheLinksPoses) {
  const UrdfModel& m = F().world->hand().urdf();
  const TrialSnapshot& s = F().trial.after_close;
  ASSERT_TRUE(s.valid);
  size_t expected = 0;
  for (const UrdfLink& l : m.links) expected += l.visuals.empty() ? l.collisions.size() : l.visuals.size();
  EXPECT_EQ(s.hand_visuals.size(), expected);
  EXPECT_EQ(s.hand_shapes.size(), 16u);  // the collision shapes as before
  // each link's visuals in W sit where its collision box is: the box's pose times the visual's
  // place in the link (X_WL = X_WC * X_LC^-1)
  std::map<int, Eigen::Isometry3d> X_WL;
  for (const ShapeInstance& c : s.hand_shapes) X_WL[c.link] = c.X_W * m.links[c.link].collisions[0].X_LC.inverse();
  size_t checked = 0;
  for (const ShapeInstance& v : s.hand_visuals) {
    const auto it = X_WL.find(v.link);
    if (it == X_WL.end()) continue;  // a knuckle: no collision shape
    const auto& vis = m.links[v.link].visuals;
    const auto same = std::find_if(vis.begin(), vis.end(), [&](const UrdfGeometry& g) {
      return ((it->second * g.X_LC).matrix() - v.X_W.matrix()).norm() < 1e-9 && g.dims == v.dims;
    });
    EXPECT_NE(same, vis.end()) << m.links[v.link].name;
    ++checked;
  }
  EXPECT_GT(checked, 60u);
  const auto pads = HandMaterials(s.hand_visuals);
  ASSERT_EQ(pads.size(), 1u);
  EXPECT_EQ(pads[0].first, "pads");
  EXPECT_EQ(&HandShapesOf(s, HandGeometry::kCollision), &s.hand_shapes);
  EXPECT_EQ(&HandShapesOf(s, HandGeometry::kVisual), &s.hand_visuals);
  EXPECT_EQ(HandGeometryFromString("collision"), HandGeometry::kCollision);
  EXPECT_FALSE(HandGeometryFromString("boxes").has_value());
}

// pixels showing `label`
std::vector<char> Mask(const DepthFrame& f, int label) {
  std::vector<char> m(f.labels.size());
  for (size_t k = 0; k < m.size(); ++k) m[k] = f.labels[k] == label;
  return m;
}

// the mask grown by d pixels (a square neighbourhood)
std::vector<char> Dilate(const std::vector<char>& m, int w, int h, int d) {
  std::vector<char> out(m.size(), 0);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      if (!m[v * w + u]) continue;
      for (int dv = -d; dv <= d; ++dv)
        for (int du = -d; du <= d; ++du) {
          const int uu = u + du, vv = v + dv;
          if (uu >= 0 && vv >= 0 && uu < w && vv < h) out[vv * w + uu] = 1;
        }
    }
  return out;
}

size_t Count(const std::vector<char>& m) { return static_cast<size_t>(std::count(m.begin(), m.end(), 1)); }

// pixels of `a` not in `b`
size_t Outside(const std::vector<char>& a, const std::vector<char>& b) {
  size_t n = 0;
  for (size_t k = 0; k < a.size(); ++k) n += a[k] && !b[k];
  return n;
}

TEST(HandVisuals, VisualPictureDiffersAndLiesInsideTheCollisionSilhouette) {
  const TrialSnapshot& s = F().trial.after_close;
  ASSERT_TRUE(s.valid);
  const int w = 480, h = 360;
  Renderer r(w, h);
  constexpr int kLabel = 7;
  const Eigen::Vector3f grey(0.7f, 0.7f, 0.7f);
  AddHandShapes(r, s.hand_shapes, grey, kLabel);
  // an oblique view of the closed hand (the fingers' backs and the thumb in sight)
  const Camera cam = FramingCamera(r.Bounds(), w, h, Eigen::Vector3d(-0.4, 1.0, -0.5));
  const DepthFrame collision_frame = r.RenderDepthAndLabels(cam);
  const auto collision = Mask(collision_frame, kLabel);
  r.Clear();
  AddHandShapes(r, s.hand_visuals, grey, kLabel);
  const auto visual = Mask(r.RenderDepthAndLabels(cam), kLabel);
  const Image colour = r.RenderColor(cam);
  r.Clear();
  std::vector<ShapeInstance> no_spheres;
  for (const auto& v : s.hand_visuals)
    if (v.type != ShapeInstance::kSphere) no_spheres.push_back(v);
  AddHandShapes(r, no_spheres, grey, kLabel);
  const auto without_spheres = Mask(r.RenderDepthAndLabels(cam), kLabel);

  // 6 mm at the hand's nearest point, in pixels
  const float z_near = *std::min_element(collision_frame.depth_m.begin(), collision_frame.depth_m.end());
  const int d6 = static_cast<int>(std::ceil(cam.fx * 0.006 / z_near));
  size_t differ = 0;
  for (size_t k = 0; k < visual.size(); ++k) differ += visual[k] != collision[k];
  const auto dilated3 = Dilate(collision, w, h, 3), dilated6mm = Dilate(collision, w, h, d6);
  const size_t n_collision = Count(collision), n_visual = Count(visual);
  std::cout << "collision " << n_collision << " px, visual " << n_visual << " px, differing " << differ
            << "; visual outside the collision silhouette + 3 px: " << Outside(visual, dilated3)
            << " (without the spheres " << Outside(without_spheres, dilated3) << "), + 6 mm (" << d6
            << " px): " << Outside(visual, dilated6mm) << "\n";
  EXPECT_GT(n_collision, 5000u);
  EXPECT_GT(n_visual, 0.7 * n_collision);  // the same hand, rounded
  EXPECT_LT(n_visual, n_collision);        // inside the boxes
  EXPECT_GT(differ, 0.05 * n_collision);   // and visibly not the boxes
  // the cylinders, pads and the palm lie inside the boxes; the knuckle spheres fill the notch a bent
  // joint's boxes leave on the back of the finger (up to 5.7 mm at 90°): a few pixels, within 6 mm
  EXPECT_EQ(Outside(without_spheres, dilated3), 0u);
  EXPECT_LT(Outside(visual, dilated3), n_visual / 200);
  EXPECT_EQ(Outside(visual, dilated6mm), 0u);
  // the pads show in their own colour
  const Eigen::Vector3f pad_rgb = HandMaterials(s.hand_visuals).at(0).second;
  EXPECT_GT(pad_rgb.z(), pad_rgb.x());
  size_t bluish = 0;
  for (int k = 0; k < w * h; ++k) {
    const uint8_t* p = &colour.rgb[3 * k];
    bluish += visual[k] && p[2] > p[0] + 40;  // blue well above red: the pad colour shaded
  }
  EXPECT_GT(bluish, 100u);
}

}  // namespace
}  // namespace graspsim::sim
