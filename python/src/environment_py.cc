// clutterfly.Environment, clutterfly.Obstacle, loaders and obstacle primitives.

#include <fmt/format.h>

#include "clutterfly/environment/loaders.h"
#include "clutterfly/environment/mission.h"
#include "clutterfly/environment/primitives.h"
#include "clutterfly/environment/random_fields.h"
#include "common.h"

namespace clutterfly::python {
namespace {

using environment::Environment;
using environment::Obstacle;

py::array_t<double> VerticesOf(const Obstacle& o) {
  const Eigen::Matrix3Xd& v = o.hull.vertices();
  py::array_t<double> out({static_cast<py::ssize_t>(v.cols()), py::ssize_t{3}});
  auto r = out.mutable_unchecked<2>();
  for (Eigen::Index i = 0; i < v.cols(); ++i) {
    for (int k = 0; k < 3; ++k) r(i, k) = v(k, i);
  }
  return out;
}

Eigen::Matrix3Xd Matrix3XOf(const py::handle& points, const std::string& what) {
  const std::vector<Eigen::Vector3d> p = PointsOf(points, what);
  Eigen::Matrix3Xd m(3, p.size());
  for (size_t i = 0; i < p.size(); ++i) m.col(i) = p[i];
  return m;
}

/** A random field with the options both generators share (environment/random_fields.h). */
template <typename Options>
Environment GenerateField(Options o, const py::object& region, double min_radius, double max_radius,
                          double radius, unsigned seed, Environment (*generate)(const Options&)) {
  if (!region.is_none()) o.region = BoundsOf(region, "region");
  o.min_radius = min_radius;
  o.max_radius = max_radius;
  o.vehicle_radius = radius;
  o.seed = seed;
  return generate(o);
}

}  // namespace

void ApplyMission(environment::Environment* env, const py::object& start, const py::object& goal, const py::object& via,
                  const py::object& bounds, const py::object& radius, const py::object& seeds) {
  environment::EnvironmentOverrides o;
  if (!start.is_none()) o.start = Vector3Of(start, "start");
  if (!goal.is_none()) o.goal = Vector3Of(goal, "goal");
  if (!via.is_none()) o.waypoints = PointsOf(via, "via");
  if (!bounds.is_none()) o.bounds = BoundsOf(bounds, "bounds");
  if (!radius.is_none()) o.vehicle_radius = radius.cast<double>();
  if (!seeds.is_none()) o.seeds = PointsOf(seeds, "seeds");
  environment::ApplyOverrides(o, env);
}


environment::Environment EnvironmentOf(const py::handle& value) {
  if (py::isinstance<Environment>(value)) return value.cast<Environment>();
  if (py::isinstance<py::str>(value) || py::hasattr(value, "__fspath__")) {
    return environment::LoadEnvironment(py::str(value).cast<std::string>());
  }
  throw std::invalid_argument("environment: expected a clutterfly.Environment, a course name or a "
                              "YAML/URDF path, got " +
                              std::string(py::str(py::type::of(value).attr("__name__"))));
}

void DefineEnvironment(py::module_& m) {
  py::class_<Obstacle>(m, "Obstacle",
                       "One convex obstacle: the hull of `vertices` (N x 3, metres), also as the "
                       "half-spaces A x <= b (rows of A unit outward normals).")
      .def(py::init([](const py::object& points, const std::string& name) {
             return environment::MakeObstacle(name, Matrix3XOf(points, "points"));
           }),
           py::arg("points"), py::arg("name") = "hull",
           "The convex hull of `points` (N x 3, metres; qhull).\n\n"
           "Raises ValueError if the points are degenerate (fewer than 4, coplanar) or not finite.")
      .def_readonly("name", &Obstacle::name)
      .def_property_readonly("vertices", &VerticesOf, "Extreme points, N x 3 (metres).")
      .def_property_readonly("A", [](const Obstacle& o) { return Eigen::MatrixX3d(o.halfspaces.A()); })
      .def_property_readonly("b", [](const Obstacle& o) { return Eigen::VectorXd(o.halfspaces.b()); })
      .def("contains", [](const Obstacle& o, const py::object& x, double tol) {
             return o.halfspaces.Contains(Vector3Of(x, "x"), tol);
           }, py::arg("x"), py::arg("tol") = 0.0, "Whether point x (metres) lies in the obstacle.")
      .def("__repr__", [](const Obstacle& o) {
        return fmt::format("Obstacle('{}', {} vertices, {} faces)", o.name, o.hull.num_vertices(),
                           o.halfspaces.num_faces());
      });

  m.def("box", [](const py::object& center, const py::object& size, const py::object& rpy, const std::string& name) {
          return environment::MakeBox(name, Vector3Of(center, "center"), Vector3Of(size, "size"),
                                      rpy.is_none() ? Eigen::Vector3d::Zero() : Vector3Of(rpy, "rpy"));
        },
        py::arg("center"), py::arg("size"), py::arg("rpy") = py::none(), py::arg("name") = "box",
        "A box obstacle: centre and edge lengths (metres) along its axes, rotated by roll, pitch, "
        "yaw (radians; R = Rz Ry Rx).");
  m.def("cylinder", [](const py::object& a, const py::object& b, double radius, int sides, const std::string& name) {
          return environment::MakeCylinder(name, Vector3Of(a, "start"), Vector3Of(b, "end"), radius, sides);
        },
        py::arg("start"), py::arg("end"), py::arg("radius"),
        py::arg("sides") = environment::kDefaultCylinderSides, py::arg("name") = "cylinder",
        "The cylinder of `radius` (metres) around the segment start-end, as the prism with `sides` "
        "side faces that contains it.");
  m.def("sphere", [](const py::object& c, double radius, const std::string& name) {
          return environment::MakeSphere(name, Vector3Of(c, "center"), radius);
        },
        py::arg("center"), py::arg("radius"), py::arg("name") = "sphere",
        "The ball as an 80-face polyhedron that contains it.");

  py::class_<Environment>(m, "Environment",
                          "A planning environment: obstacles, world bounds, vehicle radius and the "
                          "mission (start, goal, waypoints, extra IRIS seeds). Metres.")
      .def(py::init([](std::vector<Obstacle> obstacles, const py::object& bounds, const py::object& radius,
                       const py::object& start, const py::object& goal, const py::object& via,
                       const py::object& seeds, const std::string& name) {
             Environment env;
             env.name = name;
             env.obstacles = std::move(obstacles);
             if (!bounds.is_none()) env.bounds = BoundsOf(bounds, "bounds");
             if (!radius.is_none()) env.vehicle_radius = radius.cast<double>();
             if (!start.is_none()) env.start = Vector3Of(start, "start");
             if (!goal.is_none()) env.goal = Vector3Of(goal, "goal");
             // The loaders' defaults for what is not given (bounds around the obstacles, ...).
             environment::FillMissionDefaults(&env, !bounds.is_none(), !start.is_none(), !goal.is_none(),
                                              !radius.is_none());
             if (!via.is_none()) env.waypoints = PointsOf(via, "via");
             if (!seeds.is_none()) env.seeds = PointsOf(seeds, "seeds");
             return env;
           }),
           py::arg("obstacles") = std::vector<Obstacle>{}, py::kw_only(), py::arg("bounds") = py::none(),
           py::arg("radius") = py::none(), py::arg("start") = py::none(), py::arg("goal") = py::none(),
           py::arg("via") = py::none(), py::arg("seeds") = py::none(), py::arg("name") = "python",
           "An environment from obstacles (clutterfly.box(), cylinder(), sphere(), Obstacle(points)).\n"
           "What is not given takes the file loaders' defaults: bounds around the obstacles grown by "
           "0.25 m, start and goal inside the -x and +x faces at mid height, radius 0.06 m.\n"
           "Nothing is checked until validate() (plan() validates).")
      .def_readwrite("name", &Environment::name)
      .def_readwrite("obstacles", &Environment::obstacles, "The true (uninflated) obstacles (a copy).")
      .def_property("bounds", [](const Environment& e) { return BoundsArray(e.bounds); },
                    [](Environment& e, const py::object& b) { e.bounds = BoundsOf(b, "bounds"); },
                    "[xmin, ymin, zmin, xmax, ymax, zmax] (metres).")
      .def_readwrite("radius", &Environment::vehicle_radius, "Vehicle radius (metres).")
      .def_property("start", [](const Environment& e) { return e.start; },
                    [](Environment& e, const py::object& v) { e.start = Vector3Of(v, "start"); })
      .def_property("goal", [](const Environment& e) { return e.goal; },
                    [](Environment& e, const py::object& v) { e.goal = Vector3Of(v, "goal"); })
      .def_property("via", [](const Environment& e) { return PointsArray(e.waypoints); },
                    [](Environment& e, const py::object& v) { e.waypoints = PointsOf(v, "via"); },
                    "Waypoints in order, N x 3.")
      .def_property("seeds", [](const Environment& e) { return PointsArray(e.seeds); },
                    [](Environment& e, const py::object& v) { e.seeds = PointsOf(v, "seeds"); },
                    "Extra IRIS seeds, N x 3.")
      .def("validate", [](const Environment& e) { environment::ValidateEnvironment(e); },
           "Raises ValueError, with the library's message, if the environment cannot be planned in "
           "(start inside an inflated obstacle, outside the bounds, non-finite values, ...).")
      .def("inflated", [](const Environment& e, double margin, const std::string& method, double tolerance) {
             return environment::InflateObstacles(e.obstacles, e.vehicle_radius + margin,
                                                  environment::InflationOptions{environment::ParseInflationMethod(method), tolerance});
           }, py::arg("tracking_margin") = 0.0, py::kw_only(), py::arg("inflation") = "bevel",
           py::arg("inflation_tolerance") = environment::InflationOptions{}.tolerance,
           "The obstacles inflated by the vehicle radius plus `tracking_margin` (metres), with "
           "`inflation` ('bevel', the planner's default, or 'faces') as plan(inflation=) does.")
      .def("clearance", [](const Environment& e, const py::object& x, const std::string& method, double tolerance) {
             const Eigen::Vector3d p = Vector3Of(x, "x");
             const environment::InflationOptions inflation{environment::ParseInflationMethod(method), tolerance};
             double best = std::numeric_limits<double>::infinity();
             for (const auto& o : e.obstacles) best = std::min(best, environment::InflatedClearance(o, e.vehicle_radius, p, inflation));
             return best;
           }, py::arg("x"), py::kw_only(), py::arg("inflation") = "bevel",
           py::arg("inflation_tolerance") = environment::InflationOptions{}.tolerance,
           "Signed clearance (metres) of point x from the nearest obstacle inflated by the radius "
           "(with `inflation`, as inflated()).")
      .def("with_mission", [](Environment e, const py::object& start, const py::object& goal, const py::object& via,
                              const py::object& bounds, const py::object& radius, const py::object& seeds) {
             ApplyMission(&e, start, goal, via, bounds, radius, seeds);
             return e;
           }, py::kw_only(), py::arg("start") = py::none(), py::arg("goal") = py::none(),
           py::arg("via") = py::none(), py::arg("bounds") = py::none(), py::arg("radius") = py::none(),
           py::arg("seeds") = py::none(),
           "A copy with the CLI's --start/--goal/--via/--bounds/--radius applied and `seeds` appended.")
      .def("__copy__", [](const Environment& e) { return e; })
      .def("__deepcopy__", [](const Environment& e, const py::dict&) { return e; })
      .def("__repr__", [](const Environment& e) {
        return fmt::format("Environment('{}', {} obstacles, radius {} m, start [{}, {}, {}], goal [{}, {}, {}], {} via)",
                           e.name, e.obstacles.size(), e.vehicle_radius, e.start.x(), e.start.y(), e.start.z(),
                           e.goal.x(), e.goal.y(), e.goal.z(), e.waypoints.size());
      });

  m.def("courses", []() {
          std::vector<std::pair<std::string, std::string>> out;
          for (const auto& c : environment::ListCourses()) out.emplace_back(c.name, c.description);
          return out;
        },
        "The built-in courses as (name, description), in order of difficulty.");
  m.def("load_environment",
        [](const py::object& spec, const py::object& start, const py::object& goal, const py::object& via,
           const py::object& bounds, const py::object& radius, const py::object& seeds, bool validate) {
          Environment env = EnvironmentOf(spec);
          ApplyMission(&env, start, goal, via, bounds, radius, seeds);
          if (validate) environment::ValidateEnvironment(env);
          return env;
        },
        py::arg("spec"), py::kw_only(), py::arg("start") = py::none(), py::arg("goal") = py::none(),
        py::arg("via") = py::none(), py::arg("bounds") = py::none(), py::arg("radius") = py::none(),
        py::arg("seeds") = py::none(), py::arg("validate") = true,
        "Loads a built-in course name, a YAML or a URDF file (docs/environment_format.md), applies "
        "the mission arguments as the CLI's flags do, and validates (as `clutterfly env show`).\n\n"
        "Raises ValueError with the loader's message (file, line, element) on a bad file or value.");
  m.def("random_forest", [](int poles, const py::object& region, double min_r, double max_r, double radius, unsigned seed) {
          environment::RandomForestOptions o;
          o.num_poles = poles;
          return GenerateField(o, region, min_r, max_r, radius, seed, &environment::GenerateRandomForest);
        },
        py::arg("poles") = 100, py::kw_only(), py::arg("region") = py::none(), py::arg("min_radius") = 0.01,
        py::arg("max_radius") = 0.03, py::arg("radius") = 0.06, py::arg("seed") = 0,
        "A seeded random forest of vertical poles in `region` (default the unit cube).");
  m.def("random_strings", [](int strings, const py::object& region, double min_r, double max_r, double radius, unsigned seed) {
          environment::RandomStringFieldOptions o;
          o.num_strings = strings;
          return GenerateField(o, region, min_r, max_r, radius, seed, &environment::GenerateRandomStringField);
        },
        py::arg("strings") = 100, py::kw_only(), py::arg("region") = py::none(), py::arg("min_radius") = 0.001,
        py::arg("max_radius") = 0.0015, py::arg("radius") = 0.06, py::arg("seed") = 0,
        "A seeded random field of thin strings at random orientations.");
}

}  // namespace clutterfly::python
