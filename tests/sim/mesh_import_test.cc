// Mesh import cannot crash the process (issue 36): assimp reads in a child process with a budget
// of CPU time and memory. Each class of fault is tested on a file the test makes from Debian's
// assimp-testmodels: a loader's crash, a loader that allocates without end, one that loops, and a
// scene assimp's own validation refuses. The isolated import equals the in-process one.
#include "sim/mesh_import.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "base/error.h"
#include "sim/mesh.h"
#include "tests/fixture.h"

namespace graspsim::sim {
namespace {

namespace fs = std::filesystem;
using graspsim::testing::TempDir;

const std::string kModels = "/usr/share/assimp/models";

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// the InputError's message of loading `path` with `budget` ("" when it loads)
std::string LoadError(const std::string& path, const MeshImportBudget& budget) {
  MeshLoadOptions o;
  o.import_budget = &budget;
  try {
    LoadMesh(path, o);
  } catch (const base::InputError& e) {
    return e.what();
  }
  return "";
}

MeshImportBudget Budget(double seconds, double gib) {
  MeshImportBudget b;
  b.cpu_seconds = seconds;
  b.memory_bytes = gib * (1ull << 30);
  return b;
}

void ExpectOneLineNamingTheFile(const std::string& message, const std::string& path) {
  EXPECT_EQ(message.rfind(path + ": ", 0), 0u) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
}

TEST(MeshImport, ALoaderThatCrashesIsAnInputErrorAndTheProcessGoesOn) {
  // assimp 5.2.5's Half-Life MDL loader reads past the end of a truncated model: SIGSEGV
  const std::string dir = kModels + "/MDL/MDL (HL1)";
  if (!fs::exists(dir + "/man.mdl")) GTEST_SKIP() << "assimp-testmodels not installed";
  TempDir tmp;
  for (const char* sibling : {"manT.mdl", "man01.mdl"}) fs::copy_file(dir + "/" + sibling, tmp.file(sibling));
  graspsim::testing::WriteText(tmp.file("man.mdl"), ReadBytes(dir + "/man.mdl").substr(0, 6000));
  const std::string e = LoadError(tmp.file("man.mdl"), DefaultMeshImportBudget(6000));
  ExpectOneLineNamingTheFile(e, tmp.file("man.mdl"));
  EXPECT_NE(e.find("assimp crashed reading the file"), std::string::npos) << e;
#if !defined(__SANITIZE_ADDRESS__)  // (AddressSanitizer's handler turns the signal into an exit status)
  EXPECT_NE(e.find("assimp crashed reading the file (SIGSEGV)"), std::string::npos) << e;
#endif
  // the caller lives on: the next mesh loads
  SaveMeshStl(tmp.file("box.stl"), MakeBox({0.06, 0.05, 0.04}));
  EXPECT_EQ(LoadMesh(tmp.file("box.stl")).triangles.size(), 12u);
}

// sphere.dae with a word in its first <p> index list: assimp's COLLADA reader then appends
// without end (12 GB before this budget existed)
std::string RunawayDae(TempDir& tmp) {
  std::string dae = ReadBytes(kModels + "/Collada/sphere.dae");
  const size_t p = dae.find("<p>");
  if (p == std::string::npos) return "";
  dae.insert(p + 3, "x ");
  graspsim::testing::WriteText(tmp.file("runaway.dae"), dae);
  return tmp.file("runaway.dae");
}

TEST(MeshImport, ALoaderThatAllocatesWithoutEndMeetsItsMemoryBudget) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "no memory limit under AddressSanitizer (its shadow memory is address space)";
#endif
  if (!fs::exists(kModels + "/Collada/sphere.dae")) GTEST_SKIP() << "assimp-testmodels not installed";
  TempDir tmp;
  const std::string path = RunawayDae(tmp);
  ASSERT_FALSE(path.empty());
  const std::string e = LoadError(path, Budget(60, 1.0));
  ExpectOneLineNamingTheFile(e, path);
  EXPECT_NE(e.find("assimp ran out of its memory budget of 1.0 GiB"), std::string::npos) << e;
  EXPECT_NE(e.find("GRASPSIM_MESH_IMPORT_GIB"), std::string::npos) << e;
}

TEST(MeshImport, ALoaderThatDoesNotFinishMeetsItsCpuBudget) {
  if (!fs::exists(kModels + "/Collada/sphere.dae")) GTEST_SKIP() << "assimp-testmodels not installed";
  TempDir tmp;
  const std::string path = RunawayDae(tmp);
  ASSERT_FALSE(path.empty());
  const std::string e = LoadError(path, Budget(1, 0));  // no memory limit: only the CPU time stops it
  ExpectOneLineNamingTheFile(e, path);
  EXPECT_NE(e.find("assimp did not finish reading the file within its budget of 1 s of CPU time"), std::string::npos)
      << e;
  EXPECT_NE(e.find("GRASPSIM_MESH_IMPORT_SECONDS"), std::string::npos) << e;
}

TEST(MeshImport, ScenesThatCrashedPostProcessingAreRefusedByValidation) {
  // unmodified Debian files: SIGSEGV (RAW) and an ai_assert's abort (OpenGEX) before validation
  for (const std::string f : {"/RAW/WithColor.raw", "/RAW/WithTexture.raw", "/OpenGEX/camera.ogex"}) {
    if (!fs::exists(kModels + f)) GTEST_SKIP() << "assimp-testmodels not installed";
    const std::string e = LoadError(kModels + f, DefaultMeshImportBudget(0));
    ExpectOneLineNamingTheFile(e, kModels + f);
    EXPECT_NE(e.find("Validation failed"), std::string::npos) << e;
  }
}

TEST(MeshImport, TheIsolatedImportEqualsTheInProcessImport) {
  std::vector<std::string> files = {graspsim::testing::SourcePath("models/oru_box.stl")};
  for (const char* f : {"/Collada/duck.dae", "/OBJ/spider.obj", "/PLY/cube.ply",
                        "/glTF2/BoxTextured-glTF/BoxTextured.gltf", "/OFF/Cube.off"})
    if (fs::exists(kModels + f)) files.push_back(kModels + f);
  MeshImportBudget here;
  here.isolate = false;
  for (const auto& path : files) {
    if (!fs::exists(path)) continue;
    const ImportedTriangles a = ImportTriangles(path, "", "", Eigen::Vector3d(1, 2, 3), DefaultMeshImportBudget(0));
    const ImportedTriangles b = ImportTriangles(path, "", "", Eigen::Vector3d(1, 2, 3), here);
    ASSERT_GT(a.triangles.size(), 0u) << path;
    EXPECT_EQ(a.vertices, b.vertices) << path;
    EXPECT_EQ(a.triangles, b.triangles) << path;
  }
}

// A seeded sample of Debian's whole assimp test-model set (every format assimp reads), each file
// as it is and mutated once: LoadMesh either loads it or throws an InputError naming it, in
// one line, and never takes the test process with it.
TEST(MeshImport, DebiansTestModelsAndTheirMutationsNeverCrashTheCaller) {
  if (!fs::exists(kModels)) GTEST_SKIP() << "assimp-testmodels not installed";
  std::vector<std::string> all;
  for (const auto& e : fs::recursive_directory_iterator(kModels)) {
    if (!e.is_regular_file()) continue;
    const std::string ext = e.path().extension().string();
    if (ext == ".png" || ext == ".jpg" || ext == ".txt" || ext == ".tga" || ext == ".bmp" || ext == ".mtl" ||
        ext == ".bin" || ext == ".glsl" || ext == ".dds" || ext == ".xml" || ext == ".md")
      continue;
    if (e.file_size() > (1 << 20)) continue;
    all.push_back(e.path().string());
  }
  std::sort(all.begin(), all.end());
  std::mt19937 rng(36);
  std::shuffle(all.begin(), all.end(), rng);
  all.resize(std::min<size_t>(all.size(), 48));
  TempDir tmp;
  const MeshImportBudget budget = Budget(3, 1.0);
  int loaded = 0, refused = 0;
  for (size_t i = 0; i < all.size(); ++i) {
    for (int mutated = 0; mutated < 2; ++mutated) {
      std::string path = all[i];
      if (mutated) {
        std::string bytes = ReadBytes(all[i]);
        if (bytes.empty()) continue;
        std::uniform_int_distribution<size_t> at(0, bytes.size() - 1);
        for (int k = 0; k < 8; ++k) bytes[at(rng)] = static_cast<char>(rng() & 0xff);
        if (rng() % 2) bytes.resize(at(rng));
        path = tmp.file("m" + std::to_string(i) + fs::path(all[i]).extension().string());
        graspsim::testing::WriteText(path, bytes);
      }
      const std::string e = LoadError(path, budget);
      if (e.empty()) {
        ++loaded;
      } else {
        ++refused;
        ExpectOneLineNamingTheFile(e, path);
      }
    }
  }
  EXPECT_GT(loaded, 10);   // the sample's unmodified meshes mostly load
  EXPECT_GT(refused, 10);  // and most mutations are refused
}

}  // namespace
}  // namespace graspsim::sim
