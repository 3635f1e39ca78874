// The protocols: the phases of one trial in their order (the default one and DexGraspBench), the
// trials of a grasp set on a pool of threads, and the holding margin found by bisection over trials.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <mutex>
#include <thread>

#include "base/clock.h"
#include "base/error.h"
#include "base/format.h"
#include "sim/trial.h"
#include "sim/trial_phases.h"

namespace graspsim::sim {

namespace {

// The DexGraspBench protocol: per direction a fresh grasp (pre-grasp, approach, close, settle) and the
// external force; the first direction that fails ends the trial. The result keeps the first grasp's
// close snapshot and forces, the last direction's disturb snapshot, and the largest slip.
TrialResult RunDexGraspBench(const WorldModel& world, const base::Grasp& grasp_O, const TrialParams& params) {
  TrialResult r;
  double sim_seconds = 0.0;
  long steps = 0;
  std::optional<Ending> end;
  TrialParams later = params;
  later.analytic = false;  // the result keeps the first grasp's analytic check
  for (int direction = 0; direction < 6 && !end; ++direction) {
    TrialResult rd;
    double rd_time = 0.0;
    {
      TrialState s(world, grasp_O, direction == 0 ? params : later, rd);
      for (const auto phase : {&TrialState::PreGrasp, &TrialState::Approach, &TrialState::Close, &TrialState::Settle}) {
        if ((end = (s.*phase)())) break;
      }
      if (!end) {
        const TrialResult::Direction d = s.ExternalForce(direction);
        rd.directions.push_back(d);
        if (s.unstable_phase()) {
          end = s.UnstableEnding();
        } else if (!d.passed) {
          end = Ending{Outcome::kLost, Phase::kDisturb,
                       "DexGraspBench: pushed along " + d.axis + " with " +
                           base::FormatG(world.target().mass_kg * params.external_accel, 4) + " N the object moved " +
                           base::FormatG(d.slip_m * 1000, 4) + " mm, " + base::FormatG(d.slip_rad * 180 / M_PI, 4) +
                           " deg (limits " + base::FormatG(params.external_translation_tol_m * 1000, 4) + " mm, " +
                           base::FormatG(params.external_rotation_tol_rad * 180 / M_PI, 4) + " deg)"};
        }
      }
      rd_time = s.time_s();
      s.FinishTimeline();
    }
    // one timeline over the directions: each direction's samples after the earlier ones' time
    for (auto& row : rd.timeline.samples) row[0] = Micro(row[0] + sim_seconds);
    if (direction > 0)
      r.timeline.samples.insert(r.timeline.samples.end(), rd.timeline.samples.begin(), rd.timeline.samples.end());
    sim_seconds += rd_time;
    steps += rd.steps;
    if (direction == 0) {
      r = rd;
    } else {
      r.directions.insert(r.directions.end(), rd.directions.begin(), rd.directions.end());
      r.after_disturb = rd.after_disturb;
      r.min_normal_force_n = std::min(r.min_normal_force_n, rd.min_normal_force_n);
      r.contact_links = rd.contact_links;
      r.max_slip_from_close_m = std::max(r.max_slip_from_close_m, rd.max_slip_from_close_m);
      r.max_slip_from_close_rad = std::max(r.max_slip_from_close_rad, rd.max_slip_from_close_rad);
    }
  }
  for (const auto& d : r.directions) {
    r.max_slip_m = std::max(r.max_slip_m, d.slip_m);
    r.max_slip_rad = std::max(r.max_slip_rad, d.slip_rad);
  }
  if (!end) end = Ending{Outcome::kHeld, Phase::kNone, ""};
  r.outcome = end->outcome;
  r.failed_phase = end->phase;
  r.detail = end->detail;
  r.sim_seconds = sim_seconds;
  r.steps = steps;
  return r;
}

// The graspsim protocol: pre-grasp, approach, close, settle, disturb, then the verdict.
TrialResult RunGraspsim(const WorldModel& world, const base::Grasp& grasp_O, const TrialParams& params) {
  TrialResult r;
  std::optional<Ending> end;
  {
    TrialState s(world, grasp_O, params, r);
    for (const auto phase : {&TrialState::PreGrasp, &TrialState::Approach, &TrialState::Close, &TrialState::Settle,
                             &TrialState::Disturb}) {
      if ((end = (s.*phase)())) break;
    }
    if (!end) end = s.Verdict();
    s.FinishTimeline();
    r.sim_seconds = s.time_s();
  }
  r.outcome = end->outcome;
  r.failed_phase = end->phase;
  r.detail = end->detail;
  return r;
}

TrialResult RunProtocol(const WorldModel& world, const base::Grasp& grasp_O, const TrialParams& params) {
  TrialResult r = params.protocol == Protocol::kDexGraspBench ? RunDexGraspBench(world, grasp_O, params)
                                                              : RunGraspsim(world, grasp_O, params);
  SetToleranceMargins(r, params);
  return r;
}

// a grasp the trial can take: finite points, normals, approach and frame (the grasps file's reader
// checks the same; a grasp made in code may not have been)
void ValidateGrasp(const base::Grasp& g) {
  const std::pair<const char*, bool> fields[] = {{"p", g.p.allFinite()},
                                                 {"t", g.t.allFinite()},
                                                 {"normal_p", g.normal_p.allFinite()},
                                                 {"normal_t", g.normal_t.allFinite()},
                                                 {"approach", g.approach.allFinite()},
                                                 {"X_CG", g.X_CG.matrix().allFinite()}};
  for (const auto& [name, finite] : fields)
    if (!finite) throw base::InputError("grasp", std::string(name) + " is not finite");
}

// the result of a trial that could not be run: the grasp, Outcome::kError and why
TrialResult ErrorTrial(const base::Grasp& grasp_O, const std::string& why) {
  TrialResult r;
  r.grasp_O = grasp_O;
  r.outcome = Outcome::kError;
  r.failed_phase = Phase::kNone;
  r.detail = why;
  return r;
}

std::string Deg(double rad) { return base::FormatG(rad * 180 / M_PI, 3); }
std::string Mm(double m) { return base::FormatG(m * 1000, 3); }

}  // namespace

void SetToleranceMargins(TrialResult& r, const TrialParams& p) {
  TrialResult::ToleranceMargins m;
  // the verdict came from the figures: held, or failed in the disturbance
  m.valid = r.failed_phase == Phase::kNone || r.failed_phase == Phase::kDisturb;
  if (m.valid) {
    const bool dex = p.protocol == Protocol::kDexGraspBench;
    const double tol_m = dex ? p.external_translation_tol_m : p.translation_tol_m;
    const double tol_rad = dex ? p.external_rotation_tol_rad : p.rotation_tol_rad;
    const double slip_m = dex ? r.max_slip_m : std::max(r.max_slip_m, r.max_slip_from_close_m);
    const double slip_rad = dex ? r.max_slip_rad : std::max(r.max_slip_rad, r.max_slip_from_close_rad);
    m.slip_m = tol_m - slip_m;
    m.slip_rad = tol_rad - slip_rad;
    std::vector<std::string> notes;
    if (std::abs(m.slip_m) <= p.near_band * tol_m) {
      m.near.push_back("translation");
      notes.push_back("translation " + Mm(slip_m) + " mm against " + Mm(tol_m) + " mm");
    }
    if (std::abs(m.slip_rad) <= p.near_band * tol_rad) {
      m.near.push_back("rotation");
      notes.push_back("rotation " + Deg(slip_rad) + " deg against " + Deg(tol_rad) + " deg");
    }
    if (!dex) {
      m.force_n = r.min_normal_force_n - p.min_hold_force_n;
      if (std::abs(*m.force_n) <= p.near_band * p.min_hold_force_n) {
        m.near.push_back("grip");
        notes.push_back("grip " + base::FormatG(r.min_normal_force_n, 3) + " N against " +
                        base::FormatG(p.min_hold_force_n, 3) + " N");
      }
      const double residual = r.wrench.force_rel;
      m.carry = p.carry_residual - residual;
      if (std::abs(*m.carry) <= p.near_band * p.carry_residual) {
        m.near.push_back("carry");
        notes.push_back("carry residual " + base::FormatG(100 * residual, 3) + " % against " +
                        base::FormatG(100 * p.carry_residual, 3) + " %");
      }
    }
    for (size_t i = 0; i < notes.size(); ++i) m.note += (i ? ", " : "") + notes[i];
  }
  r.margins = m;
}

TrialResult RunTrial(const WorldModel& world, const base::Grasp& grasp_O, const TrialParams& params) {
  const auto wall0 = base::Clock::now();
  params.Validate();
  ValidateGrasp(grasp_O);
  TrialResult r = RunProtocol(world, grasp_O, params);
  // the convergence gate: near a tolerance (or every trial) the trial again at refined settings,
  // whose verdict wins
  const bool again = params.step_refinement == 1 &&
                     (params.verify == Verify::kAll || (params.verify == Verify::kNear && !r.margins.near.empty()));
  if (again) {
    TrialParams refined = params;
    refined.step_refinement = params.refine_factor;
    TrialResult f = RunProtocol(world, grasp_O, refined);
    TrialResult::Convergence& c = f.convergence;
    c.checked = true;
    c.converged = f.outcome == r.outcome;
    c.refine_factor = params.refine_factor;
    c.step_s = world.scene().world.time_step_s / params.refine_factor;
    c.coarse_outcome = r.outcome;
    c.coarse_slip_m = std::max(r.max_slip_m, r.max_slip_from_close_m);
    c.coarse_slip_rad = std::max(r.max_slip_rad, r.max_slip_from_close_rad);
    c.coarse_sim_seconds = r.sim_seconds;
    r = std::move(f);
  }
  r.wall_seconds = base::SecondsSince(wall0);
  return r;
}

std::vector<TrialResult> RunTrials(const WorldModel& world, const std::vector<base::Grasp>& grasps_O,
                                   const TrialParams& params, int threads, const TrialObserver& observer) {
  std::vector<TrialResult> out(grasps_O.size());
  std::atomic<size_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  // the observer's state, under report_mutex: which trials are done, how many,
  // and the first index not yet passed to on_trial_done
  std::mutex report_mutex;
  std::vector<char> done(grasps_O.size(), 0);
  size_t finished = 0, in_order = 0;
  bool observer_failed = false;
  const bool observed = observer.on_finished || observer.on_trial_done;
  const auto report = [&](size_t i) {
    std::lock_guard<std::mutex> lock(report_mutex);
    done[i] = 1;
    ++finished;
    if (observer_failed) return;
    try {
      if (observer.on_finished) observer.on_finished(finished, out[i]);
      for (; in_order < out.size() && done[in_order]; ++in_order)
        if (observer.on_trial_done) observer.on_trial_done(in_order, out[in_order]);
    } catch (...) {
      observer_failed = true;
      std::lock_guard<std::mutex> error_lock(error_mutex);
      if (!error) error = std::current_exception();
    }
  };
  params.Validate();  // bad params fail the whole call (every trial would fail the same way)
  const auto worker = [&] {
    for (size_t i = next++; i < grasps_O.size(); i = next++) {
      // one failing trial never takes the others with it: it is an `error` result of its own
      try {
        out[i] = RunTrial(world, grasps_O[i], params);
      } catch (const base::InputError& e) {
        out[i] = ErrorTrial(grasps_O[i], e.what());
      } catch (const std::exception& e) {
        out[i] = ErrorTrial(grasps_O[i], std::string("internal error: ") + e.what());
      } catch (...) {
        out[i] = ErrorTrial(grasps_O[i], "internal error: an unknown exception");
      }
      out[i].index = static_cast<int>(i);
      if (observed) report(i);
    }
  };
  const int n = std::max(1, std::min<int>(threads, static_cast<int>(grasps_O.size())));
  std::vector<std::thread> pool;
  for (int k = 1; k < n; ++k) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);
  return out;
}

double HoldingMargin(const WorldModel& world, const base::Grasp& grasp_O, const TrialParams& params, double max_accel,
                     int iterations) {
  TrialParams p = params;
  p.record_snapshots = false;
  p.analytic = false;  // only the outcome of each trial is used
  const auto holds = [&](double a) {
    p.linear_accel = a;
    return RunTrial(world, grasp_O, p).outcome == Outcome::kHeld;
  };
  double lo = params.linear_accel;
  if (!holds(lo)) return 0.0;
  double hi = lo;
  // doubling until it fails (or max_accel holds)
  while (true) {
    hi = std::min(2 * hi, max_accel);
    if (!holds(hi)) break;
    lo = hi;
    if (hi >= max_accel) return max_accel;
  }
  for (int k = 0; k < iterations; ++k) {
    const double mid = 0.5 * (lo + hi);
    if (holds(mid))
      lo = mid;
    else
      hi = mid;
  }
  return lo;
}

}  // namespace graspsim::sim
