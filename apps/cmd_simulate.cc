// graspsim simulate: execute planned grasps in the zero-gravity Bullet world (docs/design.md §5).
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "apps/cli.h"
#include "base/diagnostics.h"
#include "base/error.h"
#include "base/grasp.h"
#include "base/io.h"
#include "pipeline/simulate.h"
#include "sim/robustness.h"
#include "sim/scene.h"
#include "sim/world_model.h"

namespace graspsim::app {

namespace {

struct SimulateOptions {
  std::string scene;
  std::string grasps;
  std::string out;
  std::string forces;
  int top = 0;
  bool margin = false;
  bool no_wall_time = false;
  // robustness (docs/robustness.md): each given option overrides the scene's trial.robustness
  int robustness = 0;
  double position_sigma_m = 0.0, rotation_sigma_deg = 0.0, friction_range = 0.0, mass_range = 0.0;
  bool best_by_robustness = false;
  std::string protocol;
  std::string verify;  // "" : the scene's trial.convergence.verify
  double timeline_dt_s = sim::TrialParams{}.timeline_dt_s;
  CLI::Option *robustness_opt = nullptr, *position_sigma_opt = nullptr, *rotation_sigma_opt = nullptr,
              *friction_range_opt = nullptr, *mass_range_opt = nullptr;
  CommonOptions common;
  CacheOption cache;
};

}  // namespace

void RegisterSimulate(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<SimulateOptions>();
  auto* sub = app.add_subcommand("simulate", "Execute grasps in the zero-gravity world");
  sub->footer(
      "Each grasp (thumb on p, the four fingers on t, palm moving along +z of the grasp frame G) is\n"
      "executed by the URDF hand in a fresh zero-gravity Bullet world. The grasps file's 'frame' says\n"
      "where the grasps are: O (the target's frame) as they are; W through the scene's target pose;\n"
      "any other frame F through the file's X_WF (e.g. frame S with X_WS, as `plan --frame S` writes).\n"
      "Grasp type per pair (trials.json grasp_type): pairs up to the hand's pinch width (35 mm for the\n"
      "NUAA hand) that leave room under the palm are pinched by the thumb tip against the fingertips;\n"
      "all others with the pads (docs/physics.md, \"Grasp types\").\n"
      "pre-grasp (collision check), approach, close (torque-limited motors until thumb and fingers press),\n"
      "settle, disturb "
      "(palm accelerated along +-x, +-y, +-z and rotated about its axes; magnitudes from the scene's trial\n"
      "section, defaults 2 m/s^2 and 20 rad/s^2: the palm goes 5 mm and 2.9 deg out and back), verdict:\n"
      "held (within the slip tolerances, and the object carried: on every steady stretch the contact\n"
      "force supplies m*a within trial.carry_residual, 50 %), slipped, lost, no_contact, collision,\n"
      "unreachable, unstable or pushed (the hand struck the floating object on the approach and moved it\n"
      "over 5 mm or 5 deg); error when a trial could not be run (its detail says why; the other trials\n"
      "run as usual). Results are identical for any --threads. Exit 3 when no grasp is held.\n"
      "With --robustness N each grasp is also repeated N times under seeded perturbations (grasp frame\n"
      "offset N(0, 2 mm) per axis and turned N(0, 2 deg) about a random axis, target friction and mass\n"
      "x U(0.8, 1.2)); trials[i].robustness.fraction is the share held (docs/robustness.md).\n"
      "Each trial records where the object, the palm and the joints were at the end of close and after\n"
      "the disturbance (trials[i].states, with the contacts) and every --timeline-dt of simulated time\n"
      "(trials[i].timeline); `graspsim snapshot --scene S --trials trials.json --trial K` draws a state.\n"
      "See docs/physics.md. trials.json's grasps_file is --grasps as given.");
  sub->add_option("--scene", o->scene, "Scene file (YAML, docs/design.md §7)")->required();
  sub->add_option("--grasps", o->grasps,
                  "Grasps file written by `graspsim plan`: frame O, W (placed by the scene) or F with X_WF")
      ->required();
  sub->add_option("--out", o->out, "Trials JSON (written atomically)")->required();
  sub->add_option("--top", o->top, "Simulate only the first K grasps (0: all)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  sub->add_option("--forces", o->forces, "Also write per-trial finger forces as CSV");
  sub->add_flag("--margin", o->margin,
                "Also find each held grasp's holding margin (largest linear acceleration held, by bisection)");
  sub->add_flag("--no-wall-time", o->no_wall_time, "Write wall_seconds as null (byte-identical reruns)");
  const std::string limits = std::to_string(sim::kMaxRobustnessSamples);
  o->robustness_opt = sub->add_option("--robustness", o->robustness,
                                      "Also repeat each grasp N times (1.." + limits +
                                          ") under seeded perturbations of the grasp pose, the target's friction "
                                          "and mass, and report the fraction held (docs/robustness.md)");
  o->position_sigma_opt = sub->add_option("--robustness-position-sigma-m", o->position_sigma_m,
                                          "Robustness: standard deviation of the grasp frame's offset along each "
                                          "of its axes, m (default 0.002)");
  o->rotation_sigma_opt = sub->add_option("--robustness-rotation-sigma-deg", o->rotation_sigma_deg,
                                          "Robustness: standard deviation of the grasp frame's rotation about a "
                                          "random axis, degrees (default 2)");
  o->friction_range_opt = sub->add_option("--robustness-friction-range", o->friction_range,
                                          "Robustness: target friction x U(1-r, 1+r), r in [0, 1) (default 0.2)");
  o->mass_range_opt = sub->add_option("--robustness-mass-range", o->mass_range,
                                      "Robustness: target mass and inertia x U(1-r, 1+r), r in [0, 1) (default 0.2)");
  sub->add_flag("--best-by-robustness", o->best_by_robustness,
                "summary.best_held: the held grasp with the highest robustness (ties: lowest index) instead of "
                "the first held (needs --robustness or the scene's trial.robustness)");
  sub->add_option("--protocol", o->protocol,
                  "Disturbance protocol: graspsim (palm shaken along and about the grasp axes; default, or the "
                  "scene's trial.protocol) or dexgraspbench (DexGraspBench's six external forces of 10 m/s^2 x "
                  "mass, 2 s each; docs/physics.md)")
      ->check(CLI::IsMember({"graspsim", "dexgraspbench"}));
  AddVerifyOption(sub, o->verify);
  sub->add_option("--timeline-dt", o->timeline_dt_s,
                  "Interval of the trials' timeline (object and palm poses, joints, phase), s of simulated time; "
                  "0: no timeline (docs/physics.md, \"Timeline\")")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  AddCacheOption(sub, o->cache);
  AddCommonOptions(sub, o->common);
  sub->callback([o, &exit_code] {
    const int threads = ApplyCommonOptions(o->common);
    // the options over the scene's trial section; their values alone first (one line naming the
    // option, nothing read or written)
    pipeline::SimulateOptions options;
    if (!o->protocol.empty()) options.protocol = sim::ProtocolFromString(o->protocol);
    if (!o->verify.empty()) options.verify = sim::VerifyFromString(o->verify);
    if (o->robustness_opt->count()) options.samples = o->robustness;
    if (o->position_sigma_opt->count()) options.position_sigma_m = o->position_sigma_m;
    if (o->rotation_sigma_opt->count()) options.rotation_sigma_deg = o->rotation_sigma_deg;
    if (o->friction_range_opt->count()) options.friction_range = o->friction_range;
    if (o->mass_range_opt->count()) options.mass_range = o->mass_range;
    options.best_by_robustness = o->best_by_robustness;
    options.margin = o->margin;
    options.timeline_dt_s = o->timeline_dt_s;
    base::WithNames(SimulateFlagNames(), [&] { options.Validate(); });
    CheckOutput(o->out);
    if (!o->forces.empty()) CheckOutput(o->forces);
    // inputs: all validated before any trial runs
    base::Diagnostics diag(base::StderrSink(o->common.quiet));
    const sim::Scene scene = sim::LoadScene(o->scene);
    base::WithNames(SimulateFlagNames(), [&] { pipeline::ResolveSimulation(scene, options); });
    const auto world_model = sim::WorldModel::Compile(scene, &diag, sim::CompileOptions{o->cache.Resolve()});
    const sim::WorldModel& world = *world_model;
    const base::GraspSet set = base::GraspSetFromJson(base::ReadJsonFile(o->grasps), o->grasps);
    pipeline::SimulateParams p;
    p.top = o->top;
    p.options = options;
    p.threads = threads;
    p.seed = o->common.seed;
    const pipeline::SimulateResult r = pipeline::Simulate(world, set, p, o->grasps, &diag);

    // output
    const nlohmann::json j = pipeline::SimulateToJson(r, world, o->grasps, !o->no_wall_time);
    if (!o->forces.empty()) base::WriteFileAtomic(o->forces, pipeline::SimulateForcesCsv(r));
    base::WriteJsonAtomic(o->out, j);
    if (!o->common.quiet) {
      std::fprintf(stderr, "simulate: %zu trials, %d held, %.2f s simulated in %.2f s\n", r.trials.size(), r.held,
                   j["summary"]["sim_seconds"].get<double>(), r.wall_seconds);
      if (r.robustness) {
        std::string line = "simulate: robustness (" + std::to_string(r.robustness->params.samples) + " samples):";
        for (const auto& g : r.robustness->grasps) {
          char buf[48];
          std::snprintf(buf, sizeof buf, " #%d %.2f", g.index, g.fraction);
          line += buf;
        }
        if (r.robustness->params.best_by_robustness)
          line += r.best_held >= 0 ? "; best held by robustness #" + std::to_string(r.best_held) : "; none held";
        std::fprintf(stderr, "%s\n", line.c_str());
      }
    }
    exit_code = r.held > 0 ? kDone : kNegative;
  });
}

}  // namespace graspsim::app
