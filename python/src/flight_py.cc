// Flatness, closed-loop simulation, maximum speed and the HTML report.

#include <fmt/format.h>

#include "clutterfly/flatness/flat_outputs.h"
#include "clutterfly/flatness/flatness.h"
#include "clutterfly/environment/mission.h"
#include "clutterfly/io/plan_record.h"
#include "clutterfly/io/trajectory_json.h"
#include "clutterfly/model/vehicle_yaml.h"
#include "clutterfly/report/report.h"
#include "clutterfly/report/report_builder.h"
#include "clutterfly/simulation/flights.h"
#include "clutterfly/simulation/limits_search.h"
#include "clutterfly/simulation/max_speed.h"
#include "clutterfly/simulation/metrics.h"
#include "clutterfly/simulation/onboard_simulator.h"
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

/** What max_speed() flies: the plan, its record (regions, piece regions, mission) when it has one,
and the environment of the clearance. */
struct MaxSpeedInput {
  PiecewisePolynomial trajectory;
  std::optional<io::TrajectoryRecord> record;
  std::optional<environment::Environment> environment;
  /** Why the limits search cannot run on this input ("" when it can). */
  std::string no_regions;
};

/** The environment a trajectory file records, loaded with its mission (io::RecordedMission())
and load options: the CLI's EnvironmentFor() without flags. `spec` replaces the obstacles'
source when not empty (the CLI's --env). */
environment::Environment RecordedEnvironment(const io::TrajectoryRecord& record, const std::string& spec) {
  const environment::LoadOptions load =
      record.environment ? record.environment->load_options : environment::LoadOptions{};
  return environment::LoadValidEnvironment(spec.empty() ? record.environment->source : spec,
                                           io::RecordedMission(record), load);
}

MaxSpeedInput MaxSpeedInputOf(const py::object& plan, const py::object& env_arg) {
  MaxSpeedInput in;
  if (py::isinstance<PiecewisePolynomial>(plan)) {
    in.trajectory = plan.cast<PiecewisePolynomial>();
    in.no_regions = "a Trajectory has no regions (pass the PlanResult or its trajectory JSON)";
    if (!env_arg.is_none()) in.environment = EnvironmentOf(env_arg);
    return in;
  }
  if (py::hasattr(plan, "to_json") && py::hasattr(plan, "piece_regions") && py::hasattr(plan, "environment")) {
    // A PlanResult: its trajectory file as `clutterfly plan --out` writes it, and its environment.
    in.record = io::ParseTrajectoryJson(plan.attr("to_json")().cast<std::string>(), "<plan>");
    in.environment = env_arg.is_none() ? plan.attr("environment").cast<environment::Environment>()
                                       : EnvironmentOf(env_arg);
  } else if (py::isinstance<py::str>(plan) || py::hasattr(plan, "__fspath__")) {
    const std::string path = py::str(plan).cast<std::string>();
    if (path.size() < 5 || path.substr(path.size() - 5) != ".json") {
      throw std::invalid_argument("plan: expected a trajectory JSON path (clutterfly plan --out), got '" + path + "'");
    }
    in.record = io::ReadTrajectoryJson(path);
    const bool recorded = in.record->environment && !in.record->environment->source.empty();
    if (py::isinstance<environment::Environment>(env_arg)) {
      in.environment = env_arg.cast<environment::Environment>();
    } else if (!env_arg.is_none()) {
      in.environment = RecordedEnvironment(*in.record, py::str(env_arg).cast<std::string>());
    } else if (recorded) {
      in.environment = RecordedEnvironment(*in.record, "");
    }
  } else {
    throw std::invalid_argument("plan: expected a clutterfly.Trajectory, a PlanResult or a trajectory JSON "
                                "path, got " + std::string(py::str(py::type::of(plan).attr("__name__"))));
  }
  in.trajectory = in.record->trajectory;
  if (in.record->regions.empty() ||
      in.record->piece_regions.size() != static_cast<size_t>(in.trajectory.num_pieces())) {
    in.no_regions = "the plan has no regions or piece regions";
  } else if (!in.environment) {
    in.no_regions = "no environment (the file records none and no environment= was given)";
  }
  return in;
}

