#include "sim/mesh.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <tuple>
#include <unordered_map>

#include "base/diagnostics.h"
#include "base/error.h"
#include "base/io.h"
#include "base/ply_header.h"
#include "sim/mesh_import.h"

namespace graspsim::sim {

namespace {

// Some assimp 5.2 loaders trust the file: a huge count in a header makes
// them reserve gigabytes (assimp-testmodels' OutOfMemory.off), a truncated
// binary PLY or OFF crashes them. Check the structure of those formats
// before assimp sees the file.
void CheckOff(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  const long double size = static_cast<long double>(in.tellg());
  in.seekg(0);
  std::string head;
  in >> head;  // OFF, COFF, NOFF, 4OFF, ...
  if (head.find("OFF") == std::string::npos) return;
  if (head != "OFF") return;  // other variants: leave them to assimp
  auto next = [&](const char* what) {
    std::string token;
    while (in >> token) {
      if (token[0] != '#') break;
      std::string rest;
      std::getline(in, rest);
      token.clear();
    }
    if (token.empty()) throw base::InputError(path, std::string("OFF is truncated: ") + what + " is missing");
    char* end = nullptr;
    const double d = std::strtod(token.c_str(), &end);
    if (end == token.c_str() || *end != '\0')
      throw base::InputError(path, std::string("OFF has a malformed number '") + token.substr(0, 20) + "' in " + what);
    return d;
  };
  const double nv = next("the vertex count"), nf = next("the face count");
  next("the edge count");
  if (nv < 0 || nf < 0 || nv != std::floor(nv) || nf != std::floor(nf))
    throw base::InputError(path, "OFF header has invalid counts");
  // an ASCII vertex needs at least "0 0 0\n", a face "3 0 1 2\n"
  if (nv * 6 + nf * 8 > size)
    throw base::InputError(path, "header declares more elements than the file can hold (truncated or corrupt)");
  for (long long v = 0; v < static_cast<long long>(nv); ++v)
    for (int k = 0; k < 3; ++k) next(("vertex " + std::to_string(v)).c_str());
  for (long long f = 0; f < static_cast<long long>(nf); ++f) {
    const std::string what = "face " + std::to_string(f);
    const double n = next(what.c_str());
    if (n < 3 || n > 1e6 || n != std::floor(n))
      throw base::InputError(path, "OFF " + what + " has an invalid vertex count");
    for (long long k = 0; k < static_cast<long long>(n); ++k) {
      const double idx = next(what.c_str());
      if (!(idx >= 0 && idx < nv)) throw base::InputError(path, "OFF " + what + " refers to a missing vertex");
    }
    std::string rest;
    std::getline(in, rest);  // optional colour
  }
}

// Checks the declared structure; for a PLY whose header has comment, obj_info or free-text lines,
// returns the file with those lines removed: assimp 5.2 stops reading an element's properties at a comment
// between them (assimp issue 4866) and then refuses the file.
std::string CheckDeclaredCounts(const std::string& path) {
  const std::string ext = base::FileExtension(path);
  if (ext == "off") CheckOff(path);
  if (ext != "ply") return "";
  const base::PlyHeader header = base::ReadPlyHeader(path);
  base::CheckPlyBody(path, header);
  std::ifstream in(path, std::ios::binary);
  std::string head(static_cast<size_t>(header.header_bytes), '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  std::string kept;
  bool stripped = false;
  size_t pos = 0;
  while (pos < head.size()) {
    size_t end = head.find('\n', pos);
    end = end == std::string::npos ? head.size() : end + 1;
    const std::string line = head.substr(pos, end - pos);
    std::istringstream words(line);
    std::string key;
    words >> key;
    if (key == "ply" || key == "format" || key == "element" || key == "property" || key == "end_header")
      kept += line;
    else
      stripped = true;  // comment, obj_info, or free text such as an old Blender's "Created by ..."
    pos = end;
  }
  if (!stripped) return "";
  std::ostringstream rest;
  rest << in.rdbuf();
  return kept + rest.str();
}

}  // namespace

namespace {

// the centre of the solid's volume, or of the surface's area when it has no volume
Eigen::Vector3d MeshCentroid(const TriangleMesh& mesh) {
  if (const auto mp = ComputeMassProperties(mesh, 1.0)) return mp->com_O;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double area = 0;
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d &a = mesh.vertices[t[0]], &b = mesh.vertices[t[1]], &c = mesh.vertices[t[2]];
    const double w = 0.5 * (b - a).cross(c - a).norm();
    sum += w * (a + b + c) / 3.0;
    area += w;
  }
  return area > 0 ? Eigen::Vector3d(sum / area) : Bounds(mesh).center();
}

}  // namespace

const char* MeshOriginName(MeshOrigin origin) {
  switch (origin) {
    case MeshOrigin::kFile:
      return "file";
    case MeshOrigin::kBounds:
      return "bbox";
    case MeshOrigin::kCentroid:
      return "centroid";
  }
  return "file";
}

MeshOrigin ParseMeshOrigin(const std::string& text, const std::string& where) {
  if (text == "file") return MeshOrigin::kFile;
  if (text == "bbox") return MeshOrigin::kBounds;
  if (text == "centroid") return MeshOrigin::kCentroid;
  throw base::InputError(where, "unknown origin '" + text + "' (use file, bbox or centroid)");
}

std::string FarOriginNote(const Eigen::AlignedBox3d& box) {
  if (box.isEmpty()) return "";
  const double half = 0.5 * box.diagonal().norm();
  const double d = box.center().norm();
  if (!(d > kFarOriginRelative * half)) return "";
  char text[256];
  std::snprintf(text, sizeof text,
                "the mesh's origin lies %.3g m from the centre of its bounding box (%.3g m across); poses refer to "
                "that origin. Kept; to move it to the part, set origin: bbox or centroid (scene) or --origin",
                d, box.sizes().maxCoeff());
  return text;
}

namespace {
std::atomic<long> g_mesh_loads{0};
}  // namespace

long MeshLoadCount() { return g_mesh_loads.load(); }

TriangleMesh LoadMesh(const std::string& path, const MeshLoadOptions& options) {
  ++g_mesh_loads;
  base::CheckReadableFile(path, base::kMaxMeshInputBytes, "a mesh file");
  if (!options.scale.allFinite() || (options.scale.array() <= 0).any())
    throw base::InputError(path, "scale must be positive and finite");
  const std::string without_comments = CheckDeclaredCounts(path);
  std::error_code size_error;
  const auto file_bytes = std::filesystem::file_size(path, size_error);
  ImportedTriangles imported = ImportTriangles(
      path, without_comments, "ply", options.scale,
      options.import_budget ? *options.import_budget
                            : DefaultMeshImportBudget(size_error ? 0 : static_cast<long long>(file_bytes)));
  TriangleMesh mesh;
  mesh.vertices = std::move(imported.vertices);
  mesh.triangles = std::move(imported.triangles);
  if (mesh.triangles.empty()) throw base::InputError(path, "mesh has no triangles");
  MeshLoadReport report;
  report.file_vertices = mesh.vertices.size();
  report.file_triangles = mesh.triangles.size();
  const auto box = Bounds(mesh);
  report.weld_tolerance_m = std::max(0.0, options.weld_tolerance_relative) * box.diagonal().norm();
  report.welded_vertices = WeldVertices(mesh, report.weld_tolerance_m);
  report.dropped_triangles = DropDegenerateTriangles(mesh);
  RemoveUnusedVertices(mesh);
  if (mesh.triangles.empty())
    throw base::InputError(path, "no triangle has a non-zero area (" + std::to_string(report.file_triangles) +
                                     " triangles, all degenerate)");
  if (report.dropped_triangles > 0 && options.diagnostics)
    options.diagnostics->Warning(path + ": dropped " + std::to_string(report.dropped_triangles) + " of " +
                                 std::to_string(report.file_triangles) + " triangles of zero area");
  if (options.origin != MeshOrigin::kFile) {
    Eigen::Vector3d centre = Bounds(mesh).center();
    if (options.origin == MeshOrigin::kCentroid) centre = MeshCentroid(mesh);
    report.shift_m = -centre;
    for (auto& v : mesh.vertices) v -= centre;
  }
  if (options.check_scale && options.diagnostics) {
    const Eigen::AlignedBox3d box = Bounds(mesh);
    for (const std::string& note : {ScaleAdvice(box), FarOriginNote(box)})
      if (!note.empty()) options.diagnostics->Warning(path + ": " + note);
  }
  if (options.report) *options.report = report;
  return mesh;
}

size_t WeldVertices(TriangleMesh& mesh, double tol) {
  const size_t n = mesh.vertices.size();
  std::vector<int> rep(n, -1);
  std::vector<Eigen::Vector3d> kept;
  kept.reserve(n);
  if (!(tol > 0.0)) {
    // exact positions only
    std::map<std::tuple<double, double, double>, int> index_of;
    for (size_t i = 0; i < n; ++i) {
      const auto& p = mesh.vertices[i];
      auto [it, inserted] = index_of.emplace(std::make_tuple(p.x(), p.y(), p.z()), static_cast<int>(kept.size()));
      if (inserted) kept.push_back(p);
      rep[i] = it->second;
    }
  } else {
    // uniform grid of cell `tol`: a vertex within tol of a kept one lies in one of the 27 cells around it
    struct KeyHash {
      size_t operator()(const std::array<long long, 3>& k) const {
        uint64_t h = 1469598103934665603ull;
        for (long long v : k) h = (h ^ static_cast<uint64_t>(v)) * 1099511628211ull;
        return static_cast<size_t>(h);
      }
    };
    std::unordered_map<std::array<long long, 3>, std::vector<int>, KeyHash> cells;
    cells.reserve(n);
    const double tol2 = tol * tol;
    auto cell_of = [&](const Eigen::Vector3d& p) {
      return std::array<long long, 3>{static_cast<long long>(std::floor(p.x() / tol)),
                                      static_cast<long long>(std::floor(p.y() / tol)),
                                      static_cast<long long>(std::floor(p.z() / tol))};
    };
    for (size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d& p = mesh.vertices[i];
      const auto c = cell_of(p);
      int found = -1;
      double best = tol2;
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dz = -1; dz <= 1; ++dz) {
            auto it = cells.find({c[0] + dx, c[1] + dy, c[2] + dz});
            if (it == cells.end()) continue;
            for (int k : it->second) {
              const double d2 = (kept[k] - p).squaredNorm();
              if (d2 <= best && (found < 0 || d2 < best || k < found)) {
                best = d2;
                found = k;
              }
            }
          }
      if (found < 0) {
        found = static_cast<int>(kept.size());
        kept.push_back(p);
        cells[c].push_back(found);
      }
      rep[i] = found;
    }
  }
  for (auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) t[k] = rep[t[k]];
  const size_t merged = n - kept.size();
  mesh.vertices = std::move(kept);
  return merged;
}

