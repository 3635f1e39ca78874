#pragma once
/// File helpers: checked reads and atomic writes (temporary file, then rename),
/// so that a failed command never leaves a half-written output behind. Every
/// output file graspsim writes goes through WriteFileAtomic (clouds and PNGs are
/// encoded in memory first); docs/outputs.md.
#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <string>

namespace graspsim::base {

/// Largest inputs the readers take (docs/limits.md): a file beyond its cap is
/// refused before anything is read ("FILE: 3.1 GiB is larger than the 2 GiB a
/// mesh may be").
inline constexpr std::uint64_t kMaxSceneInputBytes = 16ull << 20;  ///< scene YAML, hand URDF
inline constexpr std::uint64_t kMaxMeshInputBytes = 2ull << 30;    ///< STL, OBJ, PLY, ... meshes
inline constexpr std::uint64_t kMaxCloudInputBytes = 4ull << 30;   ///< PCD and PLY clouds

/// Throws InputError naming `path` when it is missing, a directory, not a
/// regular file (a FIFO, device or socket: refused without opening it, so a
/// reader never blocks), unreadable, empty, or larger than `max_bytes`
/// (0: no cap; `what` names the kind of input in that message).
void CheckReadableFile(const std::string& path, std::uint64_t max_bytes = 0, const std::string& what = "an input");

/// Whole file as bytes; same checks as CheckReadableFile.
std::string ReadFileToString(const std::string& path);

/// Lower-case extension without the dot ("pcd"), or "" when there is none.
std::string FileExtension(const std::string& path);

/// Throws InputError naming `path` when no output can go there; call it before long work so that
/// an unwritable output fails at once. Refused: an empty name; a directory ("is a directory; give an
/// output file name"); anything at `path` that is not a regular file, never followed or replaced
/// ("is a character device, not a regular file; refusing to replace it"; likewise "a block
/// device", "a FIFO", "a socket", "a symbolic link"); a folder that is missing, not a folder or not
/// writable ("cannot write: folder 'D' is not writable (Read-only file system)").
void CheckWritablePath(const std::string& path);

/// The temporary path WriteFileAtomic writes before the rename: ".<name>.tmp<pid>_<n>.<ext>" in
/// the folder of `final_path` (same file system, so the rename is atomic; the extension stays
/// last). A process killed during a write leaves such a file; pipeline::RemoveStaleTemporaries
/// recognises them by this name.
std::string TemporaryPathFor(const std::string& final_path);

/// Handlers for SIGTERM, SIGINT and SIGHUP (the command line installs them; the library and the
/// Python module do not): the temporary files of the atomic writes this process has in progress
/// are removed, then the signal's default action ends the process, so its exit status is the
/// signal's as before. A signal that was ignored when they are installed (nohup) stays ignored.
void RemoveTemporariesOnSignals();

/// The one way graspsim writes an output file. CheckWritablePath, then `content` into a new
/// temporary file beside `path` (TemporaryPathFor) with write(2), every return value checked
/// (short writes continued, EINTR retried), fsync, close checked; `path` checked again (a
/// non-regular file that appeared meanwhile is refused, not replaced); rename onto `path`; fsync
/// of the folder. On any failure the temporary file is removed, `path` is left as it was, and
/// InputError(path, "cannot write: <reason>") is thrown, the reason from strerror ("No space
/// left on device", "Read-only file system", "Permission denied"). While it writes, the temporary
/// is registered for RemoveTemporariesOnSignals.
void WriteFileAtomic(const std::string& path, const std::string& content);

/// Pretty-printed JSON with a trailing newline, written atomically.
void WriteJsonAtomic(const std::string& path, const nlohmann::json& j);

/// Largest JSON input ReadJsonFile reads: 256 MiB (a grasps file of a
/// thousand grasps is about 1 MiB). Larger files are refused before reading.
inline constexpr std::uint64_t kMaxJsonInputBytes = 256ull << 20;

/// Whole file as bytes, refusing before reading anything: a missing or
/// unreadable path, a directory ("is a directory"), anything but a regular file
/// ("is not a regular file (a FIFO)", devices, sockets; checked without opening
/// it for blocking reads, so a FIFO never hangs), an empty file, and a file
/// larger than `max_bytes` ("FILE: 2.0 GiB is larger than the 256 MiB a JSON
/// input may be"; `what` names the kind of input in that message). A file that
/// grows past `max_bytes` while read is refused too.
std::string ReadRegularFile(const std::string& path, std::uint64_t max_bytes, const std::string& what = "an input");

/// Parse a JSON file; every failure is one InputError "FILE: what is wrong",
/// never a json.exception: the ReadRegularFile checks with kMaxJsonInputBytes,
/// syntax errors ("not valid JSON at line L, column C (byte B): ..."), numbers
/// that overflow a double ("number 1e999 at line L, column C is out of range"),
/// and nesting deeper than 10000 levels.
nlohmann::json ReadJsonFile(const std::string& path);

/// The message of a nlohmann::json exception without its "[json.exception.x.N] "
/// prefix, for InputError texts.
std::string JsonExceptionText(const std::exception& e);

/// Creates the output folder `dir` (one level, mode 0775) unless it is already a folder. Throws
/// InputError(dir, ...) when it exists and is not a folder or cannot be created.
void MakeDirectory(const std::string& dir);

}  // namespace graspsim::base
