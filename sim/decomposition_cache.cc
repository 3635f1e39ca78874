#include "sim/decomposition_cache.h"

#include "sim/vhacd_internal.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <iterator>

namespace graspsim::sim {

namespace {

constexpr char kMagic[8] = {'G', 'S', 'D', 'E', 'C', 'O', 'M', 'P'};

}  // namespace

std::string DecompositionCacheVersion() {
  // bump the quality/N or graspsim-decomposition/N figure when the figures or the way parts are made change
  return "graspsim-decomposition/" + std::to_string(kDecompositionCacheFormat) + " vhacd/" + VhacdVersion() +
         " hacd/bullet-extras quality/1";
}

DecompositionKey MakeDecompositionKey(const TriangleMesh& mesh, double mesh_volume_m3,
                                      const DecompositionParams& params) {
  base::ContentHasher h;
  h.AddString(DecompositionCacheVersion());
  h.AddString(ParamsKey(params));
  h.AddValue(mesh_volume_m3);
  h.AddValue(static_cast<uint64_t>(mesh.vertices.size()));
  for (const auto& v : mesh.vertices) {
    const double xyz[3] = {v.x(), v.y(), v.z()};
    h.Add(xyz, sizeof(xyz));
  }
  h.AddValue(static_cast<uint64_t>(mesh.triangles.size()));
  for (const auto& t : mesh.triangles) {
    const int32_t ijk[3] = {t.x(), t.y(), t.z()};
    h.Add(ijk, sizeof(ijk));
  }
  return h.Finish();
}

std::string DecompositionEntryPath(const std::string& dir, const DecompositionKey& key) {
  return dir + "/decomp-" + key.Hex() + ".bin";
}

std::string EncodeDecompositionEntry(const DecompositionKey& key, const std::string& params_key,
                                     const ConvexDecomposition& d, uint32_t format) {
  base::ByteWriter payload;
  payload.PutString(d.method);
  payload.PutString(params_key);
  payload.Put(static_cast<uint8_t>(d.convex ? 1 : 0));
  payload.Put(d.hull_volume_ratio);
  payload.Put(d.parts_volume_ratio);
  payload.Put(d.max_mesh_to_hulls_m);
  payload.Put(d.max_hulls_to_mesh_m);
  payload.Put(static_cast<uint32_t>(d.parts.size()));
  for (const auto& part : d.parts) {
    payload.Put(static_cast<uint32_t>(part.size()));
    for (const auto& p : part) {
      payload.Put(p.x());
      payload.Put(p.y());
      payload.Put(p.z());
    }
  }
  return base::EncodeCacheEntry(kMagic, format, key, payload.str());
}

std::optional<ConvexDecomposition> DecodeDecompositionEntry(const std::string& bytes, const DecompositionKey& key,
                                                            std::string* why, std::string* params_key_out) {
  auto fail = [&](const std::string& reason) -> std::optional<ConvexDecomposition> {
    if (why) *why = reason;
    return std::nullopt;
  };
  const std::optional<std::string> payload = base::DecodeCacheEntry(bytes, kMagic, kDecompositionCacheFormat, key, why);
  if (!payload) return std::nullopt;
  base::ByteReader r(payload->data(), payload->size());
  ConvexDecomposition d;
  std::string params_key;
  uint8_t convex = 0;
  uint32_t nparts = 0;
  if (!r.GetString(d.method, 256) || !r.GetString(params_key, 4096) || !r.Get(convex) || !r.Get(d.hull_volume_ratio) ||
      !r.Get(d.parts_volume_ratio) || !r.Get(d.max_mesh_to_hulls_m) || !r.Get(d.max_hulls_to_mesh_m) || !r.Get(nparts))
    return fail("payload malformed");
  d.convex = convex != 0;
  if (nparts > r.remaining() / 4) return fail("payload malformed (part count)");
  d.parts.resize(nparts);
  for (auto& part : d.parts) {
    uint32_t n = 0;
    if (!r.Get(n) || n > r.remaining() / 24) return fail("payload malformed (part size)");
    part.resize(n);
    for (auto& p : part) {
      double x, y, z;
      r.Get(x);
      r.Get(y);
      r.Get(z);
      p = Eigen::Vector3d(x, y, z);
    }
  }
  if (r.remaining() != 0) return fail("payload malformed (trailing bytes)");
  if (params_key_out) *params_key_out = params_key;
  return d;
}

std::string CheckDecompositionEntry(const ConvexDecomposition& d, const std::string& params_key,
                                    const TriangleMesh& mesh, const DecompositionParams& params) {
  static const char* const kMethods[] = {"hull", "vhacd", "hacd", "hull (no parts from vhacd)",
                                         "hull (no parts from hacd)"};
  if (std::find(std::begin(kMethods), std::end(kMethods), d.method) == std::end(kMethods))
    return "unknown method '" + d.method.substr(0, 40) + "'";
  if (params_key != ParamsKey(params)) return "made with other parameters";
  if (d.parts.empty()) return "no parts";
  Eigen::AlignedBox3d box;
  for (const auto& v : mesh.vertices) box.extend(v);
  if (box.isEmpty()) return "the mesh has no vertices";
  const double diag = box.diagonal().norm();
  const double tol = 0.1 * diag;
  const Eigen::AlignedBox3d grown(box.min().array() - tol, box.max().array() + tol);
  Eigen::AlignedBox3d parts_box;
  for (size_t k = 0; k < d.parts.size(); ++k) {
    if (d.parts[k].size() < 4) return "part " + std::to_string(k) + " has fewer than 4 points";
    for (const auto& p : d.parts[k]) {
      if (!p.allFinite()) return "part " + std::to_string(k) + " has a point that is not finite";
      if (!grown.contains(p)) return "part " + std::to_string(k) + " reaches beyond the mesh's bounds";
      parts_box.extend(p);
    }
  }
  const Eigen::AlignedBox3d shrunk(box.min().array() + tol, box.max().array() - tol);
  for (int a = 0; a < 3; ++a)
    if (parts_box.min()[a] > std::min(shrunk.min()[a], box.center()[a]) ||
        parts_box.max()[a] < std::max(shrunk.max()[a], box.center()[a]))
      return "the parts do not cover the mesh";
  auto in = [](double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; };
  if (!in(d.max_mesh_to_hulls_m, 0, diag) || !in(d.max_hulls_to_mesh_m, 0, diag) || !in(d.hull_volume_ratio, 0, 1e6) ||
      !in(d.parts_volume_ratio, 0, 1e6))
    return "figures outside the mesh's size";
  return "";
}

}  // namespace graspsim::sim
