#include "planner/cloud.h"

#include <pcl/PCLPointCloud2.h>
#include <pcl/common/io.h>
#include <pcl/console/print.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/search/flann_search.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include "base/error.h"
#include "base/format.h"
#include "base/io.h"
#include "base/ply_header.h"
#include "planner/pcd_header.h"
#include "planner/pcl_bridge.h"

namespace graspsim {

void QuietPcl() { pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS); }

pcl::PointCloud<pcl::PointXYZ>::Ptr ToPclXyz(const base::PointCloud& c) {
  auto out = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  out->resize(c.size());
  bool dense = true;
  for (size_t i = 0; i < c.size(); ++i) {
    (*out)[i].getVector3fMap() = c.points[i];
    dense = dense && c.points[i].allFinite();
  }
  out->width = static_cast<uint32_t>(c.size());
  out->height = 1;
  out->is_dense = dense;
  out->sensor_origin_ = Eigen::Vector4f(c.sensor_origin.x(), c.sensor_origin.y(), c.sensor_origin.z(), 0.f);
  return out;
}

pcl::PointCloud<pcl::PointNormal>::Ptr ToPclPointNormal(const base::PointCloud& c) {
  auto out = std::make_shared<pcl::PointCloud<pcl::PointNormal>>();
  out->resize(c.size());
  bool dense = true;
  for (size_t i = 0; i < c.size(); ++i) {
    auto& q = (*out)[i];
    q.getVector3fMap() = c.points[i];
    if (c.has_normals()) {
      q.getNormalVector3fMap() = c.normals[i];
    } else {
      q.getNormalVector3fMap().setConstant(std::numeric_limits<float>::quiet_NaN());
    }
    q.curvature = 0.f;
    dense = dense && c.points[i].allFinite();
  }
  out->width = static_cast<uint32_t>(c.size());
  out->height = 1;
  out->is_dense = dense;
  out->sensor_origin_ = Eigen::Vector4f(c.sensor_origin.x(), c.sensor_origin.y(), c.sensor_origin.z(), 0.f);
  return out;
}

pcl::PointCloud<pcl::Normal>::Ptr ToPclNormals(const base::PointCloud& c) {
  auto out = std::make_shared<pcl::PointCloud<pcl::Normal>>();
  out->resize(c.size());
  for (size_t i = 0; i < c.size(); ++i) {
    if (c.has_normals()) (*out)[i].getNormalVector3fMap() = c.normals[i];
    (*out)[i].curvature = 0.f;
  }
  out->width = static_cast<uint32_t>(c.size());
  out->height = 1;
  return out;
}

base::PointCloud FromPcl(const pcl::PointCloud<pcl::PointXYZ>& in) {
  base::PointCloud c;
  c.points.reserve(in.size());
  for (const auto& q : in) c.points.push_back(q.getVector3fMap());
  c.sensor_origin = in.sensor_origin_.head<3>();
  return c;
}

base::PointCloud FromPcl(const pcl::PointCloud<pcl::PointNormal>& in) {
  base::PointCloud c;
  c.points.reserve(in.size());
  c.normals.reserve(in.size());
  for (const auto& q : in) {
    c.points.push_back(q.getVector3fMap());
    c.normals.push_back(q.getNormalVector3fMap());
  }
  c.sensor_origin = in.sensor_origin_.head<3>();
  return c;
}

namespace {

bool HasField(const pcl::PCLPointCloud2& blob, const std::string& name) {
  for (const auto& f : blob.fields)
    if (f.name == name) return true;
  return false;
}

// PCL's PLY reader does not check that the body holds what the header
// promises: check the header strictly, and each ASCII vertex row.
void CheckPlyFile(const std::string& path) {
  const base::PlyHeader h = base::ReadPlyHeader(path);
  const base::PlyElement* vertex = h.find("vertex");
  if (vertex == nullptr) throw base::InputError(path, "PLY has no vertex element");
  if (vertex->count == 0) throw base::InputError(path, "PLY has no vertices");
  if (h.format != "ascii" || h.elements.front().name != "vertex") return;
  std::ifstream in(path, std::ios::binary);
  in.seekg(h.header_bytes);
  std::string line;
  long long rows = 0;
  while (rows < vertex->count && std::getline(in, line)) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::istringstream ls(line);
    size_t count = 0;
    std::string tok;
    while (ls >> tok) {
      char* end = nullptr;
      std::strtod(tok.c_str(), &end);
      if (end == tok.c_str() || *end != '\0')
        throw base::InputError(path, "PLY vertex " + std::to_string(rows) + " has a malformed number '" + tok + "'");
      ++count;
    }
    if (count < vertex->property_types.size())
      throw base::InputError(path, "PLY vertex " + std::to_string(rows) + " has " + std::to_string(count) +
                                       " values, expected " + std::to_string(vertex->property_types.size()));
    ++rows;
  }
  if (rows < vertex->count)
    throw base::InputError(path, "PLY is truncated: header promises " + std::to_string(vertex->count) +
                                     " vertices, found " + std::to_string(rows));
}

}  // namespace

