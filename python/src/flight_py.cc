// Flatness, closed-loop simulation, maximum speed and the HTML report.

#include <fmt/format.h>

#include "clutterfly/flatness/flat_outputs.h"
#include "clutterfly/flatness/flatness.h"
#include "clutterfly/io/trajectory_json.h"
#include "clutterfly/model/vehicle_yaml.h"
#include "clutterfly/report/report.h"
#include "clutterfly/report/report_builder.h"
#include "clutterfly/simulation/flights.h"
#include "clutterfly/simulation/max_speed.h"
#include "clutterfly/simulation/metrics.h"
#include "common.h"

namespace clutterfly::python {
namespace {

using trajectory::PiecewisePolynomial;

model::VehicleParameters VehicleOf(const py::object& vehicle) {
  if (vehicle.is_none()) return model::VehicleParameters{};
  return model::LoadVehicle(py::str(vehicle).cast<std::string>());
}

/** The clearance to an environment argument's true obstacles (nullopt for None). */
std::optional<simulation::ObstacleClearance> ClearanceOf(const py::object& env_arg) {
  if (env_arg.is_none()) return std::nullopt;
  const environment::Environment env = EnvironmentOf(env_arg);
  return simulation::ObstacleClearance(env.obstacles, env.vehicle_radius);
}

/** Rows of 3-vectors (or 4-arrays) gathered into an N x K array. */
template <typename Get>
py::array_t<double> Column(size_t n, int k, Get get) {
  py::array_t<double> out({static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(k)});
  auto r = out.mutable_unchecked<2>();
  for (size_t i = 0; i < n; ++i) {
    const auto v = get(i);
    for (int c = 0; c < k; ++c) r(i, c) = v[c];
  }
  return out;
}

py::dict MetricsDict(const simulation::TrackingMetrics& m) {
  py::dict d;
  d["max_position_error"] = m.max_position_error;
  d["max_position_error_time"] = m.max_position_error_time;
  d["rms_position_error"] = m.rms_position_error;
  d["min_clearance"] = m.min_clearance;
  d["min_clearance_time"] = m.min_clearance_time;
  d["closest_obstacle"] = m.closest_obstacle;
  d["saturation_time"] = m.saturation_time;
  d["collision"] = m.collision;
  d["peak_speed"] = m.peak_speed;
  d["duration"] = m.duration;
  d["samples"] = m.samples;
  return d;
}

py::dict LogDict(const simulation::FlightLog& log) {
  const auto& s = log.samples;
  const size_t n = s.size();
  py::dict d;
  d["time"] = Column(n, 1, [&](size_t i) { return std::array<double, 1>{s[i].time}; }).reshape({static_cast<py::ssize_t>(n)});
  d["position"] = Column(n, 3, [&](size_t i) { return s[i].truth.position; });
  d["velocity"] = Column(n, 3, [&](size_t i) { return s[i].truth.velocity; });
  d["rpy"] = Column(n, 3, [&](size_t i) { return s[i].truth.rpy; });
  d["w_B"] = Column(n, 3, [&](size_t i) { return s[i].truth.w_B; });
  d["reference_position"] = Column(n, 3, [&](size_t i) { return s[i].reference.position; });
  d["estimate_position"] = Column(n, 3, [&](size_t i) { return s[i].estimate.position; });
  d["squared_speed"] = Column(n, 4, [&](size_t i) { return s[i].squared_speed; });
  d["duty"] = Column(n, 4, [&](size_t i) { return s[i].duty; });
  d["battery_voltage"] = Column(n, 1, [&](size_t i) { return std::array<double, 1>{s[i].battery_voltage}; })
                             .reshape({static_cast<py::ssize_t>(n)});
  return d;
}

}  // namespace

void DefineFlight(py::module_& m) {
  m.def("flat_states", [](const PiecewisePolynomial& t, const py::object& times, const py::object& vehicle) {
          const model::VehicleParameters params = VehicleOf(vehicle);
          const auto a = AsArray(times, "times");
          const size_t n = a.size();
          std::vector<flatness::FlatState> states(n);
          {
            py::gil_scoped_release release;
            const flatness::FlatOutputSampler sampler(t);
            for (size_t i = 0; i < n; ++i) states[i] = flatness::FlatStateAt(sampler, a.data()[i], params);
          }
          py::dict d;
          d["time"] = Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(a.data(), n));
          d["position"] = Column(n, 3, [&](size_t i) { return states[i].position; });
          d["velocity"] = Column(n, 3, [&](size_t i) { return states[i].velocity; });
          d["acceleration"] = Column(n, 3, [&](size_t i) { return states[i].acceleration; });
          d["rpy"] = Column(n, 3, [&](size_t i) { return states[i].rpy; });
          d["rpy_rates"] = Column(n, 3, [&](size_t i) { return states[i].rpy_rates; });
          d["w_B"] = Column(n, 3, [&](size_t i) { return states[i].w_B; });
          d["w_dot_B"] = Column(n, 3, [&](size_t i) { return states[i].w_dot_B; });
          d["thrust"] = Column(n, 1, [&](size_t i) { return std::array<double, 1>{states[i].thrust}; })
                            .reshape({static_cast<py::ssize_t>(n)});
          d["moment_B"] = Column(n, 3, [&](size_t i) { return states[i].moment_B; });
          d["squared_speeds"] = Column(n, 4, [&](size_t i) { return states[i].squared_speeds; });
          return d;
        },
        py::arg("trajectory"), py::arg("times"), py::kw_only(), py::arg("vehicle") = py::none(),
        "The differential-flatness map (flatness/flatness.h) at `times` (s): a dict of arrays "
        "'position', 'velocity', 'acceleration', 'rpy', 'rpy_rates', 'w_B', 'w_dot_B', 'moment_B' "
        "(N x 3), 'thrust' (N, newtons) and 'squared_speeds' (N x 4 rotor inputs, (rad/s)^2).\n"
        "vehicle: a vehicle YAML path (docs/vehicle_format.md); default the paper's Crazyflie.\n"
        "Raises ValueError at a thrust or Euler-angle singularity (the message gives the time).");

