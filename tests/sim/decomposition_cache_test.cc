// The decomposition cache: a second decomposition of the same mesh and params is read, not computed;
// another parameter, scale or volume misses; corrupt, truncated, wrong-key and stale-format entries are
// detected and rebuilt; an unusable folder falls back to no cache with one warning; two processes
// decomposing the same mesh into one empty folder at once both succeed and leave one valid entry.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>

#include "base/diagnostics.h"
#include "base/io.h"
#include "sim/collision_shapes.h"
#include "sim/decomposition_cache.h"
#include "sim/mesh.h"

namespace graspsim::sim {
namespace {

namespace fs = std::filesystem;

// a U (concave): 60 mm wide, 50 mm tall, 15 mm walls, 20 mm thick
TriangleMesh MakeU(double scale = 1.0) {
  const double w = 0.06 * scale, h = 0.05 * scale, t = 0.015 * scale;
  const std::vector<Eigen::Vector2d> outline = {{0, 0}, {w, 0}, {w, h}, {w - t, h}, {w - t, t}, {t, t}, {t, h}, {0, h}};
  return MakeExtrusion(outline, Eigen::Vector2d(w / 2, t / 2), 0.02 * scale, 3, 2);
}
double Volume(const TriangleMesh& m) { return ComputeMassProperties(m, 1000)->volume_m3; }

// coarse voxels keep each V-HACD run short; the cache does not care about the params' values
DecompositionParams Fast() {
  DecompositionParams p;
  p.resolution = 10000;
  return p;
}

class CacheTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/graspsim-decomp-test-XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    root_ = tmpl;
    dir_ = root_ + "/cache";  // created by the first write
  }
  void TearDown() override { fs::remove_all(root_); }

  std::vector<std::string> Entries() const {
    std::vector<std::string> out;
    if (!fs::exists(dir_)) return out;
    for (const auto& e : fs::directory_iterator(dir_)) out.push_back(e.path().filename().string());
    std::sort(out.begin(), out.end());
    return out;
  }
  std::string EntryPath(const TriangleMesh& m, const DecompositionParams& p = Fast()) const {
    return DecompositionEntryPath(dir_, MakeDecompositionKey(m, Volume(m), p));
  }

  std::string root_, dir_;
};

bool SameParts(const ConvexDecomposition& a, const ConvexDecomposition& b) {
  return a.parts == b.parts && a.method == b.method && a.convex == b.convex &&
         a.hull_volume_ratio == b.hull_volume_ratio && a.parts_volume_ratio == b.parts_volume_ratio &&
         a.max_mesh_to_hulls_m == b.max_mesh_to_hulls_m && a.max_hulls_to_mesh_m == b.max_hulls_to_mesh_m;
}

TEST_F(CacheTest, SecondDecompositionComesFromTheCache) {
  const TriangleMesh u = MakeU();
  const long hits0 = DecompositionCacheHits(), computed0 = DecompositionsComputed(), calls0 = DecomposeConvexCount();
  base::Diagnostics diag;
  const ConvexDecomposition first = DecomposeConvex(u, Volume(u), Fast(), dir_, &diag);
  EXPECT_FALSE(first.from_cache);
  EXPECT_EQ(first.method, "vhacd");
  const ConvexDecomposition second = DecomposeConvex(u, Volume(u), Fast(), dir_, &diag);
  EXPECT_TRUE(second.from_cache);
  EXPECT_EQ(DecompositionsComputed() - computed0, 1);
  EXPECT_EQ(DecompositionCacheHits() - hits0, 1);
  EXPECT_EQ(DecomposeConvexCount() - calls0, 2);
  EXPECT_TRUE(SameParts(first, second));
  EXPECT_TRUE(diag.warnings().empty());
  EXPECT_EQ(Entries(), std::vector<std::string>{fs::path(EntryPath(u)).filename().string()});
  EXPECT_EQ(fs::path(EntryPath(u)).filename().string().size(), std::string("decomp-.bin").size() + 32);
}

