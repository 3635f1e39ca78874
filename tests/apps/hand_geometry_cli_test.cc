// `graspsim run --hand-geometry visual|collision`: what the hand pictures draw of the hand.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>

#include "sim/render.h"
#include "tests/fixture.h"

namespace graspsim {
namespace {

using graspsim::testing::RunGraspsim;
using graspsim::testing::TempDir;

// pixels of the pads' blue (blue well above red and green, as the shaded pad colour 0.32 0.55 0.78)
size_t PadPixels(const sim::Image& img) {
  size_t n = 0;
  for (int v = 0; v < img.height; ++v)
    for (int u = 0; u < img.width; ++u) {
      const uint8_t* p = img.at(u, v);
      n += p[2] > p[0] + 50 && p[2] > p[1] + 15 && p[2] > 90;
    }
  return n;
}

TEST(HandGeometryCli, VisualByDefaultCollisionOnRequest) {
  TempDir tmp;
  const std::string common = " --top 1 --width 320 --height 240 --seed 3 --quiet --no-wall-time";
  auto r = RunGraspsim("run --out " + tmp.file("v") + common);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunGraspsim("run --out " + tmp.file("c") + common + " --hand-geometry collision");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // the physics is the same: the trials are byte-identical
  EXPECT_EQ(testing::ReadText(tmp.file("v/trials.json")), testing::ReadText(tmp.file("c/trials.json")));
  for (const char* f : {"hand_closed.png", "hand_disturbed.png"}) {
    const sim::Image v = sim::LoadPng(tmp.file(std::string("v/") + f));
    const sim::Image c = sim::LoadPng(tmp.file(std::string("c/") + f));
    ASSERT_EQ(v.rgb.size(), c.rgb.size()) << f;
    size_t differ = 0;
    for (size_t k = 0; k < v.rgb.size(); k += 3) differ += v.rgb[k] != c.rgb[k] || v.rgb[k + 2] != c.rgb[k + 2];
    EXPECT_GT(differ, 300u) << f;
    EXPECT_GT(PadPixels(v), 20u) << f;  // the pads in their colour
    EXPECT_LT(PadPixels(c), 5u) << f;   // the collision boxes are grey
  }
  // the pictures that draw no hand are the same
  EXPECT_EQ(testing::ReadText(tmp.file("v/grasps.png")), testing::ReadText(tmp.file("c/grasps.png")));
}

TEST(HandGeometryCli, UnknownValueIsOneLineExit2) {
  TempDir tmp;
  const auto r = RunGraspsim("run --out " + tmp.file("o") + " --hand-geometry boxes --quiet");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--hand-geometry"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(tmp.file("o")));
}

TEST(HandGeometryCli, SnapshotDrawsAHandWithItsVisualsOrItsCollisionShapes) {
  TempDir tmp;
  const std::string common = " --hand " + testing::SourcePath("urdf/nuaa_hand.urdf") +
                             " --hand-joints index_mcp_flex=0.6 --hand-joints thumb_mcp_flex=0.8"
                             " --width 320 --height 240 --quiet --no-labels";
  auto r = RunGraspsim("snapshot --out " + tmp.file("v.png") + common);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunGraspsim("snapshot --out " + tmp.file("c.png") + common + " --hand-geometry collision");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const sim::Image v = sim::LoadPng(tmp.file("v.png")), c = sim::LoadPng(tmp.file("c.png"));
  size_t hand_v = 0, hand_c = 0;  // pixels that are not the white background
  for (size_t k = 0; k < v.rgb.size(); k += 3) {
    hand_v += v.rgb[k] != 255 || v.rgb[k + 1] != 255 || v.rgb[k + 2] != 255;
    hand_c += c.rgb[k] != 255 || c.rgb[k + 1] != 255 || c.rgb[k + 2] != 255;
  }
  EXPECT_GT(hand_c, 3000u);
  EXPECT_LT(hand_v, hand_c);  // rounded, inside the boxes
  EXPECT_GT(hand_v, hand_c * 7 / 10);
  EXPECT_GT(PadPixels(v), 100u);
  EXPECT_EQ(PadPixels(c), 0u);
  // bad input: one line, exit 2, nothing written
  for (const std::string& bad : {std::string(" --hand-joints wrist=1"), std::string(" --hand-joints index_mcp_flex")}) {
    r = RunGraspsim("snapshot --out " + tmp.file("bad.png") + common + bad);
    EXPECT_EQ(r.exit_code, 2) << bad;
    EXPECT_NE(r.err.find("--hand-joints"), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(std::filesystem::exists(tmp.file("bad.png")));
  }
  r = RunGraspsim("snapshot --out " + tmp.file("bad.png") + " --hand-pose 0,0,0,0,0,0 --quiet");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("needs --hand"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace graspsim
