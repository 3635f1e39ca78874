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
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include "base/error.h"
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

base::PointCloud LoadCloud(const std::string& path) {
  base::CheckReadableFile(path, base::kMaxCloudInputBytes, "a cloud file");
  QuietPcl();
  const std::string ext = base::FileExtension(path);
  pcl::PCLPointCloud2 blob;
  Eigen::Vector4f origin = Eigen::Vector4f::Zero();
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

  base::PointCloud c;
  if (HasField(blob, "normal_x") && HasField(blob, "normal_y") && HasField(blob, "normal_z")) {
    pcl::PointCloud<pcl::PointNormal> pn;
    pcl::fromPCLPointCloud2(blob, pn);
    c = FromPcl(pn);
  } else {
    pcl::PointCloud<pcl::PointXYZ> p;
    pcl::fromPCLPointCloud2(blob, p);
    c = FromPcl(p);
  }
  c.sensor_origin = origin.head<3>();
  if (blob.height > 1 && static_cast<size_t>(blob.width) * blob.height == c.size()) {
    c.width = blob.width;  // an image of points (base/cloud.h)
    c.height = blob.height;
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