void RemoveUnusedVertices(TriangleMesh& mesh) {
  std::vector<int> index(mesh.vertices.size(), -1);
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) index[t[k]] = 0;
  std::vector<Eigen::Vector3d> kept;
  for (size_t i = 0; i < index.size(); ++i)
    if (index[i] == 0) {
      index[i] = static_cast<int>(kept.size());
      kept.push_back(mesh.vertices[i]);
    }
  if (kept.size() == mesh.vertices.size()) return;
  for (auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) t[k] = index[t[k]];
  mesh.vertices = std::move(kept);
}

namespace {

// vertex clustering at cell size `cell` (DecimateForDisplay)
TriangleMesh ClusterVertices(const TriangleMesh& mesh, const Eigen::Vector3d& origin, double cell) {
  TriangleMesh out;
  std::unordered_map<uint64_t, int> index;  // cell key -> output vertex, in first-seen order
  std::vector<int> of_vertex(mesh.vertices.size());
  std::vector<int> count;
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3d c = ((mesh.vertices[i] - origin) / cell).array().floor();
    const uint64_t key = (static_cast<uint64_t>(c.x()) & 0x1fffff) | ((static_cast<uint64_t>(c.y()) & 0x1fffff) << 21) |
                         ((static_cast<uint64_t>(c.z()) & 0x1fffff) << 42);
    const auto [it, fresh] = index.emplace(key, static_cast<int>(out.vertices.size()));
    if (fresh) {
      out.vertices.push_back(Eigen::Vector3d::Zero());
      count.push_back(0);
    }
    of_vertex[i] = it->second;
    out.vertices[it->second] += mesh.vertices[i];
    ++count[it->second];
  }
  for (size_t v = 0; v < out.vertices.size(); ++v) out.vertices[v] /= count[v];
  std::map<std::array<int, 3>, bool> seen;
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3i n(of_vertex[t[0]], of_vertex[t[1]], of_vertex[t[2]]);
    if (n[0] == n[1] || n[1] == n[2] || n[0] == n[2]) continue;
    std::array<int, 3> key = {n[0], n[1], n[2]};
    std::sort(key.begin(), key.end());
    if (!seen.emplace(key, true).second) continue;
    out.triangles.push_back(n);
  }
  RemoveUnusedVertices(out);
  return out;
}

}  // namespace

