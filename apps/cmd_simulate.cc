// graspsim simulate: execute planned grasps in the zero-gravity Bullet world (docs/design.md §5).
#include <cstdio>
#include <nlohmann/json.hpp>

#include "apps/cli.h"
#include "base/diagnostics.h"
#include "base/error.h"
#include "base/grasp.h"
#include "base/io.h"
#include "pipeline/simulate.h"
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
      "pre-grasp (collision check), approach, close (torque-limited motors until thumb and fingers press),\n"
      "settle, disturb "
      "(palm accelerated along +-x, +-y, +-z and rotated about its axes; magnitudes from the scene's trial\n"
      "section, defaults 2 m/s^2 and 20 rad/s^2), verdict: held, slipped, lost, no_contact, collision,\n"
      "unreachable or unstable. Results are identical for any --threads. Exit 3 when no grasp is held.\n"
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
  AddCacheOption(sub, o->cache);
  AddCommonOptions(sub, o->common);
  sub->callback([o, &exit_code] {
    const int threads = ApplyCommonOptions(o->common);
    CheckWritablePath(o->out);
    if (!o->forces.empty()) CheckWritablePath(o->forces);
    // inputs: all validated before any trial runs
    Diagnostics diag(StderrSink(o->common.quiet));
    const auto world_model = sim::WorldModel::Compile(sim::LoadScene(o->scene), &diag, sim::CompileOptions{o->cache.Resolve()});
    const sim::WorldModel& world = *world_model;
    const GraspSet set = GraspSetFromJson(ReadJsonFile(o->grasps), o->grasps);
    pipeline::SimulateParams p;
    p.top = o->top;
    p.margin = o->margin;
    p.threads = threads;
    p.seed = o->common.seed;
    const pipeline::SimulateResult r = pipeline::Simulate(world, set, p, o->grasps, &diag);

    // output
    const nlohmann::json j = pipeline::SimulateToJson(r, world, o->grasps, !o->no_wall_time);
    if (!o->forces.empty()) WriteFileAtomic(o->forces, pipeline::SimulateForcesCsv(r));
    WriteJsonAtomic(o->out, j);
    if (!o->common.quiet) {
      std::fprintf(stderr, "simulate: %zu trials, %d held, %.2f s simulated in %.2f s\n", r.trials.size(), r.held,
                   j["summary"]["sim_seconds"].get<double>(), r.wall_seconds);
    }
    exit_code = r.held > 0 ? kDone : kNegative;
  });
}

}  // namespace graspsim::app
