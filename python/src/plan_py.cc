// clutterfly.plan() and clutterfly.PlanResult: the CLI's `plan` with the same settings, the same
// library calls (planning::PipelineOptionsOf(), TimedTrajectory(), io::PlanRecordOf()) and the
// same trajectory.

#include <memory>

#include <fmt/format.h>

#include "clutterfly/environment/mission.h"
#include "clutterfly/io/atomic_file.h"
#include "clutterfly/io/plan_record.h"
#include "clutterfly/io/trajectory_json.h"
#include "clutterfly/planning/pipeline.h"
#include "clutterfly/regions/region_set_io.h"
#include "common.h"

namespace clutterfly::python {
namespace {

/** What plan() returns. */
struct PlanResult {
  planning::PlanStatus status{planning::PlanStatus::kNumericalError};
  /** The library's message (why not certified; the polish note otherwise). */
  std::string message;
  /** Trajectory (timed), piece regions, certificate record, planner statistics, regions: what
  `clutterfly plan --out` writes. */
  io::TrajectoryRecord record;
  planning::PlanStatistics statistics;
  planning::CertificateReport certificate;
  regions::RegionSet regions;
  environment::Environment environment;
  double regions_seconds{0.0};
  double plan_seconds{0.0};
  double total_seconds{0.0};

  bool certified() const {
    return status == planning::PlanStatus::kOptimal || status == planning::PlanStatus::kFeasible;
  }
  std::string Why() const {
    const std::string detail = status == planning::PlanStatus::kCertificateFailed ? certificate.summary : message;
    return planning::ToString(status) + ": " + (detail.empty() ? planning::Describe(status) : detail);
  }
};

py::object ErrorClassOf(planning::PlanStatus status) {
  const Errors& e = ModuleErrors();
  switch (status) {
    case planning::PlanStatus::kInfeasible:
    case planning::PlanStatus::kRouteNotConnected:  // status says "route_not_connected"
      return e.infeasible;
    case planning::PlanStatus::kTimeLimit: return e.time_limit;
    case planning::PlanStatus::kCertificateFailed: return e.certificate;
    default: return e.numerical;
  }
}

void RaiseForStatus(const py::object& self) {
  const PlanResult& r = self.cast<const PlanResult&>();
  if (r.certified()) return;
  py::object cls = ErrorClassOf(r.status);
  py::object exc = cls(r.Why());
  exc.attr("result") = self;
  PyErr_SetObject(cls.ptr(), exc.ptr());
  throw py::error_already_set();
}

/** A Python callback called from the library (possibly from a worker thread) with the GIL taken
by the caller; the GIL serializes the calls (no lock of our own: a lock held while Python code
runs could deadlock against the GIL). The first Python exception is kept and raised after the
call instead of unwinding through the solver's threads. */
class Callback {
 public:
  explicit Callback(py::object f) : f_(std::move(f)) {}
  bool empty() const { return f_.is_none(); }
  void operator()(py::dict event) {
    if (error_) return;
    try {
      f_(event);
    } catch (py::error_already_set& e) {
      error_ = std::make_unique<py::error_already_set>(std::move(e));
    }
  }
  void RethrowIfFailed() {
    if (error_) throw *error_;
  }

