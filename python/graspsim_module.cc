// graspsim's Python module (pybind11): the pipeline's stages on numpy arrays and plain Python
// objects (docs/api.md, "Python"). The results are the documents the command line writes
// (grasps.json, trials.json) as dicts and lists; the clouds are numpy arrays.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstring>
#include <initializer_list>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "base/cloud.h"
#include "base/content_cache.h"
#include "base/error.h"
#include "base/grasp.h"
#include "base/pose.h"
#include "base/threads.h"
#include "base/version.h"
#include "pipeline/align.h"
#include "pipeline/extract.h"
#include "pipeline/plan.h"
#include "pipeline/scan.h"
#include "pipeline/simulate.h"
#include "pipeline/view.h"
#include "planner/cloud_check.h"
#include "sim/mesh.h"
#include "sim/scene.h"
#include "sim/world_model.h"

namespace py = pybind11;
namespace gs = graspsim;

namespace {

// nlohmann::json -> plain Python objects (dict, list, int, float, str, bool, None)
py::object ToPython(const nlohmann::json& j) {
  switch (j.type()) {
    case nlohmann::json::value_t::null:
      return py::none();
    case nlohmann::json::value_t::boolean:
      return py::bool_(j.get<bool>());
    case nlohmann::json::value_t::number_integer:
      return py::int_(j.get<long long>());
    case nlohmann::json::value_t::number_unsigned:
      return py::int_(j.get<unsigned long long>());
    case nlohmann::json::value_t::number_float:
      return py::float_(j.get<double>());
    case nlohmann::json::value_t::string:
      return py::str(j.get<std::string>());
    case nlohmann::json::value_t::array: {
      py::list l;
      for (const auto& e : j) l.append(ToPython(e));
      return std::move(l);
    }
    case nlohmann::json::value_t::object: {
      py::dict d;
      for (auto it = j.begin(); it != j.end(); ++it) d[py::str(it.key())] = ToPython(it.value());
      return std::move(d);
    }
    default:
      return py::none();
  }
}

// Arguments nested deeper than this are refused (ValueError) before the recursion below could run
// out of stack: graspsim's own documents are a handful of levels deep.
constexpr int kMaxNesting = 100;

// plain Python objects (and numpy arrays and scalars) -> nlohmann::json; `what` names the argument
nlohmann::json FromPython(const py::handle& o, const std::string& what, int depth = 0) {
  if (depth > kMaxNesting)
    throw gs::base::InputError(what, "is nested more than " + std::to_string(kMaxNesting) + " levels deep");
  if (o.is_none()) return nullptr;
  if (py::isinstance<py::bool_>(o)) return o.cast<bool>();
  if (py::isinstance<py::int_>(o)) {  // non-negative as unsigned, as nlohmann::json parses it from a file
    const py::int_ i = o.cast<py::int_>();
    if (PyObject_RichCompareBool(i.ptr(), py::int_(0).ptr(), Py_GE) == 1) {
      const unsigned long long u = PyLong_AsUnsignedLongLong(i.ptr());
      if (!PyErr_Occurred()) return u;
    } else {
      const long long v = PyLong_AsLongLong(i.ptr());
      if (!PyErr_Occurred()) return v;
    }
    PyErr_Clear();
    throw py::value_error(what + ": integer " + std::string(py::str(o)) + " does not fit in 64 bits");
  }
  if (py::isinstance<py::float_>(o)) return o.cast<double>();
  if (py::isinstance<py::str>(o)) return o.cast<std::string>();
  if (py::isinstance<py::dict>(o)) {
    nlohmann::json j = nlohmann::json::object();
    for (const auto& kv : o.cast<py::dict>()) {
      if (!py::isinstance<py::str>(kv.first)) throw py::type_error(what + ": dict keys must be strings");
      const std::string key = kv.first.cast<std::string>();
      j[key] = FromPython(kv.second, depth < 3 ? what + "['" + key + "']" : what, depth + 1);
    }
    return j;
  }
  if (py::isinstance<py::array>(o)) return FromPython(o.attr("tolist")(), what, depth);
  if (py::hasattr(o, "item") && py::hasattr(o, "dtype"))
    return FromPython(o.attr("item")(), what, depth);  // numpy scalar
  if (py::isinstance<py::list>(o) || py::isinstance<py::tuple>(o)) {
    nlohmann::json j = nlohmann::json::array();
    size_t i = 0;
    for (const auto& e : o) {
      j.push_back(FromPython(e, depth < 3 ? what + "[" + std::to_string(i) + "]" : what, depth + 1));
      ++i;
    }
    return j;
  }
  throw py::type_error(what + ": cannot take a " + std::string(py::str(o.get_type().attr("__name__"))));
}

// ---- numpy in and out ----------------------------------------------------------------------
// In: an (N, 3) float32 or float64 C-contiguous array. float32 is the clouds' own storage
// (Eigen::Vector3f rows, 12 bytes each, no padding): one memcpy; float64 is converted in one pass.
// Anything else is refused naming the argument: not an array or another dtype TypeError, another
// shape or a non-contiguous layout ValueError (no hidden copy: numpy.ascontiguousarray is the
// caller's choice and cost).
static_assert(sizeof(Eigen::Vector3f) == 3 * sizeof(float), "Eigen::Vector3f rows are packed");

std::string ShapeOf(const py::array& a) {
  std::string shape = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) shape += (i ? ", " : "") + std::to_string(a.shape(i));
  return shape + (a.ndim() == 1 ? ",)" : ")");
}

