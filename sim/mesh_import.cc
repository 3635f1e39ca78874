#include "sim/mesh_import.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <assimp/Importer.hpp>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <mutex>
#include <new>
#include <string>

#include "base/error.h"
#include "base/io.h"
#include "sim/mesh.h"

namespace graspsim::sim {

namespace {

void CollectTriangles(const aiScene* scene, const std::string& path, const Eigen::Vector3d& scale,
                      ImportedTriangles& out) {
  // every mesh's vertices as they are; WeldVertices joins the copies afterwards
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    if (mesh->HasNormals()) {
      for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
        const aiVector3D& n = mesh->mNormals[v];
        if (!std::isfinite(n.x) || !std::isfinite(n.y) || !std::isfinite(n.z))
          throw base::InputError(
              path, "normal of vertex " + std::to_string(v) + " in mesh " + std::to_string(m) + " is not finite");
      }
    }
    const int base = static_cast<int>(out.vertices.size());
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      const aiVector3D& a = mesh->mVertices[v];
      if (!std::isfinite(a.x) || !std::isfinite(a.y) || !std::isfinite(a.z))
        throw base::InputError(
            path, "vertex " + std::to_string(v) + " in mesh " + std::to_string(m) + " has non-finite coordinates");
      const Eigen::Vector3d p(a.x * scale.x(), a.y * scale.y(), a.z * scale.z());
      if (!p.allFinite())
        throw base::InputError(
            path, "vertex " + std::to_string(v) + " in mesh " + std::to_string(m) + " is not finite after the scale");
      const double far = p.cwiseAbs().maxCoeff();
      if (far > kMaxMeshCoordinateM) {
        char what[160];
        std::snprintf(what, sizeof(what), "vertex %u%s at %g m is beyond the %g m a mesh coordinate may be", v,
                      scene->mNumMeshes > 1 ? (" in mesh " + std::to_string(m)).c_str() : "", far, kMaxMeshCoordinateM);
        std::string message = what;
        if (scale != Eigen::Vector3d::Ones())
          message += " (after the scale)";
        else if (far * 0.001 <= kMaxMeshCoordinateM)
          message += "; if the mesh is in millimetres, set the scale to 0.001";
        throw base::InputError(path, message);
      }
      out.vertices.push_back(p);
    }
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines carry no surface
      Eigen::Vector3i t;
      for (int k = 0; k < 3; ++k) {
        if (face.mIndices[k] >= mesh->mNumVertices)
          throw base::InputError(path, "face " + std::to_string(f) + " refers to a missing vertex");
        t[k] = base + static_cast<int>(face.mIndices[k]);
      }
      out.triangles.push_back(t);
    }
  }
}

// the import itself, in whichever process runs it
ImportedTriangles ImportHere(const std::string& path, const std::string& memory, const std::string& memory_hint,
                             const Eigen::Vector3d& scale) {
  Assimp::Importer importer;
  // node transforms applied; vertices are welded within the tolerance afterwards (LoadMesh). The
  // validation step refuses what a loader left inconsistent (indices, counts, null pointers).
  const unsigned flags = aiProcess_Triangulate | aiProcess_PreTransformVertices | aiProcess_JoinIdenticalVertices |
                         aiProcess_ValidateDataStructure;
  const aiScene* scene = memory.empty()
                             ? importer.ReadFile(path, flags)
                             : importer.ReadFileFromMemory(memory.data(), memory.size(), flags, memory_hint.c_str());
  if (scene == nullptr) {
    std::string why = importer.GetErrorString();
    if (why.empty()) why = "unknown error";
    // a loader that catches its own allocation failure (the budget's memory limit) says so in words
    if (why.find("bad_alloc") != std::string::npos) throw std::bad_alloc();
    for (auto& ch : why)  // one line
      if (ch == '\n' || ch == '\r') ch = ' ';
    throw base::InputError(path, "cannot read mesh: " + why);
  }
  if (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE && scene->mNumMeshes == 0)
    throw base::InputError(path, "mesh file is incomplete (no meshes)");
  ImportedTriangles out;
  CollectTriangles(scene, path, scale, out);
  return out;
}

// The child's answer on the pipe: 'T' then the counts and the arrays, or 'E' then a message (the
// InputError's text after "path: "), or 'M' when memory ran out.
void WriteAll(int fd, const void* data, size_t n) {
  const char* p = static_cast<const char*>(data);
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) ::_exit(3);
    p += w;
    n -= static_cast<size_t>(w);
  }
}

