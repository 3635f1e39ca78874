// The batch manifest (docs/batch.md): reading and checking it, its items and their scenes, shards.
#include "pipeline/batch.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <sstream>
#include <utility>
#include <vector>

#include "base/enum_names.h"
#include "base/error.h"
#include "base/format.h"
#include "base/hash.h"
#include "base/io.h"
#include "base/pose.h"
#include "base/seed.h"
#include "pipeline/simulate.h"
#include "sim/mesh.h"
#include "sim/robustness.h"
#include "sim/scene.h"
#include "sim/urdf_model.h"
#include "sim/yaml_check.h"

namespace graspsim::pipeline {

namespace fs = std::filesystem;

namespace {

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

std::optional<BatchStages> BatchStagesFromName(const std::string& name) {
  return base::ValueOf(kBatchStagesNames, name);
}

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
         {"scene", "hand", "stages", "protocol", "top", "margin", "robustness", "pictures", "timeline", "seeds",
          "poses", "parts"});
  BatchManifest m;
  m.path = path;
  m.default_seed = default_seed;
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
  // items record no timeline unless the manifest asks (about 0.1 MB per trial in trials.json)
  m.simulate.timeline_dt_s = 0.0;
  if (root["timeline"]) {
    m.simulate.timeline_dt_s = c.Num(root["timeline"], "timeline");
    if (!(m.simulate.timeline_dt_s >= 0.0))
      c.Fail(root["timeline"], "timeline must be >= 0 (seconds of simulated time between samples; 0: none)");
  }
  if (root["pictures"]) {
    const std::string s = c.Str(root["pictures"], "pictures");
    if (s != "true" && s != "false") c.Fail(root["pictures"], "pictures must be true or false");
    m.pictures = s == "true";
    if (m.pictures && m.stages != BatchStages::kRun) c.Fail(root["pictures"], "pictures needs stages: run");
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
  // every file an item reads, with where the manifest names it: checked together below, before any
  // item runs (a misspelt path is found at once, with every other, not when its item's turn comes)
  struct NamedInput {
    YAML::Node node;
    std::string part, file;
    bool mesh = true;
  };
  std::vector<NamedInput> inputs;
  for (const auto& p : root["parts"]) {
    c.Keys(p, "a part", {"name", "mesh", "scale", "origin", "mass", "density", "friction", "grasps"});
    BatchPart part;
    if (!p["name"]) c.Fail(p, "a part needs a name");
    part.name = c.Str(p["name"], "name");
    if (!ValidPartName(part.name))
      c.Fail(p["name"], "part name '" + part.name + "' must be 1..64 of A-Z a-z 0-9 _ - .");
    if (!names.insert(part.name).second) c.Fail(p["name"], "part name '" + part.name + "' is used twice");
    if (!p["mesh"]) c.Fail(p, "part '" + part.name + "' needs a mesh");
    part.mesh = Absolute(c.dir, c.Str(p["mesh"], "mesh"));
    inputs.push_back({p["mesh"], part.name, part.mesh, true});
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
    if (p["origin"]) {
      part.origin = c.Str(p["origin"], "origin");
      if (part.origin != "file" && part.origin != "bbox" && part.origin != "centroid")
        c.Fail(p["origin"],
               "part '" + part.name + "': unknown origin '" + part.origin + "' (use file, bbox or centroid)");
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
      inputs.push_back({p["grasps"], part.name, part.grasps, false});
    } else if (m.stages == BatchStages::kSimulate) {
      c.Fail(p, "part '" + part.name + "' needs grasps (a grasps.json) with 'stages: simulate'");
    }
    m.parts.push_back(std::move(part));
  }
  // the template (its own errors name it)
  const sim::Scene tmpl = sim::LoadScene(m.scene);
  m.template_top = tmpl.planner.top;
  std::vector<std::pair<std::string, std::string>> problems;  // where the manifest names it, what is wrong
  // the hand every item uses, read whole (its bounds, every mesh it names; sim::LoadUrdf)
  try {
    sim::LoadUrdf(m.hand.empty() ? tmpl.hand_urdf : m.hand);
  } catch (const base::InputError& e) {
    problems.emplace_back(m.hand.empty() ? m.scene : c.Where(root["hand"]), std::string("hand: ") + e.what());
  }
  for (const NamedInput& in : inputs) {
    try {
      if (in.mesh)
        sim::CheckMeshFile(in.file);
      else
        base::CheckReadableFile(in.file, base::kMaxSceneInputBytes, "a grasps file");
    } catch (const base::InputError& e) {
      problems.emplace_back(c.Where(in.node), "part '" + in.part + "': " + e.what());
    }
  }
  if (problems.size() == 1) throw base::InputError(problems.front().first, problems.front().second);
  if (!problems.empty()) {
    std::string list;
    for (const auto& [where, what] : problems) list += (list.empty() ? "" : "; ") + where + ": " + what;
    throw base::InputError(path,
                           std::to_string(problems.size()) + " inputs fail their check, no item was run: " + list);
  }
  // the simulation options over the template's trial section, checked once for every item (the
  // parts change the target, not the trial section); an error names the manifest's key
  try {
    ResolveSimulation(tmpl, m.simulate);
  } catch (const base::InputError& e) {
    const base::InputError named = base::Renamed(e, {{field::kProtocol, "protocol"},
                                                     {field::kSamples, "robustness"},
                                                     {field::kMargin, "margin"},
                                                     {field::kTimelineDt, "timeline"}});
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
      .Add("timeline " + std::to_string(m.simulate.timeline_dt_s))
      .Add(FileContentToken(m.scene))
      .Add(FileContentToken(m.hand));
  // a hand description file: the URDF it names is part of the hand too
  if (!m.hand.empty() && sim::IsHandDescriptionFile(m.hand)) common.Add(FileContentToken(sim::LoadUrdf(m.hand).source));
  if (m.pictures) common.Add("pictures 320x240");  // (absent: the hashes of manifests before the key)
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
    if (!part.origin.empty()) ph.Add("origin " + part.origin);  // (absent: the hashes of manifests before the key)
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
  target.remove("origin");
  if (!part.origin.empty()) target["origin"] = part.origin;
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

}  // namespace graspsim::pipeline
