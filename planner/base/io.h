#pragma once
/// File helpers: checked reads and atomic writes (temporary file, then rename),
/// so that a failed command never leaves a half-written output behind.
#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <string>

namespace graspsim {

/// Throws InputError naming `path` when it is missing, a directory, unreadable
/// or empty.
void CheckReadableFile(const std::string& path);

/// Whole file as bytes; same checks as CheckReadableFile.
std::string ReadFileToString(const std::string& path);

/// Lower-case extension without the dot ("pcd"), or "" when there is none.
std::string FileExtension(const std::string& path);

/// Throws InputError naming `path` when its folder does not exist, is not a
/// folder or is not writable, or when `path` itself is a directory.
/// Call before long work so that an unwritable output fails early.
void CheckWritablePath(const std::string& path);

/// A temporary path in the same folder as `final_path` (same file system, so
/// rename is atomic).
std::string TemporaryPathFor(const std::string& final_path);

/// Rename `tmp` onto `final_path`; on failure removes `tmp` and throws InputError.
void CommitTemporary(const std::string& tmp, const std::string& final_path);

/// Write `content` to `path` atomically. Throws InputError on failure,
/// leaving `path` untouched.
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

}  // namespace graspsim