[[noreturn]] void RunChild(int fd, const std::string& path, const std::string& memory, const std::string& memory_hint,
                           const Eigen::Vector3d& scale, const MeshImportBudget& budget) {
  const rlimit no_core{0, 0};
  ::setrlimit(RLIMIT_CORE, &no_core);  // a crash of the loader is expected here: no core file
  if (budget.cpu_seconds > 0) {
    const auto s = static_cast<rlim_t>(std::ceil(budget.cpu_seconds));
    const rlimit cpu{s, s + 5};
    ::setrlimit(RLIMIT_CPU, &cpu);
  }
#if defined(__SANITIZE_ADDRESS__)
  const bool limit_memory = false;  // ASan's shadow memory is terabytes of address space
#else
  const bool limit_memory = budget.memory_bytes > 0;
#endif
  if (limit_memory) {
    const auto b = static_cast<rlim_t>(budget.memory_bytes);
    const rlimit as{b, b};
    ::setrlimit(RLIMIT_AS, &as);
  }
  std::string message;
  char kind = 'E';
  try {
    const ImportedTriangles t = ImportHere(path, memory, memory_hint, scale);
    const char tag = 'T';
    WriteAll(fd, &tag, 1);
    const uint64_t counts[2] = {t.vertices.size(), t.triangles.size()};
    WriteAll(fd, counts, sizeof counts);
    WriteAll(fd, t.vertices.data(), t.vertices.size() * sizeof(Eigen::Vector3d));
    WriteAll(fd, t.triangles.data(), t.triangles.size() * sizeof(Eigen::Vector3i));
    ::_exit(0);
  } catch (const base::InputError& e) {
    message = e.what();
    const std::string prefix = path + ": ";
    if (message.rfind(prefix, 0) == 0) message = message.substr(prefix.size());
  } catch (const std::bad_alloc&) {
    kind = 'M';
  } catch (const std::exception& e) {  // assimp's DeadlyImportError and the like
    message = std::string("cannot read mesh: ") + e.what();
  } catch (...) {
    message = "cannot read mesh: assimp threw an unknown exception";
  }
  for (auto& ch : message)
    if (ch == '\n' || ch == '\r') ch = ' ';
  WriteAll(fd, &kind, 1);
  WriteAll(fd, message.data(), message.size());
  ::_exit(0);
}

std::string SignalName(int sig) {
  switch (sig) {
    case SIGSEGV:
      return "SIGSEGV";
    case SIGABRT:
      return "SIGABRT";
    case SIGBUS:
      return "SIGBUS";
    case SIGFPE:
      return "SIGFPE";
    case SIGILL:
      return "SIGILL";
    case SIGKILL:
      return "SIGKILL";
    case SIGXCPU:
      return "SIGXCPU";
    default:
      return "signal " + std::to_string(sig);
  }
}

std::string Budget(const MeshImportBudget& b) {
  char text[160];
  std::snprintf(text, sizeof text, "%g s of CPU time", b.cpu_seconds);
  return text;
}

}  // namespace

MeshImportBudget DefaultMeshImportBudget(long long file_bytes) {
  MeshImportBudget b;
  b.cpu_seconds = 120;
  b.memory_bytes = 4.0 * (1ull << 30) + 4.0 * static_cast<double>(std::max(0ll, file_bytes));
  if (const char* s = std::getenv("GRASPSIM_MESH_IMPORT_SECONDS")) {
    const double v = std::atof(s);
    if (v > 0) b.cpu_seconds = v;
  }
  if (const char* g = std::getenv("GRASPSIM_MESH_IMPORT_GIB")) {
    const double v = std::atof(g);
    if (v > 0) b.memory_bytes = v * (1ull << 30);
  }
#if defined(__SANITIZE_ADDRESS__)
  b.memory_bytes = 0;  // ASan's shadow memory is terabytes of address space
#endif
  return b;
}

namespace {

// pipe, fork and the parent's close of the write end happen under this lock, so that no other
// thread's child inherits this import's write end (and holds its end of file back)
std::mutex g_fork_mutex;

#if defined(__SANITIZE_ADDRESS__)
// the number of threads of this process (/proc/self/status), 0 when it cannot be read
int ThreadCount() {
  std::FILE* f = std::fopen("/proc/self/status", "r");
  if (!f) return 0;
  char line[256];
  int threads = 0;
  while (std::fgets(line, sizeof line, f))
    if (std::strncmp(line, "Threads:", 8) == 0) threads = std::atoi(line + 8);
  std::fclose(f);
  return threads;
}
#endif

}  // namespace

