#pragma once
// A seeded, deterministic mutator of small input files for the fuzz corpus (tests/apps/fuzz_test.cc).
// The same seed and input give the same bytes on every machine: only std::mt19937_64 (its output sequence is
// fixed by the standard) and integer arithmetic on it are used, never std::*_distribution (whose algorithms
// differ between standard libraries).
#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstring>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "base/hash.h"

namespace graspsim::testing {

/// FNV-1a of a text: a portable seed from a case's name. The start value is FNV's offset basis with
/// its last digit lost (1469598103934665603), kept so that every case keeps its mutations.
inline uint64_t Fnv1a(const std::string& s) { return base::Fnv1a64(s.data(), s.size(), 1469598103934665603ull); }

struct Mutation {
  std::string data;         ///< the mutated bytes
  std::string description;  ///< what was done, in order ("flip 3 bytes at 12,40,77; truncate to 300 bytes")
};

class Mutator {
 public:
  explicit Mutator(uint64_t seed) : rng_(seed) {}

  /// One to three mutations of `in`. `binary`: the file holds raw binary values after a text header (binary STL,
  /// PLY, PCD), so number mutations also overwrite raw floats and integers.
  Mutation Mutate(const std::string& in, bool binary) {
    Mutation m{in, ""};
    const uint64_t r = Below(10);
    const int n = r < 6 ? 1 : r < 9 ? 2 : 3;
    for (int k = 0; k < n; ++k) {
      if (!m.description.empty()) m.description += "; ";
      m.description += Once(m.data, binary);
    }
    return m;
  }

  uint64_t Below(uint64_t n) { return n == 0 ? 0 : rng_() % n; }

 private:
  static constexpr size_t kMaxBytes = 1 << 20;

  std::string Once(std::string& d, bool binary) {
    switch (Below(11)) {
      case 0:
        return FlipBytes(d);
      case 1:
        return Truncate(d);
      case 2:
      case 3:
        return HostileNumber(d, binary);
      case 4:
        return DuplicateLine(d);
      case 5:
        return RandomToken(d);
      case 6:
        return CountLie(d, binary);
      case 7:
        return ZeroBytes(d);
      case 8:
        return SwapFields(d);
      case 9:
        return DeleteLine(d);
      default:
        return RepeatChunk(d);
    }
  }

  std::string FlipBytes(std::string& d) {
    if (d.empty()) return "flip nothing (empty)";
    const int n = 1 + static_cast<int>(Below(8));
    std::string at;
    for (int i = 0; i < n; ++i) {
      const size_t pos = Below(d.size());
      d[pos] = static_cast<char>(static_cast<unsigned char>(d[pos]) ^ (1 + Below(255)));
      at += (i ? "," : "") + std::to_string(pos);
    }
    return "flip " + std::to_string(n) + " bytes at " + at;
  }

  std::string Truncate(std::string& d) {
    const size_t to = Below(d.size());
    d.resize(to);
    return "truncate to " + std::to_string(to) + " bytes";
  }

  // spans [begin, end) of number tokens: an optional sign, digits, '.', exponent
  static std::vector<std::pair<size_t, size_t>> Numbers(const std::string& d, size_t limit) {
    std::vector<std::pair<size_t, size_t>> out;
    auto digit = [](char c) { return c >= '0' && c <= '9'; };
    size_t i = 0;
    const size_t n = std::min(d.size(), limit);
    while (i < n) {
      const bool start = digit(d[i]) || ((d[i] == '-' || d[i] == '.') && i + 1 < n && digit(d[i + 1]));
      const bool boundary =
          i == 0 || !(digit(d[i - 1]) || d[i - 1] == '.' || std::isalpha(static_cast<unsigned char>(d[i - 1])));
      if (start && boundary) {
        size_t j = i + 1;
        while (j < n && (digit(d[j]) || d[j] == '.' || d[j] == 'e' || d[j] == 'E' ||
                         ((d[j] == '-' || d[j] == '+') && (d[j - 1] == 'e' || d[j - 1] == 'E'))))
          ++j;
        out.emplace_back(i, j);
        i = j;
      } else {
        ++i;
      }
    }
    return out;
  }

