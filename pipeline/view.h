#pragma once
/// Stage 2, view: the work sensor S's depth view of the whole scene (object,
/// walls, handrail, panel), frame S, with the renderer's labels (ground truth,
/// for scoring only).
#include <Eigen/Geometry>
#include <cstdint>
#include <nlohmann/json_fwd.hpp>

#include "sim/depth_sensor.h"
#include "sim/mesh.h"
#include "sim/world_model.h"

namespace graspsim::pipeline {

/// The work sensor's view of the world from X_WS (scene sensors.work) with the
/// scene's noise (sensors.work.noise_mm), drawn from StageSeed(seed, Stream::kWorkView).
sim::DepthView WorkView(const sim::WorldModel& world, uint64_t seed);

/// Summary: scene_points (the pixels with a return), width and height (the
/// sensor's image: the organized cloud sim::OrganizedCloud writes), X_WS,
/// noise_mm, noise_model, frame, seed.
nlohmann::json WorkViewToJson(const sim::DepthView& view, const sim::WorldModel& world, uint64_t seed);

/// A mesh alone at X_WO seen by a sensor at X_WS with `sensor`'s optics and noise (`graspsim view
/// --mesh`): the labelled depth view, frame S, drawn from StageSeed(seed, Stream::kWorkView).
sim::DepthView MeshView(const sim::TriangleMesh& mesh, const Eigen::Isometry3d& X_WO, const Eigen::Isometry3d& X_WS,
                        const sim::DepthSensorParams& sensor, uint64_t seed);
/// Its summary: points (with a return), X_SO, X_WS, X_WO, frame, noise_mm, noise_model, seed, sensor
/// (the intrinsics).
nlohmann::json MeshViewToJson(const sim::DepthView& view, const Eigen::Isometry3d& X_WO, const Eigen::Isometry3d& X_WS,
                              const sim::DepthSensorParams& sensor, uint64_t seed);

}  // namespace graspsim::pipeline
