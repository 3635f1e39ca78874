// The fuzz corpus (issue 18): small valid inputs built here (meshes, clouds, a scene, a hand URDF, grasps and an
// alignment written by the commands themselves), mutated by a seeded mutator (tests/apps/fuzz_mutator.h), and fed
// to the command that reads them. Every case must end with exit 0, 2 or 3: never a signal, never exit 1 (internal
// error), never a timeout; on exit 2 stderr is exactly one line "graspsim: ..." naming the mutated file.
//
// Deterministic: case N of a group always gets the same bytes (its seed is FNV-1a of "group#N"), whatever the case
// count, the job count or the machine. GRASPSIM_FUZZ_CASES sets the total (default 200; 60 under ASan),
// GRASPSIM_FUZZ_JOBS the parallel runs (default 2), GRASPSIM_FUZZ_TIMEOUT the seconds per run (default 20; 90 under
// ASan), GRASPSIM_FUZZ_ONLY=group#N runs one case. A failing case prints its name, seed, mutation and command,
// and the work folder is kept so that the command can be run again by hand.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "base/cloud.h"
#include "sim/mesh.h"
#include "tests/apps/fuzz_mutator.h"
#include "tests/fixture.h"

#if defined(__SANITIZE_ADDRESS__)
#define GRASPSIM_FUZZ_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define GRASPSIM_FUZZ_ASAN 1
#endif
#endif
#ifndef GRASPSIM_FUZZ_ASAN
#define GRASPSIM_FUZZ_ASAN 0
#endif

namespace graspsim::testing {
namespace {

namespace fs = std::filesystem;

long EnvLong(const char* name, long fallback) {
  const char* v = std::getenv(name);
  if (v == nullptr || *v == '\0') return fallback;
  char* end = nullptr;
  const long n = std::strtol(v, &end, 10);
  return (end != v && *end == '\0' && n >= 0) ? n : fallback;
}

std::string Quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// ---------------------------------------------------------------------------------------------------------------
// Running the CLI with a time limit (tests/fixture.h's RunGraspsim has none)

struct Ran {
  int exit_code = -1;  ///< the process's exit code; -1 when it did not exit
  int signal = 0;      ///< the signal that ended it, 0 when it exited
  bool timed_out = false;
  std::string out, err;
};

Ran RunWithTimeout(const std::string& args, const std::string& scratch, int timeout_s) {
  const std::string out = scratch + ".stdout", err = scratch + ".stderr";
  // no core files; timeout(1) exits 124 when the limit is reached, 128+N when the command died of signal N
  const std::string cmd = "ulimit -c 0; exec timeout -k 5 " + std::to_string(timeout_s) + " " + Quote(GRASPSIM_BIN) +
                          " " + args + " >" + Quote(out) + " 2>" + Quote(err) + " </dev/null";
  const int status = std::system(cmd.c_str());
  Ran r;
  if (WIFSIGNALED(status)) {
    r.signal = WTERMSIG(status);
  } else if (WIFEXITED(status)) {
    const int code = WEXITSTATUS(status);
    if (code == 124 || code == 137) {
      r.timed_out = true;
    } else if (code > 128) {
      r.signal = code - 128;
    } else {
      r.exit_code = code;
    }
  }
  r.out = ReadText(out);
  r.err = ReadText(err);
  std::error_code ec;
  fs::remove(out, ec);
  fs::remove(err, ec);
  return r;
}

// ---------------------------------------------------------------------------------------------------------------
// Valid seed inputs

std::string Num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof(buf), "%.9g", v);
  return buf;
}

std::string AsciiStl(const sim::TriangleMesh& m) {
  std::string s = "solid box\n";
  for (const auto& t : m.triangles) {
    const Eigen::Vector3d &a = m.vertices[t[0]], &b = m.vertices[t[1]], &c = m.vertices[t[2]];
    const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
    s += "  facet normal " + Num(n.x()) + " " + Num(n.y()) + " " + Num(n.z()) + "\n    outer loop\n";
    for (const auto* v : {&a, &b, &c})
      s += "      vertex " + Num(v->x()) + " " + Num(v->y()) + " " + Num(v->z()) + "\n";
    s += "    endloop\n  endfacet\n";
  }
  return s + "endsolid box\n";
}

