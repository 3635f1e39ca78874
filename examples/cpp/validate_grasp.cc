// Does this grasp hold? Plans grasps on a cloud of the target (its mesh sampled, frame O) and
// executes the best one in the zero-g world of an installed scene (docs/api.md).
//   validate_grasp [SCENE]     default: the installed scenes/pinch_test.yaml (a 6 cm box)
// Prints one line per stage; exit 0 when the grasp held, 3 when not, 2 on bad input.
#include <cstdio>
#include <optional>
#include <string>

#include "base/error.h"
#include "base/version.h"
#include "pipeline/plan.h"
#include "pipeline/simulate.h"
#include "sim/mesh.h"
#include "sim/scene.h"
#include "sim/world_model.h"

int main(int argc, char** argv) {
  namespace gs = graspsim;
  const std::string scene_path = argc > 1 ? argv[1] : std::string(GRASPSIM_DATA_DIR) + "/scenes/pinch_test.yaml";
  try {
    // the scene compiled once: meshes, mass properties, convex parts, the hand
    const gs::sim::Scene scene = gs::sim::LoadScene(scene_path);
    const auto world = gs::sim::WorldModel::Compile(scene);
    const gs::sim::BodyModel& target = world->target();

    // a cloud of the target with normals, frame O, metres (a real program would use a sensor's cloud)
    const gs::base::PointCloud cloud_O = gs::sim::SampleSurface(target.mesh_O, 4000, 1);

    gs::pipeline::PlanStageParams plan_params;
    plan_params.planner.top = 1;
    plan_params.planner.friction = world->planner_friction();
    plan_params.planner.max_width_m = world->hand().max_opening_m();
    plan_params.planner.frame = "O";
    const gs::pipeline::PlanStageResult plan = gs::pipeline::Plan(cloud_O, std::nullopt, plan_params);
    std::printf("graspsim %s: %zu points of %s, %zu grasp(s) planned\n", gs::base::kVersion, cloud_O.size(),
                target.name.c_str(), plan.grasps.grasps.size());
    if (plan.grasps.grasps.empty()) return 3;
    const gs::base::Grasp& g = plan.grasps.grasps[0];
    std::printf("best pair: width %.4f m, angle %.4f rad\n", g.width_m, g.angle_rad);

    gs::pipeline::SimulateParams sim_params;
    sim_params.top = 1;
    const gs::pipeline::SimulateResult sim = gs::pipeline::Simulate(*world, plan.grasps, sim_params, "plan");
    const gs::sim::TrialResult& trial = sim.trials.at(0);
    std::printf("trial 0: %s (slip %.2f mm, %d hand links in contact)\n", gs::sim::ToString(trial.outcome),
                trial.max_slip_m * 1e3, trial.contact_links);
    return trial.outcome == gs::sim::Outcome::kHeld ? 0 : 3;
  } catch (const gs::base::InputError& e) {
    std::fprintf(stderr, "validate_grasp: %s\n", e.what());
    return 2;
  }
}