TEST_F(CacheTest, AnotherParameterScaleOrVolumeMisses) {
  const TriangleMesh u = MakeU();
  DecomposeConvex(u, Volume(u), Fast(), dir_);
  const long computed0 = DecompositionsComputed(), hits0 = DecompositionCacheHits();
  DecompositionParams p = Fast();
  p.max_parts = 4;
  EXPECT_FALSE(DecomposeConvex(u, Volume(u), p, dir_).from_cache);
  const TriangleMesh bigger = MakeU(1.001);
  EXPECT_FALSE(DecomposeConvex(bigger, Volume(bigger), Fast(), dir_).from_cache);
  EXPECT_FALSE(DecomposeConvex(u, Volume(u) * 1.1, Fast(), dir_).from_cache);  // another (surrogate) volume
  EXPECT_EQ(DecompositionsComputed() - computed0, 3);
  EXPECT_EQ(DecompositionCacheHits() - hits0, 0);
  EXPECT_EQ(Entries().size(), 4u);
  EXPECT_TRUE(DecomposeConvex(u, Volume(u), p, dir_).from_cache);
}

// Damage the entry with `damage`, then: one warning naming the entry and `reason`, the result computed
// again (identical), the entry rewritten valid (the next call is a hit).
void ExpectDetectedAndRebuilt(const TriangleMesh& u, const std::string& dir, const std::string& path,
                              const std::function<void(std::string&)>& damage, const std::string& reason) {
  const ConvexDecomposition good = DecomposeConvex(u, Volume(u), Fast(), dir);
  std::string bytes = base::ReadFileToString(path);
  damage(bytes);
  base::WriteFileAtomic(path, bytes);
  const long computed0 = DecompositionsComputed(), hits0 = DecompositionCacheHits();
  base::Diagnostics diag;
  const ConvexDecomposition again = DecomposeConvex(u, Volume(u), Fast(), dir, &diag);
  EXPECT_FALSE(again.from_cache) << reason;
  EXPECT_EQ(DecompositionsComputed() - computed0, 1) << reason;
  EXPECT_EQ(DecompositionCacheHits() - hits0, 0) << reason;
  EXPECT_TRUE(SameParts(good, again)) << reason;
  ASSERT_EQ(diag.warnings().size(), 1u) << reason;
  EXPECT_NE(diag.warnings()[0].find(path), std::string::npos) << diag.warnings()[0];
  EXPECT_NE(diag.warnings()[0].find(reason), std::string::npos) << diag.warnings()[0];
  const ConvexDecomposition hit = DecomposeConvex(u, Volume(u), Fast(), dir);
  EXPECT_TRUE(hit.from_cache) << reason;
  EXPECT_TRUE(SameParts(good, hit)) << reason;
}

TEST_F(CacheTest, CorruptTruncatedWrongKeyAndStaleEntriesAreRebuilt) {
  const TriangleMesh u = MakeU();
  const std::string path = EntryPath(u);
  const auto key = MakeDecompositionKey(u, Volume(u), Fast());
  ExpectDetectedAndRebuilt(
      u, dir_, path, [](std::string& b) { b[b.size() / 2] ^= 0x5a; }, "checksum mismatch");
  ExpectDetectedAndRebuilt(
      u, dir_, path, [](std::string& b) { b[b.size() - 1] ^= 0x01; }, "checksum mismatch");
  ExpectDetectedAndRebuilt(
      u, dir_, path, [](std::string& b) { b.resize(b.size() / 2); }, "truncated");
  ExpectDetectedAndRebuilt(
      u, dir_, path, [](std::string& b) { b.resize(20); }, "truncated");
  ExpectDetectedAndRebuilt(
      u, dir_, path,
      [](std::string& b) { b.assign("not a cache entry at all: these are more bytes than an entry header holds"); },
      "bad magic");
  ExpectDetectedAndRebuilt(
      u, dir_, path, [](std::string& b) { b.clear(); }, "empty");
  // a valid entry of another format (an older graspsim) at this path
  ExpectDetectedAndRebuilt(
      u, dir_, path,
      [&](std::string& b) {
        const auto d = DecodeDecompositionEntry(b, key, nullptr);
        ASSERT_TRUE(d);
        b = EncodeDecompositionEntry(key, ParamsKey(Fast()), *d, kDecompositionCacheFormat - 1);
      },
      "format 0, expected 1");
  // a valid entry of another mesh at this path
  ExpectDetectedAndRebuilt(
      u, dir_, path,
      [&](std::string& b) {
        const auto d = DecodeDecompositionEntry(b, key, nullptr);
        ASSERT_TRUE(d);
        DecompositionKey other = key;
        other.lo ^= 1;
        b = EncodeDecompositionEntry(other, ParamsKey(Fast()), *d);
      },
      "key mismatch");
}

