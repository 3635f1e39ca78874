// The tables of a batch: results.csv (one row per trial) and summary.json (counts, rates with
// their Wilson intervals, per part), written alike by `batch` and `merge`.
#include "pipeline/batch_internal.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "base/format.h"
#include "base/io.h"
#include "sim/trial_report.h"

namespace graspsim::pipeline {

namespace fs = std::filesystem;

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) {
    if (c == '"') q += '"';
    q += c;
  }
  return q + "\"";
}

namespace internal {

namespace {

// ---------------------------------------------------------------------------------------------
// the tables

std::string CsvNumber(const nlohmann::json& v, double scale = 1.0) {
  if (!v.is_number()) return "";
  return base::FormatG(v.get<double>() * scale);
}

std::string Tables(const std::vector<nlohmann::json>& items, bool wall_time) {
  // the finger columns: every finger name in the order first seen
  std::vector<std::string> fingers;
  for (const auto& it : items)
    for (const auto& t : it["trials"])
      for (const auto& [name, f] : t["finger_forces_n"].items())
        if (std::find(fingers.begin(), fingers.end(), name) == fingers.end()) fingers.push_back(name);
  std::ostringstream s;
  s << "item,part,pose,seed,x_m,y_m,z_m,roll_deg,pitch_deg,yaw_deg,status,verdict,grasp,outcome,grasp_type,width_mm,"
       "slip_mm,slip_deg,min_force_n";
  for (const auto& f : fingers) s << "," << CsvField("force_" + f + "_n");
  s << ",margin_m_s2,robustness,robustness_ci95_low,robustness_ci95_high,align_translation_mm,align_rotation_deg,align_"
       "within_tolerance,near_tolerance,"
       "converged,failed_phase,sim_seconds,wall_seconds,error\n";
  for (const auto& it : items) {
    std::ostringstream head;
    head << CsvField(it["id"].get<std::string>()) << "," << CsvField(it["part"].get<std::string>()) << ","
         << it["pose"].get<int>() << "," << it["seed"].get<uint64_t>();
    for (int k = 0; k < 3; ++k) head << "," << CsvNumber(it["xyz_m"][k]);
    for (int k = 0; k < 3; ++k) head << "," << CsvNumber(it["rpy_deg"][k]);
    head << "," << it["status"].get<std::string>() << "," << CsvField(it["verdict"].get<std::string>());
    const nlohmann::json& a = it["alignment"];
    std::string align_cols = ",,,";
    if (a.is_object())
      align_cols = "," + CsvNumber(a["translation_m"], 1000) + "," + CsvNumber(a["rotation_deg"]) + "," +
                   (a["within_tolerance"].get<bool>() ? "true" : "false");
    const std::string error = it["error"].is_string() ? CsvField(it["error"].get<std::string>()) : "";
    if (it["trials"].empty()) {
      // an item without trials (failed, not found, not graspable): one row saying so
      s << head.str() << ",,,,,,,";
      for (size_t f = 0; f < fingers.size(); ++f) s << ",";
      s << ",,,," << align_cols << ",,,,,";
      s << (wall_time ? CsvNumber(it["wall_seconds"]) : "") << "," << error << "\n";
      continue;
    }
    for (const auto& t : it["trials"]) {
      s << head.str() << "," << t["grasp"].get<int>() << "," << CsvField(t["outcome"].get<std::string>()) << ","
        << CsvField(t["grasp_type"].get<std::string>()) << "," << CsvNumber(t["width_m"], 1000) << ","
        << CsvNumber(t["slip_m"], 1000) << "," << CsvNumber(t["slip_rad"], 180 / M_PI) << ","
        << CsvNumber(t["min_normal_force_n"]);
      for (const auto& f : fingers)
        s << "," << (t["finger_forces_n"].contains(f) ? CsvNumber(t["finger_forces_n"][f]) : "");
      const nlohmann::json ci = t.value("robustness_ci95", nlohmann::json(nullptr));
      s << "," << CsvNumber(t["margin_m_s2"]) << "," << CsvNumber(t.value("robustness", nlohmann::json(nullptr))) << ","
        << (ci.is_array() ? CsvNumber(ci[0]) : "") << "," << (ci.is_array() ? CsvNumber(ci[1]) : "") << align_cols
        << "," << (t.value("near_tolerance", false) ? "true" : "false") << ","
        << (t.contains("converged") && t["converged"].is_boolean() ? (t["converged"].get<bool>() ? "true" : "false")
                                                                   : "")
        << "," << (t["failed_phase"].is_string() ? CsvField(t["failed_phase"].get<std::string>()) : "") << ","
        << CsvNumber(t["sim_seconds"]) << "," << (wall_time ? CsvNumber(t["wall_seconds"]) : "") << "," << error
        << "\n";
    }
  }
  return s.str();
}

struct Stats {
  int items = 0, items_ok = 0, items_failed = 0, trials = 0, held = 0, align_items = 0, align_ok = 0;
  std::map<std::string, int> verdicts;
  std::map<std::string, int> outcomes;
  double sim_seconds = 0.0, wall_seconds = 0.0;
  std::vector<std::string> errors;  // "<item>: <error>"
  void Add(const nlohmann::json& it) {
    ++items;
    if (it["status"] == "ok")
      ++items_ok;
    else {
      ++items_failed;
      errors.push_back(it["id"].get<std::string>() + ": " + it["error"].get<std::string>());
    }
    ++verdicts[it["verdict"].get<std::string>()];
    for (const auto& t : it["trials"]) {
      ++trials;
      held += t["outcome"] == "held";
      ++outcomes[t["outcome"].get<std::string>()];
      sim_seconds += t["sim_seconds"].get<double>();
    }
    if (it["alignment"].is_object()) {
      ++align_items;
      align_ok += it["alignment"]["within_tolerance"].get<bool>();
    }
    wall_seconds += it["wall_seconds"].get<double>();
  }
  nlohmann::json Json(bool wall_time, bool with_alignment) const {
    nlohmann::json j;
    j["items"] = items;
    j["items_ok"] = items_ok;
    j["items_failed"] = items_failed;
    j["verdicts"] = verdicts;
    j["trials"] = trials;
    j["held"] = held;
    j["held_rate"] = trials > 0 ? nlohmann::json(static_cast<double>(held) / trials) : nlohmann::json(nullptr);
    const auto [lo, hi] = WilsonInterval(held, trials);
    j["held_rate_ci95"] = trials > 0 ? nlohmann::json({lo, hi}) : nlohmann::json(nullptr);
    nlohmann::json oc = nlohmann::json::object();
    for (sim::Outcome o : sim::TrialOutcomes()) oc[sim::ToString(o)] = 0;
    for (const auto& [k, v] : outcomes) oc[k] = v;
    j["outcomes"] = oc;
    if (with_alignment)
      j["alignment"] = {{"items", align_items},
                        {"within_tolerance", align_ok},
                        {"rate", align_items > 0 ? nlohmann::json(static_cast<double>(align_ok) / align_items)
                                                 : nlohmann::json(nullptr)}};
    j["sim_seconds"] = std::round(sim_seconds * 1e6) / 1e6;  // simulated time: a sum of step counts x dt
    j["wall_seconds_items"] = wall_time ? nlohmann::json(wall_seconds) : nlohmann::json(nullptr);
    j["errors"] = errors;
    return j;
  }
};

int ExitCodeOf(const Stats& s) {
  if (s.items_failed > 0) return kBatchItemFailed;
  if (s.items == 0) return 0;  // a shard without items
  return s.verdicts.size() == 1 && s.verdicts.count("held") ? 0 : 3;
}

}  // namespace

BatchOutcome WriteTables(const BatchManifest& m, const std::vector<nlohmann::json>& items, const std::string& out_dir,
                         bool wall_time, int items_total) {
  Stats overall;
  std::vector<std::string> part_order;
  std::map<std::string, Stats> per_part;
  for (const auto& it : items) {
    overall.Add(it);
    const std::string part = it["part"];
    if (!per_part.count(part)) part_order.push_back(part);
    per_part[part].Add(it);
  }
  // parts in manifest order
  std::vector<std::string> order;
  for (const auto& p : m.parts)
    if (per_part.count(p.name)) order.push_back(p.name);
  const bool with_alignment = m.stages == BatchStages::kRun;
  nlohmann::json summary;
  summary["manifest_hash"] = m.hash;
  summary["stages"] = BatchStagesName(m.stages);
  summary["items_total"] = items_total;
  summary["overall"] = overall.Json(wall_time, with_alignment);
  nlohmann::json parts = nlohmann::json::array();
  for (const auto& name : order) {
    nlohmann::json pj = {{"part", name}};
    pj.update(per_part[name].Json(wall_time, with_alignment));
    parts.push_back(pj);
  }
  summary["parts"] = parts;
  base::WriteFileAtomic(out_dir + "/results.csv", Tables(items, wall_time));
  base::WriteJsonAtomic(out_dir + "/summary.json", summary);
  BatchOutcome out;
  out.items = overall.items;
  out.items_failed = overall.items_failed;
  out.items_negative = overall.items_ok - (overall.verdicts.count("held") ? overall.verdicts.at("held") : 0);
  out.trials = overall.trials;
  out.held = overall.held;
  out.exit_code = ExitCodeOf(overall);
  out.summary = summary;
  return out;
}

}  // namespace internal

}  // namespace graspsim::pipeline
