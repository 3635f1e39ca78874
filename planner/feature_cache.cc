#include "planner/feature_cache.h"

#include <pcl/pcl_config.h>

#include <Eigen/Geometry>

#include <atomic>
#include <chrono>
#include <cmath>
#include <deque>
#include <filesystem>
#include <mutex>
#include <utility>

#include "base/clock.h"
#include "base/diagnostics.h"
#include "base/error.h"
#include "base/io.h"

namespace graspsim {

namespace {

constexpr char kMagic[8] = {'G', 'S', 'F', 'E', 'A', 'T', 'U', 'R'};
// models whose features this process keeps (a station's handful of parts)
constexpr size_t kMemoryEntries = 8;

std::mutex g_memory_mutex;
std::deque<std::pair<base::ContentKey, std::shared_ptr<const FeatureCloud>>> g_memory;  // newest last
std::atomic<long> g_memory_hits{0}, g_disk_hits{0}, g_computed{0};

std::shared_ptr<const FeatureCloud> FromMemory(const base::ContentKey& key) {
  std::lock_guard<std::mutex> lock(g_memory_mutex);
  for (const auto& [k, f] : g_memory)
    if (k == key) return f;
  return nullptr;
}

void ToMemory(const base::ContentKey& key, std::shared_ptr<const FeatureCloud> f) {
  std::lock_guard<std::mutex> lock(g_memory_mutex);
  for (const auto& e : g_memory)
    if (e.first == key) return;
  g_memory.emplace_back(key, std::move(f));
  while (g_memory.size() > kMemoryEntries) g_memory.pop_front();
}

void AddVectors(base::WordHasher& h, const std::vector<Eigen::Vector3f>& v) {
  static_assert(sizeof(Eigen::Vector3f) == 3 * sizeof(float), "x, y, z packed");
  h.AddValue(static_cast<uint64_t>(v.size()));
  h.Add(v.data(), v.size() * sizeof(Eigen::Vector3f));
}

void PutVector(base::ByteWriter& w, const Eigen::Vector3f& p) {
  const float xyz[3] = {p.x(), p.y(), p.z()};
  w.PutBytes(xyz, sizeof(xyz));
}

bool GetVector(base::ByteReader& r, Eigen::Vector3f& p) {
  float xyz[3];
  if (!r.GetBytes(xyz, sizeof(xyz))) return false;
  p = Eigen::Vector3f(xyz[0], xyz[1], xyz[2]);
  return true;
}

using base::SecondsSince;

}  // namespace

std::string FeatureCacheVersion() {
  // bump a figure when the way the model's features are made changes (voxel
  // grid, normal estimation or orientation, FPFH)
  return "graspsim-features/" + std::to_string(kFeatureCacheFormat) + " pcl/" + PCL_VERSION_PRETTY +
         " voxel/1 normals/1 fpfh/1";
}

base::ContentKey MakeFeatureKey(const base::PointCloud& model_M, const FeatureParams& params) {
  base::WordHasher h;
  h.AddString(FeatureCacheVersion());
  h.AddString("model");  // FeatureRole::kModel
  h.AddValue(params.voxel_m);
  h.AddValue(params.normal_radius_factor);
  h.AddValue(params.feature_radius_factor);
  AddVectors(h, model_M.points);
  AddVectors(h, model_M.normals);
  AddVectors(h, model_M.viewpoints);
  AddVectors(h, {model_M.sensor_origin});
  return h.Finish();
}

std::string FeatureEntryPath(const std::string& dir, const base::ContentKey& key) {
  return dir + "/features-" + key.Hex() + ".bin";
}

const char* FeatureSourceName(FeatureSource s) {
  switch (s) {
    case FeatureSource::kMemory:
      return "memory";
    case FeatureSource::kDisk:
      return "disk";
    case FeatureSource::kComputed:
      break;
  }
  return "computed";
}

std::string EncodeFeatureEntry(const base::ContentKey& key, const FeatureCloud& f, uint32_t format) {
  base::ByteWriter w;
  w.Put(f.normal_radius_m);
  w.Put(f.feature_radius_m);
  w.Put(static_cast<uint64_t>(f.input_points));
  PutVector(w, f.cloud.sensor_origin);
  w.Put(static_cast<uint64_t>(f.cloud.size()));
  for (size_t i = 0; i < f.cloud.size(); ++i) {
    PutVector(w, f.cloud.points[i]);
    PutVector(w, f.cloud.normals[i]);
    w.PutBytes(f.fpfh[i].data(), sizeof(Fpfh));
  }
  return base::EncodeCacheEntry(kMagic, format, key, w.str());
}

std::shared_ptr<const FeatureCloud> DecodeFeatureEntry(const std::string& bytes, const base::ContentKey& key,
                                                       std::string* why) {
  const std::optional<std::string> payload = base::DecodeCacheEntry(bytes, kMagic, kFeatureCacheFormat, key, why);
  if (!payload) return nullptr;
  auto fail = [&](const char* reason) -> std::shared_ptr<const FeatureCloud> {
    if (why) *why = reason;
    return nullptr;
  };
  base::ByteReader r(payload->data(), payload->size());
  auto f = std::make_shared<FeatureCloud>();
  uint64_t input = 0, n = 0;
  if (!r.Get(f->normal_radius_m) || !r.Get(f->feature_radius_m) || !r.Get(input) ||
      !GetVector(r, f->cloud.sensor_origin) || !r.Get(n))
    return fail("payload malformed");
  constexpr size_t kPerPoint = 6 * sizeof(float) + sizeof(Fpfh);
  if (n != r.remaining() / kPerPoint || r.remaining() % kPerPoint != 0) return fail("payload malformed (point count)");
  f->input_points = static_cast<size_t>(input);
  f->cloud.points.resize(n);
  f->cloud.normals.resize(n);
  f->fpfh.resize(n);
  for (size_t i = 0; i < n; ++i) {
    GetVector(r, f->cloud.points[i]);
    GetVector(r, f->cloud.normals[i]);
    r.GetBytes(f->fpfh[i].data(), sizeof(Fpfh));
  }
  return f;
}

std::string CheckFeatureEntry(const FeatureCloud& f, const base::PointCloud& model_M) {
  Eigen::AlignedBox3f box;
  size_t finite = 0;
  for (const auto& p : model_M.points)
    if (p.allFinite()) {
      box.extend(p);
      ++finite;
    }
  if (f.input_points != finite)
    return "made from " + std::to_string(f.input_points) + " points, the model has " + std::to_string(finite);
  if (f.cloud.size() > finite || f.fpfh.size() != f.cloud.size() || f.cloud.normals.size() != f.cloud.size())
    return "more feature points than the model has";
  const float diag = box.isEmpty() ? 0.f : box.diagonal().norm();
  if (!(f.normal_radius_m > 0) || !(f.feature_radius_m > 0) || !(f.normal_radius_m <= diag) ||
      !(f.feature_radius_m <= diag))
    return "radii outside the model's size";
  // downsampled points are centroids of model points: inside the model's bounds (float rounding aside)
  const float tol = 1e-6f + 1e-4f * diag;
  const Eigen::AlignedBox3f grown(box.min().array() - tol, box.max().array() + tol);
  for (size_t i = 0; i < f.cloud.size(); ++i) {
    const Eigen::Vector3f& p = f.cloud.points[i];
    if (!p.allFinite()) return "point " + std::to_string(i) + " is not finite";
    if (!grown.contains(p)) return "point " + std::to_string(i) + " lies outside the model's bounds";
    const Eigen::Vector3f& n = f.cloud.normals[i];
    if (!n.allFinite() || std::abs(n.norm() - 1.f) > 1e-3f)
      return "normal " + std::to_string(i) + " is not a unit vector";
    for (float v : f.fpfh[i])
      if (!(v >= 0.f && v <= 100.01f)) return "histogram " + std::to_string(i) + " holds a value outside 0..100";
  }
  return "";
}

CachedFeatures ModelFeatures(const base::PointCloud& model_M, const FeatureParams& params,
                             const FeatureCacheOptions& options, base::Diagnostics* diagnostics) {
  const auto t0 = base::Clock::now();
  CachedFeatures out;
  const bool cached = options.memory || !options.dir.empty();
  const base::ContentKey key = cached ? MakeFeatureKey(model_M, params) : base::ContentKey{};
  if (options.memory) {
    if ((out.features = FromMemory(key))) {
      ++g_memory_hits;
      out.source = FeatureSource::kMemory;
      out.seconds = SecondsSince(t0);
      return out;
    }
  }
  std::string entry;
  if (!options.dir.empty()) {
    entry = FeatureEntryPath(options.dir, key);
    std::error_code ec;
    if (std::filesystem::is_regular_file(entry, ec)) {
      std::string why;
      try {
        out.features = DecodeFeatureEntry(base::ReadFileToString(entry), key, &why);
      } catch (const base::InputError& e) {
        why = e.problem();
      }
      if (out.features) {
        // the checksum only finds accidents: what the entry holds must fit this model
        const std::string misfit = CheckFeatureEntry(*out.features, model_M);
        if (!misfit.empty()) {
          out.features.reset();
          why = "does not fit the model: " + misfit;
        }
      }
      if (out.features) {
        ++g_disk_hits;
        if (options.memory) ToMemory(key, out.features);
        out.source = FeatureSource::kDisk;
        out.seconds = SecondsSince(t0);
        return out;
      }
      if (diagnostics)
        diagnostics->Warning(entry + ": cache entry ignored (" + why + "); computing the model's features again");
    }
  }
  ++g_computed;
  out.features = std::make_shared<const FeatureCloud>(ComputeFeatures(model_M, FeatureRole::kModel, params));
  out.source = FeatureSource::kComputed;
  if (options.memory) ToMemory(key, out.features);
  if (!entry.empty()) {
    std::string why;
    std::error_code ec;
    std::filesystem::create_directories(options.dir, ec);
    if (ec) {
      why = "cannot create the folder: " + ec.message();
    } else {
      try {
        base::WriteFileAtomic(entry, EncodeFeatureEntry(key, *out.features));
      } catch (const base::InputError& e) {
        why = e.problem();
      }
    }
    if (!why.empty() && diagnostics) diagnostics->Warning(options.dir + ": model-feature cache not used (" + why + ")");
  }
  out.seconds = SecondsSince(t0);
  return out;
}

FeatureCacheCounts FeatureCacheCounters() { return {g_memory_hits.load(), g_disk_hits.load(), g_computed.load()}; }

void ClearFeatureMemoryCache() {
  std::lock_guard<std::mutex> lock(g_memory_mutex);
  g_memory.clear();
}

}  // namespace graspsim
