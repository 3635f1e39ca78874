// graspsim hand: check a hand and show what graspsim understood of it (urdf/README.md, "Checking a
// hand"): digits, joints and roles, frames, the closing motion, masses; hand.json and hand.png.
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "apps/cli.h"
#include "base/diagnostics.h"
#include "base/error.h"
#include "base/format.h"
#include "base/io.h"
#include "base/version.h"
#include "pipeline/report.h"
#include "sim/bullet_hand.h"
#include "sim/hand_check.h"

namespace graspsim::app {

namespace {

struct HandOptions {
  std::string hand;
  std::string out;
  bool json = false;
  int width = 1280, height = 960;
  std::string hand_geometry = "visual";
  CommonOptions common;
};

std::string Mm(double m) { return base::FormatG(std::abs(m) < 1e-9 ? 0.0 : 1000 * m, 4) + " mm"; }
std::string Unit(double v) { return base::FormatG(std::abs(v) < 1e-9 ? 0.0 : v, 3); }

// the text summary: one block per item, two-column, as run's table
std::string Summary(const nlohmann::json& j) {
  std::string s = "graspsim hand " + j["hand"].get<std::string>() + "\n";
  const auto row = [&s](const std::string& key, const std::string& value) {
    std::string k = "  " + key;
    k.resize(std::max<size_t>(k.size() + 1, 15), ' ');
    s += k + value + "\n";
  };
  row("description", j["description"].get<std::string>() + " (URDF " + j["urdf"].get<std::string>() + ")");
  row("palm", j["palm"].get<std::string>() + "; " + std::to_string(j["links"].get<int>()) + " links, " +
                  std::to_string(j["bodies"].get<int>()) + " simulated bodies, " +
                  base::FormatG(j["total_mass_kg"].get<double>(), 3) + " kg in all");
  // each digit: its links, then its joints with their roles
  for (const auto& d : j["digits"]) {
    std::string links;
    for (const auto& l : d["links"]) links += (links.empty() ? "" : " ") + l.get<std::string>();
    std::string joints;
    for (const auto& jn : d["joints"]) {
      for (const auto& e : j["joints"]) {
        if (e["name"] != jn) continue;
        std::string what = e["name"].get<std::string>() + " " + e["role"].get<std::string>();
        if (e.contains("open") && e["upper"].is_number())
          what += " " + base::FormatG(e["open"].get<double>(), 3) + "->" + base::FormatG(e["upper"].get<double>(), 3);
        if (e.contains("position")) what += " at " + base::FormatG(e["position"].get<double>(), 3);
        if (e.contains("mimics")) what += " of " + e["mimics"].get<std::string>();
        joints += (joints.empty() ? "" : ", ") + what;
      }
    }
    row(d["name"].get<std::string>(), "(" + d["role"].get<std::string>() + ") " + links);
    if (!joints.empty()) row("", joints);
  }
  const auto& G = j["grasp_frame"]["X_HG"];  // 4 x 4 rows
  row("grasp frame", j["grasp_frame"]["link"].get<std::string>() + " at (" + Mm(G[0][3]) + ", " + Mm(G[1][3]) + ", " +
                         Mm(G[2][3]) + ") in the palm, its z (the approach) along (" + Unit(G[0][2]) + ", " +
                         Unit(G[1][2]) + ", " + Unit(G[2][2]) + ")");
  if (!j["pinch"].is_null())
    row("pinch", j["pinch"]["frame"].get<std::string>() + ", pairs up to " +
                     Mm(j["pinch"]["max_width_m"].get<double>()) + ", " + std::to_string(j["pinch"]["joints"].size()) +
                     " joints");
  if (j.contains("opening")) {
    std::string tips;
    const auto& sep = j["opening"]["tip_separation_at_pregrasp_m"];
    for (const auto& d : j["digits"])  // in digit order (the JSON object's keys are sorted)
      if (sep.contains(d["name"].get<std::string>()))
        tips += (tips.empty() ? "" : ", ") + d["name"].get<std::string>() + " " + Mm(sep[d["name"].get<std::string>()]);
    row("opening", Mm(j["opening"]["max_opening_m"].get<double>()) +
                       " (declared); the thumb's distal pad to each finger's at the pre-grasp: " + tips);
    std::string reach;
    for (const auto& dg : j["digits"]) {
      const auto& d = j["reach"]["nearest_to_G_m"][dg["name"].get<std::string>()];
      reach += (reach.empty() ? "" : ", ") + dg["name"].get<std::string>() + " " +
               (d.is_null() ? std::string("-") : Mm(d.get<double>()));
    }
    row("closing", "nearest to G from the pre-grasp to the closed hand: " + reach);
  }
  std::string flagged;
  for (const auto& m : j["masses"])
    if (!m["flags"].empty()) flagged += (flagged.empty() ? "" : ", ") + m["link"].get<std::string>();
  row("masses", flagged.empty() ? "nothing implausible" : "flagged: " + flagged + " (see the warnings)");
  return s;
}

}  // namespace

void RegisterHand(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<HandOptions>();
  auto* sub = app.add_subcommand("hand", "Check a hand and show what graspsim understood of it");
  sub->footer(
      "HAND is a URDF with a <graspsim> element, or a hand description file (*.graspsim.yaml) naming an\n"
      "unmodified URDF (urdf/README.md). Prints each digit with its links and joints (role: close, hold,\n"
      "mimic, free, fixed; a closing joint's pre-grasp -> upper limit), the grasp and pinch frames in the\n"
      "palm, the opening, how near each digit comes to the grasp frame while closing, and the links whose\n"
      "mass or inertia looks implausible (warnings on stderr). With --out DIR: DIR/hand.json (all of it)\n"
      "and DIR/hand.png (the hand at its pre-grasp and closed, digits coloured, the grasp frame's axes).\n"
      "Exit 2 with one line for a hand that cannot run a trial (no description, a digit without links, a\n"
      "closing joint with no range, a grasp frame no digit comes near), nothing written.");
  sub->add_option("hand", o->hand, "The hand: a URDF, or a *.graspsim.yaml description naming one")->required();
  sub->add_option("--out", o->out, "Folder for hand.json and hand.png (created)");
  sub->add_flag("--json", o->json, "Print hand.json on stdout instead of the summary");
  sub->add_option("--width", o->width, "hand.png width, pixels")->check(CLI::Range(16, 8192))->capture_default_str();
  sub->add_option("--height", o->height, "hand.png height, pixels")->check(CLI::Range(16, 8192))->capture_default_str();
  sub->add_option("--hand-geometry", o->hand_geometry,
                  "What hand.png draws: visual (the URDF <visual> shapes) or collision (what the physics uses)")
      ->check(CLI::IsMember({"visual", "collision"}))
      ->capture_default_str();
  AddCommonOptions(sub, o->common);
  sub->callback([o, &exit_code] {
    base::Diagnostics diag(base::StderrSink(o->common.quiet));
    ApplyCommonOptions(o->common, diag);
    if (!o->out.empty()) {
      base::MakeDirectory(o->out);
      CheckOutput(o->out + "/hand.json");
      CheckOutput(o->out + "/hand.png");
    }
    const sim::HandModel hand = sim::HandModel::Load(o->hand);
    const sim::HandCheck check = sim::CheckHand(hand, o->hand);
    if (!check.problems.empty()) {
      std::string all;
      for (const auto& p : check.problems) all += (all.empty() ? "" : "; ") + p;
      throw base::InputError(o->hand, std::to_string(check.problems.size()) +
                                          (check.problems.size() == 1 ? " problem" : " problems") +
                                          " stop it from running a trial: " + all);
    }
    for (const auto& w : check.warnings) diag.Warning(w);
    nlohmann::json report = check.report;
    if (!o->out.empty()) {
      pipeline::SnapshotParams sp;
      sp.width = o->width;
      sp.height = o->height;
      sp.hand_geometry = *sim::HandGeometryFromString(o->hand_geometry);
      report["picture"] = pipeline::SaveHandPicture(o->out, hand, o->hand, sp);
      base::WriteJsonAtomic(o->out + "/hand.json", report);
    }
    if (o->json)
      PrintLine(base::WithVersion(report).dump(2));
    else
      std::fputs((Summary(report) +
                  (o->out.empty() ? "" : "  outputs      " + o->out + "/hand.json, " + o->out + "/hand.png\n"))
                     .c_str(),
                 stdout);
    exit_code = kDone;
  });
}

}  // namespace graspsim::app