std::vector<Eigen::Vector3f> Rows3(const py::handle& o, const std::string& what) {
  if (!py::isinstance<py::array>(o))
    throw py::type_error(what + " must be a numpy array of shape (N, 3), float32 or float64, not a " +
                         std::string(py::str(o.get_type().attr("__name__"))));
  const py::array a = py::reinterpret_borrow<py::array>(o);
  const bool f32 = py::isinstance<py::array_t<float>>(a);
  const bool f64 = py::isinstance<py::array_t<double>>(a);
  if (!f32 && !f64) throw py::type_error(what + " must have dtype float32 or float64, not " + std::string(py::str(a.dtype())));
  if (a.ndim() != 2 || a.shape(1) != 3) throw py::value_error(what + " must have shape (N, 3), not " + ShapeOf(a));
  if (!(a.flags() & py::array::c_style))
    throw py::value_error(what + " must be C-contiguous (numpy.ascontiguousarray copies it)");
  const size_t n = static_cast<size_t>(a.shape(0));
  if (n > gs::kMaxCloudPoints)  // (before any copy: the stages' own bound, docs/limits.md)
    throw gs::base::InputError(what, "has " + std::to_string(n) + " rows, more than the " +
                                         std::to_string(gs::kMaxCloudPoints) + " points a cloud may have");
  std::vector<Eigen::Vector3f> rows(n);
  if (n == 0) return rows;
  if (f32) {
    std::memcpy(static_cast<void*>(rows.data()), a.data(), n * sizeof(Eigen::Vector3f));
  } else {
    const double* d = static_cast<const double*>(a.data());
    float* out = rows.data()->data();
    for (size_t i = 0; i < 3 * n; ++i) out[i] = static_cast<float>(d[i]);
  }
  return rows;
}

// Out: the vector moved to the heap and handed to numpy with a capsule that frees it: the array
// owns the data the stage wrote, nothing is copied.
template <class T>
py::capsule Owner(std::vector<T>* v) {
  return py::capsule(v, [](void* p) { delete static_cast<std::vector<T>*>(p); });
}

// rows as an (N, 3) float32 array over their own storage
py::array_t<float> Array3(std::vector<Eigen::Vector3f>&& rows) {
  auto* v = new std::vector<Eigen::Vector3f>(std::move(rows));
  py::capsule owner = Owner(v);
  const py::ssize_t n = static_cast<py::ssize_t>(v->size());
  return py::array_t<float>({n, py::ssize_t{3}}, {py::ssize_t{3 * sizeof(float)}, py::ssize_t{sizeof(float)}},
                            v->empty() ? nullptr : v->data()->data(), owner);
}

