// A hand description beside an unmodified URDF (sim/hand_sidecar.cc, urdf/README.md):
// - urdf/nuaa_hand.graspsim.yaml describes the NUAA hand as its <graspsim> element does: the same
//   digits for every link, the same frames and roles, and byte-identical trials (a palm grasp and a
//   pinch of the generated bar), with the element stripped from the URDF;
// - a frame given as a pose on a link equals the URDF frame link it replaces;
// - a hand whose links and joints are named as published hands name theirs (link_0.0, joint_0.0: no
//   name prefix says which digit a link is in) runs from a sidecar, and holds the firm pinch;
// - each broken description gives one line with the file and the line of the problem.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <regex>
#include <sstream>
#include <string>

#include "base/error.h"
#include "sim/bullet_hand.h"
#include "sim/prisms.h"
#include "sim/scene.h"
#include "sim/trial.h"
#include "sim/urdf_model.h"
#include "sim/world_model.h"

namespace graspsim::sim {
namespace {

namespace fs = std::filesystem;
const std::string kUrdf = std::string(GRASPSIM_SOURCE_DIR) + "/urdf/nuaa_hand.urdf";
const std::string kSidecar = std::string(GRASPSIM_SOURCE_DIR) + "/urdf/nuaa_hand.graspsim.yaml";

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string StripElement(std::string text) {
  const auto a = text.find("<graspsim"), b = text.find("</graspsim>");
  text.erase(a, b + std::string("</graspsim>").size() - a);
  return text;
}

struct TempDir {
  fs::path dir = fs::temp_directory_path() / ("graspsim-sidecar-" + std::to_string(::getpid()));
  TempDir() { fs::create_directories(dir); }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  std::string Write(const std::string& name, const std::string& text) const {
    const std::string p = (dir / name).string();
    std::ofstream(p) << text;
    return p;
  }
};
const TempDir& Temp() {
  static const TempDir t;
  return t;
}

// the NUAA URDF without its element, and the bundled sidecar pointing at it
std::string BareNuaaSidecar() {
  Temp().Write("bare.urdf", StripElement(ReadText(kUrdf)));
  std::string y = ReadText(kSidecar);
  y.replace(y.find("urdf: nuaa_hand.urdf"), std::string("urdf: nuaa_hand.urdf").size(), "urdf: bare.urdf");
  return Temp().Write("bare.graspsim.yaml", y);
}

std::shared_ptr<const WorldModel> BarWorld(const std::string& hand, const std::string& tag) {
  const Scene base = LoadScene(std::string(GRASPSIM_SOURCE_DIR) + "/scenes/pinch_test.yaml");
  const PrismSpec bar = BoxPrism("bar_" + tag, {0.05, 0.03, 0.12}, 0.2);
  const fs::path stl = Temp().dir / ("bar-" + tag + ".stl");
  Scene s = PrismScene(base, bar, stl.string());
  s.hand_urdf = hand;
  return WorldModel::Compile(s);
}

TEST(HandSidecar, TheBundledDescriptionSaysWhatTheElementSays) {
  const HandModel a = HandModel::Load(kUrdf);
  const HandModel b = HandModel::Load(BareNuaaSidecar());
  const HandDescription &ha = a.urdf().hand, &hb = b.urdf().hand;
  ASSERT_TRUE(hb.present);
  EXPECT_EQ(hb.palm, ha.palm);
  EXPECT_EQ(hb.grasp_frame, ha.grasp_frame);
  EXPECT_EQ(hb.max_opening_m, ha.max_opening_m);
  EXPECT_EQ(b.finger_names(), a.finger_names());
  ASSERT_EQ(b.urdf().links.size(), a.urdf().links.size());
  for (size_t li = 0; li < a.urdf().links.size(); ++li)
    EXPECT_EQ(b.FingerOfLink(static_cast<int>(li)), a.FingerOfLink(static_cast<int>(li))) << a.urdf().links[li].name;
  ASSERT_EQ(hb.roles.size(), ha.roles.size());
  for (size_t k = 0; k < ha.roles.size(); ++k) {
    EXPECT_EQ(hb.roles[k].joint, ha.roles[k].joint);
    EXPECT_EQ(hb.roles[k].close, ha.roles[k].close);
    EXPECT_EQ(hb.roles[k].open, ha.roles[k].open);
    EXPECT_EQ(hb.roles[k].anvil, ha.roles[k].anvil);
  }
  EXPECT_EQ(hb.pinch.joints, ha.pinch.joints);
  EXPECT_EQ(hb.pinch.widths_m, ha.pinch.widths_m);
  EXPECT_EQ(hb.pinch.q, ha.pinch.q);
  EXPECT_EQ(hb.pinch.max_width_m, ha.pinch.max_width_m);
  EXPECT_TRUE(b.X_GH().isApprox(a.X_GH(), 0.0));
  EXPECT_TRUE(b.X_PH().isApprox(a.X_PH(), 0.0));
}

TEST(HandSidecar, TrialsThroughTheDescriptionAreByteIdentical) {
  const auto a = BarWorld(kUrdf, "element");
  const auto b = BarWorld(BareNuaaSidecar(), "sidecar");
  const auto grasps = PrismPinches(BoxPrism("bar", {0.05, 0.03, 0.12}, 0.2), a->hand().max_opening_m());
  TrialParams p = a->scene().trial;
  p.record_snapshots = false;
  for (const size_t k : {size_t{0}, size_t{3}}) {  // the 3 cm pair (a pinch) and the 5 cm pair
    const TrialResult ra = RunTrial(*a, grasps[k], p), rb = RunTrial(*b, grasps[k], p);
    EXPECT_EQ(TrialToJson(rb, false).dump(), TrialToJson(ra, false).dump()) << "grasp " << k;
    EXPECT_EQ(ra.outcome, Outcome::kHeld) << ra.detail;
  }
}

TEST(HandSidecar, AFrameGivenAsAPoseEqualsTheFrameLink) {
  std::string y = ReadText(BareNuaaSidecar());
  y.replace(y.find("grasp_frame: grasp_frame"), std::string("grasp_frame: grasp_frame").size(),
            "grasp_frame: {link: palm, xyz: [0, 0, 0.07], rpy_deg: [180, 0, 0]}");
  y.replace(y.find("  frame: pinch_frame"), std::string("  frame: pinch_frame").size(),
            "  frame: {link: palm, xyz: [0, 0, 0.05], rpy_deg: [180, 0, 0]}");
  const HandModel a = HandModel::Load(kUrdf);
  const HandModel b = HandModel::Load(Temp().Write("posed.graspsim.yaml", y));
  EXPECT_EQ(b.urdf().hand.grasp_frame, "graspsim_grasp_frame");
  EXPECT_TRUE(b.X_GH().isApprox(a.X_GH(), 1e-12));
  EXPECT_TRUE(b.X_PH().isApprox(a.X_PH(), 1e-12));
  EXPECT_EQ(b.bodies().size(), a.bodies().size());  // frames are not simulated
}

// the three forms of a digit give the same links: a list, and a prefix (named by it when no name is given)
TEST(HandSidecar, DigitsAsListsAndPrefixesAreTheSameDigits) {
  std::string y = ReadText(BareNuaaSidecar());
  y.replace(y.find("{name: middle, base: middle_knuckle, tip: middle_distal}"), 56,
            "{name: middle, links: [middle_knuckle, middle_proximal, middle_middle, middle_distal]}");
  y.replace(y.find("{name: ring, base: ring_knuckle, tip: ring_distal}"), 50, "{prefix: ring}");
  const HandModel a = HandModel::Load(kUrdf);
  const HandModel b = HandModel::Load(Temp().Write("forms.graspsim.yaml", y));
  EXPECT_EQ(b.finger_names(), a.finger_names());
  for (size_t li = 0; li < a.urdf().links.size(); ++li)
    EXPECT_EQ(b.FingerOfLink(static_cast<int>(li)), a.FingerOfLink(static_cast<int>(li))) << a.urdf().links[li].name;
}

// the NUAA hand renamed the way published hands name their parts: every link link_<k>.0 and every
// joint joint_<k>.0, in file order, and no element: which digit a link is in, only the sidecar says
TEST(HandSidecar, AHandNamedAsPublishedHandsAreRunsFromItsDescription) {
  std::string text = StripElement(ReadText(kUrdf));
  std::map<std::string, std::string> rename;
  const std::regex name_re("<(link|joint) name=\"([^\"]+)\"");
  int k = 0;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), name_re); it != std::sregex_iterator(); ++it) {
    const std::string kind = (*it)[1], name = (*it)[2];
    if (name == "palm" || name == "grasp_frame" || name == "pinch_frame") continue;
    rename[name] = kind + "_" + std::to_string(k++) + ".0";
  }
  std::string y = ReadText(kSidecar);
  for (const auto& [from, to] : rename) {
    const std::regex word("([\"\\s\\[,{:])" + from + "([\"\\s\\],}])");
    text = std::regex_replace(text, word, "$1" + to + "$2");
    y = std::regex_replace(y, word, "$1" + to + "$2");
  }
  ASSERT_EQ(text.find("index_distal"), std::string::npos);
  Temp().Write("published.urdf", text);
  y.replace(y.find("urdf: nuaa_hand.urdf"), std::string("urdf: nuaa_hand.urdf").size(), "urdf: published.urdf");
  const std::string sidecar = Temp().Write("published.graspsim.yaml", y);
  const auto world = BarWorld(sidecar, "published");
  EXPECT_EQ(world->hand().FingerOfLink(world->hand().urdf().LinkIndex(rename.at("thumb_distal"))), 0);
  EXPECT_EQ(world->hand().FingerOfLink(world->hand().urdf().LinkIndex(rename.at("little_distal"))), 4);
  TrialParams p = world->scene().trial;
  p.record_snapshots = false;
  const auto g = PrismPinches(BoxPrism("bar", {0.05, 0.03, 0.12}, 0.2), world->hand().max_opening_m())[0];
  const TrialResult r = RunTrial(*world, g, p);
  EXPECT_EQ(r.outcome, Outcome::kHeld) << r.detail;
  ASSERT_EQ(r.finger_forces_n.size(), 5u);
  EXPECT_EQ(r.finger_forces_n[0].first, "thumb");
  EXPECT_GT(r.finger_forces_n[0].second, 1.0);
}

