// bench render: virtual depth frames per second at Kinect V2 size, snapshot
// time at 1280x960 and a six-view rig scan, on the bundled paper object (OSMesa,
// llvmpipe here). Baselines: a renderer re-created for every frame (measured
// in the same run) and the real Kinect V2 depth stream, 30 frames/s.
#include <unistd.h>
#include <chrono>
#include <cstdio>

#include "base/clock.h"
#include "base/io.h"
#include "bench/bench.h"
#include "pipeline/scan.h"
#include "sim/depth_sensor.h"
#include "sim/render.h"
#include "sim/rig.h"

namespace graspsim::bench {
namespace {

using base::Clock;
using base::SecondsSince;

nlohmann::json RunRenderBench(const BenchContext& ctx) {
  constexpr double kKinectFps = 30.0;
  const int frames = ctx.quick ? 5 : 30;
  const sim::TriangleMesh object = sim::MakePaperObject();
  const sim::TriangleMesh sphere = sim::MakeIcosphere(0.1, 5);  // 20480 triangles
  nlohmann::json out;

  // depth frames at 512x424: raw depth readback, and full captures (with back-projection and noise)
  sim::DepthSensorParams sensor;
  sim::Renderer renderer(sensor.width, sensor.height);
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  X_WO.translation() = Eigen::Vector3d(0, 0, 1.0);
  nlohmann::json depth = nlohmann::json::array();
  for (const auto& [name, mesh] : {std::pair<std::string, const sim::TriangleMesh*>{"paper_object", &object},
                                   std::pair<std::string, const sim::TriangleMesh*>{"icosphere_20k", &sphere}}) {
    renderer.Clear();
    renderer.AddMesh(*mesh, X_WO, Eigen::Vector3f(0.7f, 0.7f, 0.7f), 0);
    const sim::Camera cam = sensor.CameraAt(Eigen::Isometry3d::Identity());
    renderer.RenderDepth(cam);  // warm-up
    auto t0 = base::Clock::now();
    for (int i = 0; i < frames; ++i) renderer.RenderDepth(cam);
    const double raw_s = SecondsSince(t0) / frames;
    t0 = base::Clock::now();
    size_t points = 0;
    for (int i = 0; i < frames; ++i)
      points = sim::CaptureDepthView(renderer, Eigen::Isometry3d::Identity(), sensor, ctx.seed + i).size();
    const double capture_s = SecondsSince(t0) / frames;
    // baseline in the same run: a new context and scene for every frame
    const int fresh_frames = ctx.quick ? 2 : 5;
    t0 = base::Clock::now();
    for (int i = 0; i < fresh_frames; ++i) {
      sim::Renderer fresh(sensor.width, sensor.height);
      fresh.AddMesh(*mesh, X_WO, Eigen::Vector3f(0.7f, 0.7f, 0.7f), 0);
      fresh.RenderDepth(cam);
    }
    const double fresh_s = SecondsSince(t0) / fresh_frames;
    depth.push_back({{"mesh", name},
                     {"fresh_context_frame_seconds", fresh_s},
                     {"speedup_vs_fresh_context", fresh_s / raw_s},
                     {"triangles", mesh->triangles.size()},
                     {"width", sensor.width},
                     {"height", sensor.height},
                     {"frames", frames},
                     {"depth_frame_seconds", raw_s},
                     {"depth_fps", 1.0 / raw_s},
                     {"capture_seconds", capture_s},
                     {"capture_fps", 1.0 / capture_s},
                     {"points_per_capture", points},
                     {"capture_fps_vs_kinect_30hz", 1.0 / capture_s / kKinectFps}});
  }
  out["depth"] = depth;

  // snapshot at 1280x960: colour render and PNG encoding
  {
    sim::Renderer snap(1280, 960);
    snap.AddMesh(object, Eigen::Isometry3d::Identity(), Eigen::Vector3f(0.72f, 0.72f, 0.72f));
    const sim::ScanResult scan = pipeline::Scan(object, sim::ScanParams{});
    snap.AddPoints(scan.model, Eigen::Isometry3d::Identity(), Eigen::Vector3f(0.9f, 0.1f, 0.1f), 3.0f);
    const sim::Camera cam = sim::FramingCamera(snap.Bounds(), 1280, 960);
    snap.RenderColor(cam);
    const int n = ctx.quick ? 2 : 10;
    auto t0 = base::Clock::now();
    sim::Image img;
    for (int i = 0; i < n; ++i) img = snap.RenderColor(cam);
    const double render_s = SecondsSince(t0) / n;
    const std::string path = "/tmp/graspsim_bench_render_" + std::to_string(::getpid()) + ".png";
    t0 = base::Clock::now();
    sim::SavePng(path, img);
    const double png_s = SecondsSince(t0);
    std::remove(path.c_str());
    out["snapshot"] = {{"width", 1280},
                       {"height", 960},
                       {"model_points", scan.model.size()},
                       {"render_seconds", render_s},
                       {"png_seconds", png_s},
                       {"total_seconds", render_s + png_s}};
  }

  // a full rig scan (six 512x424 views, fusion, voxel grid, normals)
  {
    sim::ScanParams p;
    p.seed = ctx.seed;
    p.threads = ctx.threads;
    const auto t0 = base::Clock::now();
    const sim::ScanResult scan = pipeline::Scan(object, p);
    out["scan"] = {{"seconds", SecondsSince(t0)},
                   {"fused_points", scan.fused_points},
                   {"model_points", scan.model.size()},
                   {"resolution_m", p.resolution_m}};
  }
  out["baseline"] = "a new GL context per frame (same run); Kinect V2 depth stream, 30 frames/s";
  return out;
}

const bool kRenderRegistered =
    RegisterBenchStage("render", "OSMesa depth frames/s at 512x424, 1280x960 snapshot, six-view scan", RunRenderBench);

}  // namespace
}  // namespace graspsim::bench