// a vector of ints as an (N,) int32 array over its own storage
py::array_t<int> Array1(std::vector<int>&& values) {
  auto* v = new std::vector<int>(std::move(values));
  py::capsule owner = Owner(v);
  return py::array_t<int>({static_cast<py::ssize_t>(v->size())}, {py::ssize_t{sizeof(int)}},
                          v->empty() ? nullptr : v->data(), owner);
}

// a pose as a 4x4 float64 array (p_A = X_AB @ [p_B, 1])
py::array_t<double> Pose4(const Eigen::Isometry3d& X) {
  py::array_t<double> a({py::ssize_t{4}, py::ssize_t{4}});
  auto m = a.mutable_unchecked<2>();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = X.matrix()(r, c);
  return a;
}

// a 4x4 pose argument (numpy array or nested lists), checked as a rigid transform
Eigen::Isometry3d PoseArg(const py::handle& o, const std::string& what) {
  return gs::base::PoseFromJson(FromPython(o, what), what);
}

// the pose keys of an alignment.json dict as 4x4 arrays
void PosesAsArrays(py::dict& d, const nlohmann::json& j) {
  for (const char* k : {"transform", "coarse_transform", "X_WS", "X_WO_estimated", "X_WO_true"})
    if (j.contains(k)) d[k] = Pose4(gs::base::PoseFromJson(j.at(k), k));
}

// ---- messages in Python's names ------------------------------------------------------------
// The stages validate (one rule, one place) and name the command line's options ("--top"); a
// Python caller gets the same message with the argument it passed ("top"). `names` pairs each
// option as the stages spell it with the Python argument, longest spelling first.
using Names = std::initializer_list<std::pair<const char*, const char*>>;

template <class F>
auto WithPythonNames(Names names, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const gs::base::InputError& e) {
    const gs::base::NameMap map(names.begin(), names.end());
    throw gs::base::InputError(gs::base::Renamed(e.source(), map), gs::base::Renamed(e.problem(), map));
  }
}

// A cloud argument: points (N, 3) and optional normals (N, 3), refused as the command line refuses
// a cloud file (far points; non-finite points under kReject, which plan uses; non-finite or zero
// normals), naming the arguments.
gs::base::PointCloud CloudOf(const py::handle& points, const py::handle& normals, const std::string& points_name,
                             const std::string& normals_name, gs::NonFinitePoints nonfinite) {
  gs::base::PointCloud cloud;
  cloud.points = Rows3(points, points_name);
  if (!normals.is_none()) {
    cloud.normals = Rows3(normals, normals_name);
    if (cloud.normals.size() != cloud.points.size())
      throw py::value_error(normals_name + " must have one row per point: " + std::to_string(cloud.normals.size()) +
                            " rows for " + std::to_string(cloud.points.size()) + " points");
    for (size_t i = 0; i < cloud.normals.size(); ++i) {
      if (!cloud.normals[i].allFinite())
        throw gs::base::InputError(normals_name, "row " + std::to_string(i) + " is not finite");
      if (cloud.normals[i].norm() < 1e-6f)
        throw gs::base::InputError(normals_name, "row " + std::to_string(i) + " has zero length");
    }
  }
  gs::CheckCloudBounds(cloud, points_name, nonfinite, "");
  return cloud;
}

// A compiled scene: the world model every trial shares (read-only, so trials may run in threads).
// A stage holds the model by shared ownership for as long as it runs (Hold(), taken with the GIL
// held): close() in another thread while a stage runs without the GIL frees nothing under it, and
// every later use raises ValueError.
struct World {
  std::shared_ptr<const gs::sim::WorldModel> model;
  std::string path;
  const gs::sim::WorldModel& get() const { return *Hold(); }
  std::shared_ptr<const gs::sim::WorldModel> Hold() const {
    if (!model) throw py::value_error("world: this World is closed");
    return model;
  }
};

// threads= of every stage, as the command line's --threads (0: all cores; at most 1024; more than
// the cores are clamped to them)
int Threads(long long threads) { return gs::base::ResolveThreads(threads, "threads", nullptr); }