  std::string HostileNumber(std::string& d, bool binary) {
    static const char* const kText[] = {"1e999",
                                        "-1e999",
                                        "nan",
                                        "NaN",
                                        "-nan",
                                        "inf",
                                        "-inf",
                                        "Infinity",
                                        "1e20",
                                        "-1e20",
                                        "1e37",
                                        "1e308",
                                        "4.9e-324",
                                        "-0",
                                        "0",
                                        "-1",
                                        "2147483647",
                                        "2147483648",
                                        "4294967296",
                                        "-9223372036854775809",
                                        "18446744073709551616",
                                        "99999999999999999999999",
                                        "0x10",
                                        "1e",
                                        "1.2.3",
                                        ""};
    const size_t kinds = sizeof(kText) / sizeof(kText[0]);
    // binary bodies: overwrite a raw value half of the time
    if (binary && d.size() >= 8 && Below(2) == 0) {
      const size_t pos = Below(d.size() - 7);
      std::string what;
      switch (Below(9)) {
        case 0: {
          const uint32_t nan = 0x7fc00000u;
          std::memcpy(&d[pos], &nan, 4);
          what = "float NaN";
          break;
        }
        case 1: {
          const uint32_t inf = 0x7f800000u;
          std::memcpy(&d[pos], &inf, 4);
          what = "float inf";
          break;
        }
        case 2: {
          const float f = 1e20f;
          std::memcpy(&d[pos], &f, 4);
          what = "float 1e20";
          break;
        }
        case 3: {
          const float f = -3.4e38f;
          std::memcpy(&d[pos], &f, 4);
          what = "float -3.4e38";
          break;
        }
        case 4: {
          const float f = 1e37f;
          std::memcpy(&d[pos], &f, 4);
          what = "float 1e37";
          break;
        }
        case 5: {
          const uint32_t v = 0x7fffffffu;
          std::memcpy(&d[pos], &v, 4);
          what = "int32 2147483647";
          break;
        }
        case 6: {
          const uint32_t v = 0xffffffffu;
          std::memcpy(&d[pos], &v, 4);
          what = "uint32 4294967295";
          break;
        }
        case 7: {
          const uint32_t v = 0x80000000u;
          std::memcpy(&d[pos], &v, 4);
          what = "int32 -2147483648";
          break;
        }
        default: {
          const double v = 1e300;
          std::memcpy(&d[pos], &v, 8);
          what = "double 1e300";
          break;
        }
      }
      return "raw " + what + " at byte " + std::to_string(pos);
    }
    const auto nums = Numbers(d, binary ? HeaderEnd(d) : d.size());
    const std::string repl = kText[Below(kinds)];
    if (nums.empty()) {
      const size_t pos = Below(d.size() + 1);
      d.insert(pos, " " + repl + " ");
      return "insert number '" + repl + "' at byte " + std::to_string(pos);
    }
    const auto [b, e] = nums[Below(nums.size())];
    const std::string old = d.substr(b, e - b);
    d.replace(b, e - b, repl);
    return "number '" + old + "' at byte " + std::to_string(b) + " -> '" + repl + "'";
  }

  // end of a text header in a binary file: after end_header / DATA line; the whole text otherwise
  static size_t HeaderEnd(const std::string& d) {
    for (const char* key : {"end_header", "DATA "}) {
      const size_t at = d.find(key);
      if (at != std::string::npos) {
        const size_t nl = d.find('\n', at);
        return nl == std::string::npos ? d.size() : nl + 1;
      }
    }
    if (d.rfind("solid", 0) != 0 && d.size() >= 84) return 0;  // binary STL: no text at all
    return d.size();
  }

