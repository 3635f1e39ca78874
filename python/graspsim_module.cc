// graspsim's Python module (pybind11): the pipeline's stages on numpy arrays and plain Python
// objects (docs/api.md, "Python"). The results are the documents the command line writes
// (grasps.json, trials.json) as dicts and lists; the clouds are numpy arrays.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "base/cloud.h"
#include "base/error.h"
#include "base/grasp.h"
#include "base/version.h"
#include "pipeline/plan.h"
#include "pipeline/scan.h"
#include "pipeline/simulate.h"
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

// plain Python objects (and numpy arrays and scalars) -> nlohmann::json; `what` names the argument
nlohmann::json FromPython(const py::handle& o, const std::string& what) {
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
      j[key] = FromPython(kv.second, what + "['" + key + "']");
    }
    return j;
  }
  if (py::isinstance<py::array>(o)) return FromPython(o.attr("tolist")(), what);
  if (py::hasattr(o, "item") && py::hasattr(o, "dtype")) return FromPython(o.attr("item")(), what);  // numpy scalar
  if (py::isinstance<py::list>(o) || py::isinstance<py::tuple>(o)) {
    nlohmann::json j = nlohmann::json::array();
    size_t i = 0;
    for (const auto& e : o) j.push_back(FromPython(e, what + "[" + std::to_string(i++) + "]"));
    return j;
  }
  throw py::type_error(what + ": cannot take a " + std::string(py::str(o.get_type().attr("__name__"))));
}

// An (N, 3) float64 C-contiguous numpy array into Vector3f rows; ValueError/TypeError naming `what`.
std::vector<Eigen::Vector3f> Rows3(const py::handle& o, const std::string& what) {
  if (!py::isinstance<py::array>(o)) throw py::type_error(what + " must be a numpy array of shape (N, 3), float64");
  const py::array a = py::reinterpret_borrow<py::array>(o);
  if (!py::isinstance<py::array_t<double>>(a))
    throw py::type_error(what + " must have dtype float64, not " + std::string(py::str(a.dtype())));
  if (a.ndim() != 2 || a.shape(1) != 3) {
    std::string shape = "(";
    for (py::ssize_t i = 0; i < a.ndim(); ++i) shape += (i ? ", " : "") + std::to_string(a.shape(i));
    throw py::value_error(what + " must have shape (N, 3), not " + shape + (a.ndim() == 1 ? ",)" : ")"));
  }
  if (!(a.flags() & py::array::c_style))
    throw py::value_error(what + " must be C-contiguous (numpy.ascontiguousarray)");
  const py::ssize_t n = a.shape(0);
  const double* d = static_cast<const double*>(a.data());
  std::vector<Eigen::Vector3f> rows(static_cast<size_t>(n));
  for (py::ssize_t i = 0; i < n; ++i)
    rows[i] = Eigen::Vector3f(static_cast<float>(d[3 * i]), static_cast<float>(d[3 * i + 1]),
                              static_cast<float>(d[3 * i + 2]));
  return rows;
}

// rows as an (N, 3) float64 array
py::array_t<double> Array3(const std::vector<Eigen::Vector3f>& rows) {
  py::array_t<double> a({static_cast<py::ssize_t>(rows.size()), static_cast<py::ssize_t>(3)});
  auto m = a.mutable_unchecked<2>();
  for (size_t i = 0; i < rows.size(); ++i)
    for (int k = 0; k < 3; ++k) m(i, k) = rows[i][k];
  return a;
}

// The cloud of plan(): points (N, 3) and optional normals (N, 3), refused as `plan --cloud` refuses
// a cloud file (non-finite points or normals, zero normals, far points), naming the argument.
gs::PointCloud CloudOf(const py::handle& points, const py::handle& normals) {
  gs::PointCloud cloud;
  cloud.points = Rows3(points, "points");
  if (!normals.is_none()) {
    cloud.normals = Rows3(normals, "normals");
    if (cloud.normals.size() != cloud.points.size())
      throw py::value_error("normals must have one row per point: " + std::to_string(cloud.normals.size()) +
                            " rows for " + std::to_string(cloud.points.size()) + " points");
    for (size_t i = 0; i < cloud.normals.size(); ++i) {
      if (!cloud.normals[i].allFinite()) throw gs::InputError("normals", "row " + std::to_string(i) + " is not finite");
      if (cloud.normals[i].norm() < 1e-6f)
        throw gs::InputError("normals", "row " + std::to_string(i) + " has zero length");
    }
  }
  gs::CheckCloudBounds(cloud, "points", gs::NonFinitePoints::kReject, "");
  return cloud;
}

// A compiled scene: the world model every trial shares (read-only, so trials may run in threads).
struct World {
  std::shared_ptr<const gs::sim::WorldModel> model;
  std::string path;
  const gs::sim::WorldModel& get() const {
    if (!model) throw py::value_error("world: this World is closed");
    return *model;
  }
};

World LoadScene(const std::string& path, const std::string& cache_dir) {
  World w;
  w.path = path;
  gs::sim::CompileOptions options;
  options.cache_dir = cache_dir;
  py::gil_scoped_release release;
  const gs::sim::Scene scene = gs::sim::LoadScene(path);
  w.model = gs::sim::WorldModel::Compile(scene, nullptr, options);
  return w;
}