// An entry whose header and checksum are right but whose payload is not this mesh's: a forged or
// confused entry in a cache shared by many shards. The checksum (FNV-1a) is easy to recompute, so
// the decoded parts are checked against the mesh itself (issue 36).
TEST_F(CacheTest, EntriesWithAValidChecksumButPartsThatDoNotFitAreRebuilt) {
  const TriangleMesh u = MakeU();
  const std::string path = EntryPath(u);
  const auto key = MakeDecompositionKey(u, Volume(u), Fast());
  auto rewrite = [&](const std::function<void(ConvexDecomposition&)>& edit, const std::string& params_key) {
    return [=](std::string& b) {
      auto d = DecodeDecompositionEntry(b, key, nullptr);
      ASSERT_TRUE(d);
      edit(*d);
      b = EncodeDecompositionEntry(key, params_key, *d);
    };
  };
  const std::string params = ParamsKey(Fast());
  // another mesh's parts (the U at twice the size) under this mesh's key
  const ConvexDecomposition big = DecomposeConvex(MakeU(2.0), Volume(MakeU(2.0)), Fast(), "");
  ExpectDetectedAndRebuilt(u, dir_, path, rewrite([&](ConvexDecomposition& d) { d.parts = big.parts; }, params),
                           "does not fit the mesh: part 0 reaches beyond the mesh's bounds");
  // or at half the size: inside the bounds, but they do not cover the mesh
  const ConvexDecomposition small = DecomposeConvex(MakeU(0.5), Volume(MakeU(0.5)), Fast(), "");
  ExpectDetectedAndRebuilt(u, dir_, path, rewrite([&](ConvexDecomposition& d) { d.parts = small.parts; }, params),
                           "the parts do not cover the mesh");
  ExpectDetectedAndRebuilt(
      u, dir_, path,
      rewrite([](ConvexDecomposition& d) { d.parts[0][1].y() = std::numeric_limits<double>::quiet_NaN(); }, params),
      "part 0 has a point that is not finite");
  ExpectDetectedAndRebuilt(u, dir_, path, rewrite([](ConvexDecomposition& d) { d.parts.back()[0].x() = 1e30; }, params),
                           "reaches beyond the mesh's bounds");
  ExpectDetectedAndRebuilt(u, dir_, path, rewrite([](ConvexDecomposition& d) { d.parts[0].resize(3); }, params),
                           "part 0 has fewer than 4 points");
  ExpectDetectedAndRebuilt(u, dir_, path, rewrite([](ConvexDecomposition& d) { d.max_mesh_to_hulls_m = 1e30; }, params),
                           "figures outside the mesh's size");
  ExpectDetectedAndRebuilt(u, dir_, path, rewrite([](ConvexDecomposition&) {}, "method=vhacd resolution=1"),
                           "made with other parameters");
  ExpectDetectedAndRebuilt(u, dir_, path, rewrite([](ConvexDecomposition& d) { d.method = "<script>"; }, params),
                           "unknown method");
}

TEST_F(CacheTest, UnusableFolderFallsBackWithOneWarning) {
  const TriangleMesh u = MakeU();
  std::ofstream(root_ + "/file") << "a file, not a folder";
  const std::string dir = root_ + "/file/cache";  // cannot be created
  for (int round = 0; round < 2; ++round) {
    const long computed0 = DecompositionsComputed();
    base::Diagnostics diag;
    const ConvexDecomposition d = DecomposeConvex(u, Volume(u), Fast(), dir, &diag);
    EXPECT_FALSE(d.from_cache);
    EXPECT_GE(d.parts.size(), 2u);
    EXPECT_EQ(DecompositionsComputed() - computed0, 1);
    ASSERT_EQ(diag.warnings().size(), 1u);
    EXPECT_NE(diag.warnings()[0].find(dir), std::string::npos) << diag.warnings()[0];
    EXPECT_NE(diag.warnings()[0].find("cache not used"), std::string::npos) << diag.warnings()[0];
  }
  // no cache at all: no warning
  base::Diagnostics diag;
  EXPECT_FALSE(DecomposeConvex(u, Volume(u), Fast(), "", &diag).from_cache);
  EXPECT_TRUE(diag.warnings().empty());
}

