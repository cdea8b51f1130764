// The `clutterfly._clutterfly` extension module: see docs/python.md. The package's __init__.py
// re-exports everything defined here.

#include <stdexcept>
#include <string>

#include <fmt/format.h>

#include "clutterfly/environment/loaders.h"
#include "clutterfly/io/atomic_file.h"
#include "common.h"

namespace clutterfly::python {

py::array_t<double, py::array::c_style | py::array::forcecast> AsArray(const py::handle& value,
                                                                       const std::string& what) {
  auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(value);
  if (!a) {
    PyErr_Clear();
    throw std::invalid_argument(what + ": expected numbers, got " +
                                std::string(py::str(py::type::of(value).attr("__name__"))));
  }
  return a;
}

namespace {
std::string ShapeOf(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}
}  // namespace

Eigen::Vector3d Vector3Of(const py::handle& value, const std::string& what) {
  const auto a = AsArray(value, what);
  if (a.size() != 3 || a.ndim() > 2) {
    throw std::invalid_argument(what + ": expected 3 numbers (x, y, z in metres), got shape " + ShapeOf(a));
  }
  return {a.data()[0], a.data()[1], a.data()[2]};
}

std::vector<Eigen::Vector3d> PointsOf(const py::handle& value, const std::string& what) {
  const auto a = AsArray(value, what);
  if (a.size() == 0) return {};
  if (a.ndim() != 2 || a.shape(1) != 3) {
    throw std::invalid_argument(what + ": expected an N x 3 array of points (metres), got shape " + ShapeOf(a));
  }
  std::vector<Eigen::Vector3d> out;
  for (py::ssize_t i = 0; i < a.shape(0); ++i) out.emplace_back(a.at(i, 0), a.at(i, 1), a.at(i, 2));
  return out;
}

Eigen::AlignedBox3d BoundsOf(const py::handle& value, const std::string& what) {
  const auto a = AsArray(value, what);
  if (a.size() != 6) {
    throw std::invalid_argument(what + ": expected 6 numbers XMIN, YMIN, ZMIN, XMAX, YMAX, ZMAX "
                                "(metres), got shape " + ShapeOf(a));
  }
  const double* d = a.data();
  const Eigen::Vector3d lo(d[0], d[1], d[2]), hi(d[3], d[4], d[5]);
  for (int i = 0; i < 3; ++i) {
    if (!(lo[i] < hi[i]) || !std::isfinite(lo[i]) || !std::isfinite(hi[i])) {
      throw std::invalid_argument(fmt::format("{}: expected finite numbers with each min below its "
                                              "max, got [{}, {}, {}, {}, {}, {}]",
                                              what, d[0], d[1], d[2], d[3], d[4], d[5]));
    }
  }
  return Eigen::AlignedBox3d(lo, hi);
}

py::array_t<double> BoundsArray(const Eigen::AlignedBox3d& box) {
  py::array_t<double> out(6);
  auto r = out.mutable_unchecked<1>();
  for (int i = 0; i < 3; ++i) {
    r(i) = box.min()[i];
    r(i + 3) = box.max()[i];
  }
  return out;
}

py::array_t<double> PointsArray(const std::vector<Eigen::Vector3d>& points) {
  py::array_t<double> out({static_cast<py::ssize_t>(points.size()), py::ssize_t{3}});
  auto r = out.mutable_unchecked<2>();
  for (size_t i = 0; i < points.size(); ++i) {
    for (int k = 0; k < 3; ++k) r(i, k) = points[i][k];
  }
  return out;
}

py::object WriteOrReturn(const std::string& contents, const py::object& path, bool binary) {
  if (path.is_none()) return binary ? py::object(py::bytes(contents)) : py::object(py::str(contents));
  io::WriteFileAtomically(py::str(path).cast<std::string>(), contents);
  return py::none();
}

Errors& ModuleErrors() {
  static Errors* errors = new Errors();  // lives as long as the interpreter; never destroyed
  return *errors;
}

namespace {
py::object NewError(py::module_& m, const char* name, const py::handle& base, const char* doc) {
  const std::string qualified = std::string("clutterfly.") + name;
  py::object cls = py::reinterpret_steal<py::object>(
      PyErr_NewExceptionWithDoc(qualified.c_str(), doc, base.ptr(), nullptr));
  if (!cls) throw py::error_already_set();
  m.attr(name) = cls;
  return cls;
}
}  // namespace

}  // namespace clutterfly::python

PYBIND11_MODULE(_clutterfly, m) {
  namespace cp = clutterfly::python;
  namespace py = pybind11;
  m.doc() = "clutterfly: certified quadrotor trajectories through obstacle fields (docs/python.md)";
  cp::Errors& e = cp::ModuleErrors();
  e.planning = cp::NewError(m, "PlanningError", PyExc_RuntimeError,
                            "A plan without a certified trajectory (the CLI's exit codes 3, 4, 5; "
                            "1 for NumericalError). `result` holds the PlanResult.");
  e.infeasible = cp::NewError(m, "InfeasibleError", e.planning,
                              "The goal or a waypoint cannot be reached through the free space (exit 3).");
  e.time_limit = cp::NewError(m, "TimeLimitError", e.planning,
                              "The time limit passed without a certified trajectory (exit 4).");
  e.certificate = cp::NewError(m, "CertificateError", e.planning,
                               "The planner's trajectory failed the independent certificate (exit 5).");
  e.numerical = cp::NewError(m, "NumericalError", e.planning,
                             "The solvers failed without a solution: a bug to report (exit 1).");
  // File errors of io/ are OSError (they name the path and the system's reason).
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const clutterfly::io::FileError& err) {
      PyErr_SetString(PyExc_OSError, err.what());
    }
  });
  cp::DefineEnvironment(m);
  cp::DefineRegions(m);
  cp::DefineTrajectory(m);
  cp::DefinePlan(m);
  cp::DefineFlight(m);
}
