#include "sim/decomposition_cache.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "sim/vhacd_internal.h"

namespace graspsim::sim {

namespace {

constexpr char kMagic[8] = {'G', 'S', 'D', 'E', 'C', 'O', 'M', 'P'};
constexpr size_t kHeaderSize = 8 + 4 + 4 + 8 + 8 + 8 + 8;  // magic, format, endian mark, key, size, checksum
constexpr uint32_t kEndianMark = 0x01020304u;

uint64_t Fnv1a64(const char* data, size_t n, uint64_t h = 14695981039346656037ull) {
  for (size_t i = 0; i < n; ++i) {
    h ^= static_cast<unsigned char>(data[i]);
    h *= 1099511628211ull;
  }
  return h;
}

uint64_t Mix64(uint64_t z) {  // splitmix64 finaliser
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

// Two independent 64-bit hashes over one byte stream: FNV-1a and a word-wise multiply-rotate mix.
class Hasher128 {
 public:
  void Add(const void* data, size_t n) {
    const char* p = static_cast<const char*>(data);
    fnv_ = Fnv1a64(p, n, fnv_);
    for (size_t i = 0; i < n; ++i) {
      word_ |= static_cast<uint64_t>(static_cast<unsigned char>(p[i])) << (8 * fill_);
      if (++fill_ == 8) Flush();
    }
    length_ += n;
  }
  template <typename T>
  void AddValue(const T& v) {
    Add(&v, sizeof(T));
  }
  void AddString(const std::string& s) {
    AddValue(static_cast<uint64_t>(s.size()));
    Add(s.data(), s.size());
  }
  DecompositionKey Finish() {
    if (fill_) Flush();
    DecompositionKey k;
    k.hi = fnv_;
    k.lo = Mix64(mix_ ^ Mix64(length_));
    return k;
  }

 private:
  void Flush() {
    mix_ = (mix_ ^ Mix64(word_ + 0x9e3779b97f4a7c15ull * ++words_));
    mix_ = ((mix_ << 27) | (mix_ >> 37)) * 0x9e3779b97f4a7c15ull;
    word_ = 0;
    fill_ = 0;
  }
  uint64_t fnv_ = 14695981039346656037ull;
  uint64_t mix_ = 0x243f6a8885a308d3ull;
  uint64_t word_ = 0, words_ = 0, length_ = 0;
  int fill_ = 0;
};

class Writer {
 public:
  template <typename T>
  void Put(const T& v) {
    out_.append(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  void PutString(const std::string& s) {
    Put(static_cast<uint32_t>(s.size()));
    out_ += s;
  }
  std::string& str() { return out_; }

 private:
  std::string out_;
};

class Reader {
 public:
  Reader(const char* p, size_t n) : p_(p), n_(n) {}
  template <typename T>
  bool Get(T& v) {
    if (n_ - pos_ < sizeof(T)) return false;
    std::memcpy(&v, p_ + pos_, sizeof(T));
    pos_ += sizeof(T);
    return true;
  }
  bool GetString(std::string& s, size_t max) {
    uint32_t n;
    if (!Get(n) || n > max || n_ - pos_ < n) return false;
    s.assign(p_ + pos_, n);
    pos_ += n;
    return true;
  }
  size_t remaining() const { return n_ - pos_; }

 private:
  const char* p_;
  size_t n_;
  size_t pos_ = 0;
};

}  // namespace

std::string DecompositionCacheVersion() {
  // bump the quality/N or graspsim-decomposition/N figure when the figures or the way parts are made change
  return "graspsim-decomposition/" + std::to_string(kDecompositionCacheFormat) + " vhacd/" + VhacdVersion() +
         " hacd/bullet-extras quality/1";
}

std::string DecompositionKey::Hex() const {
  char buf[40];
  std::snprintf(buf, sizeof(buf), "%016llx%016llx", static_cast<unsigned long long>(hi),
                static_cast<unsigned long long>(lo));
  return buf;
}

DecompositionKey MakeDecompositionKey(const TriangleMesh& mesh, double mesh_volume_m3,
                                      const DecompositionParams& params) {
  Hasher128 h;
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

std::string DefaultCacheDir() {
  const char* xdg = std::getenv("XDG_CACHE_HOME");
  if (xdg && *xdg) return std::string(xdg) + "/graspsim";
  const char* home = std::getenv("HOME");
  if (home && *home) return std::string(home) + "/.cache/graspsim";
  return "";
}

std::string DecompositionEntryPath(const std::string& dir, const DecompositionKey& key) {
  return dir + "/decomp-" + key.Hex() + ".bin";
}

std::string EncodeDecompositionEntry(const DecompositionKey& key, const std::string& params_key,
                                     const ConvexDecomposition& d, uint32_t format) {
  Writer payload;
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
  const std::string& body = payload.str();
  Writer out;
  out.str().append(kMagic, sizeof(kMagic));
  out.Put(format);
  out.Put(kEndianMark);
  out.Put(key.hi);
  out.Put(key.lo);
  out.Put(static_cast<uint64_t>(body.size()));
  out.Put(Fnv1a64(body.data(), body.size()));
  out.str() += body;
  return std::move(out.str());
}

std::optional<ConvexDecomposition> DecodeDecompositionEntry(const std::string& bytes, const DecompositionKey& key,
                                                            std::string* why) {
  auto fail = [&](const std::string& reason) -> std::optional<ConvexDecomposition> {
    if (why) *why = reason;
    return std::nullopt;
  };
  if (bytes.size() < kHeaderSize) return fail("truncated (" + std::to_string(bytes.size()) + " bytes)");
  if (std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0) return fail("bad magic");
  Reader head(bytes.data() + sizeof(kMagic), kHeaderSize - sizeof(kMagic));
  uint32_t format = 0, endian = 0;
  uint64_t hi = 0, lo = 0, size = 0, checksum = 0;
  head.Get(format);
  head.Get(endian);
  head.Get(hi);
  head.Get(lo);
  head.Get(size);
  head.Get(checksum);
  if (endian != kEndianMark) return fail("written on a machine of another byte order");
  if (format != kDecompositionCacheFormat)
    return fail("format " + std::to_string(format) + ", expected " + std::to_string(kDecompositionCacheFormat));
  if (hi != key.hi || lo != key.lo) return fail("key mismatch");
  if (size != bytes.size() - kHeaderSize)
    return fail("truncated or padded (payload " + std::to_string(bytes.size() - kHeaderSize) + " bytes, header says " +
                std::to_string(size) + ")");
  const char* body = bytes.data() + kHeaderSize;
  if (Fnv1a64(body, size) != checksum) return fail("checksum mismatch");

  Reader r(body, size);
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
  return d;
}

}  // namespace graspsim::sim