// the CLI's content cache unless told otherwise: None gives the default folder ($XDG_CACHE_HOME/graspsim,
// else ~/.cache/graspsim), "" no cache, anything else that folder
std::string CacheDirOf(const std::optional<std::string>& cache_dir) {
  return cache_dir ? *cache_dir : gs::base::DefaultCacheDir();
}

World LoadScene(const std::string& path, const std::optional<std::string>& cache_dir) {
  World w;
  w.path = path;
  gs::sim::CompileOptions options;
  options.cache_dir = CacheDirOf(cache_dir);
  py::gil_scoped_release release;
  const gs::sim::Scene scene = gs::sim::LoadScene(path);
  w.model = gs::sim::WorldModel::Compile(scene, nullptr, options);
  return w;
}

py::object Plan(const py::object& points, const py::object& normals, int top, std::optional<double> friction,
                double max_width_m, double min_width_m, const std::string& mode, long long threads,
                std::optional<std::string> frame, std::optional<World> world, const py::object& alignment) {
  gs::base::PointCloud cloud = CloudOf(points, normals, "points", "normals", gs::NonFinitePoints::kReject);
  std::optional<gs::pipeline::Placement> placement;
  if (!alignment.is_none()) {
    if (!py::isinstance<py::dict>(alignment)) throw py::type_error("alignment must be a dict (an align() result)");
    placement = gs::pipeline::PlacementFromJson(FromPython(alignment, "alignment"), "alignment");
  }
  gs::pipeline::PlanStageParams params;
  params.planner.top = top;
  params.planner.mode = mode;
  params.planner.max_width_m = max_width_m;
  params.planner.min_width_m = min_width_m;
  params.planner.threads = Threads(threads);
  if (placement)
    params.frame = frame.value_or("");  // the frame of the written grasps ("": the planning frame)
  else
    params.planner.frame = frame.value_or("O");  // the cloud's frame
  if (world) {
    params.planner.friction = world->get().planner_friction();
    params.planner.max_width_m = world->get().hand().max_opening_m();
  }
  if (friction) params.planner.friction = *friction;
  nlohmann::json j = WithPythonNames({{"(an alignment in a known scene)", "(align() with world= or X_WS=)"},
                                      {"(an alignment in a scene)", "(align() with world=)"},
                                      {gs::plan_field::kMinWidth, "min_width_m"},
                                      {gs::plan_field::kMaxWidth, "max_width_m"},
                                      {gs::plan_field::kTop, "top"},
                                      {gs::plan_field::kFriction, "friction"},
                                      {gs::plan_field::kFrame, "frame"}},
                                     [&] {
                                       py::gil_scoped_release release;
                                       const gs::pipeline::PlanStageResult r =
                                           gs::pipeline::Plan(cloud, placement, params);
                                       return gs::pipeline::PlanToJson(r, "<numpy>", false);
                                     });
  return ToPython(gs::base::WithVersion(std::move(j)));
}

py::object Simulate(const World& world, const py::object& grasps, int top, long long threads, unsigned long long seed,
                    bool margin, const std::string& verify) {
  const std::shared_ptr<const gs::sim::WorldModel> held = world.Hold();
  const gs::sim::WorldModel& model = *held;
  if (top < 0) throw gs::base::InputError("simulate", "top must be at least 0 (0: all), got " + std::to_string(top));
  // a plan() result, a grasps.json document, or a list of grasp dicts (frame O)
  nlohmann::json doc;
  if (py::isinstance<py::dict>(grasps)) {
    doc = FromPython(grasps, "grasps");
  } else if (py::isinstance<py::list>(grasps) || py::isinstance<py::tuple>(grasps)) {
    doc = {{"frame", "O"}, {"grasps", FromPython(grasps, "grasps")}};
  } else {
    throw py::type_error("grasps must be a dict (a plan() result or a grasps.json document) or a list of grasps");
  }
  const gs::base::GraspSet set = gs::base::GraspSetFromJson(doc, "grasps");
  gs::pipeline::SimulateParams params;
  params.top = top;
  params.threads = Threads(threads);
  params.seed = seed;
  params.options.margin = margin;
  if (!verify.empty()) {
    params.options.verify = gs::sim::VerifyFromString(verify);
    if (!params.options.verify)
      throw gs::base::InputError("verify", "must be " + gs::sim::VerifyNames() + ", not '" + verify + "'");
  }
  nlohmann::json j = WithPythonNames({{gs::pipeline::field::kMargin, "margin"},
                                      {gs::pipeline::field::kVerify, "verify"},
                                      {"use trial.protocol graspsim", "use a scene with trial.protocol graspsim"}},
                                     [&] {
                                       py::gil_scoped_release release;
                                       const gs::pipeline::SimulateResult r =
                                           gs::pipeline::Simulate(model, set, params, "grasps");
                                       return gs::pipeline::SimulateToJson(r, model, "<python>", false);
                                     });
  return ToPython(gs::base::WithVersion(std::move(j)));
}

