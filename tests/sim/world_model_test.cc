// The compiled world model: trials on a shared model equal trials on a fresh one, a concave target is
// decomposed once for many trials and every mesh is loaded once, and the friction model is Bullet's.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "base/error.h"
#include "base/grasp.h"
#include "sim/collision_shapes.h"
#include "sim/render.h"
#include "sim/scene.h"
#include "sim/scene_render.h"
#include "sim/trial.h"
#include "sim/world_model.h"
#include "tests/fixture.h"
#include "tests/grasp_fixture.h"

namespace graspsim::sim {
namespace {

using graspsim::testing::SourcePath;
using graspsim::testing::TempDir;
using graspsim::testing::WriteText;
using graspsim::testing::PinchGrasp;


// the 6 cm box of pinch_test.yaml pinched across x from above
base::Grasp BoxPinch() { return PinchGrasp({-0.03, 0, 0}, {0.03, 0, 0}, Eigen::Vector3d::UnitZ()); }

TrialParams ShortParams(const Scene& scene) {
  TrialParams p = scene.trial;
  p.approach_s = 0.1;
  p.settle_s = 0.1;
  return p;
}

std::string Json(const TrialResult& r) { return TrialToJson(r, false).dump(); }
// the same without the grasp's index in the input
std::string JsonNoIndex(const TrialResult& r) {
  nlohmann::json j = TrialToJson(r, false);
  j.erase("index");
  return j.dump();
}

long Loads() { return GetCompileCounters().mesh_loads; }
long Decompositions() { return GetCompileCounters().decompositions; }

TEST(WorldModel, TrialOnASharedModelEqualsATrialOnAFreshModel) {
  const Scene scene = LoadScene(SourcePath("scenes/pinch_test.yaml"));
  const TrialParams p = ShortParams(scene);
  const auto world = WorldModel::Compile(scene);
  const TrialResult first = RunTrial(*world, BoxPinch(), p);
  const TrialResult second = RunTrial(*world, BoxPinch(), p);
  const TrialResult fresh = RunTrial(*WorldModel::Compile(scene), BoxPinch(), p);
  EXPECT_EQ(first.outcome, Outcome::kHeld) << first.detail;
  EXPECT_GT(first.steps, 500);
  EXPECT_EQ(Json(first), Json(second));
  EXPECT_EQ(Json(first), Json(fresh));
  // and on two threads sharing the model
  const auto both = RunTrials(*world, {BoxPinch(), BoxPinch()}, p, 2);
  for (const auto& r : both) EXPECT_EQ(JsonNoIndex(r), JsonNoIndex(first)) << r.index;
}

TEST(WorldModel, CompileHoldsTheSceneGeometry) {
  const Scene scene = LoadScene(SourcePath("scenes/space_station.yaml"));
  const long loads0 = Loads(), dec0 = Decompositions();
  const auto world = WorldModel::Compile(scene);
  EXPECT_EQ(Loads() - loads0, 1);  // the ORU box; the hand has no mesh, the obstacles are primitives
  EXPECT_EQ(Decompositions() - dec0, 1);
  ASSERT_EQ(world->objects().size(), 1u);
  EXPECT_EQ(world->target().name, "oru_box");
  EXPECT_DOUBLE_EQ(world->target().mass_kg, 0.8);
  EXPECT_EQ(world->target().convex, world->target().decomposition == "hull");
  EXPECT_FALSE(world->target().parts_B.empty());
  ASSERT_EQ(world->obstacles().size(), 4u);
  // boxes and cylinders tessellated for drawing: a box is 12 triangles
  EXPECT_EQ(world->obstacles()[0].mesh.triangles.size(), 12u);
  EXPECT_GT(world->obstacles()[2].mesh.triangles.size(), 48u);
  EXPECT_TRUE(world->obstacles()[0].parts.empty());
}

TEST(WorldModel, HandWithoutDescriptionIsRejectedAtCompile) {
  TempDir tmp;
  const std::string urdf = tmp.file("plain.urdf");
  WriteText(urdf,
            "<robot name=\"r\"><link name=\"a\"><inertial><mass value=\"1\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" "
            "iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link></robot>\n");
  const Scene scene = LoadScene(SourcePath("scenes/pinch_test.yaml"));
  const long loads0 = Loads();
  try {
    WorldModel::Compile(scene, HandModel::Load(urdf));
    ADD_FAILURE() << "no error";
  } catch (const base::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(urdf), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("no <graspsim> hand description"), std::string::npos) << e.what();
  }
  EXPECT_EQ(Loads(), loads0);  // checked before any mesh is read
}

// A U of three boxes (the base bar along x, two uprights along +y standing on it), 12 cm wide: hull
// about 1.5x its volume. The uprights share no vertex or edge with the bar, so the mesh stays closed
// when LoadMesh welds equal vertices. Frame O at the middle of the base bar.
TriangleMesh UShape() {
  TriangleMesh u = MakeBox(Eigen::Vector3d(0.12, 0.03, 0.03));
  for (double x : {-0.043, 0.043}) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation() = Eigen::Vector3d(x, 0.045, 0.0);
    AppendMesh(u, TransformMesh(MakeBox(Eigen::Vector3d(0.03, 0.06, 0.028)), X));
  }
  return u;
}

