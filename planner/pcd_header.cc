#include "planner/pcd_header.h"

#include <cstring>
#include <fstream>
#include <sstream>

#include "base/error.h"

namespace graspsim {

long long PcdHeader::point_step() const {
  long long step = 0;
  for (size_t i = 0; i < sizes.size(); ++i) step += static_cast<long long>(sizes[i]) * counts[i];
  return step;
}

PcdHeader ReadPcdHeader(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw base::InputError(path, "cannot open for reading");
  PcdHeader h;
  in.seekg(0, std::ios::end);
  h.file_bytes = static_cast<long long>(in.tellg());
  in.seekg(0);
  std::string line;
  int line_no = 0;
  bool have_width = false, have_height = false, have_points = false;
  while (std::getline(in, line)) {
    ++line_no;
    if (in.tellg() > 65536 || line_no > 1000) break;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    const std::string where = "PCD header line " + std::to_string(line_no);
    auto read_ll = [&](long long& v) {
      if (!(ls >> v) || v < 0) throw base::InputError(path, where + ": malformed " + key);
    };
    if (key == "VERSION" || key == "VIEWPOINT") {
      continue;
    } else if (key == "FIELDS" || key == "COLUMNS") {
      std::string f;
      while (ls >> f) h.fields.push_back(f);
    } else if (key == "SIZE") {
      int s;
      while (ls >> s) {
        if (s != 1 && s != 2 && s != 4 && s != 8) throw base::InputError(path, where + ": invalid field size");
        h.sizes.push_back(s);
      }
    } else if (key == "TYPE") {
      std::string t;
      while (ls >> t) {
        if (t != "F" && t != "I" && t != "U") throw base::InputError(path, where + ": invalid field type '" + t + "'");
        h.types.push_back(t[0]);
      }
    } else if (key == "COUNT") {
      int c;
      while (ls >> c) {
        if (c < 1) throw base::InputError(path, where + ": invalid field count");
        h.counts.push_back(c);
      }
    } else if (key == "WIDTH") {
      read_ll(h.width);
      have_width = true;
    } else if (key == "HEIGHT") {
      read_ll(h.height);
      have_height = true;
    } else if (key == "POINTS") {
      read_ll(h.points);
      have_points = true;
    } else if (key == "DATA") {
      ls >> h.data;
      if (h.data != "ascii" && h.data != "binary" && h.data != "binary_compressed")
        throw base::InputError(path, where + ": unknown DATA '" + h.data + "'");
      h.header_bytes = static_cast<long long>(in.tellg());
      break;
    } else {
      throw base::InputError(path, where + ": not a PCD header (unknown keyword '" + key.substr(0, 20) + "')");
    }
  }
  if (h.data.empty()) throw base::InputError(path, "PCD header has no DATA line (truncated or not a PCD file)");
  if (h.fields.empty()) throw base::InputError(path, "PCD header has no FIELDS");
  if (h.counts.empty()) h.counts.assign(h.fields.size(), 1);
  if (h.sizes.size() != h.fields.size() || h.types.size() != h.fields.size() || h.counts.size() != h.fields.size())
    throw base::InputError(path, "PCD header: FIELDS, SIZE, TYPE and COUNT differ in length");
  if (!have_width || !have_height) throw base::InputError(path, "PCD header has no WIDTH or HEIGHT");
  // products in long double: WIDTH 2^62 x HEIGHT 4 must not wrap around (signed overflow is undefined)
  const long double wh = static_cast<long double>(h.width) * static_cast<long double>(h.height);
  if (wh > static_cast<long double>(kMaxPcdPoints))
    throw base::InputError(path, "PCD header declares " + std::to_string(h.width) + " x " + std::to_string(h.height) +
                                     " points, more than the " + std::to_string(kMaxPcdPoints) + " a cloud may have");
  if (!have_points) h.points = h.width * h.height;
  if (h.points != h.width * h.height)
    throw base::InputError(path, "PCD header: WIDTH " + std::to_string(h.width) + " x HEIGHT " +
                                     std::to_string(h.height) + " = " + std::to_string(h.width * h.height) +
                                     " but POINTS " + std::to_string(h.points));
  const long long body = h.file_bytes - h.header_bytes;
  if (static_cast<long double>(h.points) * static_cast<long double>(h.point_step()) > static_cast<long double>(body) &&
      h.data != "ascii" && h.data != "binary_compressed")
    throw base::InputError(path, "PCD is truncated: " + std::to_string(h.points) + " points of " +
                                     std::to_string(h.point_step()) + " bytes do not fit in the " +
                                     std::to_string(body) + " bytes after the header");
  if (h.data == "binary" && body < h.points * h.point_step())
    throw base::InputError(path, "PCD is truncated: " + std::to_string(h.points) + " points need " +
                                     std::to_string(h.points * h.point_step()) + " bytes, file has " +
                                     std::to_string(body));
  if (h.data == "binary_compressed") {
    unsigned sizes[2] = {0, 0};
    if (body < 8) throw base::InputError(path, "PCD is truncated: no compressed data");
    in.read(reinterpret_cast<char*>(sizes), 8);
    if (static_cast<long long>(sizes[0]) > body - 8)
      throw base::InputError(path, "PCD is truncated: compressed data cut short");
    if (static_cast<long double>(sizes[1]) !=
        static_cast<long double>(h.points) * static_cast<long double>(h.point_step()))
      throw base::InputError(path, "PCD compressed data size does not match the header");
  }
  if (h.data == "ascii") {
    long long rows = 0;
    const size_t values = [&] {
      size_t v = 0;
      for (int c : h.counts) v += static_cast<size_t>(c);
      return v;
    }();
    while (rows < h.points && std::getline(in, line)) {
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      std::istringstream ls(line);
      size_t count = 0;
      std::string tok;
      while (ls >> tok) ++count;
      if (count != values)
        throw base::InputError(path, "PCD point " + std::to_string(rows) + " has " + std::to_string(count) +
                                         " values, expected " + std::to_string(values));
      ++rows;
    }
    if (rows < h.points)
      throw base::InputError(path, "PCD is truncated: header promises " + std::to_string(h.points) + " points, found " +
                                       std::to_string(rows));
  }
  return h;
}

}  // namespace graspsim