py::dict Scan(const std::string& mesh_path, double scale, unsigned long long seed, long long threads) {
  gs::sim::ScanResult r;
  gs::sim::ScanParams params;
  params.seed = seed;
  params.threads = Threads(threads);
  {
    py::gil_scoped_release release;
    gs::sim::MeshLoadOptions options;
    options.scale = Eigen::Vector3d::Constant(scale);
    const gs::sim::TriangleMesh mesh = gs::sim::LoadMesh(mesh_path, options);
    r = gs::pipeline::Scan(mesh, params);
  }
  py::dict d;
  d["summary"] = ToPython(gs::base::WithVersion(gs::pipeline::ScanToJson(r, params, false)));
  d["points"] = Array3(std::move(r.model.points));
  d["normals"] = Array3(std::move(r.model.normals));
  return d;
}

// view: the scene's work sensor S sees the whole scene (`graspsim view`)
py::dict View(const World& world, unsigned long long seed) {
  const std::shared_ptr<const gs::sim::WorldModel> held = world.Hold();
  const gs::sim::WorldModel& model = *held;
  gs::sim::DepthView v;
  {
    py::gil_scoped_release release;
    v = gs::pipeline::WorkView(model, seed);
  }
  const nlohmann::json j = gs::base::WithVersion(gs::pipeline::WorkViewToJson(v, model, seed));
  py::dict d = ToPython(j).cast<py::dict>();
  d["X_WS"] = Pose4(model.scene().work.X_WS);
  d["target_label"] = model.scene().target_index;
  d["points"] = Array3(std::move(v.cloud.points));
  d["labels"] = Array1(std::move(v.labels));
  d["pixels"] = Array1(std::move(v.pixels));
  return d;
}

// The model an extraction sizes clusters by: a model cloud (N, 3), or a World (its target's mesh)
gs::base::PointCloud ModelOf(const py::handle& model, const std::string& what) {
  if (py::isinstance<World>(model)) {
    gs::base::PointCloud c;
    for (const auto& v : model.cast<const World&>().get().target().mesh_O.vertices) c.points.push_back(v.cast<float>());
    return c;
  }
  return CloudOf(model, py::none(), what, "", gs::NonFinitePoints::kSkip);
}

py::dict Extract(const py::object& view_points, const py::object& model, double cluster_tolerance_m,
                 size_t min_plane_points, unsigned long long seed) {
  const gs::base::PointCloud view = CloudOf(view_points, py::none(), "view_points", "", gs::NonFinitePoints::kSkip);
  const gs::base::PointCloud model_M = ModelOf(model, "model");
  if (!(cluster_tolerance_m > 0.0) || !std::isfinite(cluster_tolerance_m))
    throw gs::base::InputError("extract", "cluster_tolerance_m must be a positive number (m)");
  if (min_plane_points < 1) throw gs::base::InputError("extract", "min_plane_points must be at least 1");
  gs::pipeline::ExtractParams params;
  params.segment.cluster_tolerance_m = cluster_tolerance_m;
  params.segment.min_plane_points = min_plane_points;
  params.segment.seed = seed;
  gs::pipeline::ExtractResult r;
  {
    py::gil_scoped_release release;
    r = gs::pipeline::Extract(view, model_M, params);
  }
  size_t returns = 0;  // the view's points with a return (an organized view also holds NaN pixels)
  for (const auto& p : view.points) returns += p.allFinite() ? 1 : 0;
  py::dict d = ToPython(gs::base::WithVersion(gs::pipeline::ExtractToJson(r, returns))).cast<py::dict>();
  d["points"] = Array3(std::move(r.segment.object.points));
  d["indices"] = Array1(std::move(r.segment.indices));
  return d;
}

