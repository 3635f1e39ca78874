// The text on the pictures of `graspsim run` and `graspsim snapshot`: a title bar across the top.
#include <gtest/gtest.h>

#include <string>

#include "sim/image_text.h"
#include "sim/render.h"
#include "tests/fixture.h"

namespace graspsim {
namespace {

using graspsim::testing::RunGraspsim;
using graspsim::testing::SourcePath;
using graspsim::testing::TempDir;

sim::Rgb8 At(const sim::Image& img, int u, int v) {
  const uint8_t* p = img.at(u, v);
  return {p[0], p[1], p[2]};
}

// the rows 0..bar-1 hold only the bar colour and the text colour, and enough text pixels to be a title
void ExpectTitleBand(const sim::Image& img, int bar, sim::Rgb8 bar_rgb, sim::Rgb8 ink, const std::string& name) {
  size_t text = 0, other = 0;
  for (int v = 0; v < bar; ++v)
    for (int u = 0; u < img.width; ++u) {
      const sim::Rgb8 c = At(img, u, v);
      text += c == ink;
      other += c != ink && c != bar_rgb;
    }
  EXPECT_EQ(other, 0u) << name;
  EXPECT_GT(text, 300u) << name;  // 30 characters or more of about 20 pixels each
  // the row under the bar is not the bar: the picture starts there
  size_t bar_below = 0;
  for (int u = 0; u < img.width; ++u) bar_below += At(img, u, bar) == bar_rgb;
  EXPECT_LT(bar_below, static_cast<size_t>(img.width)) << name;
}

TEST(ReportPictures, EveryRunPictureHasATitleBarAndTheHandPicturesTheTrial) {
  TempDir tmp;
  const auto r = RunGraspsim("run --out " + tmp.file("o") + " --top 2 --width 320 --height 240 --seed 3 --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // 320x240: text scale 1, the bar 13 + 2 * 3 rows high
  const int bar = sim::TextHeight(1) + 6;
  const sim::Rgb8 light_bar{228, 230, 234}, light_ink{50, 52, 60}, dark_bar{22, 23, 28}, dark_ink{232, 232, 236};
  for (const char* f : {"alignment.png", "grasps.png"})
    ExpectTitleBand(sim::LoadPng(tmp.file(std::string("o/") + f)), bar, light_bar, light_ink, f);
  for (const char* f : {"hand_closed.png", "hand_disturbed.png", "scene.png"}) {
    const sim::Image img = sim::LoadPng(tmp.file(std::string("o/") + f));
    ExpectTitleBand(img, bar, dark_bar, dark_ink, f);
    // the line under the title (the trial, its outcome and slip) starts at the left edge
    size_t ink = 0;
    for (int v = bar; v < 2 * bar; ++v)
      for (int u = 0; u < 120; ++u) ink += At(img, u, v) == dark_ink;
    EXPECT_GT(ink, 100u) << f;
  }
  // grasps.png: the pair numbers "0" and "1" beside the points, below the bar, in the text colour
  const sim::Image grasps = sim::LoadPng(tmp.file("o/grasps.png"));
  size_t ink = 0;
  for (int v = bar; v < grasps.height; ++v)
    for (int u = 0; u < grasps.width; ++u) ink += At(grasps, u, v) == light_ink;
  EXPECT_GT(ink, 200u);  // the legend's labels and the numbers
}

TEST(ReportPictures, SnapshotHasATitleBarUnlessNoLabels) {
  TempDir tmp;
  const std::string mesh = SourcePath("models/paper_object.stl");
  const std::string common = " --width 320 --height 240 --quiet --mesh '" + mesh + "'";
  auto r = RunGraspsim("snapshot --out " + tmp.file("a.png") + common + " --title 'a box from the side, 320x240'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const int bar = sim::TextHeight(1) + 6;
  ExpectTitleBand(sim::LoadPng(tmp.file("a.png")), bar, {228, 230, 234}, {50, 52, 60}, "snapshot");
  r = RunGraspsim("snapshot --out " + tmp.file("b.png") + common + " --no-labels");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const sim::Image plain = sim::LoadPng(tmp.file("b.png"));
  for (int v = 0; v < bar; ++v)
    for (int u = 0; u < plain.width; ++u) ASSERT_EQ(At(plain, u, v), (sim::Rgb8{255, 255, 255})) << u << "," << v;
}

}  // namespace
}  // namespace graspsim
