// Converged defaults (docs/physics.md, "Converged defaults"): the verdict at the world's default step
// and solver must not change when the step is refined. On generated parts (sim/prisms.h: a
// 5 x 3 x 12 cm bar and a hexagonal prism), grasps planned as `run` plans them (the six-sensor scan,
// the pair search at the true pose) are simulated at the defaults and again at the convergence
// gate's refined settings (a quarter of the step, four times the iterations); the test fails if any
// held / not-held verdict flips.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "pipeline/plan.h"
#include "pipeline/scan.h"
#include "sim/prisms.h"
#include "sim/scene.h"
#include "sim/trial.h"
#include "sim/world_model.h"

namespace graspsim {
namespace {

struct Planned {
  std::shared_ptr<const sim::WorldModel> world;
  std::vector<base::Grasp> grasps;
};

// the part as the only object of scenes/pinch_test.yaml, and the top `top` grasps planned on its scan
Planned PlanOn(const sim::PrismSpec& part, int top) {
  const sim::Scene base = sim::LoadScene(std::string(GRASPSIM_SOURCE_DIR) + "/scenes/pinch_test.yaml");
  const std::filesystem::path stl = std::filesystem::temp_directory_path() /
                                    ("graspsim-converged-" + part.name + "-" + std::to_string(::getpid()) + ".stl");
  const sim::Scene scene = sim::PrismScene(base, part, stl.string());
  Planned out;
  out.world = sim::WorldModel::Compile(scene);
  std::filesystem::remove(stl);
  const sim::ScanResult scan =
      pipeline::Scan(out.world->target().mesh_O, pipeline::ScanParamsFromScene(scene, /*seed=*/1, /*threads=*/2));
  const pipeline::Placement at_true_pose = pipeline::PlacementAtTruePose(scene);
  out.grasps =
      pipeline::Plan(scan.model, at_true_pose, pipeline::PlanParamsForRun(*out.world, top, 2, 1)).grasps.grasps;
  return out;
}

void ExpectSameVerdictRefined(const sim::PrismSpec& part, int top) {
  const Planned planned = PlanOn(part, top);
  ASSERT_EQ(planned.grasps.size(), static_cast<size_t>(top));
  sim::TrialParams p = planned.world->scene().trial;
  p.record_snapshots = false;
  p.analytic = false;
  const auto coarse = sim::RunTrials(*planned.world, planned.grasps, p, 2);
  p.step_refinement = p.refine_factor;  // the gate's rerun: a quarter of the step, 4x the iterations
  ASSERT_EQ(p.step_refinement, 4);
  const auto fine = sim::RunTrials(*planned.world, planned.grasps, p, 2);
  int held = 0;
  for (size_t i = 0; i < planned.grasps.size(); ++i) {
    const auto rot = [](const sim::TrialResult& r) {
      return std::max(r.max_slip_rad, r.max_slip_from_close_rad) * 180 / M_PI;
    };
    EXPECT_EQ(coarse[i].outcome == sim::Outcome::kHeld, fine[i].outcome == sim::Outcome::kHeld)
        << part.name << " grasp " << i << ": " << sim::ToString(coarse[i].outcome) << " (" << rot(coarse[i]) << " deg, "
        << coarse[i].detail << ") at the defaults, " << sim::ToString(fine[i].outcome) << " (" << rot(fine[i])
        << " deg) refined";
    held += fine[i].outcome == sim::Outcome::kHeld;
  }
  // the hand holds these parts: a set where nothing holds would agree trivially
  EXPECT_GE(held, 1) << part.name;
}

TEST(ConvergedDefaults, PlannedGraspsOnABarKeepTheirVerdictAtAQuarterOfTheStep) {
  ExpectSameVerdictRefined(sim::BoxPrism("bar_50x30x120", {0.05, 0.03, 0.12}, 0.2), 2);
}

TEST(ConvergedDefaults, PlannedGraspsOnAHexagonalPrismKeepTheirVerdictAtAQuarterOfTheStep) {
  ExpectSameVerdictRefined(sim::RegularPrism("hex_r35_l90", 6, 0.035, 0.09, 0.3), 2);
}

}  // namespace
}  // namespace graspsim
