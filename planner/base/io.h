#pragma once
/// File helpers: checked reads and atomic writes (temporary file, then rename),
/// so that a failed command never leaves a half-written output behind.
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

/// Parse a JSON file; throws InputError naming the file (and the byte offset)
/// when it is not valid JSON.
nlohmann::json ReadJsonFile(const std::string& path);

}  // namespace graspsim
