// `clutterfly simulate`, `clutterfly maxspeed`, `clutterfly export` and `clutterfly report`: the
// commands that take a trajectory file.

#include <algorithm>
#include <cmath>
#include <limits>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>

#include <fmt/format.h>

#include "cli.h"
#include "clutterfly/io/atomic_file.h"
#include "clutterfly/io/crazyswarm_csv.h"
#include "clutterfly/io/flight_export.h"
#include "clutterfly/io/lcm_messages.h"
#include "clutterfly/io/monomial_pieces.h"
#include "clutterfly/io/poly4d.h"
#include "clutterfly/io/plan_record.h"
#include "clutterfly/io/sampled_csv.h"
#include "clutterfly/planning/pipeline.h"
#include "clutterfly/planning/time_allocation.h"
#include "clutterfly/report/report_builder.h"
#include "clutterfly/simulation/limits_search.h"
#include "clutterfly/simulation/max_speed.h"
#include "commands.h"
#include "workflow.h"

namespace clutterfly::cli {
namespace {

using Json = nlohmann::ordered_json;

std::vector<int> PieceRegions(const io::TrajectoryRecord& r) { return r.piece_regions; }

bool Certified(const io::TrajectoryRecord& r) { return r.certificate && r.certificate->certified(); }

// Writes the report of a trajectory and its flights.
void WriteFlightReport(const std::string& path, const io::TrajectoryRecord& record,
                       const environment::Environment& env, const Flights* flights,
                       const model::VehicleParameters& vehicle, const FlightFlags& flags,
                       const std::string& title, const std::string& subtitle,
                       const std::vector<report::StatisticRow>& extra_rows = {}) {
  const std::string assets = ReportAssetsOrThrow();
  report::ReportInputs in;
  in.title = title;
  in.subtitle = subtitle;
  in.environment = &env;
  in.plan = &record;
  in.vehicle = vehicle;
  if (flights != nullptr) {
    for (const auto& r : flights->runs) in.flights.push_back(&r);
    in.flown_trajectory = flights->trajectory;
    in.extra_statistics.push_back({"Simulation", "noise", flags.ideal ? "ideal (none)" : "Vicon room defaults"});
    in.extra_statistics.push_back({"Simulation", "runs", std::to_string(flights->runs.size())});
    in.extra_statistics.push_back({"Simulation", "TVLQR synthesis", Seconds(flights->synthesis_time)});
    in.extra_statistics.push_back({"Simulation", "simulation wall time", Seconds(flights->simulation_time)});
  }
  if (flights != nullptr && flags.controller != "tvlqr") {
    in.extra_statistics.push_back({"Simulation", "controller", flags.controller + " (on board)"});
  }
  for (const auto& r : extra_rows) in.extra_statistics.push_back(r);
  if (flags.max_error) in.error_bound = *flags.max_error;
  report::WriteReport(path, report::BuildReport(in), assets);
}

// Issue 18: the same flights (runs, seeds, noise, retiming) under every tracking controller, for
// the report's comparison: one statistics row per controller, and its JSON.
struct ControllerComparison {
  std::vector<report::StatisticRow> rows;
  Json json = Json::array();
};

ControllerComparison CompareControllers(const trajectory::PiecewisePolynomial& trajectory,
                                        const environment::Environment& env,
                                        const model::VehicleParameters& vehicle,
                                        const FlightFlags& flags, const Flights& flown,
                                        Progress& progress) {
  ControllerComparison out;
  Progress silent(true);
  for (const char* name : {"tvlqr", "mellinger", "pid"}) {
    std::optional<Flights> other;
    const Flights* f = &flown;
    if (flags.controller != name) {
      progress.Stage(fmt::format("flying the same runs with --controller {}", name));
      FlightFlags ff = flags;
      ff.controller = name;
      ff.log_rate_hz = 0.0;
      try {
        other = Fly(trajectory, &env, vehicle, ff, silent);
      } catch (const std::exception& e) {
        // CommandError: the Riccati sweep diverged; domain_error: TVLQR's synthesis met a
        // flatness singularity the on-board controllers fly through. Said in the row.
        if (dynamic_cast<const CommandError*>(&e) == nullptr &&
            dynamic_cast<const std::domain_error*>(&e) == nullptr) {
          throw;
        }
        out.rows.push_back({"Controllers compared", name, std::string("not flown: ") + e.what()});
        out.json.push_back({{"controller", name}, {"flown", false}, {"problem", e.what()}});
        continue;
      }
      f = &*other;
    }
    out.rows.push_back({"Controllers compared", name,
                        fmt::format("max {}, RMS {} (worst of {} run(s)); min clearance {}; "
                                    "saturated {}; diverged {}",
                                    Metres(f->worst_max_error), Metres(f->worst_rms_error),
                                    f->runs.size(), Metres(f->min_clearance),
                                    Seconds(f->worst_saturation_time), f->diverged)});
    out.json.push_back({{"controller", name}, {"flown", true},
                        {"worst_max_error_m", f->worst_max_error},
                        {"worst_rms_error_m", f->worst_rms_error},
                        {"mean_rms_error_m", f->mean_rms_error},
                        {"min_clearance_m", std::isfinite(f->min_clearance) ? Json(f->min_clearance) : Json(nullptr)},
                        {"worst_saturation_time_s", f->worst_saturation_time},
                        {"diverged", f->diverged}});
  }
  return out;
}

}  // namespace

void AddSimulateCommand(CLI::App& root, std::vector<Command>* commands) {
  auto* cmd = root.add_subcommand(
      "simulate",
      "Fly a trajectory in the closed-loop Crazyflie simulation (TVLQR, attitude PD at 500 Hz, "
      "motion capture, radio); exits 6 on divergence, collision or --max-error");
  struct Args {
    CommonFlags common;
    EnvironmentSource env;
    FlightFlags flight;
    std::string traj;
    std::string lcm_log;
    std::string csv;
    std::string report;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("TRAJ", a->traj, "Trajectory: clutterfly JSON (from plan) or Crazyswarm CSV")->required();
  AddTrajectoryEnvironmentFlags(cmd, &a->env);
  AddFlightFlags(cmd, &a->flight);
  cmd->add_option("--lcm-log", a->lcm_log, "Write the first run as an LCM log file (lcm-logplayer, lcm-spy)");
  cmd->add_option("--csv", a->csv, "Write the first run's samples as CSV (docs/sampled_csv.md)");
  cmd->add_option("--report", a->report, "Write an HTML report of the plan and the flights");
  AddCommonFlags(cmd, &a->common);
  commands->push_back({"simulate", cmd, [a]() {
    Progress progress(a->common.quiet);
    const io::TrajectoryRecord record = ReadTrajectoryFile(a->traj);
    const auto env = EnvironmentFor(record, a->env, !a->report.empty());
    const auto vehicle = LoadVehicleFlag(a->flight.vehicle_file);
    const auto traj = Retime(record.trajectory, a->flight.speed, a->flight.duration);
    FlightFlags flight_flags = a->flight;
    // --lcm-log: log at the on-board rate, so that the telemetry holds every motor command the
    // attitude loop sent (system identification from a 200 Hz log biases the inertias by 2-4 %).
    if (!a->lcm_log.empty()) {
      flight_flags.log_rate_hz = std::max(flight_flags.log_rate_hz, vehicle.attitude.rate_hz);
    }
    const Flights flights = Fly(traj, env ? &*env : nullptr, vehicle, flight_flags, progress);
    std::vector<std::string> written;
    if (!a->csv.empty()) {
      io::WriteTimeSeriesCsv(a->csv, io::FlightLogSeries(flights.runs[0].log));
      written.push_back(a->csv);
    }
    if (!a->lcm_log.empty()) {
      io::FlightLcmLogOptions o;
      o.piece_regions = PieceRegions(record);
      o.certified = Certified(record);
      io::WriteFlightLcmLog(a->lcm_log, flights.runs[0].log, traj, o);
      written.push_back(a->lcm_log);
    }
    if (!a->report.empty()) {
      progress.Stage("writing the report");
      WriteFlightReport(a->report, record, *env, &flights, vehicle, a->flight,
                        env->name + ": simulated flight",
                        fmt::format("{} run(s) of {}", flights.runs.size(), a->traj));
      written.push_back(a->report);
    }
    const std::string problem = FlightProblem(flights, a->flight);
    if (a->common.json) {
      Json j = FlightsJson(flights);
      if (a->flight.controller != "tvlqr") j["controller"] = a->flight.controller;
      j["passed"] = problem.empty();
      j["problem"] = problem.empty() ? Json(nullptr) : Json(problem);
      j["written"] = written;
      if (env) j["environment"] = EnvironmentJson(*env, record);
      PrintJson(j);
    } else {
      std::printf("flew %s: %.2f s, planned peak speed %.2f m/s, %zu run(s)\n", a->traj.c_str(),
                  traj.total_duration(), traj.PeakSpeed(), flights.runs.size());
      if (a->flight.controller != "tvlqr") {
        std::printf("  controller          %s (on board, the uploaded poly4d)\n", a->flight.controller.c_str());
      }
      std::printf("  max tracking error  %s (RMS %s)\n", Metres(flights.worst_max_error).c_str(),
                  Metres(flights.worst_rms_error).c_str());
      std::printf("  min clearance       %s%s\n", Metres(flights.min_clearance).c_str(),
                  env ? " (vehicle sphere to the true obstacles)" : " (no environment)");
      std::printf("  rotor saturation    %s\n", Seconds(flights.worst_saturation_time).c_str());
      std::printf("  diverged / collided %d / %d\n", flights.diverged, flights.collisions);
      for (const auto& w : written) std::printf("  wrote %s\n", w.c_str());
    }
    if (!problem.empty()) throw CommandError(kFlightFailed, problem);
    return kSuccess;
  }});
}

namespace {

nlohmann::ordered_json LimitsJson(const planning::DynamicLimits& l) {
  auto num = [](double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); };
  return {{"max_speed_m_s", num(l.max_speed)}, {"max_acceleration_m_s2", num(l.max_acceleration)},
          {"min_thrust_m_s2", l.min_thrust}, {"max_thrust_m_s2", num(l.max_thrust)},
          {"max_tilt_rad", num(l.max_tilt)}, {"max_jerk_m_s3", num(l.max_jerk)},
          {"max_body_rate_rad_s", num(l.max_body_rate)}};
}

}  // namespace

void AddMaxSpeedCommand(CLI::App& root, std::vector<Command>* commands) {
  auto* cmd = root.add_subcommand(
      "maxspeed",
      "Find the fastest plan of the same route that seeded Monte-Carlo flights fly within the error "
      "bound, unsaturated and without contact: time-optimal plans under scaled limits (durations "
      "re-allocated, certified, proven) and the uniform retime of the plan; exits 6 if nothing passes");
  struct Args {
    CommonFlags common;
    EnvironmentSource env;
    std::string traj;
    int runs{8};
    unsigned seed{1};
    double max_error{0.05};
    double tolerance{0.02};
    int threads{0};
    bool ideal{false};
    std::string vehicle_file;
    std::string out;
    std::string controller{"tvlqr"};
    std::string search{"limits"};
    planning::PlanSettings limits;
    std::optional<double> max_speed;
  };
  auto a = std::make_shared<Args>();
  // No top body rate by default: the search then looks for the body rate the flights follow
  // (its second rung) instead of starting at the plans' default limit.
  a->limits.max_body_rate.reset();
  cmd->add_option("TRAJ", a->traj, "Trajectory: clutterfly JSON (from plan) or Crazyswarm CSV")->required();
  AddTrajectoryEnvironmentFlags(cmd, &a->env);
  cmd->add_option("--runs", a->runs, "Monte-Carlo runs per candidate duration")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--sim-seed", a->seed, "Base seed of the runs")->capture_default_str();
  cmd->add_option("--max-error", a->max_error, "Largest tracking error allowed (m)")->capture_default_str();
  cmd->add_option("--tolerance", a->tolerance, "Relative width of the final duration bracket")->capture_default_str();
  cmd->add_option("--threads", a->threads, "Worker threads (0: all cores); results do not depend on it")->capture_default_str();
  cmd->add_flag("--ideal", a->ideal, "No sensor noise, latency, dropouts or battery sag");
  cmd->add_option("--vehicle", a->vehicle_file, "Vehicle parameters YAML (default: the paper's Crazyflie)");
  cmd->add_option("--out", a->out, "Write the fastest passing plan (JSON)");
  AddControllerFlag(cmd, &a->controller);
  cmd->add_option("--search", a->search,
                  "'limits' (default): time-optimal plans under scaled limits, and the uniform retime "
                  "beside them; 'uniform': the uniform retime only")
      ->capture_default_str()
      ->check(CLI::IsMember({"limits", "uniform"}));
  cmd->add_option("--max-speed", a->max_speed, "Top speed limit of the limits search (m/s; default: none)");
  cmd->add_option("--max-acceleration", a->limits.max_acceleration, "Top acceleration limit (m/s^2; default: none)");
  cmd->add_option("--max-tilt", a->limits.max_tilt, "Tilt limit (degrees; default: none beyond the thrust)");
  cmd->add_option("--max-jerk", a->limits.max_jerk, "Top jerk limit (m/s^3; default: none)");
  cmd->add_option("--max-body-rate", a->limits.max_body_rate, "Top body-rate limit (rad/s; default: none)");
  cmd->add_option("--thrust-margin", a->limits.thrust_margin,
                  "Fraction of the rotors' thrust range kept free at each end")->capture_default_str();
  AddCommonFlags(cmd, &a->common);
  commands->push_back({"maxspeed", cmd, [a]() {
    Progress progress(a->common.quiet);
    io::TrajectoryRecord record = ReadTrajectoryFile(a->traj);
    const auto env = EnvironmentFor(record, a->env, false);
    const auto vehicle = LoadVehicleFlag(a->vehicle_file);
    // The top limits: the vehicle's thrust envelope (less the margin) and the limits given.
    planning::DynamicLimits top;
    try {
      planning::PlanSettings s = a->limits;
      s.max_speed = a->max_speed.value_or(1.0);
      top = simulation::MaxSpeedTopLimits(s, a->max_speed.has_value(), vehicle);
    } catch (const planning::PlanSettingsError& e) {
      std::string flag = "--" + e.field();
      std::replace(flag.begin(), flag.end(), '_', '-');
      if (e.field() == "vehicle") flag = a->vehicle_file.empty() ? "the default Crazyflie" : "--vehicle " + a->vehicle_file;
      throw std::invalid_argument(flag + ": " + e.detail());
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("the limits: ") + e.what());
    }
    std::optional<simulation::ObstacleClearance> clearance;
    if (env) clearance.emplace(env->obstacles, env->vehicle_radius);
    simulation::MaxSpeedOptions o;
    o.runs = a->runs;
    o.seed = a->seed;
    o.max_error = a->max_error;
    o.relative_tolerance = a->tolerance;
    o.threads = a->threads;
    o.controller = ControllerOf(a->controller);
    if (a->ideal) o.simulation = simulation::SimulationOptions::Ideal();
    // The limits search needs the plan's regions and an environment; the CLI's reasons when not.
    std::string not_run;
    if (a->search == "uniform") {
      not_run = "--search uniform";
    } else if (!env) {
      not_run = "no environment (the file records none and no --env was given)";
    } else if (record.regions.empty() ||
               record.piece_regions.size() != static_cast<size_t>(record.trajectory.num_pieces())) {
      not_run = "the file has no regions or piece regions (a Crazyswarm CSV, or a JSON written without them)";
    }
    std::optional<simulation::PlanChecks> checks;
    if (not_run.empty()) checks = io::PlanChecksOf(record, *env);
    simulation::LimitsSearchOptions lo;
    lo.flights = o;
    lo.top = top;
    lo.search_limits = not_run.empty();
    const simulation::LimitsSearchResult limits = simulation::SearchLimits(
        record.trajectory, checks ? &*checks : nullptr, vehicle, lo, clearance ? &*clearance : nullptr,
        [&](const simulation::LimitsSearchEvent& e) {
          using Kind = simulation::LimitsSearchEvent::Kind;
          switch (e.kind) {
            case Kind::kLimitsStarted:
              progress.Stage(fmt::format("searching the limits: time-optimal plans under scaled limits ({} runs "
                                         "per candidate, error bound {})", a->runs, Metres(a->max_error)));
              break;
            case Kind::kLimitsCandidate:
              progress.Finish();
              progress.Note(fmt::format("limits x{:.3f} (top body rate {:.3g} rad/s): {:.3f} s ({}{})", e.scale,
                                        e.top_body_rate, e.duration, e.allocated ? "allocated" : "uniform",
                                        e.certified ? "" : ", not certified"));
              break;
            case Kind::kUniformStarted:
              progress.Finish();
              progress.Stage(fmt::format("searching the maximum speed ({} runs per candidate, error bound {})",
                                         a->runs, Metres(a->max_error)));
              break;
            case Kind::kUniformCandidate:
              progress.Finish();
              progress.Note(fmt::format("candidate {}: {:.3f} s", e.evaluation + 1, e.duration));
              break;
            case Kind::kRuns:
              progress.Fraction(e.done, e.total, fmt::format("{}/{} runs", e.done, e.total));
              break;
          }
        });
    progress.Finish();
    if (not_run.empty() && !limits.limits_run) not_run = limits.not_run;
    const simulation::MaxSpeedResult& result = limits.uniform;
    const char* status = "found";
    switch (result.status) {
      case simulation::MaxSpeedStatus::kFound: status = "found"; break;
      case simulation::MaxSpeedStatus::kNeverPasses: status = "never_passes"; break;
      case simulation::MaxSpeedStatus::kLowerBoundReached: status = "lower_bound_reached"; break;
      case simulation::MaxSpeedStatus::kEvaluationLimit: status = "evaluation_limit"; break;
    }
    const double limits_duration = limits.duration();
    const bool limits_best = limits.choice == simulation::LimitsSearchChoice::kLimits;
    if (!a->out.empty() && (limits_best || result.duration > 0.0)) {
      io::TrajectoryRecord retimed = record;
      if (limits_best) {
        const planning::FixedAssignmentRetime& b = limits.best;
        retimed.trajectory = b.trajectory;
        retimed.limits = io::LimitsRecordOf(b.proof, b.binding);
        io::CertificateRecord cert;
        cert.status = "certified";
        cert.min_margin = b.certificate.min_face_slack;
        cert.pieces_checked = b.certificate.pieces_checked;
        cert.faces_checked = b.certificate.faces_checked;
        cert.message = b.certificate.summary;
        retimed.certificate = cert;
        retimed.planner["retimed_for_max_speed"] = "limits";
        retimed.planner["max_speed_limits_scale"] = limits.scale;
        retimed.planner["max_speed_time_allocation"] = b.allocated;
        retimed.planner["max_speed_duration_s"] = limits_duration;
      } else {
        retimed.trajectory = limits.trajectory;  // the uniform retime to result.duration
        retimed.planner["retimed_for_max_speed"] = true;
        retimed.planner["max_speed_duration_s"] = result.duration;
      }
      io::WriteTrajectoryJson(a->out, retimed);
    }
    if (a->common.json) {
      Json candidates = Json::array();
      for (const auto& c : result.candidates) {
        candidates.push_back({{"duration_s", c.duration}, {"peak_speed_m_s", c.peak_speed},
                              {"passed", c.passed}, {"failed_runs", c.failed_runs},
                              {"worst_max_error_m", c.worst_max_error},
                              {"mean_rms_error_m", c.mean_rms_error},
                              {"worst_saturation_time_s", c.worst_saturation_time},
                              {"reason", c.reason}});
      }
      Json j = {{"status", status},
                 {"environment", env ? EnvironmentJson(*env, record) : Json(nullptr)},
                 {"duration_s", result.duration},
                 {"peak_speed_m_s", result.peak_speed},
                 {"failing_duration_s", result.failing_duration},
                 {"planned_duration_s", record.trajectory.total_duration()},
                 {"planned_peak_speed_m_s", record.trajectory.PeakSpeed()},
                 {"max_error_m", a->max_error},
                 {"runs", a->runs},
                 {"candidates", candidates}};
      Json ls;
      if (!not_run.empty()) {
        ls = {{"run", false}, {"why_not", not_run}};
      } else {
        Json lc = Json::array();
        for (const auto& c : limits.candidates) {
          lc.push_back({{"scale", c.scale},
                      {"top_body_rate_rad_s", std::isfinite(c.top_body_rate) ? Json(c.top_body_rate) : Json(nullptr)},
                      {"certified", c.certified}, {"allocated", c.allocated},
                        {"duration_s", c.duration}, {"passed", c.certified && c.flights.passed},
                        {"failed_runs", c.flights.failed_runs}, {"worst_max_error_m", c.flights.worst_max_error},
                        {"mean_rms_error_m", c.flights.mean_rms_error},
                        {"worst_saturation_time_s", c.flights.worst_saturation_time},
                        {"binding", c.binding}, {"reason", c.problem}});
        }
        ls = {{"run", true}, {"found", limits.found}, {"top_limits", LimitsJson(limits.top)}, {"candidates", lc}};
        if (limits.found) {
          const planning::FixedAssignmentRetime& b = limits.best;
          ls["scale"] = limits.scale;
          ls["limits"] = LimitsJson(b.proof.limits);
          ls["duration_s"] = limits_duration;
          ls["allocated"] = b.allocated;
          ls["peak_speed_m_s"] = b.proof.max_speed;
          ls["proven"] = {{"max_speed_m_s", b.proof.max_speed}, {"max_acceleration_m_s2", b.proof.max_acceleration},
                          {"min_thrust_m_s2", b.proof.min_thrust}, {"max_thrust_m_s2", b.proof.max_thrust},
                          {"max_tilt_rad", b.proof.max_tilt}, {"max_jerk_m_s3", b.proof.max_jerk},
                          {"max_body_rate_rad_s", std::isfinite(b.proof.max_body_rate) ? Json(b.proof.max_body_rate) : Json(nullptr)}};
          ls["worst_max_error_m"] = limits.best_flights.worst_max_error;
          ls["mean_rms_error_m"] = limits.best_flights.mean_rms_error;
          ls["failing_scale"] = limits.failing_scale;
          ls["failing_duration_s"] = limits.failing_duration;
          if (result.duration > 0.0) {
            ls["time_saved_s"] = result.duration - limits_duration;
            ls["duration_over_uniform"] = limits_duration / result.duration;
          }
        }
      }
      j["limits_search"] = ls;
      j["best"] = limits_best ? "limits" : (result.duration > 0.0 ? "uniform" : "none");
      if (a->controller != "tvlqr") j["controller"] = a->controller;
      PrintJson(j);
    } else {
      if (limits.found) {
        const planning::FixedAssignmentRetime& b = limits.best;
        const std::string rate = std::isfinite(limits.top.max_body_rate)
                                     ? fmt::format(", top body rate {:.3g} rad/s", limits.top.max_body_rate)
                                     : std::string();
        std::printf("fastest plan within scaled limits: %.3f s, proven peak speed %.2f m/s (limits x%.3f of the "
                    "top limits%s, %s)\n",
                    limits_duration, b.proof.max_speed, limits.scale, rate.c_str(),
                    b.allocated ? "durations re-allocated" : "the uniform timing was faster");
        std::printf("  every one of %d runs within %s, unsaturated, no contact; worst error %s, mean RMS %s\n",
                    a->runs, Metres(a->max_error).c_str(), Metres(limits.best_flights.worst_max_error).c_str(),
                    Metres(limits.best_flights.mean_rms_error).c_str());
        if (result.duration > 0.0 && limits_duration <= result.duration) {
          std::printf("  against the uniform retime of the plan: %.3f s saved (%.1f %%)\n",
                      result.duration - limits_duration, 100 * (result.duration - limits_duration) / result.duration);
        } else if (result.duration > 0.0) {
          std::printf("  the uniform retime of the plan is faster, by %.3f s (%.1f %%): it is the answer\n",
                      limits_duration - result.duration, 100 * (limits_duration - result.duration) / result.duration);
        }
      } else if (not_run.empty()) {
        std::printf("no plan within scaled limits down to x%.4g flies within the bounds\n", lo.min_scale);
      } else {
        std::printf("limits search not run: %s\n", not_run.c_str());
      }
      if (result.duration > 0.0) {
        std::printf("uniform retime: maximum speed %.2f m/s: %.3f s for the trajectory (planned %.3f s at %.2f m/s)\n",
                    result.peak_speed, result.duration, record.trajectory.total_duration(),
                    record.trajectory.PeakSpeed());
        if (a->controller != "tvlqr") std::printf("  controller %s (on board)\n", a->controller.c_str());
        std::printf("  every one of %d runs within %s, unsaturated, no contact; worst error %s\n",
                    a->runs, Metres(a->max_error).c_str(), Metres(result.best.worst_max_error).c_str());
        if (result.failing_duration > 0.0) {
          std::string reason;
          for (const auto& c : result.candidates) {
            if (c.duration == result.failing_duration) reason = c.reason;
          }
          std::printf("  %.3f s fails (%s)\n", result.failing_duration, reason.c_str());
        }
        if (result.status != simulation::MaxSpeedStatus::kFound) std::printf("  search status: %s\n", status);
      }
      if (!a->out.empty() && (limits_best || result.duration > 0.0)) std::printf("  wrote %s\n", a->out.c_str());
    }
    if (result.status == simulation::MaxSpeedStatus::kNeverPasses && !limits.found) {
      throw CommandError(kFlightFailed,
                         fmt::format("no duration up to {:.1f} s flies within the bounds ({} runs, "
                                     "error bound {}){}",
                                     o.max_duration_factor * record.trajectory.total_duration(),
                                     a->runs, Metres(a->max_error),
                                     not_run.empty() ? ", nor any plan within scaled limits" : ""));
    }
    return kSuccess;
  }});
}

