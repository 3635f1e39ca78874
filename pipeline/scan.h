#pragma once
/// Stage 1, scan: the six-sensor rig scan of the target (paper §2) fused into
/// the model cloud, frame O (or A); or a model cloud of the user's.
#include <cstddef>
#include <nlohmann/json_fwd.hpp>
#include <string>

#include "base/diagnostics.h"
#include "planner/cloud.h"
#include "sim/rig.h"
#include "sim/world_model.h"

namespace graspsim::pipeline {

/// Rig parameters of a scene (`sensors.rig`: cube side, noise, resolution)
/// with the run's seed and threads; the rest sim::ScanParams' defaults.
sim::ScanParams ScanParamsFromScene(const sim::Scene& scene, uint64_t seed, int threads);

/// Scans a mesh in its frame O: the rig's six views (sim::CaptureRigViews), fused
/// into the model (planner/fuse.h). Throws InputError for a mesh the rig
/// cannot scan or sees almost nothing of, or bad parameters. With
/// `diagnostics`, reports progress: each view (sim::CaptureRigViews) and the fusion.
sim::ScanResult Scan(const sim::TriangleMesh& mesh_O, const sim::ScanParams& params,
                     base::Diagnostics* diagnostics = nullptr);

/// A model cloud from a file (frame O): non-finite points dropped, then at
/// least 100 points and finite normals required (InputError naming the file).
base::PointCloud LoadModelCloud(const std::string& path);

/// The scan's figures: frame, cube_side_m, noise_mm, resolution_m, seed,
/// sensor, views (name, points, X_A<name>), view_points, poses, X_AO,
/// fused_points, points, dropped_without_normal, seconds (null without wall time).
nlohmann::json ScanToJson(const sim::ScanResult& result, const sim::ScanParams& params, bool wall_time = true);

/// report.json's stages.scan of a rig scan (source "rig", points, fused_points, view_points,
/// resolution_m, noise_mm, noise_model, X_AO; the caller adds seconds).
nlohmann::json ScanBrief(const sim::ScanResult& result, const sim::ScanParams& params);
/// The run table's line of the scan stage.
std::string ScanTableLine(size_t model_points);

}  // namespace graspsim::pipeline