TriangleMesh DecimateForDisplay(const TriangleMesh& mesh, size_t max_triangles) {
  if (mesh.triangles.size() <= max_triangles || mesh.vertices.empty()) return mesh;
  const Eigen::AlignedBox3d box = Bounds(mesh);
  const double diag = box.diagonal().norm();
  if (!(diag > 0)) return mesh;
  // the number of cells grows as 1/cell^2 on a surface: start near the cell that gives the budget
  double lo = 0.0, hi = diag;  // hi always fits (one cell or so); lo may not
  const Eigen::Vector3d origin = box.min();
  TriangleMesh best = ClusterVertices(mesh, origin, hi);
  for (int it = 0; it < 40 && hi - lo > 0.01 * hi; ++it) {
    const double mid = lo > 0 ? 0.5 * (lo + hi) : hi / 4.0;
    TriangleMesh m = ClusterVertices(mesh, origin, mid);
    if (m.triangles.size() <= max_triangles) {
      hi = mid;
      best = std::move(m);
    } else {
      lo = mid;
    }
  }
  return best;
}

size_t DropDegenerateTriangles(TriangleMesh& mesh) {
  const auto degenerate = DegenerateTriangles(mesh);
  if (degenerate.empty()) return 0;
  std::vector<Eigen::Vector3i> kept;
  kept.reserve(mesh.triangles.size() - degenerate.size());
  size_t d = 0;
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    if (d < degenerate.size() && degenerate[d] == i) {
      ++d;
      continue;
    }
    kept.push_back(mesh.triangles[i]);
  }
  mesh.triangles = std::move(kept);
  return degenerate.size();
}