  // [begin, end) of every line
  static std::vector<std::pair<size_t, size_t>> Lines(const std::string& d, size_t limit) {
    std::vector<std::pair<size_t, size_t>> out;
    size_t pos = 0;
    const size_t n = std::min(limit, d.size());
    while (pos < n) {
      size_t nl = d.find('\n', pos);
      const size_t end = nl == std::string::npos ? d.size() : nl + 1;
      out.emplace_back(pos, end);
      pos = end;
    }
    return out;
  }

  std::string DuplicateLine(std::string& d) {
    const auto lines = Lines(d, HeaderEndOrAll(d));
    if (lines.empty()) return "duplicate nothing (empty)";
    const size_t k = Below(lines.size());
    const std::string line = d.substr(lines[k].first, lines[k].second - lines[k].first);
    const size_t times = Below(4) == 0 ? 1 + Below(200) : 1;
    std::string copies;
    for (size_t i = 0; i < times && copies.size() < kMaxBytes; ++i) copies += line;
    d.insert(lines[k].second, copies);
    return "duplicate line " + std::to_string(k + 1) + " x" + std::to_string(times);
  }

  // the text part of the file: a binary file's header, a text file whole
  static size_t HeaderEndOrAll(const std::string& d) {
    const size_t h = HeaderEnd(d);
    return h == 0 ? d.size() : h;
  }

  std::string RandomToken(std::string& d) {
    static const char* const kTokens[] = {"vertex",
                                          "facet normal",
                                          "endloop",
                                          "element vertex 3",
                                          "property float x",
                                          "property list uchar int v",
                                          "end_header",
                                          "comment",
                                          "DATA ascii",
                                          "FIELDS x",
                                          "POINTS 5",
                                          "f 1 2",
                                          "v",
                                          "vn",
                                          "mtllib x.mtl",
                                          "{",
                                          "}",
                                          "[",
                                          "]",
                                          ":",
                                          ",",
                                          "- ",
                                          "---",
                                          "...",
                                          "&a",
                                          "*a",
                                          "<<: *a",
                                          "!!binary",
                                          "? ",
                                          "%YAML 1.2",
                                          "\"",
                                          "'",
                                          "\\",
                                          "null",
                                          "true",
                                          "~",
                                          "<",
                                          "/>",
                                          "<!--",
                                          "]]>",
                                          "&amp;",
                                          "\t",
                                          "\r",
                                          "\xff\xfe",
                                          "\xc3\x28"};
    const size_t kinds = sizeof(kTokens) / sizeof(kTokens[0]);
    const std::string tok = kTokens[Below(kinds)];
    const size_t pos = Below(HeaderEndOrAll(d) + 1);
    d.insert(pos, tok);
    return "insert token '" + Printable(tok) + "' at byte " + std::to_string(pos);
  }

  std::string CountLie(std::string& d, bool binary) {
    static const char* const kLies[] = {
        "0", "1", "2", "7", "1000000", "2147483647", "2147483648", "4294967297", "-1", "1000000000000", "3.5"};
    const size_t lies = sizeof(kLies) / sizeof(kLies[0]);
    // binary STL: the triangle count at bytes 80..83
    if (binary && d.size() >= 84 && d.rfind("solid", 0) != 0 && HeaderEnd(d) == 0) {
      static const uint32_t kCounts[] = {0, 1, 11, 13, 1000000, 0x7fffffffu, 0xffffffffu};
      const uint32_t v = kCounts[Below(7)];
      std::memcpy(&d[80], &v, 4);
      return "STL triangle count -> " + std::to_string(v);
    }
    for (const char* key : {"element vertex ", "element face ", "POINTS ", "WIDTH ", "HEIGHT ", "\"top\": "}) {
      // each key that is present gets its turn with probability 1/2, so different keys are lied about
      const size_t at = d.find(key);
      if (at == std::string::npos || Below(2) == 0) continue;
      const size_t b = at + std::strlen(key);
      size_t e = b;
      while (e < d.size() && d[e] != '\n' && d[e] != '\r' && d[e] != ',' && d[e] != ' ') ++e;
      const std::string lie = kLies[Below(lies)];
      d.replace(b, e - b, lie);
      return "count '" + std::string(key) + "' -> " + lie;
    }
    return HostileNumber(d, false);
  }