ImportedTriangles ImportTriangles(const std::string& path, const std::string& memory, const std::string& memory_hint,
                                  const Eigen::Vector3d& scale, const MeshImportBudget& budget) {
  bool isolate = budget.isolate;
#if defined(__SANITIZE_ADDRESS__)
  // AddressSanitizer's allocator is not fork-safe: a child forked while another thread holds its lock
  // never gets memory (a batch's items deadlocked). Under ASan, a process with threads imports here.
  if (isolate && ThreadCount() != 1) isolate = false;
#endif
  if (!isolate) return ImportHere(path, memory, memory_hint, scale);
  std::unique_lock<std::mutex> fork_lock(g_fork_mutex);
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0)
    throw base::InputError(path, std::string("cannot start the mesh import: pipe: ") + std::strerror(errno));
  std::fflush(nullptr);  // nothing buffered is written twice (the child ends with _exit, which flushes nothing)
  const pid_t pid = ::fork();
  if (pid < 0) {
    const int err = errno;
    ::close(fds[0]);
    ::close(fds[1]);
    throw base::InputError(path, std::string("cannot start the mesh import: fork: ") + std::strerror(err));
  }
  if (pid == 0) {
    ::close(fds[0]);
    RunChild(fds[1], path, memory, memory_hint, scale, budget);
  }
  ::close(fds[1]);
  fork_lock.unlock();
  // read the answer; a child that neither answers nor uses CPU (a lock held at fork) is killed
  // after twice its CPU budget of wall time, plus a minute
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(static_cast<long long>((2 * budget.cpu_seconds + 60) * 1000));
  std::string answer;
  bool timed_out = false;
  char buf[1 << 16];
  for (;;) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0) {
      timed_out = true;
      ::kill(pid, SIGKILL);
      break;
    }
    pollfd p{fds[0], POLLIN, 0};
    const int r = ::poll(&p, 1, static_cast<int>(std::min<long long>(left, 1000)));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) continue;
    const ssize_t n = ::read(fds[0], buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    answer.append(buf, static_cast<size_t>(n));
  }
  ::close(fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (timed_out)
    throw base::InputError(path, "assimp did not finish reading the file (killed after " +
                                     std::to_string(static_cast<long long>(2 * budget.cpu_seconds + 60)) +
                                     " s of wall time)");
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    if (sig == SIGXCPU || sig == SIGKILL)
      throw base::InputError(path, "assimp did not finish reading the file within its budget of " + Budget(budget) +
                                       " (GRASPSIM_MESH_IMPORT_SECONDS raises it; docs/limits.md)");
    throw base::InputError(path, "assimp crashed reading the file (" + SignalName(sig) +
                                     "): a malformed file, or one its loader for this format cannot read");
  }
  if (answer.empty())  // a crash a handler turned into an exit (AddressSanitizer's SEGV report does)
    throw base::InputError(path, "assimp crashed reading the file (it exited with status " +
                                     std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) +
                                     " without an answer): a malformed file, or one its loader for this format "
                                     "cannot read");
  if (answer[0] == 'M') {
    char gib[32];
    std::snprintf(gib, sizeof gib, "%.1f", budget.memory_bytes / (1ull << 30));
    throw base::InputError(path, std::string("assimp ran out of its memory budget of ") + gib +
                                     " GiB reading the file (a count the file cannot hold, or GRASPSIM_MESH_IMPORT_GIB "
                                     "raises it; docs/limits.md)");
  }
  if (answer[0] == 'E') throw base::InputError(path, answer.substr(1));
  uint64_t counts[2] = {0, 0};
  if (answer[0] != 'T' || answer.size() < 1 + sizeof counts)
    throw base::InputError(path, "assimp's import gave a malformed answer");
  std::memcpy(counts, answer.data() + 1, sizeof counts);
  const size_t need = 1 + sizeof counts + counts[0] * sizeof(Eigen::Vector3d) + counts[1] * sizeof(Eigen::Vector3i);
  if (counts[0] > answer.size() || counts[1] > answer.size() || answer.size() != need)
    throw base::InputError(path, "assimp's import gave a truncated answer");
  ImportedTriangles out;
  out.vertices.resize(counts[0]);
  out.triangles.resize(counts[1]);
  const char* at = answer.data() + 1 + sizeof counts;
  // (an empty vector's data() may be null, which memcpy must not be given)
  if (counts[0] > 0) std::memcpy(static_cast<void*>(out.vertices.data()), at, counts[0] * sizeof(Eigen::Vector3d));
  if (counts[1] > 0)
    std::memcpy(static_cast<void*>(out.triangles.data()), at + counts[0] * sizeof(Eigen::Vector3d),
                counts[1] * sizeof(Eigen::Vector3i));
  return out;
}

void CheckMeshFile(const std::string& path) {
  base::CheckReadableFile(path, base::kMaxMeshInputBytes, "a mesh file");
  const std::string ext = base::FileExtension(path);
  if (ext.empty()) throw base::InputError(path, "has no extension: the mesh format is named by it (.stl, .obj, ...)");
  if (!Assimp::Importer().IsExtensionSupported("." + ext))
    throw base::InputError(path,
                           "'." + ext + "' is not a mesh format graspsim reads (STL, OBJ, PLY, OFF, DAE, glTF, ...)");
}

}  // namespace graspsim::sim