size_t CountShells(const TriangleMesh& mesh) {
  std::vector<int> parent(mesh.vertices.size());
  for (size_t i = 0; i < parent.size(); ++i) parent[i] = static_cast<int>(i);
  auto find = [&](int a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  };
  for (const auto& t : mesh.triangles) {
    const int a = find(t[0]);
    parent[find(t[1])] = a;
    parent[find(t[2])] = a;
  }
  std::vector<char> root_seen(mesh.vertices.size(), 0);
  size_t shells = 0;
  for (const auto& t : mesh.triangles) {
    const int r = find(t[0]);
    if (!root_seen[r]) {
      root_seen[r] = 1;
      ++shells;
    }
  }
  return shells;
}

std::string ScaleAdvice(const Eigen::AlignedBox3d& box) {
  if (box.isEmpty()) return "";
  const double size = box.sizes().maxCoeff();
  // a part is from about a millimetre (a small screw, a nut) to 2 m across; the hand's own
  // reach is a grasp question (planner.min_width, the opening), not a unit question
  constexpr double kMin = 0.001, kMax = 2.0;
  if (size >= kMin && size <= kMax) return "";
  auto fmt = [](double v) {
    char buf[32];
    std::snprintf(buf, sizeof(buf), "%.3g", v);
    return std::string(buf);
  };
  std::string fits;
  // millimetres first: most CAD exports (STL, STEP-derived meshes) are in millimetres
  const std::pair<double, const char*> units[] = {{0.001, "millimetres"}, {0.01, "centimetres"}, {0.0254, "inches"}};
  if (size > kMax) {
    for (const auto& [s, name] : units) {
      const double m = size * s;
      if (m >= kMin && m <= kMax) {
        if (!fits.empty()) fits += ", or ";
        fits += std::string("in ") + name + " (scale " + fmt(s) + ": " + fmt(m) + " m)";
      }
    }
  } else {
    if (size * 1000.0 >= kMin) fits = "in kilometres or mis-scaled (scale 1000: " + fmt(size * 1000.0) + " m)";
  }
  std::string out = "the mesh is " + fmt(size) + " m across, outside the 0.001-2 m of parts a hand grasps";
  if (!fits.empty()) out += "; if it is " + fits + ", set that scale";
  return out;
}