  std::string ZeroBytes(std::string& d) {
    const size_t n = 1 + Below(16);
    const size_t pos = Below(d.size() + 1);
    if (Below(2) == 0 || pos + n > d.size()) {
      d.insert(pos, std::string(n, '\0'));
      return "insert " + std::to_string(n) + " zero bytes at " + std::to_string(pos);
    }
    std::memset(&d[pos], 0, n);
    return "overwrite " + std::to_string(n) + " bytes with zeros at " + std::to_string(pos);
  }

  std::string SwapFields(std::string& d) {
    const auto lines = Lines(d, HeaderEndOrAll(d));
    if (lines.size() < 2) return Truncate(d);
    if (Below(2) == 0) {
      // two lines
      const size_t a = Below(lines.size()), b = Below(lines.size());
      if (a == b) return "swap line " + std::to_string(a + 1) + " with itself";
      const size_t lo = std::min(a, b), hi = std::max(a, b);
      const std::string la = d.substr(lines[lo].first, lines[lo].second - lines[lo].first);
      const std::string lb = d.substr(lines[hi].first, lines[hi].second - lines[hi].first);
      d.replace(lines[hi].first, lb.size(), la);
      d.replace(lines[lo].first, la.size(), lb);
      return "swap lines " + std::to_string(lo + 1) + " and " + std::to_string(hi + 1);
    }
    // two whitespace-separated fields of one line
    const size_t k = Below(lines.size());
    const std::string line = d.substr(lines[k].first, lines[k].second - lines[k].first);
    std::vector<std::pair<size_t, size_t>> words;
    for (size_t i = 0; i < line.size();) {
      while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\n' || line[i] == '\r')) ++i;
      const size_t b = i;
      while (i < line.size() && !(line[i] == ' ' || line[i] == '\t' || line[i] == '\n' || line[i] == '\r')) ++i;
      if (i > b) words.emplace_back(b, i);
    }
    if (words.size() < 2) return "swap fields of line " + std::to_string(k + 1) + " (fewer than two)";
    const size_t a = Below(words.size() - 1);
    const size_t b = a + 1 + Below(words.size() - a - 1);
    std::string out = line.substr(0, words[a].first) + line.substr(words[b].first, words[b].second - words[b].first) +
                      line.substr(words[a].second, words[b].first - words[a].second) +
                      line.substr(words[a].first, words[a].second - words[a].first) + line.substr(words[b].second);
    d.replace(lines[k].first, line.size(), out);
    return "swap fields " + std::to_string(a + 1) + " and " + std::to_string(b + 1) + " of line " +
           std::to_string(k + 1);
  }

  std::string DeleteLine(std::string& d) {
    const auto lines = Lines(d, HeaderEndOrAll(d));
    if (lines.empty()) return "delete nothing (empty)";
    const size_t k = Below(lines.size());
    d.erase(lines[k].first, lines[k].second - lines[k].first);
    return "delete line " + std::to_string(k + 1);
  }

  std::string RepeatChunk(std::string& d) {
    if (d.empty()) return "repeat nothing (empty)";
    const size_t b = Below(d.size());
    const size_t len = 1 + Below(std::min<size_t>(64, d.size() - b));
    const size_t times = 2 + Below(2000);
    std::string chunk = d.substr(b, len), rep;
    for (size_t i = 0; i < times && rep.size() < kMaxBytes; ++i) rep += chunk;
    d.insert(b, rep);
    return "repeat " + std::to_string(len) + " bytes at " + std::to_string(b) + " x" + std::to_string(times);
  }

  static std::string Printable(const std::string& s) {
    std::string out;
    for (unsigned char c : s) {
      if (c >= 32 && c < 127) {
        out += static_cast<char>(c);
      } else {
        static const char* const kHex = "0123456789abcdef";
        out += "\\x";
        out += kHex[c >> 4];
        out += kHex[c & 15];
      }
    }
    return out;
  }

  std::mt19937_64 rng_;
};

}  // namespace graspsim::testing
