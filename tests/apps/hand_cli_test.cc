// graspsim hand: what graspsim understood of a hand, and the hands that cannot work refused.
// - the NUAA hand, by its URDF and by its hand description file: the same digits (the thumb first,
//   then four fingers, four links each but the thumb's three), roles, frames and reach; hand.png
//   shows both hands (pre-grasp and closed) with thumb and finger colours in each half;
// - a hand made the way published hands are (a massless root, fixed tips) runs, its root flagged;
// - each broken description exits 2 with one line naming the hand and the problem, nothing written.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "sim/render.h"
#include "tests/fixture.h"

namespace graspsim {
namespace {

using testing::ReadText;
using testing::RunGraspsim;
using testing::SourcePath;
using testing::TempDir;
using testing::WriteText;

// pixels of the thumb's colour (magenta) and the fingers' (green) in the left and right half of the
// picture's middle band (the legend sits in the lower left, the title at the top)
struct DigitPixels {
  int thumb[2] = {0, 0}, fingers[2] = {0, 0};
};
DigitPixels CountDigitPixels(const sim::Image& img) {
  DigitPixels c;
  for (int y = img.height / 8; y < img.height * 3 / 4; ++y) {
    for (int x = 0; x < img.width; ++x) {
      const size_t i = 3 * (static_cast<size_t>(y) * img.width + x);
      const int r = img.rgb[i], g = img.rgb[i + 1], b = img.rgb[i + 2];
      const int half = x < img.width / 2 ? 0 : 1;
      if (r > g + 50 && b > g + 40) ++c.thumb[half];
      if (g > r + 40 && g > b + 30) ++c.fingers[half];
    }
  }
  return c;
}

TEST(HandCli, ShowsWhatGraspsimUnderstoodOfTheNuaaHand) {
  TempDir dir;
  for (const std::string& hand : {SourcePath("urdf/nuaa_hand.urdf"), SourcePath("urdf/nuaa_hand.graspsim.yaml")}) {
    const std::string out = dir.file(std::filesystem::path(hand).extension().string().substr(1));
    const auto r = RunGraspsim("hand '" + hand + "' --out '" + out + "' --width 640 --height 480 --quiet");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("thumb        (thumb) thumb_metacarpal thumb_proximal thumb_distal"), std::string::npos)
        << r.out;
    EXPECT_NE(r.out.find("index_dip_flex mimic of index_pip_flex"), std::string::npos) << r.out;
    const nlohmann::json j = nlohmann::json::parse(ReadText(out + "/hand.json"));
    ASSERT_EQ(j["digits"].size(), 5u);
    EXPECT_EQ(j["digits"][0]["name"], "thumb");
    EXPECT_EQ(j["digits"][0]["links"].size(), 3u);
    for (int d = 1; d < 5; ++d) EXPECT_EQ(j["digits"][d]["links"].size(), 4u) << d;
    EXPECT_EQ(j["problems"].size(), 0u);
    EXPECT_NEAR(j["grasp_frame"]["X_HG"][2][3].get<double>(), 0.070, 1e-12);
    EXPECT_EQ(j["pinch"]["max_width_m"].get<double>(), 0.035);
    // every digit comes within the opening of G while closing (the NUAA hand: 28-50 mm)
    for (const auto& [name, d] : j["reach"]["nearest_to_G_m"].items()) {
      EXPECT_GT(d.get<double>(), 0.0) << name;
      EXPECT_LT(d.get<double>(), 0.1) << name;
    }
    int closing = 0;
    for (const auto& jn : j["joints"])
      if (jn["role"].get<std::string>().rfind("close", 0) == 0) ++closing;
    EXPECT_EQ(closing, 10);
    // the picture: the pre-grasp on the left and the closed hand on the right, thumb and fingers in each
    const sim::Image img = sim::LoadPng(out + "/hand.png");
    EXPECT_EQ(img.width, 640);
    const DigitPixels c = CountDigitPixels(img);
    for (int half = 0; half < 2; ++half) {
      EXPECT_GT(c.thumb[half], 100) << half;
      EXPECT_GT(c.fingers[half], 100) << half;
    }
  }
}

TEST(HandCli, APublishedStyleHandRunsWithItsMasslessRootFlagged) {
  TempDir dir;
  std::string text = ReadText(SourcePath("urdf/nuaa_hand.urdf"));
  const auto palm = text.find("<link name=\"palm\">");
  const auto a = text.find("<inertial>", palm), b = text.find("</inertial>", palm) + 11;
  text.erase(a, b - a);
  WriteText(dir.file("hand.urdf"), text);
  const auto r = RunGraspsim("hand '" + dir.file("hand.urdf") + "' --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("link 'palm' has no mass"), std::string::npos) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["masses"][0]["link"], "palm");
  ASSERT_EQ(j["masses"][0]["flags"].size(), 1u);
  EXPECT_NE(j["masses"][0]["flags"][0].get<std::string>().find("clamped"), std::string::npos);
}

// one line naming the hand and the problem; exit 2; no output folder made
void ExpectRefused(const std::string& hand, const std::string& what) {
  TempDir dir;
  const auto r = RunGraspsim("hand '" + hand + "' --out '" + dir.file("out") + "'");
  EXPECT_EQ(r.exit_code, 2) << hand << ": " << r.out << r.err;
  EXPECT_NE(r.err.find(hand), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(what), std::string::npos) << r.err;
  EXPECT_EQ(testing::CountLines(r.err), 1) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir.file("out/hand.json")));
  EXPECT_FALSE(std::filesystem::exists(dir.file("out/hand.png")));
}

TEST(HandCli, HandsThatCannotWorkAreRefusedWithOneLine) {
  TempDir dir;
  const std::string nuaa = ReadText(SourcePath("urdf/nuaa_hand.urdf"));
  const std::string sidecar = ReadText(SourcePath("urdf/nuaa_hand.graspsim.yaml"));
  WriteText(dir.file("nuaa_hand.urdf"), nuaa);
  const auto edited = [&](const std::string& name, const std::string& from, const std::string& to) {
    std::string y = sidecar;
    y.replace(y.find(from), from.size(), to);
    WriteText(dir.file(name), y);
    return dir.file(name);
  };
  // a URDF without a description
  std::string bare = nuaa;
  bare.erase(bare.find("<graspsim"), bare.find("</graspsim>") + 11 - bare.find("<graspsim"));
  WriteText(dir.file("bare.urdf"), bare);
  ExpectRefused(dir.file("bare.urdf"), "has no hand description");
  // a thumb whose prefix names no link (the element's rule)
  std::string thumbless = nuaa;
  thumbless.replace(thumbless.find("thumb=\"thumb\""), 13, "thumb=\"thumbx\"");
  thumbless.erase(thumbless.find("<pinch"),
                  thumbless.find("</pinch>") + 8 - thumbless.find("<pinch"));  // (it drives the thumb)
  WriteText(dir.file("thumbless.urdf"), thumbless);
  ExpectRefused(dir.file("thumbless.urdf"), "the thumb 'thumbx' has no links");
  // a closing joint that opens at its upper limit
  ExpectRefused(
      edited("stuck.graspsim.yaml", "{close: index_mcp_flex, open: 0.9}", "{close: index_mcp_flex, open: 2.0}"),
      "the closing joint 'index_mcp_flex' has no range to close through");
  // a grasp frame half a metre above the palm
  ExpectRefused(edited("far.graspsim.yaml", "grasp_frame: grasp_frame", "grasp_frame: {link: palm, xyz: [0, 0, 0.5]}"),
                "is out of reach: no link of the thumb comes closer than");
}

}  // namespace
}  // namespace graspsim
