// The trial's names (outcomes, phases, grasp types), the choice of grasp type, and a trial as JSON.
// The trial itself: its Bullet world (trial_world.cc), its phases (trial_phases.cc) and the protocols
// that run them (trial_protocols.cc).
#include "sim/trial.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "base/enum_names.h"
#include "base/pose.h"

namespace graspsim::sim {

namespace {

constexpr std::pair<Outcome, const char*> kOutcomeNames[] = {
    {Outcome::kHeld, "held"},           {Outcome::kSlipped, "slipped"},
    {Outcome::kLost, "lost"},           {Outcome::kNoContact, "no_contact"},
    {Outcome::kCollision, "collision"}, {Outcome::kUnreachable, "unreachable"},
    {Outcome::kUnstable, "unstable"},   {Outcome::kPushed, "pushed"},
    {Outcome::kError, "error"}};
constexpr std::pair<Phase, const char*> kPhaseNames[] = {
    {Phase::kNone, ""},       {Phase::kPreGrasp, "pre_grasp"}, {Phase::kApproach, "approach"},
    {Phase::kClose, "close"}, {Phase::kSettle, "settle"},      {Phase::kDisturb, "disturb"}};
constexpr std::pair<GraspType, const char*> kGraspTypeNames[] = {{GraspType::kFingers, "fingers"},
                                                                 {GraspType::kPinch, "pinch"}};

}  // namespace

const char* ToString(Outcome o) { return base::NameOf(kOutcomeNames, o); }
const char* ToString(Phase p) { return base::NameOf(kPhaseNames, p); }
std::optional<Outcome> OutcomeFromString(const std::string& name) { return base::ValueOf(kOutcomeNames, name); }
std::optional<Phase> PhaseFromString(const std::string& name) {
  return name.empty() ? std::nullopt : base::ValueOf(kPhaseNames, name);  // "" is no phase's name in JSON
}

const std::vector<std::string>& TimelinePhases() {
  static const std::vector<std::string> k = {"approach", "close", "settle", "disturb"};
  return k;
}

const char* ToString(GraspType type) { return base::NameOf(kGraspTypeNames, type); }

double PalmGap(const TriangleMesh& mesh_O, const Eigen::Isometry3d& X_OH, const Eigen::AlignedBox3d& palm_box_H) {
  if (palm_box_H.isEmpty()) return std::numeric_limits<double>::infinity();
  const Eigen::Isometry3d X_HO = X_OH.inverse();
  const Eigen::Vector2d lo = palm_box_H.min().head<2>(), hi = palm_box_H.max().head<2>();
  const double face = palm_box_H.max().z();
  double gap = std::numeric_limits<double>::infinity();
  std::vector<Eigen::Vector3d> poly, next;
  for (const auto& t : mesh_O.triangles) {
    poly = {X_HO * mesh_O.vertices[t[0]], X_HO * mesh_O.vertices[t[1]], X_HO * mesh_O.vertices[t[2]]};
    // clip the triangle to the palm's outline (Sutherland-Hodgman against x >= lo, x <= hi, y ...)
    for (int plane = 0; plane < 4 && !poly.empty(); ++plane) {
      const int axis = plane / 2;
      const double bound = plane % 2 ? hi[axis] : lo[axis], sign = plane % 2 ? -1.0 : 1.0;
      const auto inside = [&](const Eigen::Vector3d& p) { return sign * (p[axis] - bound) >= 0; };
      next.clear();
      for (size_t i = 0; i < poly.size(); ++i) {
        const Eigen::Vector3d &a = poly[i], &b = poly[(i + 1) % poly.size()];
        if (inside(a)) next.push_back(a);
        if (inside(a) != inside(b)) next.push_back(a + (b - a) * ((bound - a[axis]) / (b[axis] - a[axis])));
      }
      poly.swap(next);
    }
    for (const auto& p : poly) gap = std::min(gap, p.z() - face);
  }
  return gap;
}

GraspType ChooseGraspType(const WorldModel& world, const base::Grasp& grasp_O, const TrialParams& params) {
  const HandModel& hand = world.hand();
  if (!params.pinch || !hand.has_pinch() || (grasp_O.t - grasp_O.p).norm() > hand.pinch_max_width_m())
    return GraspType::kFingers;
  const double gap = PalmGap(world.target().mesh_O, grasp_O.X_CG * hand.X_PH(), hand.palm_box_H());
  return gap >= params.pinch_palm_gap_m ? GraspType::kPinch : GraspType::kFingers;
}

ShapeInstance ShapeInstanceOf(const UrdfGeometry& g, const Eigen::Isometry3d& X_WL, int link) {
  ShapeInstance si;
  si.type = static_cast<ShapeInstance::Type>(g.type);
  si.dims = g.dims;
  si.X_W = X_WL * g.X_LC;
  si.link = link;
  si.mesh_path = g.mesh_path;
  si.rgb = g.rgb;
  si.material = g.material;
  return si;
}

nlohmann::json TrialToJson(const TrialResult& r, bool wall_time) {
  nlohmann::json j;
  j["index"] = r.index;
  j["grasp"] = base::GraspToJson(r.grasp_O);
  j["outcome"] = ToString(r.outcome);
  j["failed_phase"] =
      r.failed_phase == Phase::kNone ? nlohmann::json(nullptr) : nlohmann::json(ToString(r.failed_phase));
  j["detail"] = r.detail;
  j["max_slip_m"] = r.max_slip_m;
  j["max_slip_rad"] = r.max_slip_rad;
  j["max_slip_from_close_m"] = r.max_slip_from_close_m;
  j["max_slip_from_close_rad"] = r.max_slip_from_close_rad;
  nlohmann::json ff = nlohmann::json::object();
  for (const auto& [name, f] : r.finger_forces_n) ff[name] = f;
  j["finger_forces_n"] = ff;
  j["min_normal_force_n"] = r.min_normal_force_n;
  j["wrench_residual"] = {{"force_n", r.wrench.force_n},
                          {"force_rel", r.wrench.force_rel},
                          {"torque_nm", r.wrench.torque_nm},
                          {"torque_rel", r.wrench.torque_rel},
                          {"force_rel_median", r.wrench.force_rel_median},
                          {"torque_rel_median", r.wrench.torque_rel_median}};
  j["contact_links"] = r.contact_links;
  j["steps"] = r.steps;
  j["close_seconds"] = r.close_seconds;
  j["grasp_type"] = ToString(r.grasp_type);
  j["sim_seconds"] = r.sim_seconds;
  j["wall_seconds"] = wall_time ? nlohmann::json(r.wall_seconds) : nlohmann::json(nullptr);
  if (r.margin_m_s2) j["margin_m_s2"] = *r.margin_m_s2;
  j["X_WH_grasp"] = base::PoseToJson(r.X_WH_grasp);
  if (!r.directions.empty()) {
    nlohmann::json dirs = nlohmann::json::array();
    for (const auto& d : r.directions)
      dirs.push_back({{"axis", d.axis}, {"slip_m", d.slip_m}, {"slip_rad", d.slip_rad}, {"passed", d.passed}});
    j["directions"] = dirs;
  }
  if (r.analytic.valid) {
    j["analytic"] = {{"contacts", r.analytic.contacts},
                     {"epsilon", r.analytic.epsilon},
                     {"rho_m", r.analytic.rho_m},
                     {"resists_disturbance", r.analytic.resists},
                     {"min_scale", r.analytic.min_scale},
                     {"weakest", r.analytic.weakest},
                     {"bound_sum_n", r.analytic.bound_sum_n}};
  } else {
    j["analytic"] = nullptr;
  }
  // how far from the tolerances the verdict was decided, and the convergence gate's second run
  const TrialResult::ToleranceMargins& m = r.margins;
  j["tolerance_margins"] =
      m.valid ? nlohmann::json{{"slip_m", m.slip_m},
                               {"slip_deg", m.slip_rad * 180 / M_PI},
                               {"min_force_n", m.force_n ? nlohmann::json(*m.force_n) : nlohmann::json(nullptr)},
                               {"carry_residual", m.carry ? nlohmann::json(*m.carry) : nlohmann::json(nullptr)},
                               {"near", m.near}}
              : nlohmann::json(nullptr);
  j["near_tolerance"] = !m.near.empty();
  const TrialResult::Push& push = r.push;
  j["push"] = push.valid ? nlohmann::json{{"link", push.link},
                                          {"time_s", push.time_s},
                                          {"moved_m", push.moved_m},
                                          {"moved_deg", push.moved_rad * 180 / M_PI}}
                         : nlohmann::json(nullptr);
  const TrialResult::Convergence& c = r.convergence;
  j["convergence"] = c.checked ? nlohmann::json{{"converged", c.converged},
                                                {"refine_factor", c.refine_factor},
                                                {"step_s", c.step_s},
                                                {"coarse",
                                                 {{"outcome", ToString(c.coarse_outcome)},
                                                  {"slip_m", c.coarse_slip_m},
                                                  {"slip_deg", c.coarse_slip_rad * 180 / M_PI},
                                                  {"sim_seconds", c.coarse_sim_seconds}}}}
                               : nlohmann::json(nullptr);
  // where everything was: the states at the end of close and after the disturbance, and the timeline
  const auto state = [](const TrialSnapshot& snap) -> nlohmann::json {
    if (!snap.valid) return nullptr;
    nlohmann::json joints = nlohmann::json::object();
    for (const auto& [name, q] : snap.joints) joints[name] = q;
    nlohmann::json contacts = nlohmann::json::array();
    for (const auto& c : snap.contacts)
      contacts.push_back({{"body", c.body},
                          {"link", c.link >= 0 ? nlohmann::json(c.link_name) : nlohmann::json(nullptr)},
                          {"p_W", {c.p_W.x(), c.p_W.y(), c.p_W.z()}},
                          {"n_W", {c.n_W.x(), c.n_W.y(), c.n_W.z()}},
                          {"normal_force_n", c.normal_force_n}});
    return {{"t_s", snap.time_s},
            {"X_WO", base::PoseToJson(snap.X_WO)},
            {"X_WH", base::PoseToJson(snap.X_WH)},
            {"joints", joints},
            {"contacts", contacts}};
  };
  j["states"] = r.states_recorded ? nlohmann::json{{"closed", state(r.after_close)},
                                                   {"disturbed", state(r.after_disturb)},
                                                   {"struck", state(r.struck)}}
                                  : nlohmann::json(nullptr);
  if (r.timeline.samples.empty()) {
    j["timeline"] = nullptr;
  } else {
    nlohmann::json samples = nlohmann::json::array();
    for (const auto& row : r.timeline.samples) {
      nlohmann::json a = nlohmann::json::array();
      for (size_t k = 0; k + 1 < row.size(); ++k) a.push_back(row[k]);
      a.push_back(static_cast<int>(row.back()));  // the phase index
      samples.push_back(std::move(a));
    }
    j["timeline"] = {{"dt_s", r.timeline.dt_s},
                     {"joint_names", r.timeline.joint_names},
                     {"digit_names", r.timeline.digit_names},
                     {"phases", TimelinePhases()},
                     {"samples", std::move(samples)}};
  }
  return j;
}

}  // namespace graspsim::sim