TEST(WorldModel, ConcaveTargetIsDecomposedOnceForManyTrialsAndEveryMeshLoadedOnce) {
  TempDir tmp;
  SaveMeshStl(tmp.file("u.stl"), UShape());
  const std::string scene_path = tmp.file("u.yaml");
  WriteText(scene_path, "hand: {urdf: " + SourcePath("urdf/nuaa_hand.urdf") +
                            "}\n"
                            "objects:\n"
                            "  - name: u_part\n"
                            "    mesh: u.stl\n"
                            "    pose: {xyz: [0, 0, 1], rpy_deg: [0, 0, 0]}\n"
                            "    mass: 0.1\n"
                            "    friction: 0.6\n"
                            "obstacles:\n"
                            "  - name: far_block\n"
                            "    mesh: " +
                            SourcePath("models/box_6cm.stl") +
                            "\n"
                            "    pose: {xyz: [2, 0, 0]}\n");
  const Scene scene = LoadScene(scene_path);
  const long loads0 = Loads(), dec0 = Decompositions();
  base::Diagnostics diag;
  const auto world = WorldModel::Compile(scene, &diag);
  EXPECT_EQ(Loads() - loads0, 2);  // the U and the mesh obstacle
  EXPECT_EQ(Decompositions() - dec0, 2);  // the U and the mesh obstacle, once each
  EXPECT_TRUE(diag.warnings().empty());
  const BodyModel& u = world->target();
  EXPECT_FALSE(u.convex);
  EXPECT_GT(u.hull_volume_ratio, 1.3);
  EXPECT_LT(u.hull_volume_ratio, 1.7);
  EXPECT_EQ(u.decomposition, "vhacd");
  EXPECT_GE(u.parts_B.size(), 2u);
  ASSERT_EQ(world->obstacles()[0].parts.size(), 1u);  // a convex block: its hull
  EXPECT_EQ(world->obstacles()[0].parts[0].size(), world->obstacles()[0].mesh.vertices.size());

  // three trials on two threads: pinch either upright across x from above, the left one from below
  const std::vector<base::Grasp> grasps = {PinchGrasp({0.028, 0.05, 0}, {0.058, 0.05, 0}, Eigen::Vector3d::UnitZ()),
                                           PinchGrasp({-0.028, 0.05, 0}, {-0.058, 0.05, 0}, Eigen::Vector3d::UnitZ()),
                                           PinchGrasp({-0.028, 0.05, 0}, {-0.058, 0.05, 0}, -Eigen::Vector3d::UnitZ())};
  const long loads1 = Loads(), dec1 = Decompositions();
  const auto trials = RunTrials(*world, grasps, ShortParams(scene), 2);
  ASSERT_EQ(trials.size(), 3u);
  for (const auto& r : trials) {
    EXPECT_GT(r.steps, 100) << Json(r);  // really simulated
    EXPECT_NE(r.outcome, Outcome::kUnstable) << Json(r);
  }
  // drawing the scene reads no file either
  Renderer renderer(64, 48);
  AddSceneToRenderer(renderer, *world, SceneDrawOptions{});
  EXPECT_EQ(Loads() - loads1, 0);
  EXPECT_EQ(Decompositions() - dec1, 0);
}

TEST(WorldModel, HandLinkMeshesAreLoadedOnceAtCompile) {
  // the NUAA hand with its palm box replaced by the same box as a mesh
  TempDir tmp;
  SaveMeshStl(tmp.file("palm.stl"), MakeBox(Eigen::Vector3d(0.105, 0.085, 0.025)));
  std::string urdf = graspsim::testing::ReadText(SourcePath("urdf/nuaa_hand.urdf"));
  const std::string box = "<collision><origin xyz=\"0 0 0\" rpy=\"0 0 0\"/><geometry><box size=\"0.105 0.085 0.025\"/>";
  const auto at = urdf.find(box);
  ASSERT_NE(at, std::string::npos);
  urdf.replace(at, box.size(),
               "<collision><origin xyz=\"0 0 0\" rpy=\"0 0 0\"/><geometry><mesh filename=\"palm.stl\"/>");
  WriteText(tmp.file("hand.urdf"), urdf);
  Scene scene = LoadScene(SourcePath("scenes/pinch_test.yaml"));
  scene.hand_urdf = tmp.file("hand.urdf");
  const long loads0 = Loads();
  const auto world = WorldModel::Compile(scene);
  EXPECT_EQ(Loads() - loads0, 2);  // the box and the palm
  const int palm = world->hand().urdf().LinkIndex("palm");
  ASSERT_EQ(world->hand_hulls().points.at(palm).size(), 1u);
  EXPECT_EQ(world->hand_hulls().points[palm][0].size(), 8u);
  const long loads1 = Loads();
  const auto trials = RunTrials(*world, {BoxPinch(), BoxPinch(), BoxPinch()}, ShortParams(scene), 2);
  EXPECT_EQ(Loads(), loads1);
  for (const auto& r : trials) {
    EXPECT_EQ(r.outcome, Outcome::kHeld) << Json(r);
    EXPECT_EQ(JsonNoIndex(r), JsonNoIndex(trials[0]));
  }
}