namespace {

// The blob PCL's readers fill, checked: xyz present, points present, data as long as declared.
pcl::PCLPointCloud2 ReadBlob(const std::string& path, Eigen::Vector4f& origin) {
  base::CheckReadableFile(path, base::kMaxCloudInputBytes, "a cloud file");
  QuietPcl();
  const std::string ext = base::FileExtension(path);
  pcl::PCLPointCloud2 blob;
  Eigen::Quaternionf orientation = Eigen::Quaternionf::Identity();
  int rc = -1;
  try {
    if (ext == "pcd") {
      ReadPcdHeader(path);
      pcl::PCDReader reader;
      int version = 0;
      rc = reader.read(path, blob, origin, orientation, version);
    } else if (ext == "ply") {
      CheckPlyFile(path);
      pcl::PLYReader reader;
      int version = 0;
      rc = reader.read(path, blob, origin, orientation, version);
    } else {
      throw base::InputError(path, "unknown point cloud format '." + ext + "' (use .pcd or .ply)");
    }
  } catch (const base::InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw base::InputError(path, std::string("cannot read point cloud: ") + e.what());
  }
  if (rc < 0) throw base::InputError(path, "malformed or truncated " + ext + " file");
  if (!HasField(blob, "x") || !HasField(blob, "y") || !HasField(blob, "z"))
    throw base::InputError(path, "cloud has no x, y, z fields");
  if (blob.width * blob.height == 0) throw base::InputError(path, "cloud has no points");
  const size_t expected = static_cast<size_t>(blob.width) * blob.height * blob.point_step;
  if (blob.data.size() < expected) throw base::InputError(path, "cloud data is truncated");
  return blob;
}

// One field's value of point i as a double, whatever type the file stores it in.
double FieldValue(const pcl::PCLPointCloud2& blob, const pcl::PCLPointField& f, size_t i) {
  const uint8_t* at = blob.data.data() + i * blob.point_step + f.offset;
  auto read = [at](auto v) {
    std::memcpy(&v, at, sizeof(v));
    return static_cast<double>(v);
  };
  switch (f.datatype) {
    case pcl::PCLPointField::INT8:
      return read(int8_t{});
    case pcl::PCLPointField::UINT8:
      return read(uint8_t{});
    case pcl::PCLPointField::INT16:
      return read(int16_t{});
    case pcl::PCLPointField::UINT16:
      return read(uint16_t{});
    case pcl::PCLPointField::INT32:
      return read(int32_t{});
    case pcl::PCLPointField::UINT32:
      return read(uint32_t{});
    case pcl::PCLPointField::INT64:
      return read(int64_t{});
    case pcl::PCLPointField::UINT64:
      return read(uint64_t{});
    case pcl::PCLPointField::FLOAT32:
      return read(float{});
    case pcl::PCLPointField::FLOAT64:
      return read(double{});
    default:
      return std::numeric_limits<double>::quiet_NaN();
  }
}

// The named field, checked: one value per point, of a numeric type, inside the point's bytes.
const pcl::PCLPointField& CheckedField(const pcl::PCLPointCloud2& blob, const std::string& name,
                                       const std::string& path) {
  for (const auto& f : blob.fields) {
    if (f.name != name) continue;
    // (a boolean is no coordinate: refused like a type PCL does not know)
    const size_t bytes = f.datatype == pcl::PCLPointField::BOOL ? 0 : pcl::getFieldSize(f.datatype);
    if (bytes == 0) throw base::InputError(path, "cloud field '" + name + "' has a type the reader does not know");
    if (f.count != 1)
      throw base::InputError(
          path, "cloud field '" + name + "' has " + std::to_string(f.count) + " values per point, expected 1");
    if (f.offset + bytes > blob.point_step)
      throw base::InputError(path, "cloud field '" + name + "' lies outside the point's bytes");
    return f;
  }
  throw std::logic_error("CheckedField: no field " + name);
}

// The points (and normals) of the blob as doubles. PCL's fromPCLPointCloud2
// copies only fields whose type is the point type's (float), and leaves the
// rest at zero: a PLY of double x/y/z (Open3D's default) read as all zeros.
CloudFile ReadBlobFields(const pcl::PCLPointCloud2& blob, const std::string& path) {
  const size_t n = static_cast<size_t>(blob.width) * blob.height;
  auto read3 = [&](const char* a, const char* b, const char* c) {
    const pcl::PCLPointField* f[3] = {&CheckedField(blob, a, path), &CheckedField(blob, b, path),
                                      &CheckedField(blob, c, path)};
    std::vector<Eigen::Vector3d> out(n);
    for (size_t i = 0; i < n; ++i)
      for (int k = 0; k < 3; ++k) out[i][k] = FieldValue(blob, *f[k], i);
    return out;
  };
  CloudFile file;
  file.points = read3("x", "y", "z");
  if (HasField(blob, "normal_x") && HasField(blob, "normal_y") && HasField(blob, "normal_z"))
    file.normals = read3("normal_x", "normal_y", "normal_z");
  if (blob.height > 1) {
    file.width = blob.width;
    file.height = blob.height;
  }
  return file;
}

// A finite double beyond float's range would silently become infinite.
Eigen::Vector3f ToFloat(const Eigen::Vector3d& v, const std::string& path, const char* what, size_t i) {
  for (int k = 0; k < 3; ++k)
    if (std::isfinite(v[k]) && std::abs(v[k]) > std::numeric_limits<float>::max())
      throw base::InputError(path, std::string("cloud ") + what + " " + std::to_string(i) + " has a coordinate " +
                                       base::FormatG(v[k]) + " beyond single precision");
  return v.cast<float>();
}

}  // namespace

