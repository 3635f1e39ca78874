#pragma once
/// `graspsim run`: the stages in order on one scene — scan (six-sensor rig,
/// paper §2) -> view (work sensor) -> extract (the object's partial view) ->
/// align (paper §3) -> plan on the placed model (paper §4), grasps in the
/// true object frame O -> simulate against the true object -> report.json,
/// pictures and the table. Each stage is the function its subcommand calls,
/// and each file is the stage's ToJson, so a chain of subcommands by hand
/// writes the same files (docs/pipeline.md).
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "base/diagnostics.h"

#include "pipeline/align.h"
#include "pipeline/report.h"
#include "sim/scene_render.h"

namespace graspsim::pipeline {

struct RunOptions {
  std::string scene_path;
  std::string out_dir;
  uint64_t seed = 1;
  int threads = 1;
  int top = 0;             ///< grasps to plan and execute; 0: the scene's planner.top
  std::string model_path;  ///< use this model cloud (frame O) instead of scanning
  std::string align_method = "default";
  int image_width = 1280;  ///< snapshot size, pixels
  int image_height = 960;
  bool snapshots = true;
  /// what the hand pictures draw of the hand: its URDF visuals or its collision shapes
  sim::HandGeometry hand_geometry = sim::HandGeometry::kVisual;
  bool margin = false;  ///< holding margin of the held grasps (slower)
  /// perturbed repeats per grasp (docs/robustness.md), 1..sim::kMaxRobustnessSamples; 0: the scene's
  /// trial.robustness (off when the scene has none)
  int robustness = 0;
  /// the best trial (report verdict.best_trial, the pictures) is the held one with the highest
  /// robustness instead of the first held; needs samples (here or in the scene)
  bool best_by_robustness = false;
  std::string protocol;      ///< "graspsim" or "dexgraspbench"; empty: the scene's trial.protocol
  bool wall_time = true;     ///< false: wall-clock figures are null (byte-identical reports)
  AlignTolerance tolerance;  ///< when the alignment counts as correct
  std::string cache_dir;     ///< content cache: convex decompositions, the model's alignment features ("": none)
  double timeline_dt_s = sim::TrialParams{}.timeline_dt_s;  ///< trials.json's timeline interval, s (0: none)
  /// Writes the run's page into the folder (out_dir, what there is to draw, {scene, seed, verdict,
  /// best_trial}) and returns its file name; called after the pictures, before report.json, which lists
  /// it as outputs.report_html. Empty: no page. `graspsim run` sets WriteReportPage (report_html.h).
  std::function<std::string(const std::string&, const SnapshotInputs&, const nlohmann::json&)> report_page;
};

/// How a run ended; report.json verdict.result is its name.
enum class Verdict { kHeld, kObjectNotFound, kObjectNotLocated, kNotGraspable, kNoneHeld };
/// "held", "object_not_found", "object_not_located", "not_graspable", "none_held"
const char* VerdictName(Verdict verdict);

struct RunSummary {
  Verdict verdict = Verdict::kHeld;
  int exit_code = 0;      ///< 0 a grasp held; 3 otherwise
  nlohmann::json report;  ///< report.json as written
  std::string table;      ///< the human summary printed on stdout
};

/// Receives the table as it grows: one line at a time, each with its '\n'
/// (the trials' header line starts with the blank line before it). Called on
/// the calling thread, except the trial rows, which come from a worker
/// thread, one at a time, in grasp order (with robustness samples: from the
/// calling thread once the samples are done); the lines together are
/// RunSummary::table.
using TableSink = std::function<void(const std::string& line)>;

/// Runs the stages and writes every output into out_dir (created if missing;
/// each file written atomically). Throws InputError for bad input (scene,
/// meshes, URDF, an unwritable folder, robustness out of range or
/// best_by_robustness without samples) before any long work; the robustness
/// options are checked before the folder is made.
/// With robustness samples the trial table gets a `robust` column (the
/// fraction held) and its rows come when the samples are done.
/// The folder holds one run (docs/outputs.md): right after the scene is read,
/// the folder is locked (RunFolderLock; a second run into it is refused at
/// once); when every input has been checked, the files an earlier run left
/// there (RunOutputFiles, and stale temporaries, RemoveStaleTemporaries) are
/// removed before the first write; report.json, written last, records the
/// `run_id`. A folder without report.json holds the files of one unfinished
/// run. Other files in the folder are kept.
/// Order (docs/pipeline.md, "What is printed when"): each stage's table line
/// to `on_table` when the stage ends; alignment.png, grasps.png and scene.png
/// (without the hand) before the trials; each trial's row when it and all
/// before it are done; trials.json, then hand_closed.png, hand_disturbed.png
/// and scene.png with the hand, then report.json and the verdict line.
/// Progress goes to `diagnostics` (scan views, stages, trials with the time
/// left).
RunSummary Run(const RunOptions& options, base::Diagnostics& diagnostics, const TableSink& on_table = {});

/// The names of the files `run` writes into its folder (model.pcd ... scene.png).
const std::vector<std::string>& RunOutputFiles();

/// Removes from `dir` the temporary files of base/io.h's atomic writes
/// (".<name>.tmp<pid>_<n>.<ext>", TemporaryPathFor) of the files `run` writes
/// (RunOutputFiles) whose process <pid> no longer exists: what a process
/// killed in the middle of a write leaves (a rename never happened). A
/// temporary of a live process (another run writing into the same folder)
/// and every other file are kept. Returns the names removed.
std::vector<std::string> RemoveStaleTemporaries(const std::string& dir);

/// The same for the temporaries of any file in `dir`, for a folder whose
/// every file the caller writes (batch's output folder and its scenes/).
std::vector<std::string> RemoveAllStaleTemporaries(const std::string& dir);

/// Removes from `dir` the files of RunOutputFiles() that are there (report.json
/// first, so that a folder is never a finished run with files missing); returns
/// the names removed. Run calls it holding the RunFolderLock, after checking its
/// inputs and before its first write. Throws InputError(file, "cannot remove
/// ...") when one cannot be removed.
std::vector<std::string> RemoveRunOutputs(const std::string& dir);

/// The exclusive lock of a run folder: flock(2), non-blocking, on the folder
/// itself (no lock file, so nothing is left behind; the kernel releases the lock
/// when the process ends, `kill -9` included). While one process holds it,
/// another RunFolderLock on the same folder throws InputError(dir, "another
/// graspsim run is writing this folder (pid N)"), the holder's pid from
/// /proc/locks ("(pid N)" is left out where it cannot be found). A file system
/// without flock (some network mounts) gives a warning to `diagnostics` and no
/// lock.
class RunFolderLock {
 public:
  explicit RunFolderLock(const std::string& dir, base::Diagnostics* diagnostics = nullptr);
  ~RunFolderLock();
  RunFolderLock(const RunFolderLock&) = delete;
  RunFolderLock& operator=(const RunFolderLock&) = delete;
  bool locked() const { return fd_ >= 0; }

 private:
  int fd_ = -1;
};

/// report.json's run_id: 16 lower-case hex digits. New for every run (from the
/// clock, the process id and the seed); with `deterministic` (--no-wall-time,
/// whose reports are byte-identical on a rerun) from the scene path and the seed
/// only.
std::string MakeRunId(const std::string& scene_path, uint64_t seed, bool deterministic);

}  // namespace graspsim::pipeline
