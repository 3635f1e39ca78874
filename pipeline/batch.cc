#include "pipeline/batch.h"

#include <dirent.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "base/enum_names.h"
#include "base/error.h"
#include "base/format.h"
#include "base/grasp.h"
#include "base/hash.h"
#include "base/io.h"
#include "base/pose.h"
#include "base/run_folder.h"
#include "base/seed.h"
#include "pipeline/plan.h"
#include "pipeline/run.h"
#include "pipeline/scan.h"
#include "pipeline/simulate.h"
#include "planner/cloud.h"
#include "sim/robustness.h"
#include "sim/scene.h"
#include "sim/trial_report.h"
#include "sim/world_model.h"
#include "sim/yaml_check.h"

namespace graspsim::pipeline {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// FNV-1a (base/content_cache.h) over strings, each closed by a 0xff byte
struct Hasher {
  uint64_t h = base::kFnv1a64Basis;
  Hasher& Add(const std::string& s) {
    h = base::Fnv1a64(s.data(), s.size(), h);
    h = base::Fnv1a64("\xff", 1, h);  // a separator, so "ab","c" differs from "a","bc"
    return *this;
  }
  std::string Hex() const {
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
    return buf;
  }
};

std::string FileContentToken(const std::string& path) {
  if (path.empty()) return "-";
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return "missing:" + path;
  try {
    return path + ":" + Hasher().Add(base::ReadFileToString(path)).Hex();
  } catch (const std::exception&) {
    return "unreadable:" + path;
  }
}

std::string Absolute(const fs::path& base_dir, const std::string& p) {
  fs::path q(p);
  if (q.is_relative()) q = base_dir / q;
  return fs::absolute(q).lexically_normal().string();
}

// ---------------------------------------------------------------------------------------------
// the manifest

struct Ctx : sim::YamlCheck {
  int64_t Int(const YAML::Node& n, const std::string& what, int64_t lo, int64_t hi) const {
    if (!n.IsScalar()) Fail(n, what + " must be an integer");
    const std::string s = n.Scalar();
    if (s.empty() || s.size() > 19 || s.find_first_not_of("0123456789") != std::string::npos)
      Fail(n,
           what + " must be an integer from " + std::to_string(lo) + " to " + std::to_string(hi) + ", got '" + s + "'");
    const unsigned long long u = std::strtoull(s.c_str(), nullptr, 10);
    const int64_t v = u > static_cast<unsigned long long>(INT64_MAX) ? INT64_MAX : static_cast<int64_t>(u);
    if (v < lo || v > hi || u > static_cast<unsigned long long>(INT64_MAX))
      Fail(n, what + " must be from " + std::to_string(lo) + " to " + std::to_string(hi) + ", got " + s);
    return v;
  }
  std::string Str(const YAML::Node& n, const std::string& what) const {
    if (!n.IsScalar() || n.Scalar().empty()) Fail(n, what + " must be a non-empty string");
    return n.Scalar();
  }
  // a non-empty list
  void List(const YAML::Node& n, const std::string& what) const {
    if (!n.IsSequence()) Fail(n, what + " must be a list");
    if (n.size() == 0) Fail(n, what + " is an empty list");
  }
};

bool ValidPartName(const std::string& s) {
  if (s.empty() || s.size() > 64) return false;
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.')) return false;
  return s != "." && s != "..";
}

// a uniform number in [0, 1) from a 64-bit state
double Uniform(uint64_t& state) {
  state = base::SplitMix64(state);
  return static_cast<double>(state >> 11) * 0x1.0p-53;
}

}  // namespace

constexpr std::pair<BatchStages, const char*> kBatchStagesNames[] = {
    {BatchStages::kRun, "run"}, {BatchStages::kPlanSimulate, "plan+simulate"}, {BatchStages::kSimulate, "simulate"}};

const char* BatchStagesName(BatchStages s) { return base::NameOf(kBatchStagesNames, s); }