TEST(Friction, CombineIsBulletsProductClampedToTen) {
  EXPECT_EQ(FrictionModel::Combine(1.0, 0.6), 0.6);
  EXPECT_EQ(FrictionModel::Combine(0.8, 0.5), 0.8 * 0.5);
  EXPECT_EQ(FrictionModel::Combine(0.0, 0.7), 0.0);
  EXPECT_EQ(FrictionModel::Combine(5.0, 4.0), 10.0);
  EXPECT_EQ(FrictionModel::Combine(-5.0, 4.0), -10.0);
  FrictionModel m;
  m.hand = 0.9;
  EXPECT_EQ(m.HandContact(0.6), 0.9 * 0.6);
}

// every contact of a hand link on the target in the snapshot after the close
std::vector<SnapshotContact> HandContactsAfterClose(const Scene& scene) {
  const auto world = WorldModel::Compile(scene);
  const TrialResult r = RunTrial(*world, BoxPinch(), ShortParams(scene));
  EXPECT_TRUE(r.after_close.valid);
  std::vector<SnapshotContact> out;
  for (const auto& c : r.after_close.contacts)
    if (c.link >= 0) out.push_back(c);
  return out;
}

TEST(Friction, BulletsCombinedCoefficientAtHandContactsIsCombineOfHandAndObject) {
  Scene scene = LoadScene(SourcePath("scenes/pinch_test.yaml"));
  ASSERT_DOUBLE_EQ(scene.target().friction, 0.5);
  for (const double hand : {0.8, 1.0, 25.0}) {
    scene.hand_friction = hand;
    const auto contacts = HandContactsAfterClose(scene);
    ASSERT_GE(contacts.size(), 2u) << hand;  // thumb and fingers press
    for (const auto& c : contacts) {
      EXPECT_EQ(c.friction, FrictionModel::Combine(hand, 0.5)) << c.body << " hand " << hand;
      EXPECT_NE(c.body.find("hand link '"), std::string::npos) << c.body;
    }
  }
  EXPECT_EQ(FrictionModel::Combine(25.0, 0.5), 10.0);  // the last case measured the clamp
}

TEST(Friction, PlannerFrictionFollowsTheHandAndTheTargetUnlessTheSceneGivesIt) {
  // pinch_test.yaml has no planner.friction: mu of the default hand (1.0) on the box (0.5)
  Scene pinch = LoadScene(SourcePath("scenes/pinch_test.yaml"));
  EXPECT_FALSE(pinch.planner.friction.has_value());
  EXPECT_EQ(WorldModel::Compile(pinch)->planner_friction(), 0.5);
  pinch.hand_friction = 0.8;
  const auto w = WorldModel::Compile(pinch);
  EXPECT_EQ(w->friction().hand, 0.8);
  EXPECT_EQ(w->planner_friction(), FrictionModel::Combine(0.8, 0.5));
  // space_station.yaml gives planner.friction 0.5 (its ORU has 0.6): the scene wins
  const Scene station = LoadScene(SourcePath("scenes/space_station.yaml"));
  ASSERT_TRUE(station.planner.friction.has_value());
  EXPECT_EQ(WorldModel::Compile(station)->planner_friction(), 0.5);
  // through the file: hand.friction 0.9 on an object of 0.6, no planner.friction
  TempDir tmp;
  WriteText(tmp.file("s.yaml"), "hand: {friction: 0.9}\nobjects:\n  - name: b\n    mesh: " +
                                    SourcePath("models/box_6cm.stl") + "\n    friction: 0.6\n");
  Scene s = LoadScene(tmp.file("s.yaml"));
  s.hand_urdf = SourcePath("urdf/nuaa_hand.urdf");
  EXPECT_EQ(s.hand_friction, 0.9);
  EXPECT_EQ(WorldModel::Compile(s)->planner_friction(), 0.9 * 0.6);
}