py::object LimitsDict(const planning::DynamicLimits& l) {
  auto num = [](double v) -> py::object {
    if (std::isfinite(v)) return py::cast(v);
    return py::none();
  };
  py::dict d;
  d["max_speed"] = num(l.max_speed);
  d["max_acceleration"] = num(l.max_acceleration);
  d["min_thrust"] = l.min_thrust;
  d["max_thrust"] = num(l.max_thrust);
  d["max_tilt"] = num(l.max_tilt);
  d["max_jerk"] = num(l.max_jerk);
  d["max_body_rate"] = num(l.max_body_rate);
  return d;
}

/** A (N,) array of `get(i)`: float64 (Numbers) or bool (Flags). */
template <typename T, typename Get>
py::array_t<T> Column(size_t n, Get get) {
  py::array_t<T> out(static_cast<py::ssize_t>(n));
  auto r = out.template mutable_unchecked<1>();
  for (size_t i = 0; i < n; ++i) r(i) = get(i);
  return out;
}
template <typename Get>
py::array_t<double> Numbers(size_t n, Get get) { return Column<double>(n, get); }
template <typename Get>
py::array_t<bool> Flags(size_t n, Get get) { return Column<bool>(n, get); }

std::optional<double> OptionalNumber(const py::object& value, const char* name) {
  if (value.is_none()) return std::nullopt;
  try {
    return value.cast<double>();
  } catch (const py::cast_error&) {
    throw std::invalid_argument(std::string(name) + ": expected a number or None, got " +
                                std::string(py::str(py::type::of(value).attr("__name__"))));
  }
}

