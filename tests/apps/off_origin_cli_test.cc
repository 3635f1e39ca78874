// Parts off their origin (issue 36): a CAD part whose file origin lies 0.58 m from the part is a
// pose fact, not a unit problem. `graspsim run` keeps the origin (with a warning), scans the part
// centred on its bounding box, measures the alignment error at the part, and holds; with the
// scene key origin: bbox the run is the centred part's run.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "sim/mesh.h"
#include "tests/fixture.h"

namespace graspsim {
namespace {

using graspsim::testing::ReadText;
using graspsim::testing::RunGraspsim;
using graspsim::testing::SourcePath;
using graspsim::testing::TempDir;

const Eigen::Vector3d kOffset(0.45, -0.2, 0.3);  // 0.577 m: the scan refused it before

// the pinch scene with its 6 cm box as `mesh`, origin key `origin`, the box where the bundled scene has it
std::string Scene(const std::string& mesh, const std::string& origin, const Eigen::Vector3d& xyz) {
  char pose[120];
  std::snprintf(pose, sizeof pose, "[%.17g, %.17g, %.17g]", xyz.x(), xyz.y(), xyz.z());
  return "world: {gravity: [0, 0, 0], time_step: 0.0005, solver_iterations: 100, warm_start: true}\n"
         "hand: {urdf: " +
         SourcePath("urdf/nuaa_hand.urdf") +
         "}\n"
         "objects:\n"
         "  - name: box_6cm\n"
         "    mesh: " +
         mesh + "\n" + (origin.empty() ? "" : "    origin: " + origin + "\n") + "    pose: {xyz: " + pose +
         ", rpy_deg: [0, 0, 0]}\n"
         "    mass: 0.2\n"
         "    friction: 0.5\n"
         "    target: true\n"
         "obstacles:\n"
         "  - {name: wall, box: [0.02, 1.0, 1.0], pose: {xyz: [0.5, 0.0, 0.8], rpy_deg: [0, 90, 0]}}\n"
         "trial: {linear_accel: 2.0, angular_accel: 20.0, tolerance: {translation_m: 0.01, rotation_deg: 10}}\n";
}

std::vector<std::string> Outcomes(const std::string& trials_json) {
  std::vector<std::string> out;
  const nlohmann::json doc = nlohmann::json::parse(ReadText(trials_json));  // alive while the loop reads it
  for (const auto& t : doc.at("trials")) out.push_back(t.at("outcome"));
  return out;
}

TEST(OffOriginPart, RunsEndToEndAndHoldsWhereTheCentredPartDoes) {
  TempDir tmp;
  const sim::TriangleMesh box = sim::LoadMesh(SourcePath("models/box_6cm.stl"));
  sim::SaveMeshStl(tmp.file("far.stl"), sim::TransformMesh(box, Eigen::Isometry3d(Eigen::Translation3d(kOffset))));
  const Eigen::Vector3d where(0.5, 0.0, 1.0);
  graspsim::testing::WriteText(tmp.file("centred.yaml"), Scene(SourcePath("models/box_6cm.stl"), "", where));
  // the file's origin kept: the pose places that origin so that the part sits where the centred one does
  graspsim::testing::WriteText(tmp.file("far.yaml"), Scene(tmp.file("far.stl"), "", where - kOffset));
  graspsim::testing::WriteText(tmp.file("far_bbox.yaml"), Scene(tmp.file("far.stl"), "bbox", where));
  const std::string args = " --top 5 --width 160 --height 120 --seed 1";
  const auto centred = RunGraspsim("run " + tmp.file("centred.yaml") + " --out " + tmp.file("c") + args);
  const auto far = RunGraspsim("run " + tmp.file("far.yaml") + " --out " + tmp.file("f") + args);
  const auto bbox = RunGraspsim("run " + tmp.file("far_bbox.yaml") + " --out " + tmp.file("b") + args);
  ASSERT_EQ(centred.exit_code, 0) << centred.err;
  ASSERT_EQ(far.exit_code, 0) << far.err;  // before: exit 2, "mesh reaches 0.578 m from its origin ... (check --scale)"
  ASSERT_EQ(bbox.exit_code, 0) << bbox.err;
  // the origin is a pose fact: one warning saying so, none about units
  EXPECT_NE(far.err.find("the mesh's origin lies 0.577 m from the centre of its bounding box"), std::string::npos)
      << far.err;
  EXPECT_NE(far.err.find("origin: bbox"), std::string::npos) << far.err;
  std::istringstream lines(far.err);
  for (std::string line; std::getline(lines, line);)
    if (line.find("warning") != std::string::npos) {
      EXPECT_EQ(line.find("scale"), std::string::npos) << line;
    }
  EXPECT_EQ(bbox.err.find("origin lies"), std::string::npos) << bbox.err;
  // the alignment's error is measured at the part: within tolerance, a few mm at most
  const auto a = nlohmann::json::parse(ReadText(tmp.file("f/alignment.json"))).at("error");
  EXPECT_TRUE(a.at("within_tolerance").get<bool>()) << a.dump();
  EXPECT_LT(a.at("translation_m").get<double>(), 0.005) << a.dump();
  // re-centred at its box, the part is the centred part: the same outcomes, grasp by grasp
  const auto oc = Outcomes(tmp.file("c/trials.json")), of = Outcomes(tmp.file("f/trials.json")),
             ob = Outcomes(tmp.file("b/trials.json"));
  EXPECT_EQ(ob, oc);
  // kept at its origin, the cube aligns to another of its symmetric poses, so the grasps are others;
  // it holds as often as the centred part
  auto held = [](const std::vector<std::string>& v) { return std::count(v.begin(), v.end(), "held"); };
  auto text = [](const std::vector<std::string>& v) {
    std::string t;
    for (const auto& s : v) t += s + " ";
    return t;
  };
  EXPECT_GE(held(oc), 1) << text(oc) << "\n" << centred.err;
  EXPECT_GE(held(of), held(oc) - 1);
}

}  // namespace
}  // namespace graspsim
