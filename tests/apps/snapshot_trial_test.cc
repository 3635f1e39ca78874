// graspsim snapshot --scene S --trials trials.json --trial K: any trial drawn at its recorded state.
// The pixels say where the hand and the object are, and they follow the poses in trials.json.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "base/grasp.h"
#include "base/pose.h"
#include "sim/render.h"
#include "tests/camera_json.h"
#include "tests/fixture.h"
#include "tests/grasp_fixture.h"

namespace graspsim {
namespace {

using graspsim::testing::ReadText;
using graspsim::testing::RunGraspsim;
using graspsim::testing::SourcePath;
using graspsim::testing::TempDir;
using graspsim::testing::WriteText;

const std::string kScene = SourcePath("scenes/pinch_test.yaml");

// the 6 cm box of pinch_test.yaml (at 0.5, 0, 1 in W) simulated with two grasps in frame O: pinched
// across x with the palm coming from above (held), and the same pair 20 cm beside the box (no contact)
struct Trials {
  TempDir tmp;
  std::string file = tmp.file("trials.json");
  nlohmann::json doc;
  Trials() {
    base::GraspSet set;
    set.frame = "O";
    set.grasps = {graspsim::testing::PinchGrasp({-0.03, 0, 0}, {0.03, 0, 0}, Eigen::Vector3d::UnitZ()),
                  graspsim::testing::PinchGrasp({-0.03, 0.2, 0}, {0.03, 0.2, 0}, Eigen::Vector3d::UnitZ())};
    WriteText(tmp.file("grasps.json"), base::GraspSetToJson(set).dump(1));
    const auto r = RunGraspsim("simulate --scene '" + kScene + "' --grasps " + tmp.file("grasps.json") + " --out " +
                               file + " --no-wall-time --quiet --threads 2");
    EXPECT_TRUE(r.exit_code == 0) << r.err;
    doc = nlohmann::json::parse(ReadText(file));
  }
};

const Trials& T() {
  static const Trials t;
  return t;
}

sim::Camera CameraOf(const nlohmann::json& out) { return graspsim::testing::CameraFromJson(out["camera"]); }

// the hand's grey (0.75, 0.77, 0.8) under any shading: its channel ratios
bool IsHand(const uint8_t* p) {
  if (p[0] < 30) return false;
  const double g = double(p[1]) / p[0], b = double(p[2]) / p[0];
  return g > 0.99 && g < 1.07 && b > 1.02 && b < 1.13;
}
// the object's orange (0.85, 0.55, 0.15)
bool IsObject(const uint8_t* p) {
  if (p[0] < 40) return false;
  const double g = double(p[1]) / p[0], b = double(p[2]) / p[0];
  return g > 0.55 && g < 0.75 && b < 0.3;
}

// the share of the pixels within 3 px of `p_W`'s projection that pass `test`
double ShareAt(const sim::Image& img, const sim::Camera& cam, const Eigen::Vector3d& p_W, bool (*test)(const uint8_t*)) {
  const Eigen::Vector2d uv = sim::ProjectToPixel(cam, p_W);
  int n = 0, yes = 0;
  for (int dv = -3; dv <= 3; ++dv)
    for (int du = -3; du <= 3; ++du) {
      const int u = static_cast<int>(std::lround(uv.x())) + du, v = static_cast<int>(std::lround(uv.y())) + dv;
      if (u < 0 || v < 0 || u >= img.width || v >= img.height) continue;
      ++n;
      yes += test(img.at(u, v));
    }
  return n ? double(yes) / n : 0.0;
}

size_t Count(const sim::Image& img, bool (*test)(const uint8_t*)) {
  size_t n = 0;
  for (int v = 0; v < img.height; ++v)
    for (int u = 0; u < img.width; ++u) n += test(img.at(u, v));
  return n;
}

Eigen::Vector3d PalmOf(const nlohmann::json& doc, int k, const char* phase = "closed") {
  return base::PoseFromJson(doc["trials"][k]["states"][phase]["X_WH"], "X_WH").translation();
}

TEST(SnapshotTrial, TheHandIsWhereTrialsJsonSaysThePalmIs) {
  TempDir tmp;
  const auto r = RunGraspsim("snapshot --scene '" + kScene + "' --trials " + T().file + " --trial 0 --out " +
                             tmp.file("a.png") + " --width 640 --height 480 --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json out = nlohmann::json::parse(r.out);
  const sim::Camera cam = CameraOf(out);
  const sim::Image img = sim::LoadPng(tmp.file("a.png"));
  EXPECT_GT(ShareAt(img, cam, PalmOf(T().doc, 0), IsHand), 0.8);
  EXPECT_GT(Count(img, IsHand), 2000u);
  EXPECT_GT(Count(img, IsObject), 500u);
  EXPECT_EQ(out["items"][0]["trial"], 0);
  EXPECT_EQ(out["items"][0]["phase"], "closed");
  EXPECT_EQ(out["items"][0]["contacts"], T().doc["trials"][0]["states"]["closed"]["contacts"].size());
  // the title bar and the trial line: the ink of run's dark hand pictures
  size_t ink = 0;
  for (int v = 0; v < 80; ++v)
    for (int u = 0; u < img.width; ++u) {
      const uint8_t* p = img.at(u, v);
      ink += p[0] == 232 && p[1] == 232 && p[2] == 236;
    }
  EXPECT_GT(ink, 1500u);

  // the disturbed state is drawn too
  const auto d = RunGraspsim("snapshot --scene '" + kScene + "' --trials " + T().file + " --trial 0 --phase disturbed" +
                             " --out " + tmp.file("d.png") + " --width 640 --height 480 --quiet --no-labels");
  ASSERT_EQ(d.exit_code, 0) << d.err;
  EXPECT_GT(ShareAt(sim::LoadPng(tmp.file("d.png")), CameraOf(nlohmann::json::parse(d.out)),
                    PalmOf(T().doc, 0, "disturbed"), IsHand),
            0.8);
}

TEST(SnapshotTrial, MovingThePalmInTrialsJsonMovesTheHandInThePicture) {
  TempDir tmp;
  // the same trial with the palm (and so the whole hand) 15 cm along y of W
  nlohmann::json moved = T().doc;
  nlohmann::json& X = moved["trials"][0]["states"]["closed"]["X_WH"];
  X[1][3] = X[1][3].get<double>() + 0.15;
  WriteText(tmp.file("moved.json"), moved.dump(1));
  const Eigen::Vector3d old_palm = PalmOf(T().doc, 0), new_palm = PalmOf(moved, 0);
  const Eigen::Vector3d object =
      base::PoseFromJson(T().doc["trials"][0]["states"]["closed"]["X_WO"], "X_WO").translation();
  // one camera for both pictures: above the box, looking down
  const Eigen::Vector3d mid = 0.5 * (old_palm + new_palm), eye = mid + Eigen::Vector3d(0.02, 0, 0.7);
  char look[256];
  std::snprintf(look, sizeof look, "%.6f,%.6f,%.6f,%.6f,%.6f,%.6f", eye.x(), eye.y(), eye.z(), mid.x(), mid.y(),
                mid.z() - 0.1);
  const std::string common = " --scene '" + kScene + "' --trial 0 --width 640 --height 480 --quiet --no-labels" +
                             " --look-at " + look;
  const auto a = RunGraspsim("snapshot --trials " + T().file + " --out " + tmp.file("a.png") + common);
  const auto b = RunGraspsim("snapshot --trials " + tmp.file("moved.json") + " --out " + tmp.file("b.png") + common);
  ASSERT_EQ(a.exit_code, 0) << a.err;
  ASSERT_EQ(b.exit_code, 0) << b.err;
  const sim::Camera cam = CameraOf(nlohmann::json::parse(a.out));
  EXPECT_TRUE(graspsim::testing::PoseNear(cam.X_WC, CameraOf(nlohmann::json::parse(b.out)).X_WC, 1e-12, 1e-12));
  const sim::Image ia = sim::LoadPng(tmp.file("a.png")), ib = sim::LoadPng(tmp.file("b.png"));
  // the hand where each file says the palm is, and not where the other says
  EXPECT_GT(ShareAt(ia, cam, old_palm, IsHand), 0.8);
  EXPECT_LT(ShareAt(ia, cam, new_palm, IsHand), 0.05);
  EXPECT_GT(ShareAt(ib, cam, new_palm, IsHand), 0.8);
  EXPECT_LT(ShareAt(ib, cam, old_palm, IsHand), 0.05);
  // with the hand moved away the box shows from above at its centre (the palm covered it before)
  EXPECT_GT(ShareAt(ib, cam, object, IsObject), 0.8);
  EXPECT_LT(ShareAt(ia, cam, object, IsObject), 0.2);
  // the object follows its X_WO too: 10 cm along x
  nlohmann::json shifted = moved;
  nlohmann::json& O = shifted["trials"][0]["states"]["closed"]["X_WO"];
  O[0][3] = O[0][3].get<double>() + 0.1;
  WriteText(tmp.file("shifted.json"), shifted.dump(1));
  const auto c = RunGraspsim("snapshot --trials " + tmp.file("shifted.json") + " --out " + tmp.file("c.png") + common);
  ASSERT_EQ(c.exit_code, 0) << c.err;
  const sim::Image ic = sim::LoadPng(tmp.file("c.png"));
  EXPECT_GT(ShareAt(ic, cam, object + Eigen::Vector3d(0.1, 0, 0), IsObject), 0.8);
  EXPECT_LT(ShareAt(ic, cam, object, IsObject), 0.05);
}

TEST(SnapshotTrial, BadInputIsOneLineNamingTheFileAndNothingIsWritten) {
  TempDir tmp;
  const std::string out = tmp.file("x.png");
  const auto expect_refused = [&](const std::string& args, const std::string& file, const std::string& what) {
    const auto r = RunGraspsim("snapshot " + args + " --out " + out + " --width 320 --height 240");
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
    EXPECT_EQ(graspsim::testing::CountLines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(file), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(what), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(out)) << args;
  };
  const std::string scene = " --scene '" + kScene + "'";
  expect_refused(scene + " --trials " + T().file + " --trial 2", T().file,
                 "--trial 2 is out of range: the file has 2 trials (0..1)");
  expect_refused(scene + " --trials " + T().file + " --trial -1", T().file, "out of range");
  // another scene's bytes
  expect_refused(" --scene '" + SourcePath("scenes/space_station.yaml") + "' --trials " + T().file + " --trial 0",
                 T().file, "was written for another scene (scene hash " + T().doc["scene_hash"].get<std::string>());
  // trial 1 found nothing to close on: no disturbed state
  ASSERT_EQ(T().doc["trials"][1]["outcome"], "no_contact");
  expect_refused(scene + " --trials " + T().file + " --trial 1 --phase disturbed", T().file,
                 "trial 1 has no disturbed state: the trial ended before the disturbance (outcome no_contact in close)");
  expect_refused(" --trials " + T().file + " --trial 0", T().file, "--trials needs --scene");
  WriteText(tmp.file("bad.json"), "{\"trials\": [\n");
  expect_refused(scene + " --trials " + tmp.file("bad.json") + " --trial 0", tmp.file("bad.json"), "not valid JSON");
  // states switched off: null
  nlohmann::json none = T().doc;
  none["trials"][0]["states"] = nullptr;
  WriteText(tmp.file("none.json"), none.dump());
  expect_refused(scene + " --trials " + tmp.file("none.json") + " --trial 0", tmp.file("none.json"),
                 "trial 0 has no recorded states");
  // a joint the hand does not have, a pose that is not 4x4
  nlohmann::json joint = T().doc;
  joint["trials"][0]["states"]["closed"]["joints"]["elbow"] = 0.1;
  WriteText(tmp.file("joint.json"), joint.dump());
  expect_refused(scene + " --trials " + tmp.file("joint.json") + " --trial 0", tmp.file("joint.json"),
                 "joint 'elbow' is not a joint of");
  nlohmann::json pose = T().doc;
  pose["trials"][0]["states"]["closed"]["X_WO"] = {1, 2, 3};
  WriteText(tmp.file("pose.json"), pose.dump());
  expect_refused(scene + " --trials " + tmp.file("pose.json") + " --trial 0", tmp.file("pose.json"), "4x4");
}

// --scene alone: the station and its work sensor, where the scene file puts them
bool IsSensor(const uint8_t* p) {  // the sensor's blue (0.2, 0.4, 0.95)
  if (p[2] < 60) return false;
  const double r = double(p[0]) / p[2], g = double(p[1]) / p[2];
  return r < 0.35 && g > 0.3 && g < 0.55;
}

TEST(SnapshotScene, TheStationAndItsSensorAreWhereTheSceneFileSaysTheyAre) {
  TempDir tmp;
  const std::string scene = SourcePath("scenes/space_station.yaml");
  const auto r = RunGraspsim("snapshot --scene '" + scene + "' --out " + tmp.file("s.png") +
                             " --width 640 --height 480 --quiet --no-labels");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json out = nlohmann::json::parse(r.out);
  ASSERT_EQ(out["items"].size(), 1u);
  const Eigen::Isometry3d X_WS = base::PoseFromJson(out["items"][0]["X_WS"], "X_WS");
  const Eigen::Isometry3d X_WO = base::PoseFromJson(out["items"][0]["X_WO_target"], "X_WO_target");
  const sim::Camera cam = CameraOf(out);
  const sim::Image img = sim::LoadPng(tmp.file("s.png"));
  // the sensor's sphere (3 cm) at X_WS, the target orange in the picture, near its projected origin
  EXPECT_GT(ShareAt(img, cam, X_WS.translation(), IsSensor), 0.8);
  EXPECT_GT(Count(img, IsObject), 100u);
  const Eigen::Vector2d uv = sim::ProjectToPixel(cam, X_WO.translation());
  size_t near = 0;
  for (int v = 0; v < img.height; ++v)
    for (int u = 0; u < img.width; ++u)
      if (IsObject(img.at(u, v)) && (Eigen::Vector2d(u, v) - uv).norm() < 100) ++near;
  EXPECT_GT(near, 0.8 * Count(img, IsObject));
  // --scene with --trial but no --trials is refused
  const auto bad = RunGraspsim("snapshot --scene '" + scene + "' --trial 0 --out " + tmp.file("x.png"));
  EXPECT_EQ(bad.exit_code, 2) << bad.err;
  EXPECT_FALSE(std::filesystem::exists(tmp.file("x.png")));
}

}  // namespace
}  // namespace graspsim
