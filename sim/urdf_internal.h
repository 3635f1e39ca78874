#pragma once
// Pieces of the hand loader shared by the URDF reader (sim/urdf_model.cc) and the hand description
// beside a URDF (sim/hand_sidecar.cc). Not installed.
#include <string>

#include "sim/urdf_model.h"

namespace graspsim::sim {

/// The URDF alone: its links, joints and geometry, and its <graspsim> element parsed (model.hand)
/// but not yet checked against the model.
UrdfModel LoadUrdfXml(const std::string& path);

/// The description's references checked against the model: the palm is the root, every role names
/// a moving joint that is not a mimic, the pinch's joints are closing joints within their limits and
/// drive the thumb and a finger. InputError at `path`.
void CheckHandReferences(const UrdfModel& model, const HandDescription& hand, const std::string& path);

/// A hand description file (YAML) beside an unmodified URDF (urdf/README.md, "A hand description
/// beside the URDF"): the URDF it names loaded, its <graspsim> element ignored, and the description
/// read from the file, each problem an InputError at the file and line.
UrdfModel LoadHandSidecar(const std::string& path);

}  // namespace graspsim::sim
