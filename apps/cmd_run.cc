// graspsim run: the whole pipeline on a scene (default: the bundled space station).
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <system_error>

#include "apps/cli.h"
#include "base/error.h"
#include "base/io.h"
#include "base/pose.h"
#include "pipeline/report_html.h"
#include "pipeline/run.h"
#include "sim/robustness.h"
#include "sim/scene_render.h"

namespace graspsim::app {

namespace {

// the bundled default scene: installed beside the executable (PREFIX/bin/graspsim ->
// PREFIX/share/graspsim/scenes, cmake/Install.cmake) first, else in the source tree it was built from
std::string DefaultScene() {
  const std::string rel = "scenes/space_station.yaml";
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const std::filesystem::path installed = (exe.parent_path() / ".." / "share" / "graspsim" / rel).lexically_normal();
    if (std::filesystem::is_regular_file(installed, ec)) return installed.string();
  }
  return std::string(GRASPSIM_SOURCE_DIR) + "/" + rel;
}

}  // namespace

void RegisterRun(CLI::App& app, int& exit_code) {
  struct Options {
    pipeline::RunOptions run;
    std::string scene;
    CommonOptions common;
    CacheOption cache;
    bool no_snapshots = false;
    bool no_wall_time = false;
    bool no_report_page = false;
    std::string hand_geometry = "visual";
    std::string protocol;  // "" : the scene's trial.protocol
    std::string verify;    // "" : the scene's trial.convergence.verify
    std::string sensor_pose;  // "" : the scene's work sensor pose
    int robustness = 0;
  };
  auto o = std::make_shared<Options>();
  auto* sub = app.add_subcommand("run", "The whole pipeline on a scene (default: the bundled space station)");
  sub->footer(
      "Stages: scan the target with the six-sensor rig into a model cloud (paper §2); take the work\n"
      "sensor's view of the scene and extract the object's partial view (walls and panels removed by\n"
      "RANSAC planes, then the Euclidean cluster that fits the model); align the model to it (paper §3);\n"
      "plan grasps on the model placed at the estimated pose (paper §4, ranked, widths limited by the\n"
      "hand's opening); execute the top grasps in the zero-gravity world against the TRUE object, so\n"
      "alignment errors show up as physics failures. Writes into --out: model.pcd, scene_view.pcd,\n"
      "view.pcd, alignment.json, grasps.json, trials.json, report.json and alignment.png (paper Fig. 5),\n"
      "grasps.png (Fig. 7), hand_closed.png, hand_disturbed.png, scene.png, and report.html (an\n"
      "interactive page: the scene, clouds, grasps and each trial's hand in 3D, the trials' table, a\n"
      "timeline; one file that opens offline; docs/report.md). Exit 0 when a grasp held,\n"
      "3 when none did (or the object was not found, not located, or not graspable). See docs/pipeline.md.\n"
      "The same files by hand (same --seed, inside DIR): scan --scene S --out model.pcd; view --scene S\n"
      "--out scene_view.pcd; extract --view scene_view.pcd --model model.pcd --out view.pcd; align\n"
      "--model model.pcd --view view.pcd --scene S --out alignment.json; plan --cloud model.pcd\n"
      "--alignment alignment.json --scene S --frame O --out grasps.json; simulate --scene S --grasps\n"
      "grasps.json --out trials.json (add --no-wall-time to each for byte-identical files).\n"
      "The table on stdout grows as the stages end and the trials finish (rows in grasp order); the\n"
      "pictures that do not depend on the trials are written before them; a killed run leaves only\n"
      "complete files (docs/pipeline.md, \"What run prints when\"). With --robustness N (or the scene's\n"
      "trial.robustness) each executed grasp is also repeated N times under seeded perturbations (grasp\n"
      "frame N(0, 2 mm) per axis and N(0, 2 deg), target friction and mass x U(0.8, 1.2)); the table gets\n"
      "a `robust` column, the fraction held, and its rows come when the samples are done\n"
      "(docs/robustness.md).");
  o->scene = DefaultScene();  // before the option, so that --help shows which file it is
  sub->add_option("scene", o->scene, "Scene file (YAML)")->capture_default_str();
  sub->add_option("--out", o->run.out_dir, "Output folder (created if missing)")->capture_default_str();
  sub->add_option("--top", o->run.top, "Grasps to execute (0: the scene's planner.top)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  sub->add_option("--model", o->run.model_path, "Use this model cloud (frame O) instead of scanning the mesh");
  sub->add_option("--scene-view", o->run.scene_view_path,
                  "Use this recorded view of the scene (PCD or PLY in the work sensor's frame S, organized or "
                  "not, float or double fields; NaN pixels skipped) instead of rendering the work sensor's view; "
                  "the alignment's error and the trials refer to the scene's pose of the target (docs/pipeline.md)");
  sub->add_option("--sensor-pose", o->sensor_pose,
                  "Pose X_WS of the sensor that recorded --scene-view: x,y,z,roll,pitch,yaw (m, deg); default: the "
                  "scene's sensors.work pose");
  sub->add_option("--method", o->run.align_method, "Alignment: default or sac-ia (the paper's)")
      ->check(CLI::IsMember({"default", "sac-ia"}))
      ->capture_default_str();
  sub->add_option("--width", o->run.image_width, "Snapshot width, pixels")
      ->check(CLI::Range(16, 8192))
      ->capture_default_str();
  sub->add_option("--height", o->run.image_height, "Snapshot height, pixels")
      ->check(CLI::Range(16, 8192))
      ->capture_default_str();
  sub->add_flag("--no-snapshots", o->no_snapshots, "Skip the PNG snapshots");
  sub->add_option("--hand-geometry", o->hand_geometry,
                  "What the hand pictures draw of the hand: visual (its URDF <visual> shapes: rounded fingers, "
                  "pads) or collision (the shapes the physics uses: boxes for the NUAA hand)")
      ->check(CLI::IsMember({"visual", "collision"}))
      ->capture_default_str();
  sub->add_flag("--margin", o->run.simulate.margin, "Also find the holding margin of each held grasp (slower)");
  sub->add_option("--protocol", o->protocol,
                  "Disturbance protocol: graspsim (default, or the scene's trial.protocol) or dexgraspbench "
                  "(DexGraspBench's six external forces; docs/physics.md)")
      ->check(CLI::IsMember({"graspsim", "dexgraspbench"}));
  AddVerifyOption(sub, o->verify);
  const std::string limits = std::to_string(sim::kMaxRobustnessSamples);
  CLI::Option* robustness_opt =
      sub->add_option("--robustness", o->robustness,
                      "Also repeat each executed grasp N times (1.." + limits +
                          ") under seeded perturbations of the grasp pose, the target's friction and mass; the "
                          "table's `robust` column is the fraction held (overrides the scene's "
                          "trial.robustness.samples; docs/robustness.md)");
  sub->add_flag("--best-by-robustness", o->run.simulate.best_by_robustness,
                "The best trial (report, pictures) is the held grasp with the highest robustness (ties: lowest "
                "index) instead of the first held (needs --robustness or the scene's trial.robustness)");
  sub->add_flag("--no-report-page", o->no_report_page,
                "Do not write report.html, the interactive page of the run (docs/report.md)");
  sub->add_flag("--no-wall-time", o->no_wall_time, "Write wall-clock figures as null (byte-identical reruns)");
  sub->add_option("--timeline-dt", o->run.simulate.timeline_dt_s,
                  "Interval of trials.json's timeline (object and palm poses, joints, phase), s of simulated time; "
                  "0: no timeline (docs/physics.md, \"Timeline\")")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  AddCacheOption(sub, o->cache);
  AddCommonOptions(sub, o->common);
  o->run.out_dir = "graspsim_out";
  sub->callback([o, robustness_opt, &exit_code] {
    // the simulation options over the scene's trial section; their values alone first (one line
    // naming the option, nothing read or written)
    if (!o->protocol.empty()) o->run.simulate.protocol = sim::ProtocolFromString(o->protocol);
    if (!o->verify.empty()) o->run.simulate.verify = sim::VerifyFromString(o->verify);
    if (robustness_opt->count()) o->run.simulate.samples = o->robustness;
    base::WithNames(SimulateFlagNames(), [&] { o->run.simulate.Validate(); });
    base::Diagnostics diag(base::StderrSink(o->common.quiet));
    o->run.threads = ApplyCommonOptions(o->common, diag);
    o->run.seed = o->common.seed;
    o->run.cache_dir = o->cache.Resolve();
    o->run.scene_path = o->scene;
    if (!o->sensor_pose.empty()) {
      if (o->run.scene_view_path.empty())
        throw base::InputError("--sensor-pose", "is the pose of a recorded view: give --scene-view too");
      o->run.sensor_pose = base::PoseFromCliString(o->sensor_pose, "--sensor-pose");
    }
    o->run.snapshots = !o->no_snapshots;
    o->run.hand_geometry = *sim::HandGeometryFromString(o->hand_geometry);
    o->run.wall_time = !o->no_wall_time;
    if (!o->no_report_page) o->run.report_page = pipeline::WriteReportPage;
    // the table grows on stdout as the stages end and the trials finish (flushed line by line)
    const pipeline::RunSummary s = base::WithNames(SimulateFlagNames(), [&] {
      return pipeline::Run(o->run, diag, [](const std::string& line) {
        std::fputs(line.c_str(), stdout);
        std::fflush(stdout);
      });
    });
    exit_code = s.exit_code;
  });
}

}  // namespace graspsim::app
