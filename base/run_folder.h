#pragma once
/// Output folders that one process writes at a time: the exclusive lock of a folder, the clean-up
/// of what a killed process's atomic writes (base/io.h) left there, the removal of an earlier run's
/// files, and a run's id. What `graspsim run` and `graspsim batch` need of their folders, and
/// nothing of what they write.
#include <cstdint>
#include <string>
#include <vector>

namespace graspsim::base {

class Diagnostics;

/// The exclusive lock of an output folder: flock(2), non-blocking, on the folder itself (no lock
/// file, so nothing is left behind; the kernel releases the lock when the process ends, `kill -9`
/// included). While one process holds it, another RunFolderLock on the same folder throws
/// InputError(dir, "another graspsim run is writing this folder (pid N)"), the holder's pid from
/// /proc/locks ("(pid N)" is left out where it cannot be found). A file system without flock (some
/// network mounts) gives a warning to `diagnostics` and no lock.
class RunFolderLock {
 public:
  explicit RunFolderLock(const std::string& dir, Diagnostics* diagnostics = nullptr);
  ~RunFolderLock();
  RunFolderLock(const RunFolderLock&) = delete;
  RunFolderLock& operator=(const RunFolderLock&) = delete;
  bool locked() const { return fd_ >= 0; }

 private:
  int fd_ = -1;
};

/// Removes from `dir` the temporary files of the atomic writes (".<name>.tmp<pid>_<n>.<ext>",
/// TemporaryPathFor) of the files named in `files` whose process <pid> no longer exists: what a
/// process killed in the middle of a write leaves (a rename never happened). A temporary of a live
/// process (another writer of the same folder) and every other file are kept. Returns the names
/// removed, in name order.
std::vector<std::string> RemoveStaleTemporaries(const std::string& dir, const std::vector<std::string>& files);

/// The same for the temporaries of any file in `dir`, for a folder whose every file the caller
/// writes (batch's output folder and its scenes/).
std::vector<std::string> RemoveAllStaleTemporaries(const std::string& dir);

/// Removes from `dir` the files named in `names` that are there, in that order; returns the names
/// removed. A node there that is not a regular file is refused as an output is (CheckWritablePath);
/// a file that cannot be removed throws InputError(path, "<why>: <reason>").
std::vector<std::string> RemoveFilesOf(const std::string& dir, const std::vector<std::string>& names,
                                       const std::string& why);

/// A run's id (report.json's run_id): 16 lower-case hex digits. New for every run (from the clock,
/// the process id and the seed); with `deterministic` (byte-identical reruns) from `key` (the
/// scene path) and the seed only.
std::string MakeRunId(const std::string& key, uint64_t seed, bool deterministic);

}  // namespace graspsim::base
