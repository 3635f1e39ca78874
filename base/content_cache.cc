#include "base/content_cache.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace graspsim::base {

namespace {

constexpr size_t kHeaderSize = 8 + 4 + 4 + 8 + 8 + 8 + 8;  // magic, format, endian mark, key, size, checksum
constexpr uint32_t kEndianMark = 0x01020304u;

uint64_t Mix64(uint64_t z) {  // splitmix64 finaliser
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

}  // namespace

std::string ContentKey::Hex() const {
  char buf[40];
  std::snprintf(buf, sizeof(buf), "%016llx%016llx", static_cast<unsigned long long>(hi),
                static_cast<unsigned long long>(lo));
  return buf;
}

void ContentHasher::Add(const void* data, size_t n) {
  const char* p = static_cast<const char*>(data);
  fnv_ = Fnv1a64(p, n, fnv_);
  for (size_t i = 0; i < n; ++i) {
    word_ |= static_cast<uint64_t>(static_cast<unsigned char>(p[i])) << (8 * fill_);
    if (++fill_ == 8) Flush();
  }
  length_ += n;
}

ContentKey ContentHasher::Finish() {
  if (fill_) Flush();
  ContentKey k;
  k.hi = fnv_;
  k.lo = Mix64(mix_ ^ Mix64(length_));
  return k;
}

void ContentHasher::Flush() {
  mix_ = (mix_ ^ Mix64(word_ + 0x9e3779b97f4a7c15ull * ++words_));
  mix_ = ((mix_ << 27) | (mix_ >> 37)) * 0x9e3779b97f4a7c15ull;
  word_ = 0;
  fill_ = 0;
}

void WordHasher::Word(uint64_t w) {
  const auto rotl = [](uint64_t x, int r) { return (x << r) | (x >> (64 - r)); };
  a_ = rotl(a_ ^ w, 29) * 0x9e3779b97f4a7c15ull;
  b_ = rotl(b_ + w * 0xc2b2ae3d27d4eb4full, 31) * 0x165667b19e3779f9ull;
}

void WordHasher::Add(const void* data, size_t n) {
  const unsigned char* p = static_cast<const unsigned char*>(data);
  length_ += n;
  // complete a word begun by an earlier call, then whole words, then the rest
  for (; n > 0 && fill_ > 0; ++p, --n) {
    word_ |= static_cast<uint64_t>(*p) << (8 * fill_);
    if (++fill_ == 8) {
      Word(word_);
      word_ = 0;
      fill_ = 0;
    }
  }
  for (; n >= 8; p += 8, n -= 8) {
    uint64_t w;
    std::memcpy(&w, p, 8);
    Word(w);
  }
  for (; n > 0; ++p, --n) word_ |= static_cast<uint64_t>(*p) << (8 * fill_++);
}

ContentKey WordHasher::Finish() {
  if (fill_) Word(word_ ^ (static_cast<uint64_t>(fill_) << 59));
  ContentKey k;
  k.hi = Mix64(a_ ^ Mix64(length_));
  k.lo = Mix64(b_ + 0x9e3779b97f4a7c15ull * length_);
  return k;
}

bool ByteReader::GetString(std::string& s, size_t max) {
  uint32_t n;
  if (!Get(n) || n > max || n_ - pos_ < n) return false;
  s.assign(p_ + pos_, n);
  pos_ += n;
  return true;
}

std::string DefaultCacheDir() {
  const char* xdg = std::getenv("XDG_CACHE_HOME");
  if (xdg && *xdg) return std::string(xdg) + "/graspsim";
  const char* home = std::getenv("HOME");
  if (home && *home) return std::string(home) + "/.cache/graspsim";
  return "";
}

std::string EncodeCacheEntry(const char (&magic)[8], uint32_t format, const ContentKey& key,
                             const std::string& payload) {
  ByteWriter out;
  out.PutBytes(magic, sizeof(magic));
  out.Put(format);
  out.Put(kEndianMark);
  out.Put(key.hi);
  out.Put(key.lo);
  out.Put(static_cast<uint64_t>(payload.size()));
  out.Put(Fnv1a64(payload.data(), payload.size()));
  out.str() += payload;
  return std::move(out.str());
}

std::optional<std::string> DecodeCacheEntry(const std::string& bytes, const char (&magic)[8], uint32_t format,
                                            const ContentKey& key, std::string* why) {
  auto fail = [&](const std::string& reason) -> std::optional<std::string> {
    if (why) *why = reason;
    return std::nullopt;
  };
  if (bytes.size() < kHeaderSize) return fail("truncated (" + std::to_string(bytes.size()) + " bytes)");
  if (std::memcmp(bytes.data(), magic, sizeof(magic)) != 0) return fail("bad magic");
  ByteReader head(bytes.data() + sizeof(magic), kHeaderSize - sizeof(magic));
  uint32_t got_format = 0, endian = 0;
  uint64_t hi = 0, lo = 0, size = 0, checksum = 0;
  head.Get(got_format);
  head.Get(endian);
  head.Get(hi);
  head.Get(lo);
  head.Get(size);
  head.Get(checksum);
  if (endian != kEndianMark) return fail("written on a machine of another byte order");
  if (got_format != format)
    return fail("format " + std::to_string(got_format) + ", expected " + std::to_string(format));
  if (hi != key.hi || lo != key.lo) return fail("key mismatch");
  if (size != bytes.size() - kHeaderSize)
    return fail("truncated or padded (payload " + std::to_string(bytes.size() - kHeaderSize) + " bytes, header says " +
                std::to_string(size) + ")");
  const char* body = bytes.data() + kHeaderSize;
  if (Fnv1a64(body, size) != checksum) return fail("checksum mismatch");
  return std::string(body, size);
}

}  // namespace graspsim::base
