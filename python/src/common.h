#pragma once
/** @file
Shared pieces of the Python bindings: conversions between numpy arrays and the library's
fixed-size types with messages that name the argument, and the module's exception classes. */

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "clutterfly/environment/environment.h"

namespace clutterfly::python {

namespace py = pybind11;

/** A float64 array of the argument (any sequence of numbers).
@throws std::invalid_argument naming `what` if it is not numeric. */
py::array_t<double, py::array::c_style | py::array::forcecast> AsArray(const py::handle& value,
                                                                       const std::string& what);

/** Three numbers (a point, metres). @throws std::invalid_argument "WHAT: expected 3 numbers, got
SHAPE". Not finite values pass: the library's checks name them. */
Eigen::Vector3d Vector3Of(const py::handle& value, const std::string& what);

/** An N x 3 array of points (a single point of 3 numbers counts as 1 x 3 only if `allow_single`). */
std::vector<Eigen::Vector3d> PointsOf(const py::handle& value, const std::string& what);

/** Six numbers XMIN, YMIN, ZMIN, XMAX, YMAX, ZMAX, or a 2 x 3 array [min, max] (metres).
@throws std::invalid_argument naming `what` if the shape is wrong or a min is not below its max. */
Eigen::AlignedBox3d BoundsOf(const py::handle& value, const std::string& what);

/** The box as a (6,) array [xmin, ymin, zmin, xmax, ymax, zmax]. */
py::array_t<double> BoundsArray(const Eigen::AlignedBox3d& box);

/** N x 3 array of points. */
py::array_t<double> PointsArray(const std::vector<Eigen::Vector3d>& points);

/** An environment argument: a clutterfly.Environment (copied) or a course name / YAML / URDF
path (loaded). */
environment::Environment EnvironmentOf(const py::handle& value);

/** The CLI's --start, --goal, --via, --bounds, --radius and --seed (appended) applied to `env`
(environment::ApplyOverrides()); None leaves the value. */
void ApplyMission(environment::Environment* env, const py::object& start, const py::object& goal,
                  const py::object& via, const py::object& bounds, const py::object& radius,
                  const py::object& seeds);

/** Writes `contents` to `path` atomically (io::WriteFileAtomically()) and returns None, or
returns the contents (str, or bytes if `binary`) when `path` is None. */
py::object WriteOrReturn(const std::string& contents, const py::object& path, bool binary = false);

/** The module's exception classes (created in module.cc). */
struct Errors {
  py::object planning;
  py::object infeasible;
  py::object time_limit;
  py::object certificate;
  py::object numerical;
};
Errors& ModuleErrors();

void DefineEnvironment(py::module_& m);
void DefineRegions(py::module_& m);
void DefineTrajectory(py::module_& m);
void DefinePlan(py::module_& m);
void DefineFlight(py::module_& m);

}  // namespace clutterfly::python
