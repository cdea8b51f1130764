#include "workflow.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>

#include <fmt/format.h>

#include "clutterfly/control/tvlqr.h"
#include "clutterfly/environment/loaders.h"
#include "clutterfly/environment/mission.h"
#include "clutterfly/io/crazyswarm_csv.h"
#include "clutterfly/model/vehicle_yaml.h"
#include "clutterfly/report/report.h"
#include "clutterfly/simulation/max_speed.h"
#include "clutterfly/simulation/metrics.h"

namespace clutterfly::cli {

io::TrajectoryRecord ReadTrajectoryFile(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".csv") {
    io::TrajectoryRecord record;
    record.trajectory = io::ReadCrazyswarmCsv(path);
    return record;
  }
  if (ext != ".json") {
    throw std::invalid_argument("'" + path + "': expected a trajectory file ending in .json "
                                "(clutterfly plan --out) or .csv (Crazyswarm)");
  }
  return io::ReadTrajectoryJson(path);
}

void AddTrajectoryEnvironmentFlags(CLI::App* command, EnvironmentSource* source) {
  command->add_option("--env", source->spec,
                      "Environment (course, YAML or URDF) instead of the one recorded in TRAJ");
  AddEnvironmentFlags(command, &source->flags);
}

std::optional<environment::Environment> EnvironmentFor(const io::TrajectoryRecord& record,
                                                       const EnvironmentSource& source,
                                                       bool required) {
  if (!source.spec.empty()) return LoadEnvironmentWithFlags(source.spec, source.flags);
  if (!record.environment || record.environment->source.empty()) {
    if (required) {
      throw CommandError(kBadInput, "the trajectory file records no environment; pass --env ENV "
                                    "(a course name, YAML or URDF file)");
    }
    return std::nullopt;
  }
  const io::EnvironmentReference& ref = *record.environment;
  environment::EnvironmentOverrides o;
  o.start = ref.start;
  o.goal = ref.goal;
  o.waypoints = ref.waypoints;
  o.bounds = ref.bounds;
  o.vehicle_radius = ref.vehicle_radius;
  const environment::EnvironmentOverrides user = ParseOverrides(source.flags);
  if (user.start) o.start = user.start;
  if (user.goal) o.goal = user.goal;
  if (user.waypoints) o.waypoints = user.waypoints;
  if (user.bounds) o.bounds = user.bounds;
  if (user.vehicle_radius) o.vehicle_radius = user.vehicle_radius;
  o.seeds = user.seeds;
  return environment::LoadValidEnvironment(ref.source, o);
}

void AddFlightFlags(CLI::App* command, FlightFlags* flags, bool with_runs) {
  auto* speed = command->add_option("--speed", flags->speed,
                                    "Retime uniformly to this peak speed (m/s) before flying");
  auto* duration = command->add_option("--duration", flags->duration,
                                       "Retime uniformly to this total duration (s) before flying");
  speed->excludes(duration);
  if (with_runs) {
    command->add_option("--runs", flags->runs, "Monte-Carlo runs (seeded)")
        ->capture_default_str()
        ->check(CLI::PositiveNumber);
  }
  command->add_option("--sim-seed", flags->seed, "Seed of the first run's noise")->capture_default_str();
  command->add_flag("--ideal", flags->ideal,
                    "No sensor noise, latency, dropouts or battery sag (deterministic)");
  command->add_option("--vehicle", flags->vehicle_file,
                      "Vehicle parameters YAML (default: the paper's Crazyflie)");
  command->add_option("--max-error", flags->max_error,
                      "Fail (exit 6) if the tracking error exceeds this (m)");
}

model::VehicleParameters LoadVehicleFlag(const std::string& path) {
  if (path.empty()) return model::VehicleParameters{};
  return model::LoadVehicle(path);
}

trajectory::PiecewisePolynomial Retime(const trajectory::PiecewisePolynomial& trajectory,
                                       std::optional<double> speed, std::optional<double> duration) {
  if (speed) {
    if (!(*speed > 0.0) || !std::isfinite(*speed)) {
      throw std::invalid_argument(fmt::format("--speed: {} m/s, expected a positive peak speed", *speed));
    }
    return trajectory.ScaledToPeakSpeed(*speed);
  }
  if (duration) {
    if (!(*duration > 0.0) || !std::isfinite(*duration)) {
      throw std::invalid_argument(fmt::format("--duration: {} s, expected a positive duration", *duration));
    }
    return trajectory.ScaledToDuration(*duration);
  }
  return trajectory;
}