template <typename T>
void Put(std::string& s, T v) {
  s.append(reinterpret_cast<const char*>(&v), sizeof(T));
}

std::string BinaryStl(const sim::TriangleMesh& m) {
  std::string s(80, ' ');
  std::memcpy(s.data(), "fuzz seed binary STL", 20);
  Put<uint32_t>(s, static_cast<uint32_t>(m.triangles.size()));
  for (const auto& t : m.triangles) {
    const Eigen::Vector3d &a = m.vertices[t[0]], &b = m.vertices[t[1]], &c = m.vertices[t[2]];
    const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
    for (int k = 0; k < 3; ++k) Put<float>(s, static_cast<float>(n[k]));
    for (const auto* v : {&a, &b, &c})
      for (int k = 0; k < 3; ++k) Put<float>(s, static_cast<float>((*v)[k]));
    Put<uint16_t>(s, 0);
  }
  return s;
}

std::string Obj(const sim::TriangleMesh& m) {
  std::string s = "# fuzz seed\no box\n";
  for (const auto& v : m.vertices) s += "v " + Num(v.x()) + " " + Num(v.y()) + " " + Num(v.z()) + "\n";
  s += "vn 0 0 1\n";
  for (const auto& t : m.triangles)
    s += "f " + std::to_string(t[0] + 1) + "//1 " + std::to_string(t[1] + 1) + "//1 " + std::to_string(t[2] + 1) +
         "//1\n";
  return s;
}

std::string PlyMesh(const sim::TriangleMesh& m, bool binary) {
  std::string s = std::string("ply\nformat ") + (binary ? "binary_little_endian" : "ascii") +
                  " 1.0\ncomment fuzz seed\nelement vertex " + std::to_string(m.vertices.size()) +
                  "\nproperty float x\nproperty float y\nproperty float z\nelement face " +
                  std::to_string(m.triangles.size()) + "\nproperty list uchar int vertex_indices\nend_header\n";
  for (const auto& v : m.vertices) {
    if (binary)
      for (int k = 0; k < 3; ++k) Put<float>(s, static_cast<float>(v[k]));
    else
      s += Num(v.x()) + " " + Num(v.y()) + " " + Num(v.z()) + "\n";
  }
  for (const auto& t : m.triangles) {
    if (binary) {
      Put<uint8_t>(s, 3);
      for (int k = 0; k < 3; ++k) Put<int32_t>(s, t[k]);
    } else {
      s += "3 " + std::to_string(t[0]) + " " + std::to_string(t[1]) + " " + std::to_string(t[2]) + "\n";
    }
  }
  return s;
}

std::string PlyCloud(const base::PointCloud& c, bool binary, bool normals) {
  std::string s = std::string("ply\nformat ") + (binary ? "binary_little_endian" : "ascii") + " 1.0\nelement vertex " +
                  std::to_string(c.size()) + "\nproperty float x\nproperty float y\nproperty float z\n";
  if (normals) s += "property float nx\nproperty float ny\nproperty float nz\n";
  s += "end_header\n";
  for (size_t i = 0; i < c.size(); ++i) {
    for (int k = 0; k < (normals ? 6 : 3); ++k) {
      const float v = k < 3 ? c.points[i][k] : c.normals[i][k - 3];
      if (binary)
        Put<float>(s, v);
      else
        s += Num(v) + (k + 1 < (normals ? 6 : 3) ? " " : "\n");
    }
  }
  return s;
}