BatchManifest LoadBatchManifest(const std::string& path, uint64_t default_seed) {
  base::CheckReadableFile(path, 1 << 24, "a batch manifest");
  Ctx c{{path, fs::absolute(fs::path(path)).parent_path()}};
  YAML::Node root;
  try {
    root = YAML::Load(base::ReadFileToString(path));
  } catch (const YAML::Exception& e) {
    throw base::InputError(path + ":" + std::to_string(e.mark.line + 1), "malformed YAML: " + e.msg);
  }
  if (!root || root.IsNull()) throw base::InputError(path, "is empty: a manifest needs scene, parts and poses");
  c.Keys(root, "the manifest",
         {"scene", "hand", "stages", "protocol", "top", "margin", "robustness", "seeds", "poses", "parts"});
  BatchManifest m;
  m.path = path;
  if (!root["scene"]) throw base::InputError(path, "missing key 'scene' (the scene template, e.g. ../pinch_test.yaml)");
  m.scene = Absolute(c.dir, c.Str(root["scene"], "scene"));
  if (root["hand"]) m.hand = Absolute(c.dir, c.Str(root["hand"], "hand"));
  if (root["stages"]) {
    const std::string s = c.Str(root["stages"], "stages");
    const std::optional<BatchStages> stages = base::ValueOf(kBatchStagesNames, s);
    if (!stages) c.Fail(root["stages"], "stages must be " + base::NameList(kBatchStagesNames) + ", got '" + s + "'");
    m.stages = *stages;
  }
  if (root["protocol"]) {
    const std::string name = c.Str(root["protocol"], "protocol");
    m.simulate.protocol = sim::ProtocolFromString(name);
    if (!m.simulate.protocol)
      c.Fail(root["protocol"], std::string("protocol must be ") + sim::ProtocolNames() + ", got '" + name + "'");
  }
  if (root["top"]) m.top = static_cast<int>(c.Int(root["top"], "top", 0, sim::kMaxPlannerTop));
  if (root["margin"]) {
    const std::string s = c.Str(root["margin"], "margin");
    if (s != "true" && s != "false") c.Fail(root["margin"], "margin must be true or false");
    m.simulate.margin = s == "true";
  }
  if (root["robustness"])
    m.simulate.samples = static_cast<int>(c.Int(root["robustness"], "robustness", 1, sim::kMaxRobustnessSamples));
  // seeds
  if (root["seeds"]) {
    c.List(root["seeds"], "seeds");
    std::set<uint64_t> seen;
    for (const auto& s : root["seeds"]) {
      const uint64_t v = static_cast<uint64_t>(c.Int(s, "a seed", 0, INT64_MAX));
      if (!seen.insert(v).second) c.Fail(s, "seed " + std::to_string(v) + " is listed twice");
      m.seeds.push_back(v);
    }
  } else {
    m.seeds.push_back(default_seed);
  }
  // parts
  if (!root["parts"]) throw base::InputError(path, "missing key 'parts' (a list of {name, mesh, ...})");
  c.List(root["parts"], "parts");
  std::set<std::string> names;
  for (const auto& p : root["parts"]) {
    c.Keys(p, "a part", {"name", "mesh", "scale", "mass", "density", "friction", "grasps"});
    BatchPart part;
    if (!p["name"]) c.Fail(p, "a part needs a name");
    part.name = c.Str(p["name"], "name");
    if (!ValidPartName(part.name))
      c.Fail(p["name"], "part name '" + part.name + "' must be 1..64 of A-Z a-z 0-9 _ - .");
    if (!names.insert(part.name).second) c.Fail(p["name"], "part name '" + part.name + "' is used twice");
    if (!p["mesh"]) c.Fail(p, "part '" + part.name + "' needs a mesh");
    part.mesh = Absolute(c.dir, c.Str(p["mesh"], "mesh"));
    if (p["scale"]) {
      if (p["scale"].IsSequence()) {
        part.scale = c.Vec3(p["scale"], "scale");
        for (int i = 0; i < 3; ++i)
          if (!((*part.scale)[i] > 0)) c.Fail(p["scale"], "scale must be positive");
      } else {
        const double s = c.Positive(p["scale"], "scale");
        part.scale = Eigen::Vector3d::Constant(s);
      }
    }
    if (p["mass"] && p["density"]) c.Fail(p["density"], "part '" + part.name + "': give mass or density, not both");
    if (p["mass"]) part.mass_kg = c.Positive(p["mass"], "mass");
    if (p["density"]) part.density_kg_m3 = c.Positive(p["density"], "density");
    if (p["friction"]) {
      part.friction = c.Num(p["friction"], "friction");
      if (*part.friction < 0) c.Fail(p["friction"], "friction must not be negative");
    }
    if (p["grasps"]) {
      if (m.stages != BatchStages::kSimulate) c.Fail(p["grasps"], "grasps are read only with 'stages: simulate'");
      part.grasps = Absolute(c.dir, c.Str(p["grasps"], "grasps"));
    } else if (m.stages == BatchStages::kSimulate) {
      c.Fail(p, "part '" + part.name + "' needs grasps (a grasps.json) with 'stages: simulate'");
    }
    m.parts.push_back(std::move(part));
  }
  // the template (its own errors name it)
  const sim::Scene tmpl = sim::LoadScene(m.scene);
  if (!m.hand.empty()) base::CheckReadableFile(m.hand, 0, "a hand URDF");
  // the simulation options over the template's trial section, checked once for every item (the
  // parts change the target, not the trial section); an error names the manifest's key
  try {
    ResolveSimulation(tmpl, m.simulate);
  } catch (const base::InputError& e) {
    const base::InputError named =
        base::Renamed(e, {{field::kProtocol, "protocol"}, {field::kSamples, "robustness"}, {field::kMargin, "margin"}});
    throw named.source() == e.source() ? e : base::InputError(path, named.what());
  }
  const Eigen::Vector3d template_xyz = tmpl.target().X_WO.translation();
  // poses
  if (!root["poses"]) throw base::InputError(path, "missing key 'poses' (a list of {xyz, rpy_deg}, or {random: N})");
  const YAML::Node poses = root["poses"];
  if (poses.IsSequence()) {
    c.List(poses, "poses");
    for (const auto& p : poses) {
      c.Keys(p, "a pose", {"xyz", "rpy_deg"});
      BatchPose pose;
      pose.xyz_m = p["xyz"] ? c.Vec3(p["xyz"], "xyz") : template_xyz;
      if (p["rpy_deg"]) pose.rpy_deg = c.Vec3(p["rpy_deg"], "rpy_deg");
      m.poses.push_back(pose);
    }
  } else if (poses.IsMap()) {
    c.Keys(poses, "poses", {"random", "seed", "xyz", "position_jitter_m"});
    if (!poses["random"]) c.Fail(poses, "poses needs 'random: N' (or give a list of poses)");
    const int n = static_cast<int>(c.Int(poses["random"], "poses.random", 1, kMaxBatchItems));
    const uint64_t seed =
        poses["seed"] ? static_cast<uint64_t>(c.Int(poses["seed"], "poses.seed", 0, INT64_MAX)) : default_seed;
    const Eigen::Vector3d centre = poses["xyz"] ? c.Vec3(poses["xyz"], "poses.xyz") : template_xyz;
    const double jitter = poses["position_jitter_m"] ? c.Num(poses["position_jitter_m"], "position_jitter_m") : 0.0;
    if (jitter < 0 || jitter > 1) c.Fail(poses["position_jitter_m"], "position_jitter_m must be from 0 to 1 m");
    for (int i = 0; i < n; ++i) {
      // a uniform rotation (Shoemake's quaternion from three uniforms), the position in a cube
      uint64_t state = base::SplitMix64(seed ^ base::SplitMix64(0x62617463685f706full + static_cast<uint64_t>(i)));
      const double u1 = Uniform(state), u2 = Uniform(state), u3 = Uniform(state);
      const Eigen::Quaterniond q(std::sqrt(u1) * std::cos(2 * M_PI * u3), std::sqrt(1 - u1) * std::sin(2 * M_PI * u2),
                                 std::sqrt(1 - u1) * std::cos(2 * M_PI * u2), std::sqrt(u1) * std::sin(2 * M_PI * u3));
      BatchPose pose;
      for (int k = 0; k < 3; ++k) pose.xyz_m[k] = centre[k] + jitter * (2 * Uniform(state) - 1);
      pose.rpy_deg = base::RpyFromRotation(q.normalized().toRotationMatrix()) * (180.0 / M_PI);
      m.poses.push_back(pose);
    }
  } else {
    c.Fail(poses, "poses must be a list of {xyz, rpy_deg} or {random: N, seed: S}");
  }
  const double items = static_cast<double>(m.parts.size()) * m.poses.size() * m.seeds.size();
  if (items > kMaxBatchItems)
    throw base::InputError(path, "has " + base::FormatG(items) + " items (parts x poses x seeds), more than " +
                                     std::to_string(kMaxBatchItems));
  Hasher all;
  for (const BatchItem& item : BatchItems(m)) all.Add(item.input_hash);
  m.hash = all.Hex();
  return m;
}

