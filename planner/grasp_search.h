#pragma once
/// Grasp-point-pair search (paper §4) and grasp planning for a thumb-versus-
/// fingers hand. Every position, normal and pose is in the frame C of the cloud
/// given (frame-agnostic: C is the object frame O, the world W or a sensor
/// frame, whatever the caller's cloud is in); units are metres and radians.
///
/// The paper's search, made precise (docs/planning.md):
///  - resolution = mean nearest-neighbour spacing of the cloud (computed);
///    reach r = radius_factor (1.5) x resolution;
///  - for each point i with unit normal n_i, the line l_i = {p_i + s n_i : s in R}
///    (infinite in both directions, as the paper's "line");
///  - the candidates are the points j != i with squared distance to l_i
///    |v|^2 - (v.n_i)^2 <= r^2, v = p_j - p_i (double precision);
///  - t(i) is the candidate whose normal is closest to anti-parallel to n_i:
///    the smallest cosine c = n_i.n_j (alpha = acos c is then the largest),
///    ties to the smallest j;
///  - the best pair of the cloud is the i with the smallest c_i, ties to the
///    smallest i; the paper accepts it when alpha > 3.12 rad.
/// The reference search does exactly that with an all-pairs scan. The fast
/// search walks a bounding-volume hierarchy (a kd-tree with tight point and
/// normal boxes) along each line and returns bit-for-bit the same per-point
/// partners, cosines and best pair.
#include <cstdint>
#include <string>
#include <vector>

#include "base/grasp.h"
#include "planner/cloud.h"

namespace graspsim {

/// Restrictions of the candidate set shared by the reference and fast
/// searches (both apply the same tests, so they agree for any options).
struct PairSearchOptions {
  /// r = radius_factor x resolution (the paper's 1.5)
  double radius_factor = 1.5;
  /// candidates with |p_j - p_i| < min_width_m are skipped (0: none)
  double min_width_m = 0.0;
  /// candidates with |p_j - p_i| > max_width_m are skipped (0: unlimited,
  /// the paper's infinite line)
  double max_width_m = 0.0;
  /// only candidates behind p_i, (p_j - p_i).n_i < 0, i.e. on the material
  /// side of an outward normal (the paper's literal line has both sides)
  bool inward_only = false;
};

/// Per-point partners and the best pair of a cloud. Indices are into the cloud.
struct PairSearchResult {
  double resolution_m = 0.0;  ///< the resolution used
  double radius_m = 0.0;      ///< reach r of the lines
  /// partner[i]: t(i), or -1 when no candidate (or i was not queried)
  std::vector<int> partner;
  /// cos_angle[i] = n_i.n_t(i) (double, from the normalised float normals);
  /// 2 when there is no partner
  std::vector<double> cos_angle;
  int best_p = -1;  ///< the best pair's p (-1: no pair at all)
  int best_t = -1;
  double best_cos = 2.0;
  double best_angle_rad = 0.0;  ///< acos(best_cos), 0 when no pair
  uint64_t pairs_tested = 0;    ///< distance tests done (work counter)
  double seconds = 0.0;
  bool found() const { return best_p >= 0; }
};

/// Angle between two normals from their cosine: acos(clamp(c, -1, 1)).
double PairAngle(double cos_angle);

/// The paper's search, literal: for every point, every other point (O(N^2)).
/// The cloud needs finite points and finite non-zero normals (InputError
/// otherwise). `resolution_m` <= 0 computes it (MeanNearestNeighbourSpacing).
PairSearchResult PaperReferenceSearch(const base::PointCloud& cloud, double resolution_m,
                                      const PairSearchOptions& options = {});

/// The reference evaluated only for the query points `queries` (each still
/// scanning all points), for timing the O(N^2) search on big clouds by
/// sampling. Points not queried keep partner -1; best_* is over the queries.
PairSearchResult PaperReferenceSearchSubset(const base::PointCloud& cloud, double resolution_m,
                                            const std::vector<int>& queries, const PairSearchOptions& options = {});

/// The same search through a bounding-volume hierarchy over the points: a
/// line visits only the nodes whose box, grown by r, it crosses, and skips
/// those whose normals cannot beat its best cosine so far (a bound that is
/// exact under floating-point rounding). Multi-threaded (`threads` >= 1).
/// Returns exactly the reference's partner, cos_angle and best pair for any
/// thread count.
PairSearchResult FastPairSearch(const base::PointCloud& cloud, double resolution_m, int threads,
                                const PairSearchOptions& options = {});

/// The fields PlanParams::Validate names as the source of its errors (InputError(field, problem));
/// the scene's `planner:` keys. The edges spell them their own way (the CLI's PlanFlagNames, Python's
/// arguments), as base::Renamed does.
namespace plan_field {
inline constexpr char kTop[] = "planner.top";
inline constexpr char kFriction[] = "planner.friction";
inline constexpr char kMinAngle[] = "planner.min_angle";
inline constexpr char kMinWidth[] = "planner.min_width";
inline constexpr char kMaxWidth[] = "planner.max_width";
inline constexpr char kMaxCurvature[] = "planner.max_curvature";
inline constexpr char kFrame[] = "plan.frame";  ///< PlanStageParams::frame (pipeline/plan.h)
}  // namespace plan_field

/// Planner parameters (graspsim plan; the scene's `planner:` block).
struct PlanParams {
  /// "ranked": top-K distinct grasps the hand can execute (default);
  /// "paper": the paper's single best pair, accepted when alpha > 3.12 rad
  std::string mode = "ranked";
  /// how many distinct grasps to return in ranked mode (>= 1)
  int top = 10;
  /// Coulomb friction coefficient mu at the contacts; a pair is accepted when
  /// the pair axis lies in both friction cones (half-angle atan(mu): 26.6 deg
  /// for 0.5). Ignored when min_angle_rad > 0.
  double friction = 0.5;
  /// accept by the normals' angle alpha > min_angle_rad instead of the cone;
  /// 0: use the friction cone (ranked) or 3.12 rad (paper mode)
  double min_angle_rad = 0.0;
  /// widest pair the hand opens to (thumb-finger opening), m
  double max_width_m = 0.10;
  /// narrowest pair, m (about a finger's thickness): rejects pairs straddling
  /// a sharp edge whose blurred normals look opposite
  double min_width_m = 0.01;
  int threads = 1;
  uint64_t seed = 1;  ///< recorded in the output; the planner draws nothing at random
  /// the paper's 1.5 x resolution reach of the lines
  double radius_factor = 1.5;
  /// paper mode, off by default (0): a point whose neighbourhood (within 3 x
  /// resolution) has a surface variation above this lies on an edge or a
  /// vertex, where a surface normal is not defined, and takes no part in the
  /// search. A right-angled edge has 0.085; noise raises every point's figure
  /// (at 1.5 mm scan noise most points of a 6 cm box exceed 0.04), so use it
  /// on clean clouds only.
  double paper_max_curvature = 0.0;
  /// non-maximum suppression: a grasp is a duplicate of a better one when its
  /// midpoint is closer than nms_distance_m AND its axis within nms_angle_rad
  double nms_distance_m = 0.02;
  double nms_angle_rad = 0.2618;  ///< 15 deg
  /// approach directions sampled around the pair axis
  int approach_samples = 36;
  /// half-width of the corridor (across the approach plane) in which the
  /// object's extent is measured when choosing the approach, m
  double approach_corridor_m = 0.04;
  /// "fast" (default) or "reference" (the O(N^2) scan; same result)
  std::string search = "fast";
  /// frame label written in the grasps file
  std::string frame = "O";