TEST_F(CacheTest, TwoProcessesAtOnceBothSucceedWithOneValidEntry) {
  const TriangleMesh u = MakeU();
  int go[2];
  ASSERT_EQ(::pipe(go), 0);
  std::vector<pid_t> children;
  for (int i = 0; i < 2; ++i) {
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      ::close(go[1]);
      char c;
      if (::read(go[0], &c, 1) != 0) ::_exit(3);  // wait until the parent closes the pipe: start together
      try {
        base::Diagnostics diag;
        const ConvexDecomposition d = DecomposeConvex(u, Volume(u), Fast(), dir_, &diag);
        ::_exit(!d.from_cache && d.parts.size() >= 2 && diag.warnings().empty() ? 0 : 1);
      } catch (...) {
        ::_exit(2);
      }
    }
    children.push_back(pid);
  }
  ::close(go[0]);
  ::close(go[1]);  // both children start
  for (pid_t pid : children) {
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 0);
  }
  // one entry, no temporary file left behind, and it is valid
  const std::string path = EntryPath(u);
  EXPECT_EQ(Entries(), std::vector<std::string>{fs::path(path).filename().string()});
  std::string why;
  EXPECT_TRUE(DecodeDecompositionEntry(base::ReadFileToString(path), MakeDecompositionKey(u, Volume(u), Fast()), &why))
      << why;
  const long hits0 = DecompositionCacheHits();
  const ConvexDecomposition d = DecomposeConvex(u, Volume(u), Fast(), dir_);
  EXPECT_TRUE(d.from_cache);
  EXPECT_EQ(DecompositionCacheHits() - hits0, 1);
  EXPECT_TRUE(SameParts(d, DecomposeConvex(u, Volume(u), Fast())));  // and what a computation gives
}

TEST(DecompositionCache, DefaultDirFollowsXdgThenHome) {
  const char* xdg = std::getenv("XDG_CACHE_HOME");
  const char* home = std::getenv("HOME");
  const std::string xdg0 = xdg ? xdg : "", home0 = home ? home : "";
  ::setenv("XDG_CACHE_HOME", "/x/cache", 1);
  EXPECT_EQ(base::DefaultCacheDir(), "/x/cache/graspsim");
  ::setenv("XDG_CACHE_HOME", "", 1);
  ::setenv("HOME", "/home/u", 1);
  EXPECT_EQ(base::DefaultCacheDir(), "/home/u/.cache/graspsim");
  ::unsetenv("XDG_CACHE_HOME");
  ::unsetenv("HOME");
  EXPECT_EQ(base::DefaultCacheDir(), "");
  if (xdg) ::setenv("XDG_CACHE_HOME", xdg0.c_str(), 1);
  if (home) ::setenv("HOME", home0.c_str(), 1);
}

TEST(DecompositionCache, KeyDependsOnEveryByteAndParam) {
  const TriangleMesh u = MakeU();
  const double v = Volume(u);
  const DecompositionKey k = MakeDecompositionKey(u, v, {});
  EXPECT_TRUE(k == MakeDecompositionKey(u, v, {}));
  TriangleMesh moved = u;
  moved.vertices[3].x() = std::nextafter(moved.vertices[3].x(), 1.0);  // one ulp of one vertex
  EXPECT_FALSE(k == MakeDecompositionKey(moved, v, {}));
  TriangleMesh flipped = u;
  std::swap(flipped.triangles[0][1], flipped.triangles[0][2]);
  EXPECT_FALSE(k == MakeDecompositionKey(flipped, v, {}));
  DecompositionParams p;
  p.method = "vhacd";
  EXPECT_FALSE(k == MakeDecompositionKey(u, v, p));
  EXPECT_EQ(k.Hex().size(), 32u);
}

}  // namespace
}  // namespace graspsim::sim