  m.def("simulate", [](const PiecewisePolynomial& t, const py::object& env_arg, int runs, unsigned seed, bool ideal,
                       double log_rate_hz, const py::object& vehicle, int threads) {
          const model::VehicleParameters params = VehicleOf(vehicle);
          const std::optional<simulation::ObstacleClearance> clearance = ClearanceOf(env_arg);
          simulation::FlightsOptions o;
          o.runs = runs;
          o.seed = seed;
          o.threads = threads;
          if (ideal) o.simulation = simulation::SimulationOptions::Ideal();
          o.simulation.log_rate_hz = log_rate_hz;
          simulation::FlightsResult r;
          {
            py::gil_scoped_release release;
            r = simulation::FlyMonteCarlo(t, params, o, clearance ? &*clearance : nullptr);
          }
          if (r.status != simulation::FlightsStatus::kFlown) throw std::domain_error("simulate: " + r.message);
          py::dict d;
          d["worst_max_error"] = r.worst_max_error;
          d["worst_rms_error"] = r.worst_rms_error;
          d["mean_rms_error"] = r.mean_rms_error;
          d["min_clearance"] = r.min_clearance;
          d["worst_saturation_time"] = r.worst_saturation_time;
          d["diverged"] = r.diverged;
          d["collisions"] = r.collisions;
          py::list flights;
          for (const auto& run : r.runs) {
            py::dict f = LogDict(run.log);
            f["metrics"] = MetricsDict(run.metrics);
            f["diverged"] = run.status == simulation::SimulationStatus::kDiverged;
            flights.append(f);
          }
          d["runs"] = flights;
          return d;
        },
        py::arg("trajectory"), py::kw_only(), py::arg("environment") = py::none(), py::arg("runs") = 1,
        py::arg("seed") = 1, py::arg("ideal") = false, py::arg("log_rate_hz") = 200.0,
        py::arg("vehicle") = py::none(), py::arg("threads") = 1,
        "Synthesizes TVLQR and flies `runs` seeded closed-loop runs (as `clutterfly simulate`). "
        "Returns a dict: the aggregate metrics ('worst_max_error', 'worst_rms_error', "
        "'mean_rms_error', 'min_clearance' in metres, 'worst_saturation_time' in seconds, "
        "'diverged', 'collisions') and 'runs', one dict per run with the flown states as arrays "
        "('time' (N), 'position', 'velocity', 'rpy', 'w_B', 'reference_position', "
        "'estimate_position' (N x 3), 'squared_speed', 'duty' (N x 4), 'battery_voltage' (N)) and "
        "its 'metrics'. environment (clearance): an Environment or course/file; ideal: no noise, "
        "latency or battery sag. Releases the GIL. Raises ValueError if the trajectory cannot be "
        "stabilized (flatness singularity, Riccati divergence).");