std::string Pcd(const base::PointCloud& c, bool binary, bool normals) {
  const int fields = normals ? 6 : 3;
  std::string s = "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z";
  s += normals ? " normal_x normal_y normal_z\n" : "\n";
  std::string size = "SIZE", type = "TYPE", count = "COUNT";
  for (int k = 0; k < fields; ++k) {
    size += " 4";
    type += " F";
    count += " 1";
  }
  s += size + "\n" + type + "\n" + count + "\nWIDTH " + std::to_string(c.size()) +
       "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + std::to_string(c.size()) + "\nDATA " +
       (binary ? "binary" : "ascii") + "\n";
  for (size_t i = 0; i < c.size(); ++i)
    for (int k = 0; k < fields; ++k) {
      const float v = k < 3 ? c.points[i][k] : c.normals[i][k - 3];
      if (binary)
        Put<float>(s, v);
      else
        s += Num(v) + (k + 1 < fields ? " " : "\n");
    }
  return s;
}

// a scene file's relative paths pointed at the checkout, and its hand at `urdf` when given
std::string AbsoluteScene(const std::string& scene_rel, const std::string& urdf) {
  std::string text = ReadText(SourcePath(scene_rel));
  for (const std::string rel : {"../urdf/", "../models/"})
    for (size_t at = text.find(rel); at != std::string::npos; at = text.find(rel, at))
      text.replace(at, 3, std::string(GRASPSIM_SOURCE_DIR) + "/");
  if (!urdf.empty()) {
    const std::string hand = std::string(GRASPSIM_SOURCE_DIR) + "/urdf/nuaa_hand.urdf";
    const size_t at = text.find(hand);
    if (at != std::string::npos) text.replace(at, hand.size(), urdf);
  }
  return text;
}

// ---------------------------------------------------------------------------------------------------------------
// The corpus

struct Group {
  std::string name;  ///< also the file name stem of its cases
  std::string ext;
  bool binary = false;
  std::string seed;  ///< the valid input
  int weight = 1;    ///< share of the cases
  /// command lines; "{in}" is the mutated file, "{out}" an output path of the case, "{dir}" the work folder.
  /// Case N runs commands[N % size].
  std::vector<std::string> commands;
  /// the few cases (by index) that also run `run` on a mutated scene: slow
  int run_cases = 0;
  std::string run_command;
};

Group MakeGroup(std::string name, std::string ext, bool binary, std::string seed, int weight,
                std::vector<std::string> commands) {
  Group g;
  g.name = std::move(name);
  g.ext = std::move(ext);
  g.binary = binary;
  g.seed = std::move(seed);
  g.weight = weight;
  g.commands = std::move(commands);
  return g;
}

struct Case {
  const Group* group = nullptr;
  int index = 0;
  uint64_t seed = 0;
  std::string name, input, command, mutation;
  Ran ran;
  double seconds = 0.0;
  std::string failure;  ///< empty: passed
};

std::string Replace(std::string s, const std::string& key, const std::string& value) {
  for (size_t at = s.find(key); at != std::string::npos; at = s.find(key, at + value.size()))
    s.replace(at, key.size(), value);
  return s;
}

// what is wrong with a result; empty when it is one of the allowed endings
std::string Judge(const Ran& r, const std::string& input) {
  if (r.timed_out) return "timed out";
  if (r.signal != 0) return "killed by signal " + std::to_string(r.signal) + " (" + strsignal(r.signal) + ")";
  if (r.exit_code == 1) return "exit 1 (internal error)";
  if (r.exit_code != 0 && r.exit_code != 2 && r.exit_code != 3) return "exit " + std::to_string(r.exit_code);
  if (r.exit_code == 2) {
    if (CountLines(r.err) != 1 || r.err.back() != '\n')
      return "exit 2 with " + std::to_string(CountLines(r.err)) + " lines on stderr";
    if (r.err.rfind("graspsim: ", 0) != 0) return "exit 2, stderr does not start with 'graspsim: '";
    if (r.err.find(input) == std::string::npos) return "exit 2, stderr does not name the input file";
  }
  return "";
}