// one line: the sidecar's path, the line of the problem, and what is wrong
void ExpectError(const std::string& name, const std::string& from, const std::string& to, int line,
                 const std::string& what) {
  std::string y = ReadText(BareNuaaSidecar());
  const auto at = y.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  y.replace(at, from.size(), to);
  const std::string path = Temp().Write(name, y);
  try {
    LoadUrdf(path);
    ADD_FAILURE() << name << ": no error";
  } catch (const base::InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(path + ":" + std::to_string(line) + ": "), std::string::npos) << name << ": " << m;
    EXPECT_NE(m.find(what), std::string::npos) << name << ": " << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  }
}

TEST(HandSidecar, BrokenDescriptionsGiveTheFileAndLine) {
  ExpectError("unknown_link.yaml", "tip: thumb_distal", "tip: thumb_nail", 12, "names the link 'thumb_nail', which");
  ExpectError("unknown_joint.yaml", "{close: ring_pip_flex", "{close: ring_pip", 28, "names the joint 'ring_pip'");
  ExpectError("shared.yaml", "{name: middle, base: middle_knuckle, tip: middle_distal}",
              "{name: middle, base: index_knuckle, tip: index_distal}", 15,
              "the link 'index_knuckle' is also in the digit 'index'");
  ExpectError("not_descendant.yaml", "{name: ring, base: ring_knuckle, tip: ring_distal}",
              "{name: ring, base: ring_knuckle, tip: little_distal}", 16,
              "the tip 'little_distal' is not a descendant of the base 'ring_knuckle'");
  ExpectError("no_fingers.yaml",
              "  - {name: index, base: index_knuckle, tip: index_distal}\n"
              "  - {name: middle, base: middle_knuckle, tip: middle_distal}\n"
              "  - {name: ring, base: ring_knuckle, tip: ring_distal}\n"
              "  - {name: little, base: little_knuckle, tip: little_distal}\n",
              "  []\n", 14, "fingers must list at least one finger");
  ExpectError("unknown_key.yaml", "max_opening_m: 0.100", "max_opening_m: 0.100\nmax_force: 3", 11,
              "unknown key 'max_force' in the hand description");
  ExpectError("duplicate_key.yaml", "max_opening_m: 0.100", "max_opening_m: 0.100\nmax_opening_m: 0.09", 11,
              "duplicate key 'max_opening_m'");
  ExpectError("fixed_role.yaml", "{hold: ring_abduction, position: 0}", "{hold: grasp_frame_fixed, position: 0}", 29,
              "the joint 'grasp_frame_fixed' is fixed");
  ExpectError("mimic_role.yaml", "{hold: ring_abduction, position: 0}", "{hold: ring_dip_flex, position: 0}", 29,
              "the joint 'ring_dip_flex' is a mimic");
  ExpectError("twice.yaml", "{hold: ring_abduction, position: 0}", "{hold: middle_abduction, position: 0}", 29,
              "the joint 'middle_abduction' is listed twice");
  ExpectError("moving_frame.yaml", "grasp_frame: grasp_frame", "grasp_frame: {link: index_distal, xyz: [0, 0, 0.01]}",
              9, "the link 'index_distal' moves relative to the palm");
  ExpectError("two_forms.yaml", "{name: thumb, base: thumb_metacarpal, tip: thumb_distal}",
              "{name: thumb, base: thumb_metacarpal, tip: thumb_distal, prefix: thumb}", 12,
              "needs exactly one of: base and tip, links, prefix");
  ExpectError("short_q.yaml", "{width_m: 0.010, q: [1.9873, ", "{width_m: 0.010, q: [", 42,
              "must list 10 positions, one per pinch joint");
  ExpectError("pinch_thumbless.yaml", "joints: [thumb_mcp_flex, thumb_ip_flex, ", "joints: [", 40,
              "pinch.joints drive no joint of the thumb");
  ExpectError("palm.yaml", "palm: palm", "palm: index_knuckle", 6, "is not the URDF's root link 'palm'");
  ExpectError("urdf.yaml", "urdf: bare.urdf", "urdf: nope.urdf", 5, "urdf 'nope.urdf' not found");
}

}  // namespace
}  // namespace graspsim::sim
