// clutterfly.Region, clutterfly.RegionSet, grow_regions() and the regions JSON file.

#include <fmt/format.h>

#include "clutterfly/environment/environment.h"
#include "clutterfly/environment/inflation.h"
#include "clutterfly/io/atomic_file.h"
#include "clutterfly/regions/region_set.h"
#include "clutterfly/regions/region_set_io.h"
#include "clutterfly/regions/seeding.h"
#include "common.h"

namespace clutterfly::python {
namespace {

using regions::Region;
using regions::RegionSet;

}  // namespace

void DefineRegions(py::module_& m) {
  py::class_<geometry::Ellipsoid>(m, "Ellipsoid", "The ellipsoid {C u + d : |u| <= 1} (metres).")
      .def_property_readonly("C", [](const geometry::Ellipsoid& e) { return Eigen::Matrix3d(e.C()); })
      .def_property_readonly("d", [](const geometry::Ellipsoid& e) { return Eigen::Vector3d(e.d()); })
      .def_property_readonly("volume", &geometry::Ellipsoid::Volume, "Cubic metres.")
      .def("__repr__", [](const geometry::Ellipsoid& e) {
        return fmt::format("Ellipsoid(d=[{:.4g}, {:.4g}, {:.4g}], volume={:.4g} m^3)", e.d().x(), e.d().y(),
                           e.d().z(), e.Volume());
      });

  py::class_<Region>(m, "Region", "One obstacle-free convex region {x : A x <= b} (metres) grown by IRIS.")
      .def_property_readonly("A", [](const Region& r) { return Eigen::MatrixX3d(r.polytope.A()); },
                             "Unit outward face normals, F x 3.")
      .def_property_readonly("b", [](const Region& r) { return Eigen::VectorXd(r.polytope.b()); }, "Offsets, F.")
      .def_readonly("ellipsoid", &Region::ellipsoid, "The maximum-volume inscribed ellipsoid IRIS found.")
      .def_readonly("seed", &Region::seed, "Where IRIS started (metres).")
      .def_readonly("seed_kind", &Region::seed_kind, "'start', 'goal', 'waypoint', 'user' or 'auto'.")
      .def_property_readonly("num_faces", [](const Region& r) { return r.polytope.num_faces(); })
      .def("contains", [](const Region& r, const py::object& x, double tol) {
             return r.polytope.Contains(Vector3Of(x, "x"), tol);
           }, py::arg("x"), py::arg("tol") = 0.0, "Whether point x (metres) lies in the region.")
      .def("__repr__", [](const Region& r) {
        return fmt::format("Region({} faces, seed [{:.4g}, {:.4g}, {:.4g}] ({}))", r.polytope.num_faces(),
                           r.seed.x(), r.seed.y(), r.seed.z(), r.seed_kind);
      });

  py::class_<RegionSet>(m, "RegionSet", "Regions and their intersection graph (what plan() assigns pieces to).")
      .def("__len__", &RegionSet::size)
      .def("__getitem__", [](const RegionSet& s, int i) {
             if (i < 0) i += s.size();
             if (i < 0 || i >= s.size()) throw py::index_error(fmt::format("region {} of {}", i, s.size()));
             return s.region(i);
           }, py::arg("i"))
      .def_property_readonly("regions", &RegionSet::regions, "All regions (copies), in order.")
      .def("neighbors", [](const RegionSet& s, int i) {
             if (i < 0 || i >= s.size()) throw py::index_error(fmt::format("region {} of {}", i, s.size()));
             return s.neighbors(i);
           }, py::arg("i"), "Indices of the regions that overlap region i, ascending.")
      .def_property_readonly("overlaps", [](const RegionSet& s) {
             std::vector<std::tuple<int, int, Eigen::Vector3d, double>> out;
             for (const auto& o : s.overlaps()) out.emplace_back(o.a, o.b, o.point, o.depth);
             return out;
           }, "Every overlapping pair as (a, b, point in both, depth in metres), a < b.")
      .def_property_readonly("edges", [](const RegionSet& s) {
             py::array_t<int> out({static_cast<py::ssize_t>(s.overlaps().size()), py::ssize_t{2}});
             auto r = out.mutable_unchecked<2>();
             for (size_t k = 0; k < s.overlaps().size(); ++k) {
               r(k, 0) = s.overlaps()[k].a;
               r(k, 1) = s.overlaps()[k].b;
             }
             return out;
           }, "The intersection graph's edges, E x 2 (a < b).")
      .def("regions_containing", [](const RegionSet& s, const py::object& x, double tol) {
             return s.RegionsContaining(Vector3Of(x, "x"), tol);
           }, py::arg("x"), py::arg("tol") = 0.0)
      .def("to_json", [](const RegionSet& s, const py::object& path) -> py::object {
             return WriteOrReturn(regions::RegionSetToJson(s), path);
           }, py::arg("path") = py::none(),
           "Writes the regions JSON (docs/regions.md; what `clutterfly regions -o` writes) to "
           "`path` atomically, or returns it as text without a path.")
      .def_static("from_json", [](const std::string& text) { return regions::RegionSetFromJson(text); },
                  py::arg("text"), "Parses regions JSON text.")
      .def("__repr__", [](const RegionSet& s) {
        return fmt::format("RegionSet({} regions, {} overlaps)", s.size(), s.overlaps().size());
      });

  m.def("load_regions", [](const py::object& path) { return regions::LoadRegionSet(py::str(path).cast<std::string>()); },
        py::arg("path"), "Reads a regions file (`clutterfly regions -o`, RegionSet.to_json()).");

  m.def("grow_regions",
        [](const py::object& env_arg, const py::object& seeds, int max_regions, double coverage, int threads,
           double tracking_margin, const std::string& inflation_method, double inflation_tolerance,
           int samples, unsigned random_seed, const py::object& progress) {
          environment::Environment env = EnvironmentOf(env_arg);
          if (!seeds.is_none()) {
            for (const auto& s : PointsOf(seeds, "seeds")) env.seeds.push_back(s);
          }
          if (!(tracking_margin >= 0.0) || !std::isfinite(tracking_margin)) {
            throw std::invalid_argument("tracking_margin: expected a distance >= 0 in metres");
          }
          environment::InflationOptions inflation;
          inflation.method = environment::ParseInflationMethod(inflation_method);
          inflation.tolerance = inflation_tolerance;
          environment::ValidateInflationOptions(inflation);
          regions::SegmentationOptions o;
          o.max_regions = max_regions;
          o.coverage_target = coverage;
          o.num_threads = threads;
          o.samples = samples;
          o.random_seed = random_seed;
          if (!progress.is_none()) {
            o.progress = [&progress](const regions::SegmentationProgress& p) {
              py::gil_scoped_acquire gil;
              progress(p.regions, p.coverage, p.connected);
            };
          }
          py::gil_scoped_release release;
          const auto inflated =
              environment::InflateObstacles(env.obstacles, env.vehicle_radius + tracking_margin, inflation);
          return regions::SegmentFreeSpace(inflated, env.bounds, regions::SeedsOf(env), o);
        },
        py::arg("environment"), py::kw_only(), py::arg("seeds") = py::none(), py::arg("max_regions") = 40,
        py::arg("coverage") = 0.8, py::arg("threads") = 0, py::arg("tracking_margin") = 0.01,
        py::arg("inflation") = "bevel", py::arg("inflation_tolerance") = environment::InflationOptions{}.tolerance,
        py::arg("samples") = 4000, py::arg("random_seed") = 1, py::arg("progress") = py::none(),
        "Grows IRIS regions as `clutterfly regions` does: around the obstacles inflated by the radius "
        "plus `tracking_margin` (with `inflation`, 'bevel' or 'faces', and `inflation_tolerance`, as the "
        "CLI's --inflation and --inflation-tolerance), from the start, goal, waypoints, the environment's seeds and `seeds` "
        "(N x 3, extra), then by the farthest-free-point heuristic until `coverage` with the route "
        "connected, or `max_regions`.\n\n"
        "environment: a clutterfly.Environment or a course name / YAML / URDF path (not validated: "
        "call validate() first to check the mission).\n"
        "progress: called as progress(regions, coverage, connected) after every batch.\n"
        "Releases the GIL. Raises ValueError if a seed lies inside an obstacle or an option is out of "
        "range.");
}

}  // namespace clutterfly::python