std::vector<BatchItem> BatchItems(const BatchManifest& m) {
  // what every item shares: the settings and the template's and hand's content
  Hasher common;
  common.Add("graspsim batch item 1")
      .Add(BatchStagesName(m.stages))
      .Add(m.simulate.protocol ? sim::ToString(*m.simulate.protocol) : "")
      .Add(std::to_string(m.top))
      .Add(m.simulate.margin ? "margin" : "-")
      .Add("robustness " + std::to_string(m.simulate.samples.value_or(0)))
      .Add(FileContentToken(m.scene))
      .Add(FileContentToken(m.hand));
  std::vector<BatchItem> items;
  int index = 0;
  for (size_t p = 0; p < m.parts.size(); ++p) {
    const BatchPart& part = m.parts[p];
    Hasher ph = common;
    ph.Add(part.name).Add(FileContentToken(part.mesh)).Add(FileContentToken(part.grasps));
    ph.Add(part.scale ? base::FormatG(part.scale->x(), base::kRoundTripDigits) + " " +
                            base::FormatG(part.scale->y(), base::kRoundTripDigits) + " " +
                            base::FormatG(part.scale->z(), base::kRoundTripDigits)
                      : "-");
    ph.Add(part.mass_kg ? base::FormatG(*part.mass_kg, base::kRoundTripDigits) : "-")
        .Add(part.density_kg_m3 ? base::FormatG(*part.density_kg_m3, base::kRoundTripDigits) : "-");
    ph.Add(part.friction ? base::FormatG(*part.friction, base::kRoundTripDigits) : "-");
    for (size_t q = 0; q < m.poses.size(); ++q) {
      for (uint64_t seed : m.seeds) {
        BatchItem item;
        item.index = index++;
        item.part = static_cast<int>(p);
        item.pose = static_cast<int>(q);
        item.seed = seed;
        char id[160];
        std::snprintf(id, sizeof id, "%05d_%s_p%d_s%llu", item.index, part.name.c_str(), item.pose,
                      static_cast<unsigned long long>(seed));
        item.id = id;
        Hasher h = ph;
        const BatchPose& pose = m.poses[q];
        for (int k = 0; k < 3; ++k)
          h.Add(base::FormatG(pose.xyz_m[k], base::kRoundTripDigits))
              .Add(base::FormatG(pose.rpy_deg[k], base::kRoundTripDigits));
        h.Add(std::to_string(seed)).Add(item.id);
        item.input_hash = h.Hex();
        items.push_back(std::move(item));
      }
    }
  }
  return items;
}

std::string BatchItemScene(const BatchManifest& m, const BatchItem& item) {
  const sim::Scene loaded = sim::LoadScene(m.scene);
  YAML::Node root = YAML::Load(base::ReadFileToString(m.scene));
  const BatchPart& part = m.parts[item.part];
  const BatchPose& pose = m.poses[item.pose];
  // every path absolute: the item's scene lives elsewhere than the template
  root["hand"]["urdf"] = m.hand.empty() ? loaded.hand_urdf : m.hand;
  for (size_t i = 0; i < loaded.objects.size(); ++i)
    root["objects"][i]["mesh"] = fs::absolute(loaded.objects[i].mesh).lexically_normal().string();
  for (size_t i = 0; i < loaded.obstacles.size(); ++i)
    if (loaded.obstacles[i].kind == sim::SceneObstacle::kMesh)
      root["obstacles"][i]["mesh"] = fs::absolute(loaded.obstacles[i].mesh).lexically_normal().string();
  YAML::Node target = root["objects"][loaded.target_index];
  target["name"] = part.name;
  target["mesh"] = part.mesh;
  // the template's mass-property overrides belong to its own part
  target.remove("center_of_mass");
  target.remove("inertia");
  // scale, mass and density are the part's own (or the scene defaults: 1, density 1000), never the
  // template part's; friction is the part's or the template target's
  target.remove("scale");
  if (part.scale) {
    YAML::Node s(YAML::NodeType::Sequence);
    for (int k = 0; k < 3; ++k) s.push_back((*part.scale)[k]);
    s.SetStyle(YAML::EmitterStyle::Flow);
    target["scale"] = s;
  }
  target.remove("mass");
  target.remove("density");
  if (part.mass_kg) target["mass"] = *part.mass_kg;
  if (part.density_kg_m3) target["density"] = *part.density_kg_m3;
  if (part.friction) target["friction"] = *part.friction;
  YAML::Node xyz(YAML::NodeType::Sequence), rpy(YAML::NodeType::Sequence);
  for (int k = 0; k < 3; ++k) {
    xyz.push_back(pose.xyz_m[k]);
    rpy.push_back(pose.rpy_deg[k]);
  }
  xyz.SetStyle(YAML::EmitterStyle::Flow);
  rpy.SetStyle(YAML::EmitterStyle::Flow);
  YAML::Node p(YAML::NodeType::Map);
  p["xyz"] = xyz;
  p["rpy_deg"] = rpy;
  target["pose"] = p;
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << root;
  return "# graspsim batch item " + item.id + " of " + m.path + " (template " + m.scene + ")\n" +
         std::string(out.c_str()) + "\n";
}

