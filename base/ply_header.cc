#include "base/ply_header.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>

#include "base/error.h"

namespace graspsim::base {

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
        std::string count_type, item_type, list_name;
        ls >> count_type >> item_type >> list_name;
        if (TypeBytes(count_type) == 0 || TypeBytes(item_type) == 0)
          throw InputError(path, where + ": list property '" + list_name + "' of element '" + h.elements.back().name +
                                     "' has an unknown type ('" + count_type + "', '" + item_type + "')");
        h.elements.back().property_types.push_back("list");
        h.elements.back().list_count_types.push_back(count_type);
        h.elements.back().list_item_types.push_back(item_type);
        h.elements.back().property_names.push_back(list_name);
      } else {
        if (TypeBytes(type) == 0) {
          std::string name;
          ls >> name;
          throw InputError(path, where + ": property '" + name + "' of element '" + h.elements.back().name +
                                     "' has the unknown type '" + type + "'");
        }
        h.elements.back().property_types.push_back(type);
        h.elements.back().list_count_types.push_back("");
        h.elements.back().list_item_types.push_back("");
        std::string name;
        ls >> name;
        h.elements.back().property_names.push_back(name);
      }
    } else {
      // free text: some exporters (Blender 2.4x) write "Created by ..." without the comment keyword
      ++h.free_text_lines;
    }
  }
  if (!ended) throw InputError(path, "PLY header has no end_header (truncated or not a PLY file)");
  if (h.format.empty()) throw InputError(path, "PLY header has no format line");
  h.header_bytes = static_cast<long long>(in.tellg());
  for (const auto& e : h.elements)
    if (e.count > 0 && e.property_types.empty())
      // rows of nothing: a reader would loop over a count as large as 2^63 without reading a byte
      throw InputError(path, "PLY element '" + e.name + "' has " + std::to_string(e.count) + " rows but no properties");
  // the smallest body the declared elements need
  long double need = 0;
  for (const auto& e : h.elements) {
    long double per = 0;
    for (const auto& t : e.property_types) {
      if (h.format == "ascii")
        per += 2;  // a digit and a separator
      else
        per += t == "list" ? 1 : TypeBytes(t);
    }
    need += per * static_cast<long double>(e.count);
  }
  if (need > static_cast<long double>(h.file_bytes - h.header_bytes))
    throw InputError(path, "PLY is truncated: its header declares more data than the file holds");
  return h;
}

namespace {

// one binary value of a PLY type as a double
bool ReadBinary(std::istream& in, const std::string& type, bool big_endian, double& out) {
  const int n = TypeBytes(type);
  unsigned char b[8];
  if (!in.read(reinterpret_cast<char*>(b), n)) return false;
  if (big_endian) std::reverse(b, b + n);
  if (type == "float" || type == "float32") {
    float f;
    std::memcpy(&f, b, 4);
    out = f;
  } else if (type == "double" || type == "float64") {
    std::memcpy(&out, b, 8);
  } else {
    const bool is_signed =
        type == "char" || type == "int8" || type == "short" || type == "int16" || type == "int" || type == "int32";
    uint64_t u = 0;
    for (int i = n - 1; i >= 0; --i) u = (u << 8) | b[i];
    if (is_signed && (b[n - 1] & 0x80)) {
      const int64_t s = static_cast<int64_t>(u | (~uint64_t{0} << (8 * n)));
      out = static_cast<double>(s);
    } else {
      out = static_cast<double>(u);
    }
  }
  return true;
}

}  // namespace

void CheckPlyBody(const std::string& path, const PlyHeader& h) {
  std::ifstream in(path, std::ios::binary);
  in.seekg(h.header_bytes);
  const bool ascii = h.format == "ascii";
  const bool big = h.format == "binary_big_endian";
  const PlyElement* vertex = h.find("vertex");
  const double vertex_count = vertex ? static_cast<double>(vertex->count) : 0.0;
  std::string line;
  for (const auto& e : h.elements) {
    const bool is_face = e.name == "face";
    for (long long row = 0; row < e.count; ++row) {
      const std::string where = "PLY " + e.name + " " + std::to_string(row);
      std::vector<double> values;
      if (ascii) {
        do {
          if (!std::getline(in, line)) throw InputError(path, "PLY is truncated: " + where + " is missing");
        } while (line.find_first_not_of(" \t\r") == std::string::npos);
        std::istringstream ls(line);
        std::string tok;
        while (ls >> tok) {
          char* end = nullptr;
          const double d = std::strtod(tok.c_str(), &end);
          if (end == tok.c_str() || *end != '\0')
            throw InputError(path, where + " has a malformed number '" + tok.substr(0, 20) + "'");
          values.push_back(d);
        }
      }
      size_t at = 0;  // position in `values` (ASCII)
      for (size_t k = 0; k < e.property_types.size(); ++k) {
        const bool list = e.property_types[k] == "list";
        double count = 1;
        if (list) {
          if (ascii) {
            if (at >= values.size()) throw InputError(path, where + " has too few values");
            count = values[at++];
          } else if (!ReadBinary(in, e.list_count_types[k], big, count)) {
            throw InputError(path, "PLY is truncated in " + where);
          }
          if (!(count >= 0) || count > 1e6 || count != std::floor(count))
            throw InputError(path, where + " has an invalid list length");
          if (is_face && count < 3) throw InputError(path, where + " has fewer than 3 vertices");
        }
        const std::string& item = list ? e.list_item_types[k] : e.property_types[k];
        const bool indices = is_face && list;
        for (long long i = 0; i < static_cast<long long>(count); ++i) {
          double v = 0;
          if (ascii) {
            if (at >= values.size()) throw InputError(path, where + " has too few values");
            v = values[at++];
          } else if (!ReadBinary(in, item, big, v)) {
            throw InputError(path, "PLY is truncated in " + where);
          }
          if (indices && !(v >= 0 && v < vertex_count))
            throw InputError(path, where + " refers to vertex " + std::to_string(static_cast<long long>(v)) + " of " +
                                       std::to_string(static_cast<long long>(vertex_count)));
        }
      }
      if (ascii && at != values.size() && e.name == "vertex")
        throw InputError(path,
                         where + " has " + std::to_string(values.size()) + " values, expected " + std::to_string(at));
    }
  }
}

}  // namespace graspsim::base