  /// Throws InputError (source "plan") naming the bad parameter.
  void Validate() const;
};

/// Figures of a planning run besides the grasps.
struct PlanStats {
  size_t points = 0;
  bool normals_estimated = false;
  std::string normals_orientation;  ///< "given", "viewpoints" or "mst"
  size_t edge_points = 0;           ///< paper mode: points left out as edges or vertices
  size_t pairs_found = 0;           ///< points with a partner
  size_t pairs_accepted = 0;        ///< pairs passing angle/cone and widths
  double best_angle_rad = 0.0;      ///< the search's best alpha
  double radius_m = 0.0;
  double search_seconds = 0.0;
  double resolution_seconds = 0.0;                       ///< the mean nearest-neighbour spacing (kd-tree)
  double normals_seconds = 0.0;                          ///< normal estimation (0 when given)
  double orient_seconds = 0.0;                           ///< MST orientation (0 unless normals_orientation is "mst")
  double approach_seconds = 0.0;                         ///< the approach direction of every returned grasp
  double cone_half_angle_rad = 0.0;                      ///< 0 when accepting by angle
  double min_angle_rad = 0.0;                            ///< the angle criterion used (0: cone)
  Eigen::Vector3d centroid_C = Eigen::Vector3d::Zero();  ///< COM estimate (points' mean)
  /// fraction of normals pointing away from the centroid: well above 0.5 for
  /// outward normals of most objects; below 0.5 suggests inward-facing normals
  double away_from_centroid_fraction = 0.0;
  std::string verdict;  ///< one line: why graspable or not
};

/// Plans grasps on `cloud_C` (frame C). Uses the cloud's normals when present
/// (they must be outward); otherwise estimates them (PCL) and orients them
/// outward (towards cloud.viewpoints when filled, else by MST propagation
/// seeded at extreme points: see planner/orient_normals.h). Throws InputError
/// on an empty or too small cloud (< 10 points), non-finite points or normals,
/// a degenerate resolution, or bad parameters. No grasp is not an error:
/// graspable = false. Grasps are sorted by score (best first).
base::GraspSet PlanGrasps(const base::PointCloud& cloud_C, const PlanParams& params, PlanStats* stats = nullptr);

/// The approach direction for a pair (used by PlanGrasps): among
/// `samples` unit directions perpendicular to p->t, the one along which the
/// cloud's points inside a corridor of half-width `corridor_m` extend least
/// beyond the midpoint (towards free space, away from the bulk); ties to the
/// first sample. The palm comes from +approach.
Eigen::Vector3d ChooseApproach(const base::PointCloud& cloud_C, const Eigen::Vector3d& p, const Eigen::Vector3d& t,
                               int samples, double corridor_m);

}  // namespace graspsim
