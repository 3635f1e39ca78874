#pragma once
/// A strict reader of PCD headers, run before PCL sees a file: PCL 1.13's
/// PCDReader crashes on some malformed headers and trusts the declared sizes.
#include <string>
#include <vector>

namespace graspsim {

struct PcdHeader {
  std::vector<std::string> fields;
  std::vector<int> sizes;
  std::vector<char> types;
  std::vector<int> counts;
  long long width = 0, height = 0, points = 0;
  std::string data;  ///< ascii, binary or binary_compressed
  long long header_bytes = 0;
  long long file_bytes = 0;
  long long point_step() const;
};

/// Most points a PCD header may declare (WIDTH x HEIGHT): 2^32, the most PCL's uint32 width holds with height 1.
/// Beyond it the header is refused before any product of the counts is formed.
inline constexpr long long kMaxPcdPoints = 1ll << 32;

/// Throws InputError naming the file on a malformed or truncated header or
/// a body too small for the declared points.
PcdHeader ReadPcdHeader(const std::string& path);

}  // namespace graspsim
