#pragma once
/// What graspsim understood of a hand (`graspsim hand`, urdf/README.md "Checking a hand"): its
/// digits and their links and joints, each joint's role, the frames, the closing motion, masses and
/// inertias with what looks implausible, and the problems that stop it from running a trial.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sim/bullet_hand.h"

namespace graspsim::sim {

struct HandCheck {
  /// hand.json: {"hand", "urdf", "description", "palm", "links", "bodies", "total_mass_kg", "digits",
  /// "joints", "grasp_frame", "pinch", "opening", "reach", "masses", "warnings", "problems"}
  nlohmann::json report;
  /// a description that cannot work (no description, a digit without links, a closing joint with no
  /// range to close through, a grasp frame the digits do not come near): one sentence each
  std::vector<std::string> problems;
  /// implausible but usable: clamped masses, inertias no rigid body has, densities far from any
  /// material's, the loader's warnings
  std::vector<std::string> warnings;
};

/// The hand's joint positions, one per URDF joint: the pre-grasp (`closed` false: closing joints at
/// their `open`, held joints at their position, others 0) or the closed hand (closing joints at their
/// upper limit, or open + 1.5 rad for a continuous one). Mimic entries are derived by the callers'
/// kinematics (UrdfLinkPoses, HandShapesAt).
std::vector<double> HandPose(const HandModel& hand, bool closed);

/// Checks `hand` (loaded from `path`, a URDF or a hand description file).
HandCheck CheckHand(const HandModel& hand, const std::string& path);

}  // namespace graspsim::sim