 private:
  py::object f_;
  std::unique_ptr<py::error_already_set> error_;
};

py::object JsonToPython(const nlohmann::ordered_json& j) {
  return py::module_::import("json").attr("loads")(j.dump());
}

}  // namespace

void DefinePlan(py::module_& m) {
  py::class_<planning::AssignmentStatistics>(m, "AssignmentStatistics",
                                             "The mixed-integer assignment of pieces to regions.")
      .def_readonly("binaries", &planning::AssignmentStatistics::binaries)
      .def_readonly("nodes", &planning::AssignmentStatistics::nodes)
      .def_readonly("cost", &planning::AssignmentStatistics::cost)
      .def_readonly("lower_bound", &planning::AssignmentStatistics::lower_bound)
      .def_readonly("root_bound", &planning::AssignmentStatistics::root_bound)
      .def_readonly("gap", &planning::AssignmentStatistics::gap)
      .def_readonly("seconds", &planning::AssignmentStatistics::seconds)
      .def_readonly("piece_retries", &planning::AssignmentStatistics::piece_retries)
      .def("__repr__", [](const planning::AssignmentStatistics& a) {
        return fmt::format("AssignmentStatistics(nodes={}, gap={:.3g}, cost={:.6g}, seconds={:.3g})", a.nodes,
                           a.gap, a.cost, a.seconds);
      });
  py::class_<planning::PolishStatistics>(m, "PolishStatistics", "The fixed-assignment SOS polish.")
      .def_readonly("polished", &planning::PolishStatistics::polished)
      .def_readonly("cost", &planning::PolishStatistics::cost)
      .def_readonly("seconds", &planning::PolishStatistics::seconds)
      .def_readonly("message", &planning::PolishStatistics::message)
      .def("__repr__", [](const planning::PolishStatistics& p) {
        return fmt::format("PolishStatistics(polished={}, cost={:.6g}, seconds={:.3g})", p.polished ? "True" : "False",
                           p.cost, p.seconds);
      });
  py::class_<planning::PlanStatistics>(m, "PlanStatistics", "The planner's statistics, typed.")
      .def_readonly("num_regions", &planning::PlanStatistics::num_regions)
      .def_readonly("num_pieces", &planning::PlanStatistics::num_pieces)
      .def_readonly("assignment", &planning::PlanStatistics::assignment)
      .def_readonly("polish", &planning::PlanStatistics::polish)
      .def_readonly("certificate_seconds", &planning::PlanStatistics::certificate_seconds)
      .def_readonly("cost", &planning::PlanStatistics::cost, "Cost of the returned trajectory.")
      .def("__repr__", [](const planning::PlanStatistics& s) {
        return fmt::format("PlanStatistics(regions={}, pieces={}, cost={:.6g}, nodes={})", s.num_regions,
                           s.num_pieces, s.cost, s.assignment.nodes);
      });
  py::class_<planning::CertificateReport>(m, "Certificate",
                                          "The independent safety certificate (planning/certificate.h).")
      .def_readonly("certified", &planning::CertificateReport::certified)
      .def_readonly("margin", &planning::CertificateReport::margin, "The margin proven (metres).")
      .def_readonly("pieces_checked", &planning::CertificateReport::pieces_checked)
      .def_readonly("faces_checked", &planning::CertificateReport::faces_checked)
      .def_readonly("region_obstacle_pairs_checked", &planning::CertificateReport::region_obstacle_pairs_checked)
      .def_readonly("min_face_slack", &planning::CertificateReport::min_face_slack,
                    "Smallest exact slack of a piece inside a face of its region (metres).")
      .def_readonly("proven_min_face_slack", &planning::CertificateReport::proven_min_face_slack,
                    "Its proven lower bound (metres).")
      .def_readonly("summary", &planning::CertificateReport::summary)
      .def_property_readonly("violations", [](const planning::CertificateReport& c) {
             py::list out;
             for (const auto& v : c.violations) {
               py::dict d;
               d["kind"] = planning::ToString(v.kind);
               d["piece"] = v.piece;
               d["region"] = v.region;
               d["face"] = v.face;
               d["obstacle"] = v.obstacle;
               d["s"] = v.s;
               d["amount"] = v.amount;
               out.append(d);
             }
             return out;
           }, "Failed checks as dicts (kind, piece, region, face, obstacle, s, amount).")
      .def("__bool__", [](const planning::CertificateReport& c) { return c.certified; })
      .def("__repr__", [](const planning::CertificateReport& c) { return "Certificate(" + c.summary + ")"; });

  py::class_<PlanResult>(m, "PlanResult", "What plan() returns.")
      .def_property_readonly("status", [](const PlanResult& r) { return planning::ToString(r.status); },
                             "'optimal' or 'feasible' (certified), 'infeasible', 'time_limit', "
                             "'certificate_failed' or 'numerical_error'.")
      .def_property_readonly("certified", &PlanResult::certified)
      .def_readonly("message", &PlanResult::message, "The library's message (empty when certified).")
      .def_property_readonly("trajectory", [](const PlanResult& r) -> py::object {
             if (r.record.trajectory.empty()) return py::none();
             return py::cast(r.record.trajectory);
           }, "The certified trajectory, timed as asked (None unless certified).")
      .def_property_readonly("piece_regions", [](const PlanResult& r) { return r.record.piece_regions; },
                             "Index into `regions` of each piece's region.")
      .def_readonly("certificate", &PlanResult::certificate)
      .def_readonly("statistics", &PlanResult::statistics)
      .def_readonly("regions", &PlanResult::regions)
      .def_readonly("environment", &PlanResult::environment, "The validated environment planned in.")
      .def_readonly("regions_seconds", &PlanResult::regions_seconds)
      .def_readonly("plan_seconds", &PlanResult::plan_seconds)
      .def_readonly("total_seconds", &PlanResult::total_seconds)
      .def_property_readonly("planner", [](const PlanResult& r) { return JsonToPython(r.record.planner); },
                             "The planner-statistics object of the trajectory file, as a dict.")
      .def("to_json", [](const PlanResult& r, const py::object& path) -> py::object {
             if (r.record.trajectory.empty()) {
               throw std::invalid_argument("to_json: the plan is not certified (" + r.Why() + "); nothing to write");
             }
             return WriteOrReturn(io::FormatTrajectoryJson(r.record), path);
           }, py::arg("path") = py::none(),
           "The trajectory file `clutterfly plan --out` writes (docs/trajectory_json.md), to `path` "
           "or as text.")
      .def("raise_for_status", &RaiseForStatus,
           "Raises InfeasibleError, TimeLimitError, CertificateError or NumericalError (each a "
           "PlanningError with this result as `.result`) unless certified.")
      .def("__bool__", &PlanResult::certified)
      .def("__repr__", [](const PlanResult& r) {
        if (!r.certified()) return fmt::format("PlanResult({}, {} regions)", r.Why(), r.regions.size());
        const auto& t = r.record.trajectory;
        return fmt::format("PlanResult({}, {} regions, {} pieces, {:.3g} s, min margin {:.3g} m)",
                           planning::ToString(r.status), r.regions.size(), t.num_pieces(), t.total_duration(),
                           r.certificate.proven_min_face_slack);
      });

  m.def("plan",
        [](const py::object& env_arg, const py::object& start, const py::object& goal, const py::object& via,
           const py::object& bounds, const py::object& radius, const py::object& seeds,
           std::optional<double> duration, std::optional<double> speed, int pieces, const std::string& mode,
           const std::string& branching, double time_limit, double gap, int max_regions, double coverage,
           const py::object& regions_arg, int threads, double tracking_margin, double require_margin,
           const std::string& inflation, double inflation_tolerance,
           double max_speed, std::optional<double> max_acceleration, std::optional<double> max_tilt,
           double thrust_margin, std::optional<double> max_jerk, std::optional<double> max_body_rate,
           bool time_allocation, double time_weight,
           const std::string& time_allocation_method, bool time_allocation_split, const py::object& progress,
           bool raise_on_failure) {
          if (duration && speed) throw std::invalid_argument("plan: give duration or speed, not both");
          environment::Environment env = EnvironmentOf(env_arg);
          ApplyMission(&env, start, goal, via, bounds, radius, seeds);
          environment::ValidateEnvironment(env);
          planning::PlanSettings settings;
          settings.duration = duration;
          settings.speed = speed;
          settings.pieces = pieces;
          settings.mode = mode;
          settings.branching = branching;
          settings.time_limit = time_limit;
          settings.gap = gap;
          settings.max_regions = max_regions;
          settings.coverage = coverage;
          settings.threads = threads;
          settings.tracking_margin = tracking_margin;
          settings.require_margin = require_margin;
          settings.inflation = inflation;
          settings.inflation_tolerance = inflation_tolerance;
          settings.max_speed = max_speed;
          settings.max_acceleration = max_acceleration;
          settings.max_tilt = max_tilt;
          settings.thrust_margin = thrust_margin;
          settings.max_jerk = max_jerk;
          settings.max_body_rate = max_body_rate;
          settings.time_allocation = time_allocation;
          settings.time_weight = time_weight;
          settings.time_allocation_method = time_allocation_method;
          settings.time_allocation_split = time_allocation_split;
          planning::PipelineOptions po = planning::PipelineOptionsOf(settings);
          (void)planning::DynamicLimitsOf(settings);  // bad limits fail before the long work
          regions::RegionSet given;
          if (!regions_arg.is_none()) {
            if (py::isinstance<regions::RegionSet>(regions_arg)) {
              given = regions_arg.cast<regions::RegionSet>();
            } else {
              settings.regions_file = py::str(regions_arg).cast<std::string>();
              given = regions::LoadRegionSet(settings.regions_file);
            }
            po.regions = &given;
          }
          Callback callback(progress);
          if (!callback.empty()) {
            po.segmentation.progress = [&callback](const regions::SegmentationProgress& p) {
              py::gil_scoped_acquire gil;
              callback(py::dict(py::arg("stage") = "regions", py::arg("regions") = p.regions,
                                py::arg("coverage") = p.coverage, py::arg("connected") = p.connected));
            };
            po.planner.progress = [&callback](const planning::PlanProgress& p) {
              py::gil_scoped_acquire gil;
              callback(py::dict(py::arg("stage") = p.stage, py::arg("nodes") = p.bnb.nodes_explored,
                                py::arg("gap") = p.bnb.gap, py::arg("lower_bound") = p.bnb.lower_bound,
                                py::arg("incumbent") = p.bnb.incumbent,
                                py::arg("elapsed") = p.bnb.elapsed_seconds));
            };
          }
          const std::string source = py::isinstance<py::str>(env_arg) || py::hasattr(env_arg, "__fspath__")
                                         ? py::str(env_arg).cast<std::string>()
                                         : env.name;
          auto result = std::make_unique<PlanResult>();
          {
            py::gil_scoped_release release;
            planning::PipelineResult r = planning::PlanThroughEnvironment(env, po);
            result->status = r.plan.status;
            result->message = r.plan.message;
            result->record = io::PlanRecordOf(r, env, io::PlanRecordContextOf(source, settings));
            if (result->certified()) {
              planning::TimedPlan timed = planning::TimePlan(r.plan.trajectory, settings);
              if (timed.within) {
                result->record.trajectory = std::move(timed.trajectory);
                result->record.limits = io::LimitsRecordOf(timed.proof, timed.binding);
              } else {  // the timing asked for breaks a limit: as the CLI, infeasible
                result->status = planning::PlanStatus::kInfeasible;
                result->message = "infeasible: " + timed.message;
                result->record.piece_regions.clear();
              }
            }
            result->statistics = r.plan.stats;
            result->certificate = r.plan.certificate;
            result->regions_seconds = r.inflation_seconds + r.segmentation_seconds;
            result->plan_seconds = r.plan.stats.assignment.seconds + r.plan.stats.polish.seconds;
            result->total_seconds = r.total_seconds;
            result->regions = std::move(r.regions);
            result->environment = std::move(env);
          }
          callback.RethrowIfFailed();
          py::object out = py::cast(std::move(result));
          if (raise_on_failure) RaiseForStatus(out);
          return out;
        },
        py::arg("environment"), py::kw_only(), py::arg("start") = py::none(), py::arg("goal") = py::none(),
        py::arg("via") = py::none(), py::arg("bounds") = py::none(), py::arg("radius") = py::none(),
        py::arg("seeds") = py::none(), py::arg("duration") = py::none(), py::arg("speed") = py::none(),
        py::arg("pieces") = 0, py::arg("mode") = "tight", py::arg("branching") = "spread",
        py::arg("time_limit") = 10.0, py::arg("gap") = 0.01, py::arg("max_regions") = 40,
        py::arg("coverage") = 0.8, py::arg("regions") = py::none(), py::arg("threads") = 0,
        py::arg("tracking_margin") = 0.01, py::arg("require_margin") = 0.0, py::arg("inflation") = "bevel",
        py::arg("inflation_tolerance") = planning::PlanSettings{}.inflation_tolerance, py::arg("max_speed") = 1.0,
        py::arg("max_acceleration") = py::none(), py::arg("max_tilt") = py::none(),
        py::arg("thrust_margin") = 0.2, py::arg("max_jerk") = py::none(),
        py::arg("max_body_rate") = planning::kDefaultMaxBodyRate,
        py::arg("time_allocation") = false, py::arg("time_weight") = 0.0,
        py::arg("time_allocation_method") = "descent", py::arg("time_allocation_split") = false,
        py::arg("progress") = py::none(),
        py::arg("raise_on_failure") = false,
        R"doc(Plans a certified trajectory, as `clutterfly plan` does (docs/cli.md): IRIS regions,
the mixed-integer assignment of pieces to regions, the polish, the independent certificate, and
the certified plan timed uniformly: the fastest timing whose speed, acceleration, thrust and tilt
are proven within max_speed (m/s, default 1), max_acceleration (m/s^2), max_tilt (degrees) and
the default Crazyflie's thrust range less thrust_margin, or to `duration` (s) or a peak `speed`
(m/s) with the limits proven (a timing outside them is infeasible). max_jerk (m/s^3) and
max_body_rate (rad/s): the CLI's --max-jerk (default none) and --max-body-rate (default 10;
None or inf: none).

environment: a course name, a YAML or URDF path, or a clutterfly.Environment.
start, goal (3 numbers), via (N x 3), bounds (6 numbers), radius (m), seeds (N x 3, extra IRIS
seeds): the CLI's --start, --goal, --via, --bounds, --radius, --seed.
pieces (0: from the region graph), mode ('tight' or 'paper'), branching ('spread' or
'most-ambiguous'), time_limit (s), gap, max_regions, coverage, regions (a regions file path or a
RegionSet, instead of growing them), threads (0: all cores), tracking_margin (m), require_margin
(m), inflation ('bevel' or 'faces'), inflation_tolerance: as the CLI's flags, with its defaults.
time_allocation (bool), time_weight, time_allocation_method ('descent' or 'sos-search'): the
CLI's --time-allocation, --time-weight and --time-allocation-method (the pieces' durations as
decisions under the same limits, proven the same way); time_allocation_split (bool): the CLI's
--time-allocation-split.
progress: called with a dict {'stage': 'regions', 'regions', 'coverage', 'connected'} while
growing regions, and {'stage': 'assignment', 'nodes', 'gap', 'lower_bound', 'incumbent',
'elapsed' (s)} during the branch-and-bound (planning::PlanProgress); it runs with the GIL held, an exception it
raises is re-raised after the plan.

Returns a PlanResult; an uncertified plan (the CLI's exit codes 3, 4, 5, 1) is reported in
`status`, or raised as InfeasibleError, TimeLimitError, CertificateError or NumericalError with
raise_on_failure=True (or result.raise_for_status()).
Releases the GIL while planning. Raises ValueError with the library's message on bad input (NaN,
a negative radius, a start inside an inflated obstacle, an unreadable file, an option out of
range).)doc");
}

}  // namespace clutterfly::python