Flights Fly(const trajectory::PiecewisePolynomial& trajectory, const environment::Environment* env,
            const model::VehicleParameters& vehicle, const FlightFlags& flags, Progress& progress) {
  if (flags.runs < 1) throw std::invalid_argument("--runs: expected at least 1");
  Flights out;
  out.trajectory = trajectory;
  progress.Stage(fmt::format("synthesizing TVLQR for {:.2f} s of flight", trajectory.total_duration()));
  auto t0 = std::chrono::steady_clock::now();
  // A trajectory too aggressive for the model makes the Riccati integration diverge: that is an
  // outcome of the flight, not a bug.
  std::optional<control::TvlqrController> synthesized;
  try {
    synthesized.emplace(control::TvlqrController::Synthesize(trajectory, vehicle));
  } catch (const std::domain_error&) {
    throw;
  } catch (const std::invalid_argument&) {
    throw;
  } catch (const std::runtime_error& e) {
    throw CommandError(kFlightFailed, std::string("the trajectory cannot be flown: ") + e.what());
  }
  const control::TvlqrController& controller = *synthesized;
  out.synthesis_time = SecondsSince(t0);
  progress.Note("TVLQR: " + Seconds(out.synthesis_time));
  std::optional<simulation::ObstacleClearance> clearance;
  if (env != nullptr) clearance.emplace(env->obstacles, env->vehicle_radius);
  simulation::SimulationOptions options = flags.ideal ? simulation::SimulationOptions::Ideal()
                                                      : simulation::SimulationOptions{};
  options.log_rate_hz = flags.log_rate_hz;
  out.min_clearance = std::numeric_limits<double>::infinity();
  t0 = std::chrono::steady_clock::now();
  for (int run = 0; run < flags.runs; ++run) {
    options.seed = simulation::RunSeed(flags.seed, run);
    progress.Stage(flags.runs == 1 ? std::string("simulating the flight")
                                   : fmt::format("simulating run {}/{}", run + 1, flags.runs));
    auto result = simulation::Simulate(controller, options, clearance ? &*clearance : nullptr,
                                       [&progress](double done, double total) {
                                         progress.Fraction(done, total,
                                                           fmt::format("{:.1f} / {:.1f} s", done, total));
                                       });
    progress.Finish();
    const auto& m = result.metrics;
    out.diverged += result.status == simulation::SimulationStatus::kDiverged ? 1 : 0;
    out.collisions += m.collision ? 1 : 0;
    out.worst_max_error = std::max(out.worst_max_error, m.max_position_error);
    out.worst_rms_error = std::max(out.worst_rms_error, m.rms_position_error);
    out.min_clearance = std::min(out.min_clearance, m.min_clearance);
    out.worst_saturation_time = std::max(out.worst_saturation_time, m.saturation_time);
    progress.Note(fmt::format("max error {}, RMS {}, min clearance {}{}", Metres(m.max_position_error),
                              Metres(m.rms_position_error), Metres(m.min_clearance),
                              result.status == simulation::SimulationStatus::kDiverged ? ", DIVERGED" : ""));
    out.runs.push_back(std::move(result));
  }
  out.simulation_time = SecondsSince(t0);
  return out;
}

std::string FlightProblem(const Flights& f, const FlightFlags& flags) {
  if (f.diverged > 0) return fmt::format("{} of {} simulated runs diverged", f.diverged, f.runs.size());
  if (f.collisions > 0) {
    return fmt::format("{} of {} simulated runs hit an obstacle (min clearance {})", f.collisions,
                       f.runs.size(), Metres(f.min_clearance));
  }
  if (flags.max_error && f.worst_max_error > *flags.max_error) {
    return fmt::format("tracking error {} exceeds --max-error {}", Metres(f.worst_max_error),
                       Metres(*flags.max_error));
  }
  return "";
}

nlohmann::ordered_json FlightsJson(const Flights& f) {
  using Json = nlohmann::ordered_json;
  Json runs = Json::array();
  for (const auto& r : f.runs) {
    const auto& m = r.metrics;
    runs.push_back({{"status", r.status == simulation::SimulationStatus::kCompleted ? "completed" : "diverged"},
                    {"max_error_m", m.max_position_error},
                    {"max_error_time_s", m.max_position_error_time},
                    {"rms_error_m", m.rms_position_error},
                    {"min_clearance_m", std::isfinite(m.min_clearance) ? Json(m.min_clearance) : Json(nullptr)},
                    {"closest_obstacle", m.closest_obstacle},
                    {"saturation_time_s", m.saturation_time},
                    {"collision", m.collision},
                    {"peak_speed_m_s", m.peak_speed}});
  }
  return {{"duration_s", f.trajectory.total_duration()},
          {"planned_peak_speed_m_s", f.trajectory.PeakSpeed()},
          {"runs", runs.size()},
          {"diverged", f.diverged},
          {"collisions", f.collisions},
          {"worst_max_error_m", f.worst_max_error},
          {"worst_rms_error_m", f.worst_rms_error},
          {"min_clearance_m", std::isfinite(f.min_clearance) ? Json(f.min_clearance) : Json(nullptr)},
          {"worst_saturation_time_s", f.worst_saturation_time},
          {"tvlqr_time_s", f.synthesis_time},
          {"simulation_time_s", f.simulation_time},
          {"per_run", runs}};
}

std::string ReportAssetsOrThrow() {
  try {
    return report::FindReportAssets();
  } catch (const std::runtime_error& e) {
    throw CommandError(kBadInput, e.what());
  }
}

}  // namespace clutterfly::cli
