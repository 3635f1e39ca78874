// run's hand pictures explain the verdict: the thumb and the fingers opposing it are both seen, each in
// its colour, and a force mark sits on every contact (projected with the camera that report.json gives).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sim/image_text.h"
#include "sim/render.h"
#include "tests/camera_json.h"
#include "tests/fixture.h"

namespace graspsim {
namespace {

using graspsim::testing::ReadText;
using graspsim::testing::RunGraspsim;
using graspsim::testing::SourcePath;
using graspsim::testing::TempDir;

// the colours of the pictures (pipeline/report.cc): thumb magenta, fingers green, forces yellow; a
// pixel of a shaded surface keeps its hue. The legend (lower left corner, under 40 % of the width and
// 25 % of the height at 1280 x 960) shows the same colours and is left out; the camera centres the
// object and the hand.
enum Kind { kOther, kThumb, kFingers, kForce };

bool InLegend(const sim::Image& img, int u, int v) { return u < 0.4 * img.width && v > 0.75 * img.height; }

Kind KindOf(const uint8_t* p) {
  const int r = p[0], g = p[1], b = p[2];
  if (r > 200 && g > 160 && b < 90) return kForce;
  if (r > g + 50 && b > g + 40) return kThumb;
  if (g > r + 40 && g > b + 25) return kFingers;
  return kOther;
}

struct Census {
  size_t thumb = 0, fingers = 0, force = 0;
};

Census Count(const sim::Image& img) {
  Census c;
  for (int v = 0; v < img.height; ++v)
    for (int u = 0; u < img.width; ++u) {
      const Kind k = InLegend(img, u, v) ? kOther : KindOf(img.at(u, v));
      c.thumb += k == kThumb;
      c.fingers += k == kFingers;
      c.force += k == kForce;
    }
  return c;
}

// a force-coloured pixel within r pixels of (u, v)
bool ForceNear(const sim::Image& img, const Eigen::Vector2d& px, int r) {
  const int u0 = static_cast<int>(std::lround(px.x())), v0 = static_cast<int>(std::lround(px.y()));
  for (int v = v0 - r; v <= v0 + r; ++v)
    for (int u = u0 - r; u <= u0 + r; ++u)
      if (u >= 0 && v >= 0 && u < img.width && v < img.height && KindOf(img.at(u, v)) == kForce) return true;
  return false;
}

void ExpectBothDigitsAndForces(const std::string& scene) {
  TempDir tmp;
  const std::string out = tmp.file("o");
  const auto r = RunGraspsim("run " + (scene.empty() ? std::string() : "'" + SourcePath(scene) + "' ") + "--out " +
                             out + " --top 1 --quiet");
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 3) << r.err;
  const nlohmann::json report = nlohmann::json::parse(ReadText(out + "/report.json"));
  const nlohmann::json trials = nlohmann::json::parse(ReadText(out + "/trials.json"));
  const int shown = report["verdict"]["best_trial"].is_number() ? report["verdict"]["best_trial"].get<int>() : 0;
  for (const auto& [file, state] : {std::pair{"hand_closed", "closed"}, std::pair{"hand_disturbed", "disturbed"}}) {
    const sim::Image img = sim::LoadPng(out + "/" + file + ".png");
    const Census c = Count(img);
    SCOPED_TRACE(scene + " " + file + ": thumb " + std::to_string(c.thumb) + ", fingers " + std::to_string(c.fingers) +
                 ", force " + std::to_string(c.force) + " pixels");
    // the default 1280 x 960 = 1.2 M pixels: each digit group covers at least 0.1 % of the picture
    EXPECT_GT(c.thumb, 1200u);
    EXPECT_GT(c.fingers, 1200u);
    EXPECT_GT(c.force, 400u);  // the arrows and the contact dots
    // every hand contact of the state drawn projects onto a force mark (a dot, or an arrow's tip); a
    // digit's label may cover one of them
    const sim::Camera cam = graspsim::testing::CameraFromJson(report["stages"]["snapshots"]["images"][file]);
    size_t contacts = 0, marked = 0;
    for (const auto& k : trials["trials"][shown]["states"][state]["contacts"]) {
      if (k["body"].get<std::string>().rfind("hand link", 0) != 0) continue;
      ++contacts;
      const Eigen::Vector3d p(k["p_W"][0], k["p_W"][1], k["p_W"][2]);
      marked += ForceNear(img, sim::ProjectToPixel(cam, p), 4);
    }
    EXPECT_GE(contacts, 2u);
    EXPECT_GE(marked, contacts * 3 / 4) << marked << " of " << contacts << " contacts marked";
  }
}

TEST(HandPictures, DefaultSceneShowsTheThumbTheFingersAndTheirForces) { ExpectBothDigitsAndForces(""); }

TEST(HandPictures, PinchSceneShowsTheThumbTheFingersAndTheirForces) {
  ExpectBothDigitsAndForces("scenes/pinch_test.yaml");
}

}  // namespace
}  // namespace graspsim
