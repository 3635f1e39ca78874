#pragma once
/// The one byte hash of the project: FNV-1a, 64 bits (Fowler, Noll, Vo). Run ids, batch item and
/// manifest hashes and the content keys of the caches (base/content_cache.h) are built on it;
/// seeds come from base/seed.h's SplitMix64, never from here.
#include <cstddef>
#include <cstdint>

namespace graspsim::base {

/// FNV-1a's 64-bit offset basis: the start value of a new hash.
inline constexpr uint64_t kFnv1a64Basis = 14695981039346656037ull;

/// FNV-1a over `n` bytes at `data`, continuing the hash `h` (kFnv1a64Basis: a new hash).
constexpr uint64_t Fnv1a64(const char* data, size_t n, uint64_t h = kFnv1a64Basis) {
  for (size_t i = 0; i < n; ++i) {
    h ^= static_cast<unsigned char>(data[i]);
    h *= 1099511628211ull;
  }
  return h;
}

}  // namespace graspsim::base