CloudFile ReadCloudFile(const std::string& path) {
  Eigen::Vector4f origin = Eigen::Vector4f::Zero();
  const pcl::PCLPointCloud2 blob = ReadBlob(path, origin);
  CloudFile file = ReadBlobFields(blob, path);
  file.sensor_origin = origin.head<3>().cast<double>();
  return file;
}

base::PointCloud LoadCloud(const std::string& path) {
  const CloudFile file = ReadCloudFile(path);
  base::PointCloud c;
  const size_t n = file.points.size();
  c.points.resize(n);
  for (size_t i = 0; i < n; ++i) c.points[i] = ToFloat(file.points[i], path, "point", i);
  if (!file.normals.empty()) {
    c.normals.resize(n);
    for (size_t i = 0; i < n; ++i) c.normals[i] = ToFloat(file.normals[i], path, "normal", i);
  }
  c.sensor_origin = file.sensor_origin.cast<float>();
  if (file.height > 1 && static_cast<size_t>(file.width) * file.height == c.size()) {
    c.width = file.width;  // an image of points (base/cloud.h)
    c.height = file.height;
  }
  return c;
}

namespace {

// The bytes of the file PCL's binary writers write (PCDWriter::writeBinary,
// PLYWriter::write(binary, no camera)), produced in memory: PCL's own header
// generators, then each point's named fields, packed, in field order. PCL's
// writers do not report a short write (a full disk gave a truncated PLY and
// exit 0), so the bytes go to the one checked writer, WriteFileAtomic.
template <typename PointT>
std::string EncodeCloud(const pcl::PointCloud<PointT>& pc, const std::string& ext, const std::string& path) {
  if (ext == "pcd") {
    std::ostringstream header;
    header << pcl::PCDWriter::generateHeader<PointT>(pc) << "DATA binary\n";
    std::string bytes = header.str();
    std::vector<std::pair<std::size_t, std::size_t>> fields;  // offset, size
    std::size_t point_bytes = 0;
    for (const auto& f : pcl::getFields<PointT>()) {
      if (f.name == "_") continue;
      const std::size_t size = std::max<std::size_t>(f.count, 1) * pcl::getFieldSize(f.datatype);
      fields.emplace_back(f.offset, size);
      point_bytes += size;
    }
    bytes.reserve(bytes.size() + pc.size() * point_bytes);
    for (const auto& point : pc)
      for (const auto& [offset, size] : fields) bytes.append(reinterpret_cast<const char*>(&point) + offset, size);
    return bytes;
  }
  if (pc.empty()) throw base::InputError(path, "cannot write an empty point cloud as PLY");
  pcl::PCLPointCloud2 blob;
  pcl::toPCLPointCloud2(pc, blob);
  const std::size_t n = static_cast<std::size_t>(blob.width) * blob.height;
  std::string bytes = pcl::PLYWriter().generateHeaderBinary(blob, pc.sensor_origin_, pc.sensor_orientation_,
                                                            static_cast<int>(n), false);
  std::vector<std::pair<std::size_t, std::size_t>> fields;
  for (const auto& f : blob.fields) {
    if (f.name == "_") continue;
    // xyz and normals: one float each; PLYWriter writes other kinds (lists, colours) differently
    if (f.count > 1 || f.datatype != pcl::PCLPointField::FLOAT32 || f.name.find("rgb") != std::string::npos)
      throw std::logic_error("SaveCloud: PLY field '" + f.name + "' is not a plain float");
    fields.emplace_back(f.offset, sizeof(float));
  }
  bytes.reserve(bytes.size() + n * fields.size() * sizeof(float));
  for (std::size_t i = 0; i < n; ++i)
    for (const auto& [offset, size] : fields)
      bytes.append(reinterpret_cast<const char*>(blob.data.data()) + i * blob.point_step + offset, size);
  return bytes;
}

}  // namespace