std::pair<int, int> ParseShard(const std::string& text) {
  const auto slash = text.find('/');
  const auto digits = [](const std::string& s) {
    return !s.empty() && s.size() <= 6 && s.find_first_not_of("0123456789") == std::string::npos;
  };
  if (slash == std::string::npos || !digits(text.substr(0, slash)) || !digits(text.substr(slash + 1)))
    throw base::InputError("--shard", "must be I/N (the I-th of N shards, 0 <= I < N), got '" + text + "'");
  const int i = std::stoi(text.substr(0, slash)), n = std::stoi(text.substr(slash + 1));
  if (n < 1 || n > kMaxBatchShards)
    throw base::InputError("--shard", "the shard count must be from 1 to " + std::to_string(kMaxBatchShards) +
                                          ", got " + std::to_string(n));
  if (i >= n)
    throw base::InputError("--shard", "index " + std::to_string(i) + " is out of range for " + std::to_string(n) +
                                          " shards (0.." + std::to_string(n - 1) + ")");
  return {i, n};
}

std::pair<double, double> WilsonInterval(int k, int n) {
  if (n <= 0) return {0.0, 1.0};
  const double z = 1.959963984540054, p = static_cast<double>(k) / n, z2 = z * z;
  const double denom = 1 + z2 / n;
  const double centre = (p + z2 / (2.0 * n)) / denom;
  const double half = z / denom * std::sqrt(p * (1 - p) / n + z2 / (4.0 * n * n));
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) {
    if (c == '"') q += '"';
    q += c;
  }
  return q + "\"";
}