py::object Plan(const py::object& points, const py::object& normals, int top, std::optional<double> friction,
                double max_width_m, double min_width_m, const std::string& mode, int threads, const std::string& frame,
                std::optional<World> world) {
  gs::PointCloud cloud = CloudOf(points, normals);
  gs::pipeline::PlanStageParams params;
  params.planner.top = top;
  params.planner.mode = mode;
  params.planner.max_width_m = max_width_m;
  params.planner.min_width_m = min_width_m;
  params.planner.threads = threads;
  params.planner.frame = frame;
  if (world) {
    params.planner.friction = world->get().planner_friction();
    params.planner.max_width_m = world->get().hand().max_opening_m();
  }
  if (friction) params.planner.friction = *friction;
  nlohmann::json j;
  {
    py::gil_scoped_release release;
    const gs::pipeline::PlanStageResult r = gs::pipeline::Plan(cloud, std::nullopt, params);
    j = gs::pipeline::PlanToJson(r, "<numpy>", false);
  }
  return ToPython(gs::WithVersion(std::move(j)));
}

py::object Simulate(const World& world, const py::object& grasps, int top, int threads, unsigned long long seed,
                    bool margin) {
  const gs::sim::WorldModel& model = world.get();
  // a plan() result, a grasps.json document, or a list of grasp dicts (frame O)
  nlohmann::json doc;
  if (py::isinstance<py::dict>(grasps)) {
    doc = FromPython(grasps, "grasps");
  } else if (py::isinstance<py::list>(grasps) || py::isinstance<py::tuple>(grasps)) {
    doc = {{"frame", "O"}, {"grasps", FromPython(grasps, "grasps")}};
  } else {
    throw py::type_error("grasps must be a dict (a plan() result or a grasps.json document) or a list of grasps");
  }
  const gs::GraspSet set = gs::GraspSetFromJson(doc, "grasps");
  gs::pipeline::SimulateParams params;
  params.top = top;
  params.threads = threads;
  params.seed = seed;
  params.margin = margin;
  nlohmann::json j;
  {
    py::gil_scoped_release release;
    const gs::pipeline::SimulateResult r = gs::pipeline::Simulate(model, set, params, "grasps");
    j = gs::pipeline::SimulateToJson(r, model, "<python>", false);
  }
  return ToPython(gs::WithVersion(std::move(j)));
}

py::dict Scan(const std::string& mesh_path, double scale, unsigned long long seed, int threads) {
  gs::sim::ScanResult r;
  gs::sim::ScanParams params;
  params.seed = seed;
  params.threads = threads;
  {
    py::gil_scoped_release release;
    gs::sim::MeshLoadOptions options;
    options.scale = Eigen::Vector3d::Constant(scale);
    const gs::sim::TriangleMesh mesh = gs::sim::LoadMesh(mesh_path, options);
    r = gs::pipeline::Scan(mesh, params);
  }
  py::dict d;
  d["points"] = Array3(r.model.points);
  d["normals"] = Array3(r.model.normals);
  d["summary"] = ToPython(gs::WithVersion(gs::pipeline::ScanToJson(r, params, false)));
  return d;
}

}  // namespace

PYBIND11_MODULE(_graspsim, m) {
  m.doc() = "graspsim: plan grasps on point clouds and prove them in a zero-gravity Bullet world";
  m.attr("__version__") = gs::kVersion;
  // graspsim.InputError: bad input, "FILE[:LINE]: what is wrong" (a ValueError)
  py::register_exception<gs::InputError>(m, "InputError", PyExc_ValueError);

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
            const gs::PointCloud c = gs::sim::SampleSurface(w.get().target().mesh_O, count, seed);
            return py::make_tuple(Array3(c.points), Array3(c.normals));
          },
          py::arg("count") = 4000, py::arg("seed") = 1,
          "(points, normals): `count` points sampled on the target's surface, frame O, metres");

  m.def("load_scene", &LoadScene, py::arg("path"), py::arg("cache_dir") = "",
        "Reads and compiles a scene file (YAML); InputError naming the file on bad input");
  m.def("plan", &Plan, py::arg("points"), py::arg("normals") = py::none(), py::kw_only(), py::arg("top") = 10,
        py::arg("friction") = py::none(), py::arg("max_width_m") = 0.10, py::arg("min_width_m") = 0.01,
        py::arg("mode") = "ranked", py::arg("threads") = 1, py::arg("frame") = "O", py::arg("world") = py::none(),
        "Grasp pairs on an (N, 3) float64 cloud (m) with optional (N, 3) outward normals; grasps.json as a dict");
  m.def("simulate", &Simulate, py::arg("world"), py::arg("grasps"), py::kw_only(), py::arg("top") = 0,
        py::arg("threads") = 1, py::arg("seed") = 1, py::arg("margin") = false,
        "Executes grasps (frame O, or as the document says) in the world; trials.json as a dict");
  m.def("scan", &Scan, py::arg("mesh"), py::kw_only(), py::arg("scale") = 1.0, py::arg("seed") = 1,
        py::arg("threads") = 1,
        "The six-sensor rig scan of a mesh fused into the model cloud, frame O: {points, normals, summary}");
}
