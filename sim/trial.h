#pragma once
/// Grasp trials in a zero-gravity Bullet world (docs/design.md §5): pre-grasp
/// (collision check), approach, close, settle, disturb, verdict. Every trial
/// builds a fresh Bullet world from the compiled WorldModel (shared, read
/// only) with a fixed insertion order and runs single-threaded Bullet, so
/// results are bit-identical across repeats and thread counts.
/// Frames: W world, O object (mesh frame), B a body's principal COM frame,
/// H palm, G grasp frame.
#include <Eigen/Geometry>
#include <functional>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

#include "base/grasp.h"
#include "sim/bullet_hand.h"
#include "sim/mesh.h"
#include "sim/scene.h"
#include "sim/trial_params.h"
#include "sim/world_model.h"

namespace graspsim::sim {

/// How a trial ended (JSON: "held", "slipped", "lost", "no_contact", "collision", "unreachable",
/// "unstable", "pushed", "error"; docs/physics.md). kPushed: the hand struck the floating object before
/// the close and moved it beyond the push tolerances (TrialParams::push_translation_tol_m). kError: the
/// trial could not be run (a grasp that is not finite, or an internal error); `detail` says what, and
/// the other trials of the set run as usual (RunTrials).
enum class Outcome { kHeld, kSlipped, kLost, kNoContact, kCollision, kUnreachable, kUnstable, kPushed, kError };
/// The phase a trial failed in (JSON: null, "pre_grasp", "approach", "close", "settle", "disturb").
enum class Phase { kNone, kPreGrasp, kApproach, kClose, kSettle, kDisturb };

/// The JSON name of an outcome or a phase ("" for Phase::kNone, written as null).
const char* ToString(Outcome outcome);
const char* ToString(Phase phase);
/// The outcome or phase of a JSON name; nullopt for an unknown name.
std::optional<Outcome> OutcomeFromString(const std::string& name);
std::optional<Phase> PhaseFromString(const std::string& name);

/// How the hand closes on a pair (JSON "grasp_type"; docs/physics.md, "Grasp types"): kFingers, the
/// paper's thumb against the four fingers' pads, for pairs the pads can oppose; kPinch, a fingertip
/// pinch for narrow pairs (up to the hand's <pinch max_width_m>): thumb and finger tips driven along
/// the hand's pinch table from open to closed, meeting at the pinch frame P.
enum class GraspType { kFingers, kPinch };
/// "fingers", "pinch"
const char* ToString(GraspType type);

/// A collision or visual shape instance of the hand in the world, for snapshots.
struct ShapeInstance {
  enum Type { kBox, kCylinder, kSphere, kMesh } type = kBox;
  Eigen::Vector3d dims = Eigen::Vector3d::Zero();  ///< box full size; cylinder (radius, length); sphere radius
  Eigen::Isometry3d X_W = Eigen::Isometry3d::Identity();
  int link = -1;          ///< URDF link index of the hand
  std::string mesh_path;  ///< kMesh only: the mesh file (dims = its scale)
  /// visuals only: the URDF material's colour and name (UrdfGeometry::rgb); nullopt: the picture's hand colour
  std::optional<Eigen::Vector3f> rgb;
  std::string material;
};

/// URDF geometry `g` of hand link `link` as a shape in W, the link at X_WL.
ShapeInstance ShapeInstanceOf(const UrdfGeometry& g, const Eigen::Isometry3d& X_WL, int link);

/// A contact point on the target in a snapshot.
struct SnapshotContact {
  std::string body;  ///< the other body: "hand link 'thumb_distal'", "obstacle 'wall'", "object 'b'"
  int link = -1;     ///< URDF link index when the other body is a hand link, else -1
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();  ///< the point on the target, world, m
  std::string link_name;                          ///< that hand link's URDF name, "" when not a hand link
  /// unit normal along which the normal force pushes the target (into it), world
  Eigen::Vector3d n_W = Eigen::Vector3d::Zero();
  double normal_force_n = 0.0;                    ///< of the last step, N
  double friction = 0.0;  ///< the coefficient Bullet used (m_combinedFriction; FrictionModel::Combine)
};

struct TrialSnapshot {
  bool valid = false;
  double time_s = 0.0;
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_WH = Eigen::Isometry3d::Identity();
  std::vector<ShapeInstance> hand_shapes;  ///< the hand's collision shapes (what Bullet collides)
  /// the hand's visual shapes (URDF <visual>, what the pictures draw by default): links without a
  /// visual contribute their collision shapes; frame-only links their visuals at their frame
  std::vector<ShapeInstance> hand_visuals;
  std::vector<SnapshotContact> contacts;  ///< every contact point on the target
  /// every moving (non-fixed) URDF joint of the hand in URDF order: its name and position, rad or m
  std::vector<std::pair<std::string, double>> joints;
};

/// Where everything was during a trial, sampled every dt_s of simulated time from the start of the
/// approach to the end of the trial (and at its last step), inside the trial's own step loop
/// (docs/physics.md, "Timeline"). Numbers are rounded to 1e-6.
struct TrialTimeline {
  double dt_s = 0.0;
  std::vector<std::string> joint_names;  ///< the moving URDF joints, URDF order
  std::vector<std::string> digit_names;  ///< "thumb", then the fingers (HandModel::finger_names)
  /// one row per sample: t_s, X_WO (x, y, z, qw, qx, qy, qz), X_WH (the same), the joints'
  /// positions (joint_names order), each digit's total normal force on the object, N (digit_names
  /// order), and last the phase index (0 approach, 1 close, 2 settle, 3 disturb)
  std::vector<std::vector<double>> samples;
};
/// The timeline's phase names, by phase index: "approach", "close", "settle", "disturb".
const std::vector<std::string>& TimelinePhases();

/// Net contact wrench on the object against m·a (I·alpha) of the commanded palm motion, averaged
/// over the steady part of each constant-acceleration stretch (12 linear, 12 angular stretches).
struct WrenchResidual {
  double force_n = 0.0;            ///< largest |mean contact force - m·a| over the linear stretches, N
  double force_rel = 0.0;          ///< the same divided by m·|a|
  double force_rel_median = 0.0;   ///< median over the linear stretches of |mean force - m·a| / (m·|a|)
  double torque_nm = 0.0;          ///< largest |mean contact torque about the COM - I·alpha|, N·m
  double torque_rel = 0.0;         ///< divided by |I·alpha|
  double torque_rel_median = 0.0;  ///< median over the angular stretches
};

/// The analytic check of a trial (docs/physics.md, "Checks that do not depend on Bullet"): from the
/// hand's contacts on the object at the end of settle alone (points, normals, the friction Bullet
/// applied, normal-force bounds from the joints' torque limits), can forces inside the linearised
/// friction cones resist each of the twelve disturbance wrenches (±x, ±y, ±z linear, ±x, ±y, ±z
/// angular, as the disturb phase commands them)? And the Ferrari–Canny ε of the contact set.
struct AnalyticCheck {
  bool valid = false;        ///< false when the trial ended before the end of settle
  int contacts = 0;          ///< contact points used (nearby points of one link merged)
  double epsilon = 0.0;      ///< Ferrari–Canny ε (L1, torques over the object's radius from its COM)
  double rho_m = 0.0;        ///< that radius, m
  bool resists = false;      ///< every disturbance wrench can be balanced within the bounds
  double min_scale = 0.0;    ///< smallest fraction of a disturbance wrench that can be balanced, [0, 1]
  std::string weakest;       ///< the disturbance of min_scale: "+x", "-y", "+rx", ...
  double bound_sum_n = 0.0;  ///< sum of the contacts' normal-force bounds, N
};

struct TrialResult {
  int index = 0;  ///< index of the grasp in the input
  base::Grasp grasp_O;
  GraspType grasp_type = GraspType::kFingers;  ///< chosen from the pair's width (TrialParams::pinch)
  Outcome outcome = Outcome::kNoContact;       ///< set by every trial
  Phase failed_phase = Phase::kNone;           ///< kNone when held
  std::string detail;                          ///< one line: what failed (body names for collisions and instability)
  double max_slip_m = 0.0;  ///< largest object motion in the palm frame during disturb, from the end of settle
  double max_slip_rad = 0.0;
  /// the same measured from the end of close (the moment the grasp formed), over settle and disturb:
  /// what the pictures hand_closed.png -> hand_disturbed.png show
  double max_slip_from_close_m = 0.0;
  double max_slip_from_close_rad = 0.0;
  std::vector<std::pair<std::string, double>> finger_forces_n;  ///< normal force per finger at the end of settle
  double min_normal_force_n = 0.0;  ///< smallest of thumb and fingers' total normal force during disturb
  WrenchResidual wrench;
  int contact_links = 0;  ///< hand links touching the object at the end
  double sim_seconds = 0.0;
  double wall_seconds = 0.0;
  long steps = 0;
  double close_seconds = 0.0;         ///< duration of the close phase (stall or timeout), s
  std::optional<double> margin_m_s2;  ///< holding margin (largest linear acceleration held)
  Eigen::Isometry3d X_WH_grasp = Eigen::Isometry3d::Identity();
  TrialSnapshot after_close, after_disturb;
  /// a pushed trial: the state when the push tolerance was crossed on the approach (JSON states.struck)
  TrialSnapshot struck;
  bool states_recorded = false;  ///< TrialParams::record_snapshots was on (trials.json "states" is not null)
  TrialTimeline timeline;        ///< empty samples: no timeline (off, or the trial ended before the approach)
  AnalyticCheck analytic;  ///< the analytic check at the end of settle (TrialParams::analytic)
  /// kDexGraspBench: per direction tried ("-x", "+x", ...; stops at the first failure), the largest
  /// object translation (m) and rotation (rad) from its initial pose, and whether it passed
  struct Direction {
    std::string axis;
    double slip_m = 0.0, slip_rad = 0.0;
    bool passed = false;
  };
  std::vector<Direction> directions;
  /// How far the figures that decided the verdict lie from their tolerances (docs/physics.md, "Near a
  /// tolerance and the convergence gate"): positive on the held side, negative beyond. Set
  /// (`valid`) when the trial reached its verdict: held, or slipped or lost in the disturbance.
  struct ToleranceMargins {
    bool valid = false;
    /// the translation tolerance minus the larger slip (from the end of settle or of close), m
    /// (DexGraspBench: its external translation tolerance minus the largest translation)
    double slip_m = 0.0;
    double slip_rad = 0.0;          ///< the same for the rotation, rad
    std::optional<double> force_n;  ///< the weakest grip minus min_hold_force_n, N (graspsim protocol only)
    /// carry_residual minus the force residual (WrenchResidual::force_rel): how far the object was
    /// from not being carried (graspsim protocol only)
    std::optional<double> carry;
    /// the figures within TrialParams::near_band of their tolerance: "translation", "rotation",
    /// "grip", "carry"
    std::vector<std::string> near;
    /// one line for the table and the report: "rotation 9.59 deg against 10 deg", "" when none is near
    std::string note;
  };
  ToleranceMargins margins;
  /// The strike that ended a pushed trial (Outcome::kPushed): the hand link that first touched the
  /// object on the approach, when (s of simulated time), and how far the object had moved when the
  /// push tolerance was crossed.
  struct Push {
    bool valid = false;
    std::string link;
    double time_s = 0.0;
    double moved_m = 0.0;
    double moved_rad = 0.0;
  };
  Push push;
  /// The convergence gate's second run (TrialParams::verify): when `checked`, the trial was run again
  /// at refined settings and this result is the refined run's; `coarse` is the verdict at the world's
  /// own step.
  struct Convergence {
    bool checked = false;
    bool converged = true;  ///< the refined outcome equals the coarse one
    int refine_factor = 1;
    double step_s = 0.0;  ///< the refined step, s
    Outcome coarse_outcome = Outcome::kNoContact;
    double coarse_slip_m = 0.0, coarse_slip_rad = 0.0;  ///< the coarse run's larger slips
    double coarse_sim_seconds = 0.0;
  };
  Convergence convergence;
};

/// How close (m) the part comes to the palm's face, along the palm normal, within the palm's outline,
/// when the palm is at X_OH (frame O of the part): the smallest height above the face over the mesh's
/// triangles clipped to the outline; +infinity when nothing lies over the palm (negative: it
/// intersects the palm).
double PalmGap(const TriangleMesh& mesh_O, const Eigen::Isometry3d& X_OH, const Eigen::AlignedBox3d& palm_box_H);

/// The grasp type a trial of grasp_O uses (TrialParams::pinch, the hand's pinch width, and the
/// palm gap of the pinch pose against pinch_palm_gap_m).
GraspType ChooseGraspType(const WorldModel& world, const base::Grasp& grasp_O, const TrialParams& params);

/// Sets r.margins from the trial's figures against the tolerances of `params` (RunTrial does it for
/// every trial; docs/physics.md, "Near a tolerance and the convergence gate").
void SetToleranceMargins(TrialResult& r, const TrialParams& params);

/// Runs one trial of grasp_O (expressed in the target frame O) in a fresh
/// Bullet world built from `world` (read only; nothing is loaded or
/// decomposed here), with its tolerance margins; the convergence gate
/// (params.verify) runs it again at refined settings when asked, and the
/// refined result is returned with its `convergence`. Throws InputError for
/// out-of-range params, and for a grasp with a non-finite point, normal or
/// frame (naming the field).
TrialResult RunTrial(const WorldModel& world, const base::Grasp& grasp_O, const TrialParams& params);

/// What RunTrials tells its caller while it works. Both callbacks are called
/// from whichever worker thread finished a trial, one call at a time (never
/// concurrently), so they need no locking of their own. They must not call
/// RunTrials. An exception thrown by a callback stops further callbacks and is
/// rethrown by RunTrials once the workers are done. They observe only: the
/// results do not depend on them.
struct TrialObserver {
  /// Each trial as it finishes, in completion order (which depends on the
  /// thread count); `finished` counts the trials done so far, 1..n.
  std::function<void(size_t finished, const TrialResult& result)> on_finished;
  /// Trial k as soon as trials 0..k are all done: called in index order
  /// 0, 1, ..., n-1 whatever the thread count (a table printed from it is the
  /// same for any --threads).
  std::function<void(size_t index, const TrialResult& result)> on_trial_done;
};

/// Runs the trials on `threads` threads sharing `world`; result i is grasp i,
/// identical for any thread count. `observer` hears of each trial as it ends.
/// Out-of-range params throw InputError before any trial runs. One failing
/// trial never takes the others with it: a trial that throws (a grasp that
/// is not finite, an internal error) is result i with Outcome::kError and
/// the exception's message in `detail` ("grasp: p is not finite", "internal
/// error: ..."), reported to the observer like any other.
std::vector<TrialResult> RunTrials(const WorldModel& world, const std::vector<base::Grasp>& grasps_O,
                                   const TrialParams& params, int threads, const TrialObserver& observer = {});

/// Largest linear acceleration (m/s²) that the grasp holds, by doubling from
/// params.linear_accel and then bisection (`iterations` halvings); 0 when it
/// does not hold at params.linear_accel. Angular acceleration stays fixed.
double HoldingMargin(const WorldModel& world, const base::Grasp& grasp_O, const TrialParams& params,
                     double max_accel = 256.0, int iterations = 4);

/// The per-trial JSON of trials.json (keys in docs/physics.md). With
/// `wall_time` false, wall_seconds is null (byte-identical reruns).
nlohmann::json TrialToJson(const TrialResult& r, bool wall_time = true);

}  // namespace graspsim::sim