py::dict Align(const py::object& model_points, const py::object& view_points, const py::object& model_normals,
               const std::string& method, double voxel_m, unsigned long long seed, long long threads,
               std::optional<World> world, const py::object& X_WS, const std::optional<std::string>& cache_dir) {
  const gs::base::PointCloud model_M =
      CloudOf(model_points, model_normals, "model_points", "model_normals", gs::NonFinitePoints::kSkip);
  const gs::base::PointCloud view_S = CloudOf(view_points, py::none(), "view_points", "", gs::NonFinitePoints::kSkip);
  if (method != "default" && method != "sac-ia")
    throw gs::base::InputError("align", "method must be 'default' or 'sac-ia', not '" + method + "'");
  gs::pipeline::AlignFrames frames;
  if (world && !X_WS.is_none()) throw gs::base::InputError("align", "give world or X_WS, not both");
  if (world) frames = {world->get().scene().work.X_WS, world->get().target().X_WO};
  if (!X_WS.is_none()) frames.X_WS = PoseArg(X_WS, "X_WS");
  gs::pipeline::AlignStageParams params;
  params.align.method = method;
  params.align.voxel_m = voxel_m;
  params.align.seed = seed;
  params.align.threads = Threads(threads);
  params.align.model_cache.dir = CacheDirOf(cache_dir);
  nlohmann::json j;
  try {
    py::gil_scoped_release release;
    j = gs::pipeline::AlignToJson(gs::pipeline::Align(model_M, view_S, params, frames), "<numpy>", "<numpy>", false);
  } catch (const gs::base::InputError& e) {  // the stage names the clouds "model" and "view" (the CLI: their files)
    if (e.source() == "model") throw gs::base::InputError("model_points", e.problem());
    if (e.source() == "view") throw gs::base::InputError("view_points", e.problem());
    throw;
  }
  py::dict d = ToPython(gs::base::WithVersion(j)).cast<py::dict>();
  PosesAsArrays(d, j);
  return d;
}

// What plan() does with its cloud arguments before planning, alone (for measuring it): with `checks`
// the conversion and the checks, without them the conversion into the planner's storage only.
// Returns the number of points.
size_t ConvertCloud(const py::object& points, const py::object& normals, bool checks) {
  if (checks) return CloudOf(points, normals, "points", "normals", gs::NonFinitePoints::kReject).size();
  gs::base::PointCloud cloud;
  cloud.points = Rows3(points, "points");
  if (!normals.is_none()) cloud.normals = Rows3(normals, "normals");
  return cloud.size();
}

}  // namespace

