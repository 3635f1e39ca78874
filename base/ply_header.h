#pragma once
/// A strict reader of PLY headers, run before PCL or assimp see a file: both
/// trust the header (assimp 5.2 loops forever on a header without
/// end_header; a huge element count makes either reserve gigabytes).
#include <string>
#include <vector>

namespace graspsim::base {

struct PlyElement {
  std::string name;
  long long count = 0;
  std::vector<std::string> property_types;  ///< "float", "uchar", or "list" for list properties
  std::vector<std::string> property_names;
  std::vector<std::string> list_count_types;  ///< per property: the list's count type ("" if not a list)
  std::vector<std::string> list_item_types;   ///< per property: the list's item type ("" if not a list)
};

struct PlyHeader {
  std::string format;  ///< ascii, binary_little_endian or binary_big_endian
  std::vector<PlyElement> elements;
  long long header_bytes = 0;  ///< offset of the body
  long long file_bytes = 0;
  int free_text_lines = 0;  ///< header lines with no keyword, read as comments ("Created by ..." of old Blender)
  const PlyElement* find(const std::string& name) const;
};

/// Parses and checks the header: 'ply' magic, a known format, well-formed
/// element and property lines (a line with no keyword is free text, like a comment), end_header within the first 64
/// KiB, non-negative counts, and a body large enough for the declared elements. Throws InputError naming the file.
PlyHeader ReadPlyHeader(const std::string& path);

/// Reads the whole body against the header: every row has its values
/// (ASCII: well-formed numbers; binary: enough bytes, sane list lengths),
/// and face indices refer to existing vertices. Throws InputError naming the
/// file and the element row that is wrong.
void CheckPlyBody(const std::string& path, const PlyHeader& header);

}  // namespace graspsim::base
