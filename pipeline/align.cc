#include "pipeline/align.h"

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "base/error.h"
#include "base/format.h"
#include "base/pose.h"
#include "planner/metrics.h"

namespace graspsim::pipeline {

AlignStageResult Align(const base::PointCloud& model_M, const base::PointCloud& view_S, const AlignStageParams& params,
                       const AlignFrames& frames, base::Diagnostics* diagnostics) {
  AlignStageResult out;
  out.frames = frames;
  out.tolerance = params.tolerance;
  out.result = AlignModelToView(model_M, view_S, params.align, diagnostics);
  if (frames.X_WS) out.X_WO_estimated = *frames.X_WS * out.result.X_SM;
  if (out.X_WO_estimated && frames.X_WO_true) {
    const Eigen::Isometry3d& X_est = *out.X_WO_estimated;
    const Eigen::Isometry3d& X_true = *frames.X_WO_true;
    AlignError e;
    // measured at the part (its cloud's centroid), not at the frame's origin: a CAD file whose
    // origin lies far from the part would turn a small rotation into a large translation
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    size_t finite = 0;
    for (const auto& p : model_M.points)
      if (p.allFinite()) {
        centre += p.cast<double>();
        ++finite;
      }
    if (finite > 0) centre /= static_cast<double>(finite);
    e.translation_m = (X_est * centre - X_true * centre).norm();
    e.rotation_deg = base::RotationAngleBetween(X_est, X_true) * 180.0 / M_PI;
    e.add_m = Add(model_M, X_est, X_true);
    e.add_s_m = AddS(model_M, X_est, X_true);
    e.adds_tolerance_m = params.tolerance.adds_fraction * Diameter(model_M);
    // correct: the pose itself, or a pose the object's symmetry cannot tell apart
    e.within_tolerance =
        (e.translation_m <= params.tolerance.translation_m && e.rotation_deg <= params.tolerance.rotation_deg) ||
        e.add_s_m <= e.adds_tolerance_m;
    out.error = e;
  }
  return out;
}

nlohmann::json AlignToJson(const AlignStageResult& r, const std::string& model_file, const std::string& view_file,
                           bool wall_time) {
  nlohmann::json j = AlignResultToJson(r.result);
  j.erase("threads");
  if (!wall_time)
    for (const char* k : {"seconds", "seconds_features", "seconds_coarse", "seconds_refine", "model_features",
                          "seconds_model_features"})
      j[k] = nullptr;
  j["model"] = model_file;
  j["view"] = view_file;
  if (r.frames.X_WS) j["X_WS"] = base::PoseToJson(*r.frames.X_WS);
  if (r.X_WO_estimated) j["X_WO_estimated"] = base::PoseToJson(*r.X_WO_estimated);
  if (r.frames.X_WO_true) j["X_WO_true"] = base::PoseToJson(*r.frames.X_WO_true);
  if (r.error) {
    const AlignError& e = *r.error;
    j["error"] = {{"translation_m", e.translation_m},
                  {"rotation_deg", e.rotation_deg},
                  {"add_m", e.add_m},
                  {"add_s_m", e.add_s_m},
                  {"tolerance",
                   {{"translation_m", r.tolerance.translation_m},
                    {"rotation_deg", r.tolerance.rotation_deg},
                    {"add_s_m", e.adds_tolerance_m}}},
                  {"within_tolerance", e.within_tolerance}};
  }
  return j;
}

Placement PlacementFromJson(const nlohmann::json& j, const std::string& source) {
  if (!j.is_object() || !j.contains("transform"))
    throw base::InputError(source, "not an alignment file (no 'transform', the X_SM written by `graspsim align`)");
  Placement p;
  p.X_SM = base::PoseFromJson(j.at("transform"), source + ": transform");
  if (j.contains("X_WS")) p.frames.X_WS = base::PoseFromJson(j.at("X_WS"), source + ": X_WS");
  if (j.contains("X_WO_true")) p.frames.X_WO_true = base::PoseFromJson(j.at("X_WO_true"), source + ": X_WO_true");
  p.converged = j.value("converged", false);
  return p;
}

Placement PlacementOf(const AlignStageResult& r) { return {r.result.X_SM, r.frames, r.result.converged}; }

nlohmann::json AlignBrief(const AlignStageResult& r, bool wall_time) {
  const AlignResult& a = r.result;
  const AlignError& e = *r.error;
  return {{"method", a.method},
          {"converged", a.converged},
          {"fitness", a.fitness},
          {"rmse_m", a.rmse_m},
          {"ambiguous", a.ambiguous},
          {"confidence", a.confidence},
          {"error_translation_m", e.translation_m},
          {"error_rotation_deg", e.rotation_deg},
          {"add_m", e.add_m},
          {"add_s_m", e.add_s_m},
          {"within_tolerance", e.within_tolerance},
          {"seconds", wall_time ? nlohmann::json(a.seconds) : nlohmann::json(nullptr)}};
}

std::string AlignTableLine(const AlignStageResult& r) {
  const AlignResult& a = r.result;
  const AlignError& e = *r.error;
  return std::string("  align     ") + (a.converged ? "converged" : "NOT converged") + ", error " +
         base::FormatFixed(e.translation_m * 1000, 1) + " mm, " + base::FormatFixed(e.rotation_deg, 2) +
         " deg, ADD-S " + base::FormatFixed(e.add_s_m * 1000, 1) + " mm" +
         (e.within_tolerance ? "" : " (outside tolerance)") + ", fitness " + base::FormatFixed(a.fitness, 2) +
         (a.ambiguous ? " (ambiguous)" : "") + "\n";
}

}  // namespace graspsim::pipeline