namespace {

// ---------------------------------------------------------------------------------------------
// one item

const char* kItemFile = "item.json";
const char* kDoneFile = "done.json";
const char* kBatchFile = "batch.json";

nlohmann::json TrialRow(const nlohmann::json& t) {
  nlohmann::json r;
  r["grasp"] = t["index"];
  r["outcome"] = t["outcome"];
  r["grasp_type"] = t["grasp_type"];
  r["width_m"] = t["grasp"].contains("width_m") ? t["grasp"]["width_m"] : nlohmann::json(nullptr);
  r["slip_m"] = std::max(t["max_slip_m"].get<double>(), t["max_slip_from_close_m"].get<double>());
  r["slip_rad"] = std::max(t["max_slip_rad"].get<double>(), t["max_slip_from_close_rad"].get<double>());
  r["min_normal_force_n"] = t["min_normal_force_n"];
  r["finger_forces_n"] = t["finger_forces_n"];
  r["margin_m_s2"] = t.contains("margin_m_s2") ? t["margin_m_s2"] : nlohmann::json(nullptr);
  r["robustness"] =
      t.contains("robustness") && t["robustness"].is_object() ? t["robustness"]["fraction"] : nlohmann::json(nullptr);
  r["failed_phase"] = t["failed_phase"];
  r["sim_seconds"] = t["sim_seconds"];
  r["wall_seconds"] = t["wall_seconds"];
  return r;
}

struct ItemContext {
  const BatchManifest* manifest;
  const BatchOptions* options;
  base::Diagnostics* diagnostics;
  int stage_threads = 1;
};

// runs the item's stages into `dir` (a fresh folder); returns item.json without the wall times of
// the batch itself
nlohmann::json RunItemStages(const ItemContext& ctx, const BatchItem& item, const std::string& scene_path,
                             const std::string& dir, base::Diagnostics& diag) {
  const BatchManifest& m = *ctx.manifest;
  nlohmann::json result;
  nlohmann::json trials_doc;
  std::string verdict;
  nlohmann::json alignment = nullptr;
  nlohmann::json stage_seconds = nlohmann::json::object();
  const auto t0 = Clock::now();
  if (m.stages == BatchStages::kRun) {
    RunOptions ro;
    ro.scene_path = scene_path;
    ro.out_dir = dir;
    ro.seed = item.seed;
    ro.threads = ctx.stage_threads;
    ro.top = m.top;
    ro.snapshots = false;
    ro.simulate = m.simulate;
    ro.wall_time = false;  // the item's stage files byte-identical to `graspsim run --no-wall-time`
    ro.cache_dir = ctx.options->cache_dir;
    ro.report_page = ctx.options->report_page;
    const RunSummary s = Run(ro, diag);
    verdict = VerdictName(s.verdict);
    const nlohmann::json& stages = s.report["stages"];
    if (stages.contains("align") && stages["align"].contains("error_translation_m")) {
      alignment = {{"converged", stages["align"]["converged"]},
                   {"translation_m", stages["align"]["error_translation_m"]},
                   {"rotation_deg", stages["align"]["error_rotation_deg"]},
                   {"within_tolerance", stages["align"]["within_tolerance"]}};
    } else if (s.verdict == Verdict::kObjectNotFound || s.verdict == Verdict::kObjectNotLocated) {
      alignment = {
          {"converged", false}, {"translation_m", nullptr}, {"rotation_deg", nullptr}, {"within_tolerance", false}};
    }
    if (fs::exists(dir + "/trials.json")) trials_doc = base::ReadJsonFile(dir + "/trials.json");
  } else {
    const sim::Scene scene = sim::LoadScene(scene_path);
    const auto world_model = sim::WorldModel::Compile(scene, &diag, sim::CompileOptions{ctx.options->cache_dir});
    const sim::WorldModel& world = *world_model;
    SimulateParams sp;
    sp.top = m.top > 0 ? m.top : 0;
    sp.options = m.simulate;
    sp.threads = ctx.stage_threads;
    sp.seed = item.seed;
    base::GraspSet grasps;
    std::string grasps_file;
    if (m.stages == BatchStages::kPlanSimulate) {
      // scan, then plan on the model placed at the TRUE pose (a perfect alignment), grasps in frame O
      auto ts = Clock::now();
      const sim::ScanParams scan_params = ScanParamsFromScene(scene, item.seed, ctx.stage_threads);
      const sim::ScanResult scan = Scan(world.target().mesh_O, scan_params, nullptr);
      SaveCloud(dir + "/model.pcd", scan.model);
      stage_seconds["scan"] = Since(ts);
      ts = Clock::now();
      Placement placement;
      placement.frames.X_WS = scene.work.X_WS;
      placement.frames.X_WO_true = scene.target().X_WO;
      placement.X_SM = scene.work.X_WS.inverse() * scene.target().X_WO;
      placement.converged = true;
      PlanStageParams pp;
      pp.planner.friction = world.planner_friction();
      pp.planner.top = m.top > 0 ? m.top : scene.planner.top;
      pp.planner.min_width_m = scene.planner.min_width_m;
      pp.planner.max_width_m = world.hand().max_opening_m();
      pp.planner.threads = ctx.stage_threads;
      pp.planner.seed = item.seed;
      pp.frame = "O";
      const PlanStageResult plan = Plan(scan.model, placement, pp);
      base::WriteJsonAtomic(dir + "/grasps.json", PlanToJson(plan, "model.pcd", false));
      stage_seconds["plan"] = Since(ts);
      grasps = plan.grasps;
      grasps_file = "grasps.json";
      if (!plan.grasps.graspable || plan.grasps.grasps.empty()) verdict = "not_graspable";
    } else {
      grasps = base::GraspSetFromJson(base::ReadJsonFile(m.parts[item.part].grasps), m.parts[item.part].grasps);
      grasps_file = m.parts[item.part].grasps;
      sp.top = m.top;
    }
    if (verdict.empty()) {
      const auto ts = Clock::now();
      const SimulateResult sim = Simulate(world, grasps, sp, grasps_file, nullptr);
      trials_doc = SimulateToJson(sim, world, grasps_file, false);
      base::WriteJsonAtomic(dir + "/trials.json", trials_doc);
      stage_seconds["simulate"] = Since(ts);
      // keep the trials' own wall times for the table
      for (size_t i = 0; i < sim.trials.size(); ++i)
        trials_doc["trials"][i]["wall_seconds"] = sim.trials[i].wall_seconds;
      verdict = sim.best_held >= 0 ? "held" : "none_held";
    }
  }
  if (m.stages == BatchStages::kRun && trials_doc.is_object()) {
    // run writes its trials without wall times (byte-identical files); the stage time is in the item
    for (auto& t : trials_doc["trials"]) t["wall_seconds"] = nullptr;
  }
  nlohmann::json rows = nlohmann::json::array();
  if (trials_doc.is_object())
    for (const auto& t : trials_doc["trials"]) rows.push_back(TrialRow(t));
  result["verdict"] = verdict;
  result["alignment"] = alignment;
  result["trials"] = rows;
  result["stage_wall_seconds"] = Since(t0);
  result["stages_wall_seconds"] = stage_seconds;
  return result;
}

void RemoveTree(const std::string& path) {
  std::error_code ec;
  fs::remove_all(path, ec);
}

void SyncDir(const std::string& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

// item.json of a complete, valid item folder, or null
nlohmann::json ReadCompleteItem(const std::string& folder, const BatchItem& item) {
  try {
    std::error_code ec;
    if (!fs::is_regular_file(folder + "/" + kDoneFile, ec)) return nullptr;
    const nlohmann::json done = base::ReadJsonFile(folder + "/" + kDoneFile);
    if (done.value("input_hash", "") != item.input_hash || done.value("id", "") != item.id) return nullptr;
    nlohmann::json j = base::ReadJsonFile(folder + "/" + kItemFile);
    if (j.value("input_hash", "") != item.input_hash) return nullptr;
    return j;
  } catch (const std::exception&) {
    return nullptr;
  }
}

nlohmann::json RunOneItem(const ItemContext& ctx, const BatchItem& item, const std::string& out_dir) {
  const BatchManifest& m = *ctx.manifest;
  const auto t0 = Clock::now();
  const std::string items_dir = out_dir + "/items";
  const std::string tmp = items_dir + "/.tmp-" + item.id + "-" + std::to_string(::getpid());
  const std::string final_dir = items_dir + "/" + item.id;
  RemoveTree(tmp);
  base::MakeDirectory(tmp);
  const BatchPart& part = m.parts[item.part];
  const BatchPose& pose = m.poses[item.pose];
  nlohmann::json j;
  j["id"] = item.id;
  j["index"] = item.index;
  j["part"] = part.name;
  j["pose"] = item.pose;
  j["xyz_m"] = {pose.xyz_m.x(), pose.xyz_m.y(), pose.xyz_m.z()};
  j["rpy_deg"] = {pose.rpy_deg.x(), pose.rpy_deg.y(), pose.rpy_deg.z()};
  j["seed"] = item.seed;
  j["input_hash"] = item.input_hash;
  j["manifest_hash"] = m.hash;
  j["stages"] = BatchStagesName(m.stages);
  // the item's warnings reach the batch's diagnostics, named by the item; its progress does not
  base::Diagnostics item_diag([&](base::Diagnostics::Kind kind, const std::string& line) {
    if (kind == base::Diagnostics::Kind::kWarning) ctx.diagnostics->Warning(item.id + ": " + line);
  });
  const std::string scene_path = out_dir + "/scenes/" + item.id + ".yaml";
  try {
    base::WriteFileAtomic(scene_path, BatchItemScene(m, item));
    j["scene"] = "scenes/" + item.id + ".yaml";
    j.update(RunItemStages(ctx, item, scene_path, tmp, item_diag));
    j["status"] = "ok";
    j["error"] = nullptr;
  } catch (const base::InputError& e) {
    j["status"] = "failed";
    j["error"] = e.what();
  } catch (const std::exception& e) {
    j["status"] = "failed";
    j["error"] = std::string("internal error: ") + e.what();
  }
  if (j["status"] == "failed") {
    j["verdict"] = "error";
    j["alignment"] = nullptr;
    j["trials"] = nlohmann::json::array();
    j["stages_wall_seconds"] = nlohmann::json::object();
  }
  j["wall_seconds"] = Since(t0);
  base::WriteJsonAtomic(tmp + "/" + kItemFile, j);
  // the marker last: a folder with it holds a whole item
  base::WriteJsonAtomic(tmp + "/" + kDoneFile, {{"id", item.id}, {"input_hash", item.input_hash}});
  SyncDir(tmp);
  RemoveTree(final_dir);  // an incomplete or outdated folder of an earlier run
  if (::rename(tmp.c_str(), final_dir.c_str()) != 0)
    throw base::InputError(final_dir, std::string("cannot move the item's folder into place: ") + std::strerror(errno));
  SyncDir(items_dir);
  return j;
}

// ---------------------------------------------------------------------------------------------
// the tables

std::string CsvNumber(const nlohmann::json& v, double scale = 1.0) {
  if (!v.is_number()) return "";
  return base::FormatG(v.get<double>() * scale);
}

std::string Tables(const std::vector<nlohmann::json>& items, bool wall_time) {
  // the finger columns: every finger name in the order first seen
  std::vector<std::string> fingers;
  for (const auto& it : items)
    for (const auto& t : it["trials"])
      for (const auto& [name, f] : t["finger_forces_n"].items())
        if (std::find(fingers.begin(), fingers.end(), name) == fingers.end()) fingers.push_back(name);
  std::ostringstream s;
  s << "item,part,pose,seed,x_m,y_m,z_m,roll_deg,pitch_deg,yaw_deg,status,verdict,grasp,outcome,grasp_type,width_mm,"
       "slip_mm,slip_deg,min_force_n";
  for (const auto& f : fingers) s << "," << CsvField("force_" + f + "_n");
  s << ",margin_m_s2,robustness,align_translation_mm,align_rotation_deg,align_within_tolerance,failed_phase,sim_"
       "seconds,"
       "wall_seconds,error\n";
  for (const auto& it : items) {
    std::ostringstream head;
    head << CsvField(it["id"].get<std::string>()) << "," << CsvField(it["part"].get<std::string>()) << ","
         << it["pose"].get<int>() << "," << it["seed"].get<uint64_t>();
    for (int k = 0; k < 3; ++k) head << "," << CsvNumber(it["xyz_m"][k]);
    for (int k = 0; k < 3; ++k) head << "," << CsvNumber(it["rpy_deg"][k]);
    head << "," << it["status"].get<std::string>() << "," << CsvField(it["verdict"].get<std::string>());
    const nlohmann::json& a = it["alignment"];
    std::string align_cols = ",,,";
    if (a.is_object())
      align_cols = "," + CsvNumber(a["translation_m"], 1000) + "," + CsvNumber(a["rotation_deg"]) + "," +
                   (a["within_tolerance"].get<bool>() ? "true" : "false");
    const std::string error = it["error"].is_string() ? CsvField(it["error"].get<std::string>()) : "";
    if (it["trials"].empty()) {
      // an item without trials (failed, not found, not graspable): one row saying so
      s << head.str() << ",,,,,,,";
      for (size_t f = 0; f < fingers.size(); ++f) s << ",";
      s << ",," << align_cols << ",,,";
      s << (wall_time ? CsvNumber(it["wall_seconds"]) : "") << "," << error << "\n";
      continue;
    }
    for (const auto& t : it["trials"]) {
      s << head.str() << "," << t["grasp"].get<int>() << "," << CsvField(t["outcome"].get<std::string>()) << ","
        << CsvField(t["grasp_type"].get<std::string>()) << "," << CsvNumber(t["width_m"], 1000) << ","
        << CsvNumber(t["slip_m"], 1000) << "," << CsvNumber(t["slip_rad"], 180 / M_PI) << ","
        << CsvNumber(t["min_normal_force_n"]);
      for (const auto& f : fingers)
        s << "," << (t["finger_forces_n"].contains(f) ? CsvNumber(t["finger_forces_n"][f]) : "");
      s << "," << CsvNumber(t["margin_m_s2"]) << "," << CsvNumber(t.value("robustness", nlohmann::json(nullptr)))
        << align_cols << "," << (t["failed_phase"].is_string() ? CsvField(t["failed_phase"].get<std::string>()) : "")
        << "," << CsvNumber(t["sim_seconds"]) << "," << (wall_time ? CsvNumber(t["wall_seconds"]) : "") << "," << error
        << "\n";
    }
  }
  return s.str();
}

struct Stats {
  int items = 0, items_ok = 0, items_failed = 0, trials = 0, held = 0, align_items = 0, align_ok = 0;
  std::map<std::string, int> verdicts;
  std::map<std::string, int> outcomes;
  double sim_seconds = 0.0, wall_seconds = 0.0;
  std::vector<std::string> errors;  // "<item>: <error>"
  void Add(const nlohmann::json& it) {
    ++items;
    if (it["status"] == "ok")
      ++items_ok;
    else {
      ++items_failed;
      errors.push_back(it["id"].get<std::string>() + ": " + it["error"].get<std::string>());
    }
    ++verdicts[it["verdict"].get<std::string>()];
    for (const auto& t : it["trials"]) {
      ++trials;
      held += t["outcome"] == "held";
      ++outcomes[t["outcome"].get<std::string>()];
      sim_seconds += t["sim_seconds"].get<double>();
    }
    if (it["alignment"].is_object()) {
      ++align_items;
      align_ok += it["alignment"]["within_tolerance"].get<bool>();
    }
    wall_seconds += it["wall_seconds"].get<double>();
  }
  nlohmann::json Json(bool wall_time, bool with_alignment) const {
    nlohmann::json j;
    j["items"] = items;
    j["items_ok"] = items_ok;
    j["items_failed"] = items_failed;
    j["verdicts"] = verdicts;
    j["trials"] = trials;
    j["held"] = held;
    j["held_rate"] = trials > 0 ? nlohmann::json(static_cast<double>(held) / trials) : nlohmann::json(nullptr);
    const auto [lo, hi] = WilsonInterval(held, trials);
    j["held_rate_ci95"] = trials > 0 ? nlohmann::json({lo, hi}) : nlohmann::json(nullptr);
    nlohmann::json oc = nlohmann::json::object();
    for (sim::Outcome o : sim::TrialOutcomes()) oc[sim::ToString(o)] = 0;
    for (const auto& [k, v] : outcomes) oc[k] = v;
    j["outcomes"] = oc;
    if (with_alignment)
      j["alignment"] = {{"items", align_items},
                        {"within_tolerance", align_ok},
                        {"rate", align_items > 0 ? nlohmann::json(static_cast<double>(align_ok) / align_items)
                                                 : nlohmann::json(nullptr)}};
    j["sim_seconds"] = std::round(sim_seconds * 1e6) / 1e6;  // simulated time: a sum of step counts x dt
    j["wall_seconds_items"] = wall_time ? nlohmann::json(wall_seconds) : nlohmann::json(nullptr);
    j["errors"] = errors;
    return j;
  }
};

int ExitCodeOf(const Stats& s) {
  if (s.items_failed > 0) return kBatchItemFailed;
  if (s.items == 0) return 0;  // a shard without items
  return s.verdicts.size() == 1 && s.verdicts.count("held") ? 0 : 3;
}

// writes results.csv and summary.json; the same bytes for the same items whatever the shards
BatchOutcome WriteTables(const BatchManifest& m, const std::vector<nlohmann::json>& items, const std::string& out_dir,
                         bool wall_time, int items_total) {
  Stats overall;
  std::vector<std::string> part_order;
  std::map<std::string, Stats> per_part;
  for (const auto& it : items) {
    overall.Add(it);
    const std::string part = it["part"];
    if (!per_part.count(part)) part_order.push_back(part);
    per_part[part].Add(it);
  }
  // parts in manifest order
  std::vector<std::string> order;
  for (const auto& p : m.parts)
    if (per_part.count(p.name)) order.push_back(p.name);
  const bool with_alignment = m.stages == BatchStages::kRun;
  nlohmann::json summary;
  summary["manifest_hash"] = m.hash;
  summary["stages"] = BatchStagesName(m.stages);
  summary["items_total"] = items_total;
  summary["overall"] = overall.Json(wall_time, with_alignment);
  nlohmann::json parts = nlohmann::json::array();
  for (const auto& name : order) {
    nlohmann::json pj = {{"part", name}};
    pj.update(per_part[name].Json(wall_time, with_alignment));
    parts.push_back(pj);
  }
  summary["parts"] = parts;
  base::WriteFileAtomic(out_dir + "/results.csv", Tables(items, wall_time));
  base::WriteJsonAtomic(out_dir + "/summary.json", summary);
  BatchOutcome out;
  out.items = overall.items;
  out.items_failed = overall.items_failed;
  out.items_negative = overall.items_ok - (overall.verdicts.count("held") ? overall.verdicts.at("held") : 0);
  out.trials = overall.trials;
  out.held = overall.held;
  out.exit_code = ExitCodeOf(overall);
  out.summary = summary;
  return out;
}

nlohmann::json BatchJson(const BatchManifest& m, const BatchOptions& o, const std::vector<BatchItem>& mine,
                         size_t total, bool complete) {
  nlohmann::json ids = nlohmann::json::array();
  for (const auto& it : mine) ids.push_back(it.id);
  return {{"manifest", m.path},
          {"manifest_hash", m.hash},
          {"stages", BatchStagesName(m.stages)},
          {"shard", {{"index", o.shard_index}, {"count", o.shard_count}}},
          {"items_total", total},
          {"items", ids},
          {"complete", complete}};
}

}  // namespace

BatchOutcome RunBatch(const BatchManifest& m, const BatchOptions& o, base::Diagnostics& diagnostics) {
  const auto t_start = Clock::now();
  const std::vector<BatchItem> all = BatchItems(m);
  std::vector<BatchItem> mine;
  for (const auto& it : all)
    if (it.index % o.shard_count == o.shard_index) mine.push_back(it);
  // an earlier batch in the folder must be this one (checked before anything is written)
  const std::string batch_file = o.out_dir + "/" + kBatchFile;
  std::error_code ec;
  if (fs::exists(batch_file, ec)) {
    nlohmann::json earlier;
    try {
      earlier = base::ReadJsonFile(batch_file);
    } catch (const std::exception&) {
      throw base::InputError(batch_file, "is not a batch file; use a new --out folder");
    }
    if (earlier.value("manifest_hash", "") != m.hash)
      throw base::InputError(batch_file, "holds the batch of another manifest (hash " +
                                             earlier.value("manifest_hash", "?") + ", this one " + m.hash +
                                             "); use a new --out folder");
    if (earlier["shard"].value("index", -1) != o.shard_index || earlier["shard"].value("count", -1) != o.shard_count)
      throw base::InputError(batch_file, "holds shard " + std::to_string(earlier["shard"].value("index", -1)) + "/" +
                                             std::to_string(earlier["shard"].value("count", -1)) + ", not " +
                                             std::to_string(o.shard_index) + "/" + std::to_string(o.shard_count));
  } else if (fs::exists(o.out_dir, ec) && !fs::is_directory(o.out_dir, ec)) {
    throw base::InputError(o.out_dir, "is not a folder");
  }
  base::MakeDirectory(o.out_dir);
  base::RunFolderLock lock(o.out_dir, &diagnostics);
  base::MakeDirectory(o.out_dir + "/items");
  base::MakeDirectory(o.out_dir + "/scenes");
  // temporaries of a killed batch (the lock says no other batch writes here):
  // item folders in the making, and the atomic writes of its own files
  for (const auto& e : fs::directory_iterator(o.out_dir + "/items", ec))
    if (e.path().filename().string().rfind(".tmp-", 0) == 0) RemoveTree(e.path().string());
  base::RemoveAllStaleTemporaries(o.out_dir);
  base::RemoveAllStaleTemporaries(o.out_dir + "/scenes");
  base::WriteJsonAtomic(batch_file, BatchJson(m, o, mine, all.size(), false));

  // the items complete from an earlier run
  std::vector<nlohmann::json> results(mine.size());
  std::vector<size_t> todo;
  int skipped = 0;
  for (size_t i = 0; i < mine.size(); ++i) {
    results[i] = ReadCompleteItem(o.out_dir + "/items/" + mine[i].id, mine[i]);
    if (results[i].is_null())
      todo.push_back(i);
    else
      ++skipped;
  }
  if (skipped > 0)
    diagnostics.Progress("batch", std::to_string(skipped) + " of " + std::to_string(mine.size()) +
                                      " items complete from an earlier run, skipped");
  const int workers = std::max(1, std::min<int>(o.threads, static_cast<int>(todo.size())));
  ItemContext ctx{&m, &o, &diagnostics, std::max(1, o.threads / workers)};
  std::atomic<size_t> next{0};
  std::mutex mu;
  size_t done = 0;
  long trials_done = 0;
  std::exception_ptr failure;
  const auto t_work = Clock::now();
  auto work = [&] {
    for (;;) {
      const size_t k = next.fetch_add(1);
      if (k >= todo.size()) return;
      {
        std::lock_guard<std::mutex> g(mu);
        if (failure) return;
      }
      nlohmann::json j;
      try {
        j = RunOneItem(ctx, mine[todo[k]], o.out_dir);
      } catch (...) {
        std::lock_guard<std::mutex> g(mu);
        if (!failure) failure = std::current_exception();
        return;
      }
      std::lock_guard<std::mutex> g(mu);
      results[todo[k]] = j;
      ++done;
      trials_done += static_cast<long>(j["trials"].size());
      const double elapsed = Since(t_work);
      const double rate = elapsed > 0 ? trials_done / elapsed : 0.0;
      const double left = elapsed / done * (todo.size() - done);
      char line[256];
      std::snprintf(line, sizeof line,
                    "%zu/%zu items done (%s: %s), %ld trials, %.2f trials/s; %.1f s elapsed, about %.0f s left",
                    skipped + done, mine.size(), mine[todo[k]].id.c_str(), j["verdict"].get<std::string>().c_str(),
                    trials_done, rate, elapsed, left);
      diagnostics.Progress("batch", line);
    }
  };
  std::vector<std::thread> pool;
  for (int w = 1; w < workers; ++w) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);

