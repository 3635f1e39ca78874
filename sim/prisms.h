#pragma once
/// Flat-faced test prisms and their exact antipodal pinches, for the physics tests and
/// `graspsim bench physics` (docs/physics.md, "The prism set"): a convex polygon in the xy plane of O
/// extruded along z, centred on the origin of O. Generated, not read, so that no constant is tuned
/// to a bundled model.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "base/grasp.h"
#include "sim/mesh.h"
#include "sim/scene.h"

namespace graspsim::sim {

struct PrismSpec {
  std::string name;
  std::vector<Eigen::Vector2d> polygon;  ///< convex, counter-clockwise, xy of O, m
  double length_m = 0.1;                 ///< along z of O
  double mass_kg = 0.2;
};

/// A box of full size (x, y, z), m.
PrismSpec BoxPrism(const std::string& name, const Eigen::Vector3d& size, double mass_kg);
/// A regular n-gon of circumradius r (m), one vertex on +x, extruded to `length_m`.
PrismSpec RegularPrism(const std::string& name, int sides, double radius_m, double length_m, double mass_kg);

/// The closed, outward-oriented triangle mesh of a prism (frame O, m).
TriangleMesh PrismMesh(const PrismSpec& prism);

/// Exact antipodal pinches across every pair of parallel side faces not wider than `max_width_m`,
/// in frame O: points at the middle of the two faces (z = 0), approached from both in-plane
/// directions perpendicular to the pair (the palm facing a side), and from +z with the pair
/// 0.025 m below the end face (the palm facing the end). Deterministic order.
std::vector<base::Grasp> PrismPinches(const PrismSpec& prism, double max_width_m);

/// `base` with the prism as its only object: its target, named after the prism, with the prism's
/// mass (density cleared), friction 0.5, at the target's pose, the mesh written as STL to
/// `stl_path`; no obstacles.
Scene PrismScene(const Scene& base, const PrismSpec& prism, const std::string& stl_path);

/// The bench and test set: bars, boxes and hexagonal prisms inside the NUAA hand's opening, and
/// three narrow parts (15-25 mm across) for the fingertip pinch.
std::vector<PrismSpec> StandardPrismSet();

/// The grasp moved by `shift_m` along z of O (the prism's axis) and turned by `angle_rad` about its
/// approach axis through the grasp centre (the width and normals stay consistent).
base::Grasp ShiftedGrasp(const base::Grasp& g, double shift_m, double angle_rad);

}  // namespace graspsim::sim
