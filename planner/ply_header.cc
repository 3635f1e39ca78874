#include "planner/ply_header.h"

#include <fstream>
#include <sstream>

#include "planner/error.h"

namespace graspsim {

const PlyElement* PlyHeader::find(const std::string& name) const {
  for (const auto& e : elements)
    if (e.name == name) return &e;
  return nullptr;
}

namespace {
int TypeBytes(const std::string& t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "float" || t == "int32" || t == "uint32" || t == "float32") return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}
}  // namespace

PlyHeader ReadPlyHeader(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot open for reading");
  PlyHeader h;
  in.seekg(0, std::ios::end);
  h.file_bytes = static_cast<long long>(in.tellg());
  in.seekg(0);
  std::string line;
  if (!std::getline(in, line) || line.rfind("ply", 0) != 0) throw InputError(path, "not a PLY file (no 'ply' magic)");
  bool ended = false;
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (in.tellg() > 65536) break;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    const std::string where = "PLY header line " + std::to_string(line_no);
    if (key.empty() || key == "comment" || key == "obj_info") continue;
    if (key == "end_header") {
      ended = true;
      break;
    }
    if (key == "format") {
      ls >> h.format;
      if (h.format != "ascii" && h.format != "binary_little_endian" && h.format != "binary_big_endian")
        throw InputError(path, where + ": unknown format '" + h.format + "'");
    } else if (key == "element") {
      PlyElement e;
      if (!(ls >> e.name >> e.count)) throw InputError(path, where + ": malformed element line");
      if (e.count < 0) throw InputError(path, where + ": negative element count");
      h.elements.push_back(e);
    } else if (key == "property") {
      if (h.elements.empty()) throw InputError(path, where + ": property before any element");
      std::string type;
      ls >> type;
      if (type == "list") {
        std::string count_type, item_type;
        ls >> count_type >> item_type;
        if (TypeBytes(count_type) == 0 || TypeBytes(item_type) == 0)
          throw InputError(path, where + ": list property of unknown type");
        h.elements.back().property_types.push_back("list");
      } else {
        if (TypeBytes(type) == 0) throw InputError(path, where + ": property of unknown type '" + type + "'");
        h.elements.back().property_types.push_back(type);
      }
    } else {
      throw InputError(path, where + ": unknown keyword '" + key + "'");
    }
  }
  if (!ended) throw InputError(path, "PLY header has no end_header (truncated or not a PLY file)");
  if (h.format.empty()) throw InputError(path, "PLY header has no format line");
  h.header_bytes = static_cast<long long>(in.tellg());
  // the smallest body the declared elements need
  long double need = 0;
  for (const auto& e : h.elements) {
    long double per = 0;
    for (const auto& t : e.property_types) {
      if (h.format == "ascii") per += 2;  // a digit and a separator
      else per += t == "list" ? 1 : TypeBytes(t);
    }
    need += per * static_cast<long double>(e.count);
  }
  if (need > static_cast<long double>(h.file_bytes - h.header_bytes))
    throw InputError(path, "PLY is truncated: its header declares more data than the file holds");
  return h;
}

}  // namespace graspsim
