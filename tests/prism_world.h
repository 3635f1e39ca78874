#pragma once
// Test fixture: a generated prism (sim/prisms.h) as the only object of scenes/pinch_test.yaml, its
// world compiled once per test binary; the STL lives in a temporary folder removed at exit.
#include <unistd.h>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "base/grasp.h"
#include "sim/prisms.h"
#include "sim/scene.h"
#include "sim/world_model.h"

namespace graspsim::testing {

struct PrismWorld {
  std::filesystem::path dir;
  sim::PrismSpec prism;
  std::shared_ptr<const sim::WorldModel> world;
  std::vector<base::Grasp> pinches;  ///< sim::PrismPinches within the hand's opening
  explicit PrismWorld(sim::PrismSpec spec) : prism(std::move(spec)) {
    dir = std::filesystem::temp_directory_path() / ("graspsim-test-" + prism.name + "-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    const sim::Scene base = sim::LoadScene(std::string(GRASPSIM_SOURCE_DIR) + "/scenes/pinch_test.yaml");
    world = sim::WorldModel::Compile(sim::PrismScene(base, prism, (dir / (prism.name + ".stl")).string()));
    pinches = sim::PrismPinches(prism, world->hand().max_opening_m());
  }
  ~PrismWorld() {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
};

/// The 5 x 3 x 12 cm, 0.2 kg bar. pinches: [0..2] the 3 cm pair (palm from +x, -x, the end),
/// [3..5] the 5 cm pair (palm from +y, -y, the end).
inline const PrismWorld& Bar() {
  static const PrismWorld bar(sim::BoxPrism("bar_50x30x120", {0.05, 0.03, 0.12}, 0.2));
  return bar;
}

}  // namespace graspsim::testing
