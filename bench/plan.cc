// bench plan: the paper's O(N^2) grasp-pair search against the BVH line walk,
// on noisy box clouds of growing size, from one run.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <random>

#include "base/clock.h"
#include "bench/bench.h"
#include "planner/grasp_search.h"
#include "sim/mesh.h"

namespace graspsim::bench {
namespace {

base::PointCloud BenchCloud(size_t n, uint64_t seed) {
  base::PointCloud c = sim::SampleSurface(sim::MakeBox({0.12, 0.08, 0.05}), n, seed);
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> g(0.f, 1.f);
  for (size_t i = 0; i < c.size(); ++i) {
    c.points[i] += 0.0003f * Eigen::Vector3f(g(rng), g(rng), g(rng));
    c.normals[i] = (c.normals[i] + 0.03f * Eigen::Vector3f(g(rng), g(rng), g(rng))).normalized();
  }
  return c;
}

// process CPU time, s: for the single-threaded runs, less disturbed than wall
// time by other processes on a shared machine
double CpuSeconds() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }

// PlanGrasps' stage figures as JSON
nlohmann::json StageJson(const PlanStats& st) {
  return {{"resolution", st.resolution_seconds},
          {"normals", st.normals_seconds},
          {"orient", st.orient_seconds},
          {"search", st.search_seconds},
          {"approach", st.approach_seconds}};
}

// The whole plan, fast and reference search, on `c` without its normals (or
// with them: `keep_normals`). The
// reference's whole plan is run when `full`; beyond, it is the fast plan's
// other stages (the same code) plus the all-pairs reference's search time
// extrapolated from sampled queries (`ref_search_seconds`: every pair is
// tested in either mode, so the mode changes little of it).
nlohmann::json WholePlan(const base::PointCloud& with_normals, bool keep_normals, const BenchContext& ctx, bool full,
                         double ref_search_seconds) {
  base::PointCloud c = with_normals;
  if (!keep_normals) c.normals.clear();
  PlanParams pp;
  pp.threads = ctx.threads;
  pp.seed = ctx.seed;
  PlanStats fast_st;
  const base::GraspSet fast = PlanGrasps(c, pp, &fast_st);
  nlohmann::json j;
  j["threads"] = ctx.threads;
  j["fast_seconds"] = fast.seconds;
  j["fast_stage_seconds"] = StageJson(fast_st);
  j["normals"] = fast_st.normals_orientation;
  j["grasps"] = fast.grasps.size();
  if (full) {
    pp.search = "reference";
    PlanStats ref_st;
    const base::GraspSet ref = PlanGrasps(c, pp, &ref_st);
    j["reference_seconds"] = ref.seconds;
    j["reference_stage_seconds"] = StageJson(ref_st);
    bool same = ref.grasps.size() == fast.grasps.size();
    for (size_t g = 0; same && g < ref.grasps.size(); ++g)
      same = ref.grasps[g].index_p == fast.grasps[g].index_p && ref.grasps[g].index_t == fast.grasps[g].index_t;
    j["same_grasps"] = same;
  } else {
    const double others = fast.seconds - fast_st.search_seconds;
    j["reference_seconds"] = others + ref_search_seconds;
    j["reference_extrapolated"] = true;
  }
  j["speedup"] = j["reference_seconds"].get<double>() / fast.seconds;
  return j;
}

nlohmann::json RunPlanBench(const BenchContext& ctx) {
  const std::vector<size_t> sizes =
      ctx.quick ? std::vector<size_t>{2000, 10000} : std::vector<size_t>{10000, 57000, 200000};
  const size_t full_reference_limit = ctx.quick ? 10000 : 57000;  // beyond: sampled queries
  const size_t sampled_queries = 2000;
  nlohmann::json rows = nlohmann::json::array();
  std::vector<double> t_ref, t_fast1, t_fast;
  for (size_t n : sizes) {
    const base::PointCloud c = BenchCloud(n, ctx.seed + n);
    nlohmann::json row;
    row["points"] = n;

    // the resolution once (kd-tree), outside both timings
    const auto t0 = base::Clock::now();
    const double res = MeanNearestNeighbourSpacing(c);
    row["resolution_seconds"] = base::SecondsSince(t0);
    row["resolution_m"] = res;

    // fast search, one thread and all threads
    const double c0 = CpuSeconds();
    const PairSearchResult f1 = FastPairSearch(c, res, 1);
    const double fast_cpu = CpuSeconds() - c0;
    const PairSearchResult fn = FastPairSearch(c, res, ctx.threads);
    row["fast_seconds_1_thread"] = f1.seconds;
    row["fast_seconds"] = fn.seconds;
    row["fast_threads"] = ctx.threads;
    row["fast_pairs_tested"] = f1.pairs_tested;
    row["threads_identical"] = f1.partner == fn.partner && f1.cos_angle == fn.cos_angle;

    // the reference: full, or on a random subset of query points, extrapolated
    std::vector<int> queries;
    const bool full = n <= full_reference_limit;
    if (!full) {
      std::mt19937_64 rng(ctx.seed);
      std::uniform_int_distribution<int> pick(0, static_cast<int>(n) - 1);
      for (size_t q = 0; q < sampled_queries; ++q) queries.push_back(pick(rng));
    }
    const double c1 = CpuSeconds();
    const PairSearchResult ref = full ? PaperReferenceSearch(c, res) : PaperReferenceSearchSubset(c, res, queries);
    const double scale = full ? 1.0 : static_cast<double>(n) / sampled_queries;
    const double ref_cpu = (CpuSeconds() - c1) * scale;
    const double ref_seconds = ref.seconds * scale;
    row["reference_cpu_seconds"] = ref_cpu;
    row["fast_cpu_seconds_1_thread"] = fast_cpu;
    row["speedup_cpu_1_thread"] = ref_cpu / fast_cpu;
    row["reference_seconds"] = ref_seconds;
    row["reference_extrapolated"] = !full;
    if (!full) row["reference_queries"] = sampled_queries;
    row["reference_pairs_tested"] = ref.pairs_tested;

    // identical results on the points both evaluated
    size_t compared = 0, mismatches = 0;
    for (size_t i = 0; i < n; ++i) {
      if (!full && ref.partner[i] < 0 &&
          std::find(queries.begin(), queries.end(), static_cast<int>(i)) == queries.end())
        continue;
      ++compared;
      if (ref.partner[i] != f1.partner[i] || ref.cos_angle[i] != f1.cos_angle[i]) ++mismatches;
    }
    row["compared_points"] = compared;
    row["mismatches"] = mismatches;
    if (full) row["same_best_pair"] = ref.best_p == f1.best_p && ref.best_t == f1.best_t && ref.best_cos == f1.best_cos;
    row["best_angle_rad"] = f1.best_angle_rad;
    row["speedup_1_thread"] = ref_seconds / f1.seconds;
    row["speedup"] = ref_seconds / fn.seconds;

    // the ranked mode's restricted search (inward side, 1-10 cm widths)
    PairSearchOptions ro;
    ro.inward_only = true;
    ro.min_width_m = 0.01;
    ro.max_width_m = 0.10;
    row["ranked_search_seconds_1_thread"] = FastPairSearch(c, res, 1, ro).seconds;

    // the whole plan (what `graspsim plan` does between reading the cloud and
    // writing the grasps: resolution, normal estimation and MST orientation,
    // the search, ranking, approach directions) on the cloud without its
    // normals, default ranked mode, fast against reference search
    row["whole_plan"] = WholePlan(c, /*keep_normals=*/false, ctx, full, ref_seconds);
    // and on the cloud with its normals (as `scan` writes a model)
    row["whole_plan_given_normals"] = WholePlan(c, /*keep_normals=*/true, ctx, full, ref_seconds);

    t_ref.push_back(ref_seconds);
    t_fast1.push_back(f1.seconds);
    t_fast.push_back(fn.seconds);
    rows.push_back(row);
  }
  // empirical scaling exponents between the smallest and largest size
  const double span = std::log(static_cast<double>(sizes.back()) / sizes.front());
  nlohmann::json out;
  out["baseline"] = "paper §4 all-pairs search (reference), single thread";
  out["cloud"] = "noisy box 0.12 x 0.08 x 0.05 m (0.3 mm point noise, 0.03 normal noise)";
  out["whole_plan"] =
      "sizes[].whole_plan: PlanGrasps on the cloud without normals (estimated, MST-oriented), ranked mode, "
      "fast against reference search; beyond the reference limit the reference is the fast plan's other stages "
      "plus the extrapolated paper-search reference time; sizes[].whole_plan_given_normals: the same with the "
      "cloud's normals given (a model from scan)";
  out["sizes"] = rows;
  out["scaling_exponent_reference"] = std::log(t_ref.back() / t_ref.front()) / span;
  out["scaling_exponent_fast_1_thread"] = std::log(t_fast1.back() / t_fast1.front()) / span;
  out["scaling_exponent_fast"] = std::log(t_fast.back() / t_fast.front()) / span;
  return out;
}

const bool kPlanRegistered = RegisterBenchStage(
    "plan",
    "grasp-pair search: paper's all-pairs reference vs line walk in a BVH (exact), at 10k/57k/200k points; "
    "and the whole plan (normals, orientation, search, approach) fast vs reference",
    RunPlanBench);

}  // namespace
}  // namespace graspsim::bench