PYBIND11_MODULE(_graspsim, m) {
  m.doc() = "graspsim: plan grasps on point clouds and prove them in a zero-gravity Bullet world";
  m.attr("__version__") = gs::base::kVersion;
  // graspsim.InputError: bad input, "FILE[:LINE]: what is wrong" (a ValueError)
  py::register_exception<gs::base::InputError>(m, "InputError", PyExc_ValueError);

  py::class_<World>(m, "World", "A compiled scene (graspsim.load_scene): meshes, mass properties, convex parts, hand")
      .def_property_readonly("path", [](const World& w) { return w.path; })
      .def_property_readonly("target", [](const World& w) { return w.get().target().name; })
      .def_property_readonly("max_opening_m", [](const World& w) { return w.get().hand().max_opening_m(); })
      .def_property_readonly("planner_friction", [](const World& w) { return w.get().planner_friction(); })
      .def_property_readonly("closed", [](const World& w) { return !w.model; })
      .def(
          "close", [](World& w) { w.model.reset(); }, "Frees the compiled model; later use raises ValueError")
      .def(
          "target_surface",
          [](const World& w, size_t count, unsigned long long seed) {
            if (count > gs::kMaxCloudPoints)
              throw gs::base::InputError("count", "must be at most " + std::to_string(gs::kMaxCloudPoints) +
                                                      " (the points a cloud may have), got " + std::to_string(count));
            gs::base::PointCloud c = gs::sim::SampleSurface(w.get().target().mesh_O, count, seed);
            return py::make_tuple(Array3(std::move(c.points)), Array3(std::move(c.normals)));
          },
          py::arg("count") = 4000, py::arg("seed") = 1,
          "(points, normals): `count` points sampled on the target's surface, (N, 3) float32, frame O, metres");

  m.def("load_scene", &LoadScene, py::arg("path"), py::arg("cache_dir") = py::none(),
        "Reads and compiles a scene file (YAML); InputError naming the file on bad input. cache_dir: None (the "
        "CLI's cache: $XDG_CACHE_HOME/graspsim or ~/.cache/graspsim), \"\" (none) or a folder");
  m.def("view", &View, py::arg("world"), py::kw_only(), py::arg("seed") = 1,
        "The scene's work sensor's view, frame S: {points (N, 3) float32, labels, pixels, X_WS, target_label, ...}");
  m.def("extract", &Extract, py::arg("view_points"), py::arg("model"), py::kw_only(),
        py::arg("cluster_tolerance_m") = 0.012, py::arg("min_plane_points") = 1500, py::arg("seed") = 1,
        "The object's partial view cut out of a scene view (frame S); `model` an (N, 3) cloud or a World: "
        "{found, points, indices, planes_removed, ...}");
  m.def("align", &Align, py::arg("model_points"), py::arg("view_points"), py::kw_only(),
        py::arg("model_normals") = py::none(), py::arg("method") = "default", py::arg("voxel_m") = 0.0,
        py::arg("seed") = 1, py::arg("threads") = 1, py::arg("world") = py::none(), py::arg("X_WS") = py::none(),
        py::arg("cache_dir") = py::none(),
        "X_SM, the model (frame M) located in the view (frame S): alignment.json as a dict, poses as 4x4 arrays");
  m.def("plan", &Plan, py::arg("points"), py::arg("normals") = py::none(), py::kw_only(), py::arg("top") = 10,
        py::arg("friction") = py::none(), py::arg("max_width_m") = 0.10, py::arg("min_width_m") = 0.01,
        py::arg("mode") = "ranked", py::arg("threads") = 1, py::arg("frame") = py::none(),
        py::arg("world") = py::none(), py::arg("alignment") = py::none(),
        "Grasp pairs on an (N, 3) float32/float64 cloud (m) with optional (N, 3) outward normals, or on the model "
        "placed by an align() result; grasps.json as a dict");
  m.def("simulate", &Simulate, py::arg("world"), py::arg("grasps"), py::kw_only(), py::arg("top") = 0,
        py::arg("threads") = 1, py::arg("seed") = 1, py::arg("margin") = false, py::arg("verify") = "",
        "Executes grasps (frame O, or as the document says) in the world; trials.json as a dict. verify: the "
        "convergence gate, 'off', 'near' or 'all' ('': the scene's trial.convergence.verify)");
  m.def("scan", &Scan, py::arg("mesh"), py::kw_only(), py::arg("scale") = 1.0, py::arg("seed") = 1,
        py::arg("threads") = 1,
        "The six-sensor rig scan of a mesh fused into the model cloud, frame O: {points, normals, summary}");
  m.def("_convert_cloud", &ConvertCloud, py::arg("points"), py::arg("normals") = py::none(), py::kw_only(),
        py::arg("checks") = true,
        "plan()'s conversion (and with `checks` its checks) of its cloud arguments alone, for measuring: the count");
}