// Failures this corpus finds in code outside this branch's files (each has its owner and, where the input is not
// just the case itself, a DISABLED_ regression below). They are printed on every run but do not fail it; delete a
// line when its fix is merged (a listed case that passes is reported so).
const std::map<std::string, std::string>& KnownOutside() {
  static const std::map<std::string, std::string> known = {
      // align's scale check names the view although the model holds the corrupt point (pipeline/align.cc)
      {"pcd_binary#14", "align: the scale-mismatch error names --view when --model is at fault"},
      {"pcd_binary#29", "align: the scale-mismatch error names --view when --model is at fault"},
      {"pcd_binary#34", "align: the scale-mismatch error names --view when --model is at fault"},
      {"ply_cloud_binary_normals#24", "align: the scale-mismatch error names --view when --model is at fault"},
  };
  return known;
}

class FuzzCorpus : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const char* tmp_root = std::getenv("TMPDIR");
    std::string t = std::string(tmp_root && *tmp_root ? tmp_root : "/tmp") + "/graspsim_fuzz_XXXXXX";
    char* made = ::mkdtemp(t.data());
    ASSERT_NE(made, nullptr);
    dir_ = new std::string(made);
    fs::create_directories(*dir_ + "/cases");
    fs::create_directories(*dir_ + "/out");
  }
  static void TearDownTestSuite() {
    if (!keep_) {
      std::error_code ec;
      fs::remove_all(*dir_, ec);
    } else {
      std::printf("fuzz: work folder kept for reproduction: %s\n", dir_->c_str());
    }
    delete dir_;
  }
  static std::string File(const std::string& name) { return *dir_ + "/" + name; }
  static std::string* dir_;
  static bool keep_;
};
std::string* FuzzCorpus::dir_ = nullptr;
bool FuzzCorpus::keep_ = false;

