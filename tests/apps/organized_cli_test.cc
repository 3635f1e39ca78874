// Organized clouds on the command line: `view` writes the sensor's whole image
// (WIDTH x HEIGHT, NaN where a pixel has no return), the commands that read a
// view take it, and a PCD whose POINTS is not WIDTH x HEIGHT is one line, exit 2.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "planner/cloud.h"
#include "tests/fixture.h"

namespace graspsim {
namespace {

using graspsim::testing::CountLines;
using graspsim::testing::ReadText;
using graspsim::testing::RunGraspsim;
using graspsim::testing::SourcePath;
using graspsim::testing::TempDir;
using graspsim::testing::WriteText;

std::string Quote(const std::string& s) { return "'" + s + "'"; }

size_t Finite(const base::PointCloud& c) {
  size_t n = 0;
  for (const auto& p : c.points) n += p.allFinite();
  return n;
}

// the header of a PCD file (up to DATA)
std::string Header(const std::string& path) {
  const std::string text = ReadText(path);
  return text.substr(0, text.find("DATA"));
}

TEST(OrganizedCli, APcdWhosePointsAreNotWidthTimesHeightIsOneLineNamingTheFile) {
  TempDir tmp;
  const std::string bad = tmp.file("bad.pcd");
  WriteText(bad,
            "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 512\nHEIGHT 424\nPOINTS 1000\n"
            "DATA binary\n" +
                std::string(12 * 1000, '\0'));
  for (const std::string& args :
       {"plan --cloud " + Quote(bad) + " --out " + Quote(tmp.file("g.json")), "inspect " + Quote(bad)}) {
    const auto r = RunGraspsim(args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
    EXPECT_EQ(CountLines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(bad + ": PCD header: WIDTH 512 x HEIGHT 424 = 217088 but POINTS 1000"), std::string::npos)
        << r.err;
  }
}

// a 6 cm box's model and its partial view, written as a list and as the whole image
class OrganizedViews : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    const std::string mesh = Quote(SourcePath("models/box_6cm.stl"));
    const auto scan = RunGraspsim("scan --mesh " + mesh + " --out " + Quote(File("model.pcd")) + " --quiet");
    ASSERT_EQ(scan.exit_code, 0) << scan.err;
    const std::string view = "view --mesh " + mesh + " --pose 0.01,0,0.7,20,30,0 --quiet --out ";
    const auto list = RunGraspsim(view + Quote(File("list.pcd")));
    ASSERT_EQ(list.exit_code, 0) << list.err;
    const auto image = RunGraspsim(view + Quote(File("image.pcd")) + " --organized");
    ASSERT_EQ(image.exit_code, 0) << image.err;
    list_json_ = new nlohmann::json(nlohmann::json::parse(list.out));
    image_json_ = new nlohmann::json(nlohmann::json::parse(image.out));
  }
  static void TearDownTestSuite() {
    delete list_json_;
    delete image_json_;
    delete dir_;
  }
  static std::string File(const std::string& name) { return dir_->file(name); }
  static TempDir* dir_;
  static nlohmann::json* list_json_;
  static nlohmann::json* image_json_;
};
TempDir* OrganizedViews::dir_ = nullptr;
nlohmann::json* OrganizedViews::list_json_ = nullptr;
nlohmann::json* OrganizedViews::image_json_ = nullptr;

TEST_F(OrganizedViews, TheWholeImageHoldsTheListsPointsInPixelOrder) {
  EXPECT_NE(Header(File("image.pcd")).find("\nWIDTH 512\nHEIGHT 424\n"), std::string::npos)
      << Header(File("image.pcd"));
  EXPECT_NE(Header(File("list.pcd")).find("\nHEIGHT 1\n"), std::string::npos);
  EXPECT_EQ((*image_json_)["organized"]["width"], 512);
  EXPECT_EQ((*image_json_)["organized"]["height"], 424);
  EXPECT_FALSE(list_json_->contains("organized"));
  const base::PointCloud image = LoadCloud(File("image.pcd")), list = LoadCloud(File("list.pcd"));
  ASSERT_TRUE(base::IsOrganized(image));
  EXPECT_EQ(image.size(), 512u * 424u);
  EXPECT_FALSE(base::IsOrganized(list));
  EXPECT_EQ(list.size(), (*list_json_)["points"].get<size_t>());
  EXPECT_EQ((*image_json_)["points"], (*list_json_)["points"]);  // "points": the returns, either way
  ASSERT_EQ(Finite(image), list.size());
  size_t k = 0;
  for (const auto& p : image.points)
    if (p.allFinite()) {
      ASSERT_EQ(p, list.points[k++]);
    }
}

TEST_F(OrganizedViews, ReadersOfAViewTakeTheWholeImage) {
  // align skips the pixels without a return: the same alignment as from the list
  auto align = [&](const std::string& view) {
    const auto r = RunGraspsim("align --model " + Quote(File("model.pcd")) + " --view " + Quote(File(view)) +
                               " --out " + Quote(File(view + ".json")) + " --no-wall-time --quiet");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return nlohmann::json::parse(ReadText(File(view + ".json")));
  };
  const auto a = align("list.pcd"), b = align("image.pcd");
  EXPECT_EQ(a["transform"], b["transform"]);
  // inspect counts the pixels without a return as non-finite points
  const auto r = RunGraspsim("inspect " + Quote(File("image.pcd")));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["points"], 512 * 424);
  EXPECT_EQ(j["nonfinite_points"].get<size_t>(), 512u * 424u - (*list_json_)["points"].get<size_t>());
  // plan takes the image: integral-image normals facing the sensor, the
  // pixels without a return skipped, grasp indices are pixels with a return
  const auto planned =
      RunGraspsim("plan --cloud " + Quote(File("image.pcd")) + " --quiet --out " + Quote(File("g.json")));
  ASSERT_TRUE(planned.exit_code == 0 || planned.exit_code == 3) << planned.err;
  const auto g = nlohmann::json::parse(ReadText(File("g.json")));
  EXPECT_EQ(g["normals"], "image");
  const base::PointCloud image = LoadCloud(File("image.pcd"));
  for (const auto& grasp : g["grasps"]) {
    const int p = grasp["index_p"].get<int>(), t = grasp["index_t"].get<int>();
    ASSERT_TRUE(image.points.at(p).allFinite());
    ASSERT_TRUE(image.points.at(t).allFinite());
    for (int k = 0; k < 3; ++k) EXPECT_FLOAT_EQ(grasp["p"][k].get<float>(), image.points[p][k]);
  }
  // with --drop-nonfinite the same (an image keeps its pixels)
  const auto dropped = RunGraspsim("plan --cloud " + Quote(File("image.pcd")) + " --drop-nonfinite --quiet --out " +
                                   Quote(File("g2.json")) + " --no-wall-time");
  EXPECT_EQ(dropped.exit_code, planned.exit_code) << dropped.err;
  // the list of returns gets radius normals oriented by MST
  const auto list = RunGraspsim("plan --cloud " + Quote(File("list.pcd")) + " --quiet --out " + Quote(File("g3.json")));
  ASSERT_TRUE(list.exit_code == 0 || list.exit_code == 3) << list.err;
  EXPECT_EQ(nlohmann::json::parse(ReadText(File("g3.json")))["normals"], "mst");
}