TEST(Outcomes, JsonNamesRoundTrip) {
  const std::vector<std::pair<Outcome, std::string>> outcomes = {
      {Outcome::kHeld, "held"},           {Outcome::kSlipped, "slipped"},
      {Outcome::kLost, "lost"},           {Outcome::kNoContact, "no_contact"},
      {Outcome::kCollision, "collision"}, {Outcome::kUnreachable, "unreachable"},
      {Outcome::kUnstable, "unstable"}};
  for (const auto& [o, name] : outcomes) {
    EXPECT_EQ(ToString(o), name);
    EXPECT_EQ(OutcomeFromString(name), o);
  }
  const std::vector<std::pair<Phase, std::string>> phases = {{Phase::kPreGrasp, "pre_grasp"},
                                                             {Phase::kApproach, "approach"},
                                                             {Phase::kClose, "close"},
                                                             {Phase::kSettle, "settle"},
                                                             {Phase::kDisturb, "disturb"}};
  for (const auto& [p, name] : phases) {
    EXPECT_EQ(ToString(p), name);
    EXPECT_EQ(PhaseFromString(name), p);
  }
  EXPECT_FALSE(OutcomeFromString("Held").has_value());
  EXPECT_FALSE(PhaseFromString("").has_value());
  // the JSON edge: a held trial has a null failed_phase
  TrialResult r;
  r.outcome = Outcome::kHeld;
  EXPECT_EQ(TrialToJson(r)["outcome"], "held");
  EXPECT_TRUE(TrialToJson(r)["failed_phase"].is_null());
  r.outcome = Outcome::kNoContact;
  r.failed_phase = Phase::kClose;
  EXPECT_EQ(TrialToJson(r)["outcome"], "no_contact");
  EXPECT_EQ(TrialToJson(r)["failed_phase"], "close");
}

}  // namespace
}  // namespace graspsim::sim

namespace graspsim::sim {
namespace {

TEST(WorldModel, SceneDecompositionKeysConcaveObstaclesAndTheCache) {
  TempDir tmp;
  SaveMeshStl(tmp.file("u.stl"), UShape());
  const std::string head = "hand: {urdf: " + SourcePath("urdf/nuaa_hand.urdf") +
                           "}\nobjects:\n  - name: u_part\n    mesh: u.stl\n    pose: {xyz: [0, 0, 1]}\n    mass: 0.1\n";
  // a concave mesh obstacle is decomposed too; the scene sets the parameters
  WriteText(tmp.file("s.yaml"), head +
                                    "    decomposition: {method: vhacd, max_parts: 4}\nobstacles:\n  - name: rack\n"
                                    "    mesh: u.stl\n    pose: {xyz: [1, 0, 1]}\n    decomposition: {method: hull}\n"
                                    "  - name: frame\n    mesh: u.stl\n    pose: {xyz: [-1, 0, 1]}\n");
  const Scene scene = LoadScene(tmp.file("s.yaml"));
  EXPECT_EQ(scene.objects[0].decomposition.max_parts, 4);
  const CompileOptions cached{tmp.file("cache")};
  const CompileCounters c0 = GetCompileCounters();
  const auto w = WorldModel::Compile(scene, nullptr, cached);
  const CompileCounters c1 = GetCompileCounters();
  EXPECT_GE(w->target().parts_B.size(), 2u);
  EXPECT_LE(w->target().parts_B.size(), 4u);
  EXPECT_EQ(w->obstacles()[0].parts.size(), 1u);  // method: hull
  EXPECT_GE(w->obstacles()[1].parts.size(), 2u);  // default: decomposed
  EXPECT_EQ(c1.decompositions - c0.decompositions, 3);
  EXPECT_EQ(c1.decomposition_cache_hits - c0.decomposition_cache_hits, 0);
  // a second compile (as a second process would) reads every decomposition from the cache
  const auto again = WorldModel::Compile(scene, nullptr, cached);
  const CompileCounters c2 = GetCompileCounters();
  EXPECT_EQ(c2.decomposition_cache_hits - c1.decomposition_cache_hits, 3);
  EXPECT_EQ(c2.decompositions_computed - c1.decompositions_computed, 0);
  EXPECT_EQ(again->target().parts_B, w->target().parts_B);
  EXPECT_TRUE(again->target().collision.from_cache);

  // bad parameters: the scene file and line, the key
  WriteText(tmp.file("bad.yaml"), head + "    decomposition: {max_parts: 0}\n");
  try {
    LoadScene(tmp.file("bad.yaml"));
    FAIL() << "max_parts 0 accepted";
  } catch (const base::InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("bad.yaml:7"), std::string::npos) << what;
    EXPECT_NE(what.find("objects[0].decomposition.max_parts"), std::string::npos) << what;
  }
  WriteText(tmp.file("bad2.yaml"), head + "    decomposition: {method: magic}\n");
  EXPECT_THROW(LoadScene(tmp.file("bad2.yaml")), base::InputError);
}

}  // namespace
}  // namespace graspsim::sim
