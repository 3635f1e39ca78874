#pragma once
/// Content caches on disk: what both the convex-decomposition cache
/// (sim/decomposition_cache.h) and the model-feature cache
/// (planner/feature_cache.h) share. An entry is one file whose name carries a
/// 128-bit hash of everything its content depends on; its bytes are a header
/// (8-byte magic, format, byte-order mark, key, payload size, FNV-1a 64
/// checksum of the payload) and the payload. Entries are written atomically
/// (base/io.h), so concurrent writers leave one valid entry, and read back
/// only when every header field and the checksum agree.
#include <cstdint>
#include <cstring>
#include <optional>
#include <string>

#include "base/hash.h"

namespace graspsim::base {

/// A 128-bit content key.
struct ContentKey {
  uint64_t hi = 0, lo = 0;
  std::string Hex() const;  ///< 32 lower-case hex digits
  bool operator==(const ContentKey& o) const { return hi == o.hi && lo == o.lo; }
  bool operator!=(const ContentKey& o) const { return !(*this == o); }
};

/// Two independent 64-bit hashes over one byte stream (FNV-1a and a
/// word-wise multiply-rotate mix): the key of a cache entry.
class ContentHasher {
 public:
  void Add(const void* data, size_t n);
  template <typename T>
  void AddValue(const T& v) {
    Add(&v, sizeof(T));
  }
  void AddString(const std::string& s) {
    AddValue(static_cast<uint64_t>(s.size()));
    Add(s.data(), s.size());
  }
  ContentKey Finish();

 private:
  void Flush();
  uint64_t fnv_ = kFnv1a64Basis;
  uint64_t mix_ = 0x243f6a8885a308d3ull;
  uint64_t word_ = 0, words_ = 0, length_ = 0;
  int fill_ = 0;
};

/// Two independent 64-bit multiply-rotate lanes over the stream's 8-byte
/// words: a content key at a few cycles per word where ContentHasher's
/// FNV-1a takes a multiply per byte; for large inputs hashed often (the
/// model cloud behind every feature-cache look-up). Not interchangeable
/// with ContentHasher: the same bytes give another key.
class WordHasher {
 public:
  void Add(const void* data, size_t n);
  template <typename T>
  void AddValue(const T& v) {
    Add(&v, sizeof(T));
  }
  void AddString(const std::string& s) {
    AddValue(static_cast<uint64_t>(s.size()));
    Add(s.data(), s.size());
  }
  ContentKey Finish();

 private:
  void Word(uint64_t w);
  uint64_t a_ = 0x243f6a8885a308d3ull, b_ = 0x13198a2e03707344ull;
  uint64_t word_ = 0, length_ = 0;
  int fill_ = 0;
};

/// Little helpers to lay out a payload (host byte order; the header's mark
/// refuses entries of another byte order).
class ByteWriter {
 public:
  template <typename T>
  void Put(const T& v) {
    out_.append(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  void PutBytes(const void* p, size_t n) { out_.append(static_cast<const char*>(p), n); }
  void PutString(const std::string& s) {
    Put(static_cast<uint32_t>(s.size()));
    out_ += s;
  }
  std::string& str() { return out_; }

 private:
  std::string out_;
};

class ByteReader {
 public:
  ByteReader(const char* p, size_t n) : p_(p), n_(n) {}
  template <typename T>
  bool Get(T& v) {
    return GetBytes(&v, sizeof(T));
  }
  bool GetBytes(void* v, size_t n) {
    if (n_ - pos_ < n) return false;
    std::memcpy(v, p_ + pos_, n);
    pos_ += n;
    return true;
  }
  bool GetString(std::string& s, size_t max);
  size_t remaining() const { return n_ - pos_; }

 private:
  const char* p_;
  size_t n_;
  size_t pos_ = 0;
};

/// The folder of graspsim's caches: `$XDG_CACHE_HOME/graspsim` when
/// XDG_CACHE_HOME is set and not empty, else `$HOME/.cache/graspsim`, else ""
/// (no cache).
std::string DefaultCacheDir();

/// An entry's bytes: the header (magic: 8 characters) and the payload.
std::string EncodeCacheEntry(const char (&magic)[8], uint32_t format, const ContentKey& key,
                             const std::string& payload);

/// The payload of `bytes` when they are a valid entry of this magic, format
/// and key; otherwise nullopt and `why` says what is wrong ("truncated",
/// "bad magic", "format 0, expected 1", "key mismatch", "checksum
/// mismatch", ...).
std::optional<std::string> DecodeCacheEntry(const std::string& bytes, const char (&magic)[8], uint32_t format,
                                            const ContentKey& key, std::string* why);

}  // namespace graspsim::base