  BatchOutcome out = WriteTables(m, results, o.out_dir, o.wall_time, static_cast<int>(all.size()));
  if (o.index_page) base::WriteFileAtomic(o.out_dir + "/index.html", o.index_page(o.out_dir, results));
  out.items_skipped = skipped;
  nlohmann::json bj = BatchJson(m, o, mine, all.size(), true);
  bj["exit_code"] = out.exit_code;
  bj["wall_seconds"] = o.wall_time ? nlohmann::json(Since(t_start)) : nlohmann::json(nullptr);
  base::WriteJsonAtomic(batch_file, bj);
  return out;
}

BatchOutcome MergeBatches(const std::vector<std::string>& dirs, const std::string& out_dir, bool wall_time,
                          base::Diagnostics& diagnostics) {
  if (dirs.empty()) throw base::InputError("merge", "needs at least one batch folder");
  std::string hash, manifest_path;
  int count = -1;
  size_t total = 0;
  std::map<int, std::string> shards;  // index -> folder
  std::vector<nlohmann::json> items;
  for (const std::string& d : dirs) {
    const std::string f = d + "/" + kBatchFile;
    std::error_code ec;
    if (!fs::is_regular_file(f, ec)) throw base::InputError(f, "not found: " + d + " is not a batch folder");
    nlohmann::json b;
    try {
      b = base::ReadJsonFile(f);
    } catch (const std::exception& e) {
      throw base::InputError(f, "is not a batch file");
    }
    if (!b.value("complete", false)) throw base::InputError(f, "the shard is not complete (rerun its batch command)");
    const std::string h = b.value("manifest_hash", "");
    const int index = b["shard"].value("index", -1), n = b["shard"].value("count", -1);
    if (hash.empty()) {
      hash = h;
      count = n;
      total = b.value("items_total", size_t{0});
      manifest_path = b.value("manifest", "");
    } else if (h != hash) {
      throw base::InputError(f, "is a shard of another manifest (hash " + h + ", the first folder's " + hash + ")");
    } else if (n != count) {
      throw base::InputError(f, "is shard " + std::to_string(index) + "/" + std::to_string(n) +
                                    ", the first folder's count is " + std::to_string(count));
    }
    if (!shards.emplace(index, d).second)
      throw base::InputError(f, "shard " + std::to_string(index) + "/" + std::to_string(n) + " is given twice (also " +
                                    shards[index] + ")");
    for (const auto& id : b["items"]) {
      const std::string folder = d + "/items/" + id.get<std::string>();
      nlohmann::json j;
      try {
        j = base::ReadJsonFile(folder + "/" + kItemFile);
        const nlohmann::json done = base::ReadJsonFile(folder + "/" + kDoneFile);
        if (done.value("input_hash", "") != j.value("input_hash", "-") || j.value("manifest_hash", "") != hash)
          throw std::runtime_error("hash");
      } catch (const std::exception&) {
        throw base::InputError(folder, "the item is missing or incomplete (rerun the shard's batch command)");
      }
      items.push_back(std::move(j));
    }
  }
  std::string missing;
  for (int i = 0; i < count; ++i)
    if (!shards.count(i)) missing += (missing.empty() ? "" : ", ") + std::to_string(i);
  if (!missing.empty())
    throw base::InputError(dirs.front() + "/" + kBatchFile,
                           "shards missing of " + std::to_string(count) + ": " + missing);
  std::sort(items.begin(), items.end(), [](const nlohmann::json& a, const nlohmann::json& b) {
    return a["index"].get<int>() < b["index"].get<int>();
  });
  if (items.size() != total)
    throw base::InputError(dirs.front() + "/" + kBatchFile, "the shards hold " + std::to_string(items.size()) +
                                                                " items, the manifest " + std::to_string(total));
  // the manifest's parts (in its order) and stages, for the summary
  BatchManifest m;
  m.hash = hash;
  m.path = manifest_path;
  const std::string stages = items.empty() ? "plan+simulate" : items.front()["stages"].get<std::string>();
  m.stages = stages == "run"        ? BatchStages::kRun
             : stages == "simulate" ? BatchStages::kSimulate
                                    : BatchStages::kPlanSimulate;
  for (const auto& it : items) {
    const std::string p = it["part"];
    if (std::none_of(m.parts.begin(), m.parts.end(), [&](const BatchPart& bp) { return bp.name == p; }))
      m.parts.push_back(BatchPart{p, "", std::nullopt, std::nullopt, std::nullopt, std::nullopt, ""});
  }
  base::MakeDirectory(out_dir);
  BatchOutcome out = WriteTables(m, items, out_dir, wall_time, static_cast<int>(total));
  nlohmann::json bj = {{"manifest", manifest_path}, {"manifest_hash", hash}, {"stages", stages},
                       {"merged_shards", count},    {"items_total", total},  {"complete", true},
                       {"exit_code", out.exit_code}};
  base::WriteJsonAtomic(out_dir + "/merge.json", bj);
  diagnostics.Progress("merge", std::to_string(count) + " shards, " + std::to_string(items.size()) + " items, " +
                                    std::to_string(out.trials) + " trials joined");
  return out;
}

}  // namespace graspsim::pipeline