void SaveCloud(const std::string& path, const base::PointCloud& cloud) {
  const std::string ext = base::FileExtension(path);
  if (ext != "pcd" && ext != "ply")
    throw base::InputError(path, "unknown point cloud format '." + ext + "' (use .pcd or .ply)");
  if (cloud.has_normals() && cloud.normals.size() != cloud.points.size())
    throw base::InputError(path, "internal: normals and points differ in count");
  base::CheckWritablePath(path);
  // a PCD keeps an organized cloud's image shape (WIDTH, HEIGHT); a PLY is a list
  auto shaped = [&](auto pc) {
    if (ext == "pcd" && base::IsOrganized(cloud)) {
      pc->width = cloud.width;
      pc->height = cloud.height;
    }
    return pc;
  };
  base::WriteFileAtomic(path, cloud.has_normals() ? EncodeCloud(*shaped(ToPclPointNormal(cloud)), ext, path)
                                                  : EncodeCloud(*shaped(ToPclXyz(cloud)), ext, path));
}

double MeanNearestNeighbourSpacing(const base::PointCloud& cloud) {
  auto pc = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  for (const auto& p : cloud.points)
    if (p.allFinite()) pc->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  if (pc->size() < 2) return 0.0;
  // one batch query: FLANN enters an OpenMP region per call, which costs a
  // futex system call (about 3 us per query on the CI VMs, more than the
  // search itself), so per-point queries through KdTreeFLANN are avoided
  pcl::search::FlannSearch<pcl::PointXYZ> tree;
  tree.setInputCloud(pc);
  std::vector<pcl::Indices> idx;
  std::vector<std::vector<float>> d2;
  tree.nearestKSearch(*pc, pcl::Indices(), 2, idx, d2);
  double sum = 0.0;
  for (size_t i = 0; i < pc->size(); ++i)
    if (d2[i].size() == 2) sum += std::sqrt(static_cast<double>(d2[i][1]));
  return sum / static_cast<double>(pc->size());
}

CloudStats ComputeCloudStats(const base::PointCloud& cloud) {
  CloudStats s;
  s.points = cloud.size();
  s.has_normals = cloud.has_normals();
  bool first = true;
  for (size_t i = 0; i < cloud.size(); ++i) {
    const auto& p = cloud.points[i];
    if (!p.allFinite()) {
      ++s.nonfinite_points;
      continue;
    }
    if (s.has_normals && !cloud.normals[i].allFinite()) ++s.nonfinite_normals;
    const Eigen::Vector3d q = p.cast<double>();
    if (first) {
      s.min = s.max = q;
      first = false;
    } else {
      s.min = s.min.cwiseMin(q);
      s.max = s.max.cwiseMax(q);
    }
  }
  s.mean_spacing_m = MeanNearestNeighbourSpacing(cloud);
  return s;
}

void ValidateCloud(const base::PointCloud& cloud, const std::string& source, size_t min_points) {
  if (cloud.size() < min_points)
    throw base::InputError(
        source, "cloud has " + std::to_string(cloud.size()) + " points, need at least " + std::to_string(min_points));
  for (size_t i = 0; i < cloud.size(); ++i) {
    if (!cloud.points[i].allFinite())
      throw base::InputError(source, "point " + std::to_string(i) + " has non-finite coordinates");
    if (cloud.has_normals()) {
      const auto& n = cloud.normals[i];
      if (!n.allFinite()) throw base::InputError(source, "normal " + std::to_string(i) + " is not finite");
      if (n.norm() < 1e-6f) throw base::InputError(source, "normal " + std::to_string(i) + " has zero length");
    }
  }
}

}  // namespace graspsim