void AddExportCommand(CLI::App& root, std::vector<Command>* commands) {
  auto* cmd = root.add_subcommand(
      "export", "Write a trajectory for the Crazyflie and for analysis: Crazyswarm CSV, firmware "
                "poly4d binary, sampled flat outputs and full state (CSV), LCM message");
  struct Args {
    CommonFlags common;
    std::string traj;
    std::optional<double> speed;
    std::optional<double> duration;
    std::string csv;
    bool csv_split{false};
    std::string poly4d;
    bool poly4d_split{false};
    std::string compressed;
    std::string samples;
    std::string states;
    std::string lcm;
    double rate{100.0};
    std::string vehicle_file;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("TRAJ", a->traj, "Trajectory: clutterfly JSON (from plan) or Crazyswarm CSV")->required();
  auto* speed = cmd->add_option("--speed", a->speed, "Retime uniformly to this peak speed (m/s)");
  cmd->add_option("--duration", a->duration, "Retime uniformly to this total duration (s)")->excludes(speed);
  cmd->add_option("--csv", a->csv, "Crazyswarm CSV (33 columns, docs/crazyswarm_csv.md)");
  cmd->add_option("--poly4d", a->poly4d, "Firmware poly4d binary (132 bytes a piece, docs/poly4d.md)");
  cmd->add_flag("--csv-split", a->csv_split,
                "Above 31 pieces (the Crazyflie's memory), write parts NAME.part1.csv, ... that each "
                "end at rest, certified and within the limits (without it: refused)");
  cmd->add_flag("--poly4d-split", a->poly4d_split,
                "Above 31 pieces, write parts NAME.part1.EXT, NAME.part2.EXT, ... of at most 31 "
                "pieces that each end at rest, certified and within the limits");
  cmd->add_option("--compressed", a->compressed,
                  "Firmware compressed trajectory (Bezier, int16 mm, ms; about 90 pieces in the "
                  "memory), certified and proven again as rounded (needs the plan's JSON)");
  cmd->add_option("--samples", a->samples, "Sampled flat outputs and derivatives (CSV)");
  cmd->add_option("--states", a->states, "Sampled full state and rotor inputs from the flatness map (CSV)");
  cmd->add_option("--rate", a->rate, "Sample rate of --samples and --states (Hz)")->capture_default_str();
  cmd->add_option("--lcm", a->lcm, "The trajectory_t message as a one-event LCM log");
  cmd->add_option("--vehicle", a->vehicle_file, "Vehicle parameters YAML for --states");
  AddCommonFlags(cmd, &a->common);
  commands->push_back({"export", cmd, [a]() {
    if (a->csv.empty() && a->poly4d.empty() && a->compressed.empty() && a->samples.empty() &&
        a->states.empty() && a->lcm.empty()) {
      throw CommandError(kBadInput, "nothing to export: give --csv, --poly4d, --compressed, --samples, "
                                    "--states or --lcm");
    }
    const io::TrajectoryRecord record = ReadTrajectoryFile(a->traj);
    const auto traj = Retime(record.trajectory, a->speed, a->duration);
    // Everything is encoded first, so a bad value writes no file at all.
    std::vector<std::pair<std::string, std::string>> files;
    FirmwareFiles firmware;
    firmware.csv = a->csv;
    firmware.csv_split = a->csv_split;
    firmware.poly4d = a->poly4d;
    firmware.poly4d_split = a->poly4d_split;
    firmware.compressed = a->compressed;
    const std::vector<std::string> notes = EncodeFirmwareFiles(traj, firmware, [&] {
      return SplitChecksOf(record, *EnvironmentFor(record, EnvironmentSource{}, true));
    }, &files);
    if (!a->samples.empty()) {
      files.emplace_back(a->samples, io::FormatTimeSeriesCsv(io::SampleFlatOutputs(traj, a->rate)));
    }
    if (!a->states.empty()) {
      files.emplace_back(a->states, io::FormatTimeSeriesCsv(io::SampleFlatStates(
                                        traj, LoadVehicleFlag(a->vehicle_file), a->rate)));
    }
    for (const auto& [path, bytes] : files) io::WriteFileAtomically(path, bytes);
    std::vector<std::string> written;
    for (const auto& f : files) written.push_back(f.first);
    if (!a->lcm.empty()) {
      io::WriteLcmLog(a->lcm, {{0, io::kLcmTrajectoryChannel,
                                io::EncodeLcm(io::ToLcmTrajectory(traj, PieceRegions(record),
                                                                  Certified(record), 0))}});
      written.push_back(a->lcm);
    }
    if (a->common.json) {
      PrintJson({{"pieces", traj.num_pieces()}, {"duration_s", traj.total_duration()},
                 {"peak_speed_m_s", traj.PeakSpeed()}, {"written", written}, {"notes", notes}});
    } else {
      std::printf("%d pieces, %.3f s, peak speed %.2f m/s\n", traj.num_pieces(), traj.total_duration(),
                  traj.PeakSpeed());
      for (const auto& n : notes) std::printf("  %s\n", n.c_str());
      for (const auto& w : written) std::printf("  wrote %s\n", w.c_str());
    }
    return kSuccess;
  }});
}

void AddReportCommand(CLI::App& root, std::vector<Command>* commands) {
  auto* cmd = root.add_subcommand(
      "report", "Write the offline HTML report of a planned trajectory (3-D scene, plots, "
                "statistics), flying it in the simulator first unless --no-sim");
  struct Args {
    CommonFlags common;
    EnvironmentSource env;
    FlightFlags flight;
    std::string traj;
    std::string out{"report.html"};
    bool no_sim{false};
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("TRAJ", a->traj, "Trajectory JSON written by 'clutterfly plan'")->required();
  cmd->add_option("-o,--out", a->out, "Report file")->capture_default_str();
  cmd->add_flag("--no-sim", a->no_sim, "Do not simulate: show the plan only");
  AddTrajectoryEnvironmentFlags(cmd, &a->env);
  AddFlightFlags(cmd, &a->flight);
  AddCommonFlags(cmd, &a->common);
  commands->push_back({"report", cmd, [a]() {
    Progress progress(a->common.quiet);
    const std::string assets = ReportAssetsOrThrow();  // fail before the long work
    (void)assets;
    const io::TrajectoryRecord record = ReadTrajectoryFile(a->traj);
    const auto env = EnvironmentFor(record, a->env, true);
    const auto vehicle = LoadVehicleFlag(a->flight.vehicle_file);
    std::optional<Flights> flights;
    ControllerComparison compared;
    if (!a->no_sim) {
      const auto flown = Retime(record.trajectory, a->flight.speed, a->flight.duration);
      flights = Fly(flown, &*env, vehicle, a->flight, progress);
      compared = CompareControllers(flown, *env, vehicle, a->flight, *flights, progress);
    }
    progress.Stage("writing the report");
    WriteFlightReport(a->out, record, *env, flights ? &*flights : nullptr, vehicle, a->flight,
                      env->name + (flights ? ": planned and flown" : ": planned"),
                      "from " + a->traj, compared.rows);
    if (a->common.json) {
      Json j = {{"report", a->out}, {"environment", EnvironmentJson(*env, record)}};
      if (flights) j["flight"] = FlightsJson(*flights);
      if (flights) j["controllers"] = compared.json;
      PrintJson(j);
    } else {
      std::printf("wrote %s\n", a->out.c_str());
    }
    return kSuccess;
  }});
}

}  // namespace clutterfly::cli