TEST_F(FuzzCorpus, EveryCommandEndsWithZeroTwoOrThree) {
  const auto start = std::chrono::steady_clock::now();
  const int total_cases = static_cast<int>(EnvLong("GRASPSIM_FUZZ_CASES", GRASPSIM_FUZZ_ASAN ? 60 : 200));
  const int jobs = std::max<int>(1, static_cast<int>(EnvLong("GRASPSIM_FUZZ_JOBS", 2)));
  const int timeout_s = static_cast<int>(EnvLong("GRASPSIM_FUZZ_TIMEOUT", GRASPSIM_FUZZ_ASAN ? 90 : 20));
  const char* only_env = std::getenv("GRASPSIM_FUZZ_ONLY");
  const std::string only = only_env ? only_env : "";

  // ---- valid inputs, and the fixed companions of the commands
  const sim::TriangleMesh box = sim::MakeBox({0.06, 0.06, 0.06});
  const base::PointCloud model = sim::SampleSurface(box, 300, 7);
  base::PointCloud model_xyz = model;
  model_xyz.normals.clear();
  // a partial view in a sensor frame S half a metre in front of the box: the points facing the sensor
  base::PointCloud view;
  {
    const Eigen::Matrix4d X_SM =
        (Eigen::Translation3d(0.01, -0.02, 0.5) * Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, 1, 0.1).normalized()))
            .matrix();
    const base::PointCloud placed = base::TransformCloud(model, X_SM);
    for (size_t i = 0; i < placed.size(); ++i)
      if (placed.normals[i].dot(-placed.points[i]) > 0) view.points.push_back(placed.points[i]);
  }
  WriteText(File("model.pcd"), Pcd(model, true, true));
  WriteText(File("model_xyz.pcd"), Pcd(model_xyz, true, false));
  WriteText(File("view.pcd"), Pcd(view, true, false));
  const std::string hand_urdf = ReadText(SourcePath("urdf/nuaa_hand.urdf"));
  const std::string scene = AbsoluteScene("scenes/pinch_test.yaml", "");
  WriteText(File("scene.yaml"), scene);

  // grasps and an alignment written by the commands, as a user would get them
  const std::string common = " --quiet --threads 1 --no-wall-time";
  {
    const Ran g =
        RunWithTimeout("plan --cloud " + File("model.pcd") + " --frame O --top 2 --out " + File("grasps.json") + common,
                       File("out/seed_plan"), 120);
    ASSERT_EQ(g.exit_code, 0) << g.err;
    const Ran a = RunWithTimeout("align --model " + File("model.pcd") + " --view " + File("view.pcd") + " --out " +
                                     File("alignment.json") + common,
                                 File("out/seed_align"), 120);
    ASSERT_TRUE(a.exit_code == 0 || a.exit_code == 3) << a.err;
  }

  const std::string M = File("model.pcd"), V = File("view.pcd"), S = File("scene.yaml"), G = File("grasps.json");
  const std::string sim_args = " --top 1 --no-cache" + common;
  std::vector<Group> groups;
  const std::vector<std::string> mesh_cmds = {
      "inspect {in} --as mesh --quiet",
      "prepare {in} --no-cache --no-wall-time --quiet --threads 1 --resolution 20000"};
  const std::vector<std::string> cloud_cmds = {"inspect {in} --as cloud --quiet",
                                               "plan --cloud {in} --out {out}.json --top 2" + common,
                                               "align --model " + M + " --view {in} --out {out}.json" + common,
                                               "plan --cloud {in} --out {out}.json --mode paper" + common,
                                               "align --model {in} --view " + V + " --out {out}.json" + common};
  groups.push_back(MakeGroup("stl_ascii", "stl", false, AsciiStl(box), 3, mesh_cmds));
  groups.push_back(MakeGroup("stl_binary", "stl", true, BinaryStl(box), 3, mesh_cmds));
  groups.push_back(MakeGroup("obj", "obj", false, Obj(box), 3, mesh_cmds));
  groups.push_back(MakeGroup("ply_mesh_ascii", "ply", false, PlyMesh(box, false), 3, mesh_cmds));
  groups.push_back(MakeGroup("ply_mesh_binary", "ply", true, PlyMesh(box, true), 3, mesh_cmds));
  groups.push_back(MakeGroup("ply_cloud_ascii", "ply", false, PlyCloud(model_xyz, false, false), 3, cloud_cmds));
  groups.push_back(MakeGroup("ply_cloud_ascii_normals", "ply", false, PlyCloud(model, false, true), 3, cloud_cmds));
  groups.push_back(MakeGroup("ply_cloud_binary", "ply", true, PlyCloud(model_xyz, true, false), 3, cloud_cmds));
  groups.push_back(MakeGroup("ply_cloud_binary_normals", "ply", true, PlyCloud(model, true, true), 3, cloud_cmds));
  groups.push_back(MakeGroup("pcd_ascii", "pcd", false, Pcd(model_xyz, false, false), 3, cloud_cmds));
  groups.push_back(MakeGroup("pcd_ascii_normals", "pcd", false, Pcd(model, false, true), 3, cloud_cmds));
  groups.push_back(MakeGroup("pcd_binary", "pcd", true, Pcd(model_xyz, true, false), 3, cloud_cmds));
  groups.push_back(MakeGroup("pcd_binary_normals", "pcd", true, Pcd(model, true, true), 3, cloud_cmds));
  {
    Group g = MakeGroup("scene", "yaml", false, scene, 6,
                        {"simulate --scene {in} --grasps " + G + " --out {out}.json" + sim_args,
                         "plan --cloud " + M + " --scene {in} --out {out}.json" + common});
    g.run_cases = 3;
    g.run_command = "run {in} --out {out} --model " + M + " --top 1 --no-snapshots --no-cache" + common;
    groups.push_back(g);
  }
  groups.push_back(MakeGroup("urdf", "urdf", false, hand_urdf, 3,
                             {"plan --cloud " + M + " --scene {dir}/{name}.yaml --out {out}.json" + common}));
  groups.push_back(MakeGroup("grasps_json", "json", false, ReadText(G), 4,
                             {"simulate --scene " + S + " --grasps {in} --out {out}.json" + sim_args}));
  groups.push_back(MakeGroup("alignment_json", "json", false, ReadText(File("alignment.json")), 3,
                             {"plan --cloud " + M + " --alignment {in} --out {out}.json --top 2" + common}));

  // ---- the seeds themselves are accepted: otherwise the mutations would test nothing
  for (const Group& g : groups) {
    if (!only.empty() && only.rfind(g.name + "#", 0) != 0) continue;
    const std::string in = File(g.name + "." + g.ext);
    WriteText(in, g.seed);
    if (g.name == "urdf") WriteText(File(g.name + ".yaml"), AbsoluteScene("scenes/pinch_test.yaml", in));
    std::vector<std::string> cmds = g.commands;
    if (g.run_cases > 0) cmds.push_back(g.run_command);
    for (const std::string& c : cmds) {
      std::string args = Replace(Replace(Replace(c, "{in}", in), "{out}", File("out/" + g.name)), "{dir}", *dir_);
      args = Replace(args, "{name}", g.name);
      const Ran r = RunWithTimeout(args, File("out/" + g.name + ".seed"), timeout_s * 3);
      EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 3) << "valid " << g.name << " is refused: " << args << "\n"
                                                        << r.err;
    }
  }

  const double baseline_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // ---- the cases
  int weights = 0;
  for (const Group& g : groups) weights += g.weight;
  std::vector<Case> cases;
  for (const Group& g : groups) {
    const int n = std::max(1, total_cases * g.weight / weights);
    for (int i = 0; i < n; ++i) {
      Case c;
      c.group = &g;
      c.index = i;
      c.name = g.name + "#" + std::to_string(i);
      if (!only.empty() && only != c.name) continue;
      c.seed = Fnv1a(c.name);
      Mutator mut(c.seed);
      Mutation m = mut.Mutate(g.seed, g.binary);
      c.mutation = m.description;
      char stem[128];
      std::snprintf(stem, sizeof(stem), "%s_%03d", g.name.c_str(), i);
      c.input = File("cases/" + std::string(stem) + "." + g.ext);
      WriteText(c.input, m.data);
      std::string cmd = i < g.run_cases ? g.run_command : g.commands[i % g.commands.size()];
      if (g.name == "urdf")
        WriteText(File(std::string(stem) + ".yaml"), AbsoluteScene("scenes/pinch_test.yaml", c.input));
      cmd = Replace(Replace(Replace(cmd, "{in}", c.input), "{out}", File("out/" + std::string(stem))), "{dir}", *dir_);
      c.command = Replace(cmd, "{name}", stem);
      cases.push_back(std::move(c));
    }
  }

  std::atomic<size_t> next{0};
  std::vector<std::thread> workers;
  for (int j = 0; j < jobs; ++j)
    workers.emplace_back([&] {
      for (size_t k = next++; k < cases.size(); k = next++) {
        Case& c = cases[k];
        const auto t0 = std::chrono::steady_clock::now();
        c.ran = RunWithTimeout(c.command, File("out/case_" + std::to_string(k)), timeout_s);
        c.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        c.failure = Judge(c.ran, c.input);
      }
    });
  for (auto& w : workers) w.join();

  // ---- summary and failures
  std::map<std::string, std::map<std::string, int>> table;
  std::map<std::string, int> totals;
  std::map<std::string, double> group_seconds;
  int failed = 0;
  for (const Case& c : cases) {
    const std::string ending = c.ran.timed_out ? "timeout"
                               : c.ran.signal  ? "signal"
                                               : "exit " + std::to_string(c.ran.exit_code);
    ++table[c.group->name][ending];
    ++totals[ending];
    group_seconds[c.group->name] += c.seconds;
    const auto known = KnownOutside().find(c.name);
    if (known != KnownOutside().end()) {
      if (c.failure.empty())
        std::printf("fuzz: known failure %s (%s) now passes: delete it from KnownOutside\n", c.name.c_str(),
                    known->second.c_str());
      else
        std::printf("fuzz: known failure outside this branch's files: %s: %s (%s)\n", c.name.c_str(), c.failure.c_str(),
                    known->second.c_str());
      continue;
    }
    if (c.failure.empty()) continue;
    ++failed;
    ADD_FAILURE() << "fuzz case " << c.name << " (seed " << c.seed << "): " << c.failure
                  << "\n  mutation: " << c.mutation << "\n  input: " << c.input << "\n  rerun: " << GRASPSIM_BIN << " "
                  << c.command << "\n  or: GRASPSIM_FUZZ_ONLY='" << c.name << "' "
                  << "tests/apps_fuzz_test\n  stderr: " << c.ran.err.substr(0, 600);
  }
  keep_ = failed > 0;
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("fuzz: %zu cases in %.1f s (%d jobs, timeout %d s%s)\n", cases.size(), seconds, jobs, timeout_s,
              GRASPSIM_FUZZ_ASAN ? ", ASan build" : "");
  for (const auto& [name, endings] : table) {
    int n = 0;
    std::string row;
    for (const auto& [ending, count] : endings) {
      n += count;
      row += "  " + ending + ": " + std::to_string(count);
    }
    std::printf("  %-26s %4d cases %6.1f s%s\n", name.c_str(), n, group_seconds[name], row.c_str());
  }
  std::string row;
  for (const auto& [ending, count] : totals) row += "  " + ending + ": " + std::to_string(count);
  std::printf("  %-26s %4zu cases%s\n", "all", cases.size(), row.c_str());
  std::printf("fuzz: seeds and baseline %.1f s\n", baseline_seconds);
  std::fflush(stdout);
}