Eigen::AlignedBox3d Bounds(const TriangleMesh& mesh) {
  Eigen::AlignedBox3d box;
  for (const auto& v : mesh.vertices) box.extend(v);
  return box;
}

std::vector<size_t> DegenerateTriangles(const TriangleMesh& mesh) {
  std::vector<size_t> out;
  const auto box = Bounds(mesh);
  const double diag2 = box.isEmpty() ? 0.0 : box.diagonal().squaredNorm();
  const double min_area = 1e-12 * diag2;
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    const auto& t = mesh.triangles[i];
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
      out.push_back(i);
      continue;
    }
    const Eigen::Vector3d& a = mesh.vertices[t[0]];
    const double area = 0.5 * (mesh.vertices[t[1]] - a).cross(mesh.vertices[t[2]] - a).norm();
    if (!(area > min_area)) out.push_back(i);
  }
  return out;
}

MeshCheck CheckMesh(const TriangleMesh& mesh) {
  MeshCheck c;
  c.degenerate_triangles = DegenerateTriangles(mesh).size();
  // undirected edge -> (uses, forward uses)
  std::map<std::pair<int, int>, std::pair<int, int>> edges;
  for (const auto& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      if (a == b) continue;
      auto& e = edges[{std::min(a, b), std::max(a, b)}];
      ++e.first;
      if (a < b) ++e.second;
    }
  }
  for (const auto& [key, e] : edges) {
    if (e.first == 1)
      ++c.boundary_edges;
    else if (e.first > 2)
      ++c.nonmanifold_edges;
    else if (e.second != 1)
      ++c.misoriented_edges;
  }
  c.closed = !edges.empty() && c.boundary_edges == 0 && c.nonmanifold_edges == 0;
  c.consistently_oriented = c.closed && c.misoriented_edges == 0;
  return c;
}

double SurfaceArea(const TriangleMesh& mesh) {
  double area = 0.0;
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d& a = mesh.vertices[t[0]];
    area += 0.5 * (mesh.vertices[t[1]] - a).cross(mesh.vertices[t[2]] - a).norm();
  }
  return area;
}

std::optional<MassProperties> ComputeMassProperties(const TriangleMesh& mesh, double density) {
  const MeshCheck check = CheckMesh(mesh);
  if (!check.closed || !check.consistently_oriented) return std::nullopt;
  return IntegrateMassProperties(mesh, density);
}