  m.def("max_speed", [](const PiecewisePolynomial& t, const py::object& env_arg, int runs, double max_error,
                        double tolerance, unsigned seed, int threads, bool ideal, const py::object& vehicle) {
          const model::VehicleParameters params = VehicleOf(vehicle);
          const std::optional<simulation::ObstacleClearance> clearance = ClearanceOf(env_arg);
          simulation::MaxSpeedOptions o;
          o.runs = runs;
          o.max_error = max_error;
          o.relative_tolerance = tolerance;
          o.seed = seed;
          o.threads = threads;
          if (ideal) o.simulation = simulation::SimulationOptions::Ideal();
          simulation::MaxSpeedResult r;
          {
            py::gil_scoped_release release;
            r = simulation::FindMaxSpeed(t, params, o, clearance ? &*clearance : nullptr);
          }
          const char* status[] = {"found", "never_passes", "lower_bound_reached", "evaluation_limit"};
          py::dict d;
          d["status"] = status[static_cast<int>(r.status)];
          d["peak_speed"] = r.peak_speed;
          d["duration"] = r.duration;
          d["failing_duration"] = r.failing_duration;
          d["reason"] = r.best.reason;
          py::list c;
          for (const auto& k : r.candidates) {
            c.append(py::dict(py::arg("duration") = k.duration, py::arg("peak_speed") = k.peak_speed,
                              py::arg("passed") = k.passed, py::arg("worst_max_error") = k.worst_max_error,
                              py::arg("reason") = k.reason));
          }
          d["candidates"] = c;
          return d;
        },
        py::arg("trajectory"), py::kw_only(), py::arg("environment") = py::none(), py::arg("runs") = 8,
        py::arg("max_error") = 0.05, py::arg("tolerance") = 0.02, py::arg("seed") = 1, py::arg("threads") = 0,
        py::arg("ideal") = false, py::arg("vehicle") = py::none(),
        "The maximum speed (as `clutterfly maxspeed`): bisection on the uniform time scale for the "
        "shortest duration at which every seeded run keeps the error under `max_error` (m), the "
        "rotors unsaturated and the clearance positive. Returns a dict with 'status', 'peak_speed' "
        "(m/s, the answer), 'duration' (s), 'failing_duration' and every candidate. Releases the GIL.");

  m.def("report_assets", []() { return report::FindReportAssets(); },
        "The report's front-end folder (three.js, plotly.js). Raises RuntimeError with the set-up "
        "hint if they are not installed.");
  m.def("write_report", [](const py::object& path, const py::object& result, const std::string& title) {
          const std::string assets = report::FindReportAssets();
          // A PlanResult's record and environment, read back through its own accessors.
          const io::TrajectoryRecord record =
              io::ParseTrajectoryJson(result.attr("to_json")().cast<std::string>(), "<plan>");
          const environment::Environment env = result.attr("environment").cast<environment::Environment>();
          report::ReportInputs in;
          in.title = title.empty() ? env.name + ": planned" : title;
          in.environment = &env;
          in.plan = &record;
          report::WriteReport(py::str(path).cast<std::string>(), report::BuildReport(in), assets);
        },
        py::arg("path"), py::arg("result"), py::kw_only(), py::arg("title") = "",
        "The offline HTML report of a certified PlanResult (no flight; as `clutterfly plan "
        "--report`). Needs the report assets (scripts/setup.sh installs them).");
}

}  // namespace clutterfly::python