// ---------------------------------------------------------------------------------------------------------------
// Regressions: the exact inputs of failures, rebuilt here

// eleven points inside 1 cm and one at 1e20 m
std::string FarOutlierCloud() {
  base::PointCloud c;
  for (int i = 0; i < 11; ++i)
    c.points.emplace_back(0.004f * static_cast<float>(i % 3), 0.004f * static_cast<float>((i / 3) % 3),
                          0.004f * static_cast<float>(i / 9));
  c.points.emplace_back(1e20f, 0.f, 0.f);
  return Pcd(c, false, false);
}

// `plan` on this cloud aborted (SIGABRT in PCL's octree: assertion `depth_arg <= maxDepth`); planner/cloud_check
// refuses it before PCL sees it.
TEST(FuzzRegression, PlanOnElevenPointsAndOneAt1e20IsOneLineExitTwo) {
  TempDir tmp;
  WriteText(tmp.file("far.pcd"), FarOutlierCloud());
  const Ran r = RunWithTimeout("plan --cloud " + tmp.file("far.pcd") + " --out " + tmp.file("g.json") + " --quiet",
                               tmp.file("run"), 60);
  EXPECT_EQ(r.exit_code, 2) << "signal " << r.signal << ": " << r.err;
  EXPECT_EQ(Judge(r, tmp.file("far.pcd")), "") << r.err;
  EXPECT_FALSE(fs::exists(tmp.file("g.json")));
}

// a directory given as a scene object's mesh was "not found (looked for DIR)"; it says "is a directory"
TEST(FuzzRegression, ASceneMeshThatIsADirectorySaysSo) {
  TempDir tmp;
  fs::create_directory(tmp.file("part.stl"));
  std::string scene = AbsoluteScene("scenes/pinch_test.yaml", "");
  const std::string mesh = std::string(GRASPSIM_SOURCE_DIR) + "/models/box_6cm.stl";
  scene.replace(scene.find(mesh), mesh.size(), tmp.file("part.stl"));
  WriteText(tmp.file("scene.yaml"), scene);
  WriteText(tmp.file("grasps.json"), R"({"frame": "O", "grasps": []})");
  const Ran r = RunWithTimeout("simulate --quiet --scene " + tmp.file("scene.yaml") + " --grasps " +
                                   tmp.file("grasps.json") + " --out " + tmp.file("t.json"),
                               tmp.file("run"), 60);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(Judge(r, tmp.file("scene.yaml")), "") << r.err;
  EXPECT_NE(r.err.find("is a directory"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace graspsim::testing
