#pragma once
/// The model's side of an alignment, computed once per model: its cloud at
/// the working resolution with oriented normals and FPFH descriptors
/// (planner/features.h), kept in memory for the process and on disk in the
/// content cache (base/content_cache.h; docs/alignment.md, "Model feature
/// cache"). A station knows its parts in advance, so only the view's
/// features are left to compute at work time.
///
/// Disk entries: `<dir>/features-<32 hex>.bin`, keyed by the model cloud's
/// exact bytes (points, normals, viewpoints), the FeatureParams that matter
/// (voxel, normal and feature radius factors; not the thread count: the
/// result does not depend on it) and FeatureCacheVersion().
#include <cstdint>
#include <memory>
#include <string>

#include "base/content_cache.h"
#include "planner/features.h"

namespace graspsim::base {
class Diagnostics;  // base/diagnostics.h
}  // namespace graspsim::base

namespace graspsim {

/// Entry file format; an entry of another format is stale.
constexpr uint32_t kFeatureCacheFormat = 1;

/// Algorithm and format identity mixed into every key, e.g.
/// "graspsim-features/1 pcl/1.13.0 voxel/1 normals/1 fpfh/1".
std::string FeatureCacheVersion();

/// The key of a model's features at `params`.
base::ContentKey MakeFeatureKey(const base::PointCloud& model_M, const FeatureParams& params);

/// `<dir>/features-<key hex>.bin`
std::string FeatureEntryPath(const std::string& dir, const base::ContentKey& key);

/// An entry's bytes (magic "GSFEATUR"); `format` other than kFeatureCacheFormat is for tests.
std::string EncodeFeatureEntry(const base::ContentKey& key, const FeatureCloud& features,
                               uint32_t format = kFeatureCacheFormat);

/// The features in `bytes` when they are a valid entry for `key`; otherwise
/// nullptr and `why` says what is wrong.
/// Whether decoded features can be the model's: made from as many points as the model has
/// finite ones; every point finite and inside the model's bounds; unit normals; radii within
/// the model's size; histogram values in 0..100. "" when they fit, else the first misfit. A
/// disk entry that does not fit is ignored with one warning and computed again.
std::string CheckFeatureEntry(const FeatureCloud& features, const base::PointCloud& model_M);

std::shared_ptr<const FeatureCloud> DecodeFeatureEntry(const std::string& bytes, const base::ContentKey& key,
                                                       std::string* why);

struct FeatureCacheOptions {
  /// folder of the disk cache ("": none); the command line passes
  /// DefaultCacheDir() unless --cache or --no-cache says otherwise
  std::string dir;
  /// keep the last few models' features in this process (batch runs, the
  /// bench, library users aligning many views of one part)
  bool memory = true;
};

/// Where a model's features came from.
enum class FeatureSource { kComputed, kMemory, kDisk };
const char* FeatureSourceName(FeatureSource s);  ///< "computed", "memory", "disk"

struct CachedFeatures {
  std::shared_ptr<const FeatureCloud> features;
  FeatureSource source = FeatureSource::kComputed;
  double seconds = 0.0;  ///< wall time of this call: the look-up, and the computation when there was one
};

/// The model's features at `params` (FeatureRole::kModel): from this
/// process's memory, else from the disk entry, else computed and stored in
/// both. An entry that cannot be read or written gives one warning through
/// `diagnostics` and the features are computed; never an error. Equal to
/// ComputeFeatures(model_M, FeatureRole::kModel, params) bit for bit,
/// whatever the source.
CachedFeatures ModelFeatures(const base::PointCloud& model_M, const FeatureParams& params,
                             const FeatureCacheOptions& options = {}, base::Diagnostics* diagnostics = nullptr);

/// Calls of ModelFeatures answered from memory, from disk, and computed, in
/// this process (tests, the bench).
struct FeatureCacheCounts {
  long memory = 0, disk = 0, computed = 0;
};
FeatureCacheCounts FeatureCacheCounters();

/// Empties this process's memory cache (the bench's cold runs, tests).
void ClearFeatureMemoryCache();

}  // namespace graspsim