TEST(OrganizedCli, OrganizedNeedsAPcdAndTheSceneViewIsTheWholeImage) {
  TempDir tmp;
  const auto ply = RunGraspsim("view --mesh " + Quote(SourcePath("models/box_6cm.stl")) +
                               " --pose 0,0,0.7,0,0,0 --organized --out " + Quote(tmp.file("v.ply")));
  EXPECT_EQ(ply.exit_code, 2);
  EXPECT_EQ(CountLines(ply.err), 1) << ply.err;
  EXPECT_NE(ply.err.find("v.ply"), std::string::npos) << ply.err;

  const auto scene = RunGraspsim("view --scene " + Quote(SourcePath("scenes/space_station.yaml")) + " --out " +
                                 Quote(tmp.file("scene.pcd")) + " --quiet");
  ASSERT_EQ(scene.exit_code, 0) << scene.err;
  const auto j = nlohmann::json::parse(scene.out);
  EXPECT_EQ(j["width"], 512);
  EXPECT_EQ(j["height"], 424);
  EXPECT_NE(Header(tmp.file("scene.pcd")).find("\nWIDTH 512\nHEIGHT 424\n"), std::string::npos);
  const base::PointCloud c = LoadCloud(tmp.file("scene.pcd"));
  EXPECT_TRUE(base::IsOrganized(c));
  EXPECT_EQ(Finite(c), j["scene_points"].get<size_t>());
}

}  // namespace
}  // namespace graspsim