py::dict MaxSpeed(const py::object& plan, const py::object& env_arg, int runs, double max_error, double tolerance,
                  unsigned seed, int threads, bool ideal, const py::object& vehicle, const std::string& controller,
                  const std::string& search, const py::object& max_speed, const py::object& max_acceleration,
                  const py::object& max_tilt, const py::object& max_jerk, const py::object& max_body_rate,
                  double thrust_margin) {
  if (search != "limits" && search != "uniform") {
    throw std::invalid_argument("search: expected 'limits' or 'uniform', got '" + search + "'");
  }
  const auto tracking = simulation::ParseTrackingController(controller);
  if (!tracking) throw std::invalid_argument("controller: '" + controller + "', expected tvlqr, mellinger or pid");
  const model::VehicleParameters params = VehicleOf(vehicle);
  // The top limits, as `clutterfly maxspeed` builds them (a PlanSettingsError names the argument).
  planning::PlanSettings settings;
  const std::optional<double> speed = OptionalNumber(max_speed, "max_speed");
  settings.max_speed = speed.value_or(1.0);
  settings.max_acceleration = OptionalNumber(max_acceleration, "max_acceleration");
  settings.max_tilt = OptionalNumber(max_tilt, "max_tilt");
  settings.max_jerk = OptionalNumber(max_jerk, "max_jerk");
  settings.max_body_rate = OptionalNumber(max_body_rate, "max_body_rate");
  settings.thrust_margin = thrust_margin;
  planning::DynamicLimits top;
  try {
    top = simulation::MaxSpeedTopLimits(settings, speed.has_value(), params);
  } catch (const planning::PlanSettingsError&) {
    throw;
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("the limits: ") + e.what());
  }
  const MaxSpeedInput in = MaxSpeedInputOf(plan, env_arg);
  std::string not_run = search == "uniform" ? "search='uniform'" : in.no_regions;
  std::optional<simulation::PlanChecks> checks;
  if (not_run.empty()) checks = io::PlanChecksOf(*in.record, *in.environment);
  std::optional<simulation::ObstacleClearance> clearance;
  if (in.environment) clearance.emplace(in.environment->obstacles, in.environment->vehicle_radius);
  simulation::LimitsSearchOptions o;
  o.flights.runs = runs;
  o.flights.max_error = max_error;
  o.flights.relative_tolerance = tolerance;
  o.flights.seed = seed;
  o.flights.threads = threads;
  o.flights.controller = *tracking;
  if (ideal) o.flights.simulation = simulation::SimulationOptions::Ideal();
  o.top = top;
  o.search_limits = not_run.empty();
  simulation::LimitsSearchResult r;
  {
    py::gil_scoped_release release;
    r = simulation::SearchLimits(in.trajectory, checks ? &*checks : nullptr, params, o,
                                 clearance ? &*clearance : nullptr);
  }
  if (not_run.empty() && !r.limits_run) not_run = r.not_run;
  const simulation::MaxSpeedResult& u = r.uniform;
  const char* status[] = {"found", "never_passes", "lower_bound_reached", "evaluation_limit"};
  py::dict d;
  d["status"] = status[static_cast<int>(u.status)];
  d["peak_speed"] = u.peak_speed;
  d["duration"] = u.duration;
  d["failing_duration"] = u.failing_duration;
  d["reason"] = u.best.reason;
  py::list c;
  for (const auto& k : u.candidates) {
    c.append(py::dict(py::arg("duration") = k.duration, py::arg("peak_speed") = k.peak_speed,
                      py::arg("passed") = k.passed, py::arg("worst_max_error") = k.worst_max_error,
                      py::arg("reason") = k.reason));
  }
  d["candidates"] = c;
  const char* best[] = {"limits", "uniform", "none"};
  d["best"] = best[static_cast<int>(r.choice)];
  d["trajectory"] = r.trajectory.empty() ? py::object(py::none()) : py::cast(r.trajectory);
  py::dict ls;
  ls["run"] = not_run.empty();
  ls["why_not"] = not_run.empty() ? py::object(py::none()) : py::cast(not_run);
  ls["found"] = r.found;
  ls["top_limits"] = LimitsDict(r.top);
  if (r.found) {
    const planning::FixedAssignmentRetime& b = r.best;
    ls["scale"] = r.scale;
    ls["limits"] = LimitsDict(b.proof.limits);
    ls["duration"] = r.duration();
    ls["allocated"] = b.allocated;
    ls["binding"] = b.binding;
    py::dict proven;
    proven["max_speed"] = b.proof.max_speed;
    proven["max_acceleration"] = b.proof.max_acceleration;
    proven["min_thrust"] = b.proof.min_thrust;
    proven["max_thrust"] = b.proof.max_thrust;
    proven["max_tilt"] = b.proof.max_tilt;
    proven["max_jerk"] = b.proof.max_jerk;
    proven["max_body_rate"] = b.proof.max_body_rate;
    ls["proven"] = proven;
    ls["worst_max_error"] = r.best_flights.worst_max_error;
    ls["mean_rms_error"] = r.best_flights.mean_rms_error;
    ls["failing_scale"] = r.failing_scale;
    ls["failing_duration"] = r.failing_duration;
    ls["trajectory"] = py::cast(b.trajectory);
    if (u.duration > 0.0) {
      ls["time_saved"] = u.duration - r.duration();
      ls["duration_over_uniform"] = r.duration() / u.duration;
    }
  }
  const auto& k = r.candidates;
  const size_t n = k.size();
  py::dict kc;
  kc["scale"] = Numbers(n, [&](size_t i) { return k[i].scale; });
  kc["top_body_rate"] = Numbers(n, [&](size_t i) { return k[i].top_body_rate; });
  kc["duration"] = Numbers(n, [&](size_t i) { return k[i].duration; });
  kc["certified"] = Flags(n, [&](size_t i) { return k[i].certified; });
  kc["allocated"] = Flags(n, [&](size_t i) { return k[i].allocated; });
  kc["passed"] = Flags(n, [&](size_t i) { return k[i].passed(); });
  kc["failed_runs"] = Numbers(n, [&](size_t i) { return static_cast<double>(k[i].flights.failed_runs); });
  kc["worst_max_error"] = Numbers(n, [&](size_t i) { return k[i].flights.worst_max_error; });
  kc["mean_rms_error"] = Numbers(n, [&](size_t i) { return k[i].flights.mean_rms_error; });
  kc["worst_saturation_time"] = Numbers(n, [&](size_t i) { return k[i].flights.worst_saturation_time; });
  // Contact: the smallest clearance of the vehicle ball to the true obstacles over the runs (m;
  // inf without obstacles or without a flight, negative: contact).
  kc["min_clearance"] = Numbers(n, [&](size_t i) { return k[i].flights.min_clearance; });
  // The candidate's limits, one row each: speed, acceleration, thrust floor and ceiling, tilt,
  // jerk, body rate (SI, inf where none).
  py::array_t<double> limits({static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(7)});
  auto lr = limits.mutable_unchecked<2>();
  for (size_t i = 0; i < n; ++i) {
    const planning::DynamicLimits& l = k[i].limits;
    const double row[7] = {l.max_speed, l.max_acceleration, l.min_thrust, l.max_thrust, l.max_tilt, l.max_jerk,
                           l.max_body_rate};
    for (int j = 0; j < 7; ++j) lr(i, j) = row[j];
  }
  kc["limits"] = limits;
  py::list binding, reason;
  for (const auto& x : k) {
    binding.append(x.binding);
    reason.append(x.problem);
  }
  kc["binding"] = binding;
  kc["reason"] = reason;
  ls["candidates"] = kc;
  d["limits_search"] = ls;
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

  m.def("max_speed", &MaxSpeed, py::arg("plan"), py::kw_only(), py::arg("environment") = py::none(),
        py::arg("runs") = 8, py::arg("max_error") = 0.05, py::arg("tolerance") = 0.02, py::arg("seed") = 1,
        py::arg("threads") = 0, py::arg("ideal") = false, py::arg("vehicle") = py::none(),
        py::arg("controller") = "tvlqr", py::arg("search") = "limits", py::arg("max_speed") = py::none(),
        py::arg("max_acceleration") = py::none(), py::arg("max_tilt") = py::none(),
        py::arg("max_jerk") = py::none(), py::arg("max_body_rate") = py::none(), py::arg("thrust_margin") = 0.2,
        "The fastest plan of the route that seeded closed-loop flights fly within `max_error` (m), "
        "unsaturated and without contact, as `clutterfly maxspeed` (simulation::SearchLimits()): "
        "time-optimal plans under scaled limits (re-timed, certified, proven, flown) and the uniform "
        "retime of the plan beside them.\n"
        "plan: a PlanResult or a trajectory JSON path (both searches), or a Trajectory (the uniform "
        "search alone: it has no regions). environment: the clearance's obstacles (default: the "
        "PlanResult's, or the one the file records, with its mission). max_speed, max_acceleration "
        "(m/s, m/s^2), max_tilt (degrees), max_jerk (m/s^3), max_body_rate (rad/s), thrust_margin: the "
        "top limits, the CLI's flags; search='uniform' skips the limits search.\n"
        "Returns a dict: the uniform search's 'status', 'peak_speed' (m/s), 'duration', "
        "'failing_duration' (s), 'reason' and 'candidates' (as before); 'best' ('limits', 'uniform' "
        "or 'none') and 'trajectory' (the chosen plan, None if nothing passed); 'limits_search': "
        "'run', 'why_not', 'found', 'top_limits' and, when found, 'scale', 'limits', 'duration', "
        "'allocated', 'binding', 'proven', 'worst_max_error', 'mean_rms_error', 'failing_scale', "
        "'failing_duration', 'trajectory', 'time_saved' and 'duration_over_uniform'; its "
        "'candidates' as arrays (N): 'scale', 'top_body_rate', 'duration', 'certified', 'allocated', "
        "'passed', 'failed_runs', 'worst_max_error', 'mean_rms_error', 'worst_saturation_time', "
        "'min_clearance', 'limits' (N x 7: speed, acceleration, thrust floor, ceiling, tilt, jerk, body rate; inf: "
        "none) and the lists 'binding' and 'reason'. Releases the GIL. Raises ValueError naming the "
        "argument on bad input.");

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