std::optional<MassProperties> IntegrateMassProperties(const TriangleMesh& mesh, double density) {
  if (mesh.vertices.empty() || mesh.triangles.empty()) return std::nullopt;
  // integrate about the vertex centroid for accuracy far from the origin
  Eigen::Vector3d shift = Eigen::Vector3d::Zero();
  for (const auto& v : mesh.vertices) shift += v;
  shift /= static_cast<double>(mesh.vertices.size());

  auto subexpressions = [](double w0, double w1, double w2, double& f1, double& f2, double& f3, double& g0, double& g1,
                           double& g2) {
    const double temp0 = w0 + w1;
    f1 = temp0 + w2;
    const double temp1 = w0 * w0;
    const double temp2 = temp1 + w1 * temp0;
    f2 = temp2 + w2 * f1;
    f3 = w0 * temp1 + w1 * temp2 + w2 * f2;
    g0 = f2 + w0 * (f1 + w0);
    g1 = f2 + w1 * (f1 + w1);
    g2 = f2 + w2 * (f1 + w2);
  };
  std::array<double, 10> in{};
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d p0 = mesh.vertices[t[0]] - shift;
    const Eigen::Vector3d p1 = mesh.vertices[t[1]] - shift;
    const Eigen::Vector3d p2 = mesh.vertices[t[2]] - shift;
    const Eigen::Vector3d d = (p1 - p0).cross(p2 - p0);
    double f1x, f2x, f3x, g0x, g1x, g2x;
    double f1y, f2y, f3y, g0y, g1y, g2y;
    double f1z, f2z, f3z, g0z, g1z, g2z;
    subexpressions(p0.x(), p1.x(), p2.x(), f1x, f2x, f3x, g0x, g1x, g2x);
    subexpressions(p0.y(), p1.y(), p2.y(), f1y, f2y, f3y, g0y, g1y, g2y);
    subexpressions(p0.z(), p1.z(), p2.z(), f1z, f2z, f3z, g0z, g1z, g2z);
    in[0] += d.x() * f1x;
    in[1] += d.x() * f2x;
    in[2] += d.y() * f2y;
    in[3] += d.z() * f2z;
    in[4] += d.x() * f3x;
    in[5] += d.y() * f3y;
    in[6] += d.z() * f3z;
    in[7] += d.x() * (p0.y() * g0x + p1.y() * g1x + p2.y() * g2x);
    in[8] += d.y() * (p0.z() * g0y + p1.z() * g1y + p2.z() * g2y);
    in[9] += d.z() * (p0.x() * g0z + p1.x() * g1z + p2.x() * g2z);
  }
  const std::array<double, 10> mult{1.0 / 6,  1.0 / 24, 1.0 / 24,  1.0 / 24,  1.0 / 60,
                                    1.0 / 60, 1.0 / 60, 1.0 / 120, 1.0 / 120, 1.0 / 120};
  for (int i = 0; i < 10; ++i) in[i] *= mult[i];

  MassProperties mp;
  double sign = 1.0;
  if (in[0] < 0) {
    sign = -1.0;
    mp.inward_oriented = true;
  }
  for (auto& v : in) v *= sign;
  const double volume = in[0];
  if (!(volume > 0)) return std::nullopt;
  const Eigen::Vector3d c(in[1] / volume, in[2] / volume, in[3] / volume);
  // second moments about the centroid of the volume (unit density)
  double xx = in[5] + in[6] - volume * (c.y() * c.y() + c.z() * c.z());
  double yy = in[4] + in[6] - volume * (c.z() * c.z() + c.x() * c.x());
  double zz = in[4] + in[5] - volume * (c.x() * c.x() + c.y() * c.y());
  double xy = -(in[7] - volume * c.x() * c.y());
  double yz = -(in[8] - volume * c.y() * c.z());
  double xz = -(in[9] - volume * c.z() * c.x());
  mp.volume_m3 = volume;
  mp.mass_kg = volume * density;
  mp.com_O = c + shift;
  mp.inertia_com << xx, xy, xz, xy, yy, yz, xz, yz, zz;
  mp.inertia_com *= density;
  return mp;
}

TriangleMesh MakeBox(const Eigen::Vector3d& s) {
  TriangleMesh m;
  const Eigen::Vector3d h = 0.5 * s;
  for (int i = 0; i < 8; ++i)
    m.vertices.emplace_back((i & 1) ? h.x() : -h.x(), (i & 2) ? h.y() : -h.y(), (i & 4) ? h.z() : -h.z());
  // faces counter-clockwise seen from outside
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.triangles.emplace_back(q[0], q[1], q[2]);
    m.triangles.emplace_back(q[0], q[2], q[3]);
  }
  return m;
}

