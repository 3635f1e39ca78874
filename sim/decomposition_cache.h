#pragma once
/// Content cache of convex decompositions (docs/decomposition.md, "Cache").
/// One file per entry, `<dir>/decomp-<32 hex>.bin`, keyed by a 128-bit hash of
/// the exact mesh bytes as decomposed (vertices as doubles, triangles, so the
/// scale is in), the mesh volume, ParamsKey and kDecompositionCacheVersion.
/// Entries are written atomically (temporary file + rename), so concurrent
/// processes that decompose the same mesh all succeed and leave one valid
/// entry; an entry is used only when its magic, format, key, sizes and
/// payload checksum all check.
#include <cstdint>
#include <optional>
#include <string>

#include "base/content_cache.h"
#include "sim/collision_shapes.h"
#include "sim/mesh.h"

namespace graspsim::sim {

/// Entry file format (the header's format field); an entry of another format is stale.
constexpr uint32_t kDecompositionCacheFormat = 1;

/// Algorithm and format identity mixed into every key, e.g.
/// "graspsim-decomposition/1 vhacd/4.1 hacd/bullet-2.x quality/1": a change
/// of the algorithms gives new keys.
std::string DecompositionCacheVersion();

using DecompositionKey = base::ContentKey;

/// Hash of the mesh bytes, the volume, ParamsKey(params) and DecompositionCacheVersion().
DecompositionKey MakeDecompositionKey(const TriangleMesh& mesh, double mesh_volume_m3,
                                      const DecompositionParams& params);

/// `$XDG_CACHE_HOME/graspsim` when XDG_CACHE_HOME is set and not empty, else
/// `$HOME/.cache/graspsim`, else "" (no cache): base/content_cache.h's, shared
/// with the model-feature cache.
using ::graspsim::base::DefaultCacheDir;

/// `<dir>/decomp-<key hex>.bin`
std::string DecompositionEntryPath(const std::string& dir, const DecompositionKey& key);

/// An entry's bytes (base/content_cache.h's layout): magic "GSDECOMP",
/// format, key, payload size, FNV-1a 64 checksum of the payload, then the payload (method, params key, flags,
/// figures, parts). `format` other than kDecompositionCacheFormat is for tests.
std::string EncodeDecompositionEntry(const DecompositionKey& key, const std::string& params_key,
                                     const ConvexDecomposition& d, uint32_t format = kDecompositionCacheFormat);

/// The decomposition in `bytes` when they are a valid entry for `key`;
/// otherwise nullopt and `why` says what is wrong ("truncated", "bad magic",
/// "format 0, expected 1", "key mismatch", "checksum mismatch", ...). `params_key`, when given,
/// receives the entry's parameters key.
std::optional<ConvexDecomposition> DecodeDecompositionEntry(const std::string& bytes, const DecompositionKey& key,
                                                            std::string* why, std::string* params_key = nullptr);

/// Whether a decoded decomposition can be this mesh's under these parameters: a method graspsim
/// makes, the parameters' key, at least one part of at least 4 points, every point finite and
/// within the mesh's bounds grown by a tenth of its diagonal, the parts' bounds covering the mesh's
/// bounds shrunk by as much, and finite figures within the mesh's size. "" when it fits, else the
/// first misfit. A cached entry that does not fit is ignored with one warning and decomposed again.
std::string CheckDecompositionEntry(const ConvexDecomposition& d, const std::string& params_key,
                                    const TriangleMesh& mesh, const DecompositionParams& params);

}  // namespace graspsim::sim