TriangleMesh MakeIcosphere(double r, int subdivisions) {
  TriangleMesh m;
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  const double base[12][3] = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                              {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  for (const auto& b : base) m.vertices.push_back(Eigen::Vector3d(b[0], b[1], b[2]).normalized());
  const int faces[20][3] = {{0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                            {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                            {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (const auto& f : faces) m.triangles.emplace_back(f[0], f[1], f[2]);
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::make_pair(std::min(a, b), std::max(a, b));
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      m.vertices.push_back((m.vertices[a] + m.vertices[b]).normalized());
      const int idx = static_cast<int>(m.vertices.size()) - 1;
      mid.emplace(key, idx);
      return idx;
    };
    std::vector<Eigen::Vector3i> next;
    for (const auto& f : m.triangles) {
      const int a = midpoint(f[0], f[1]), b = midpoint(f[1], f[2]), c = midpoint(f[2], f[0]);
      next.emplace_back(f[0], a, c);
      next.emplace_back(f[1], b, a);
      next.emplace_back(f[2], c, b);
      next.emplace_back(a, b, c);
    }
    m.triangles = std::move(next);
  }
  for (auto& v : m.vertices) v *= r;
  return m;
}

TriangleMesh MakeCylinder(double r, double len, int n) {
  TriangleMesh m;
  const double h = 0.5 * len;
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * M_PI * i / n;
    m.vertices.emplace_back(r * std::cos(a), r * std::sin(a), -h);
    m.vertices.emplace_back(r * std::cos(a), r * std::sin(a), h);
  }
  const int bottom = static_cast<int>(m.vertices.size());
  m.vertices.emplace_back(0, 0, -h);
  const int top = bottom + 1;
  m.vertices.emplace_back(0, 0, h);
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    const int b0 = 2 * i, t0 = 2 * i + 1, b1 = 2 * j, t1 = 2 * j + 1;
    m.triangles.emplace_back(b0, b1, t1);
    m.triangles.emplace_back(b0, t1, t0);
    m.triangles.emplace_back(bottom, b1, b0);
    m.triangles.emplace_back(top, t0, t1);
  }
  return m;
}

TriangleMesh TransformMesh(const TriangleMesh& mesh, const Eigen::Isometry3d& X_BA) {
  TriangleMesh out = mesh;
  for (auto& v : out.vertices) v = X_BA * v;
  return out;
}

void AppendMesh(TriangleMesh& into, const TriangleMesh& more) {
  const int offset = static_cast<int>(into.vertices.size());
  into.vertices.insert(into.vertices.end(), more.vertices.begin(), more.vertices.end());
  for (const auto& t : more.triangles) into.triangles.push_back(t + Eigen::Vector3i::Constant(offset));
}

base::PointCloud SampleSurface(const TriangleMesh& mesh, size_t count, unsigned long long seed) {
  base::PointCloud out;
  std::vector<double> cumulative;
  cumulative.reserve(mesh.triangles.size());
  double total = 0.0;
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d& a = mesh.vertices[t[0]];
    total += 0.5 * (mesh.vertices[t[1]] - a).cross(mesh.vertices[t[2]] - a).norm();
    cumulative.push_back(total);
  }
  if (total <= 0.0) return out;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  out.points.reserve(count);
  out.normals.reserve(count);
  for (size_t i = 0; i < count; ++i) {
    // pick a triangle by area, then a uniform point in it
    const double r = u(rng) * total;
    size_t k = static_cast<size_t>(std::lower_bound(cumulative.begin(), cumulative.end(), r) - cumulative.begin());
    k = std::min(k, mesh.triangles.size() - 1);
    const auto& t = mesh.triangles[k];
    const Eigen::Vector3d &a = mesh.vertices[t[0]], &b = mesh.vertices[t[1]], &c = mesh.vertices[t[2]];
    double s1 = u(rng), s2 = u(rng);
    if (s1 + s2 > 1.0) {
      s1 = 1.0 - s1;
      s2 = 1.0 - s2;
    }
    out.points.push_back((a + s1 * (b - a) + s2 * (c - a)).cast<float>());
    out.normals.push_back((b - a).cross(c - a).normalized().cast<float>());
  }
  return out;
}

void SaveMeshStl(const std::string& path, const TriangleMesh& mesh) {
  std::string buf(80, '\0');
  const std::string header = "graspsim binary STL";
  std::memcpy(buf.data(), header.data(), header.size());
  auto put_u32 = [&](uint32_t v) { buf.append(reinterpret_cast<const char*>(&v), 4); };
  auto put_f = [&](float v) { buf.append(reinterpret_cast<const char*>(&v), 4); };
  put_u32(static_cast<uint32_t>(mesh.triangles.size()));
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d &a = mesh.vertices[t[0]], &b = mesh.vertices[t[1]], &c = mesh.vertices[t[2]];
    Eigen::Vector3d n = (b - a).cross(c - a);
    if (n.norm() > 0) n.normalize();
    for (int k = 0; k < 3; ++k) put_f(static_cast<float>(n[k]));
    for (const auto* v : {&a, &b, &c})
      for (int k = 0; k < 3; ++k) put_f(static_cast<float>((*v)[k]));
    buf.append(2, '\0');
  }
  base::WriteFileAtomic(path, buf);
}

}  // namespace graspsim::sim
