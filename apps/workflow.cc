#include "workflow.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <fmt/format.h>

#include "clutterfly/environment/loaders.h"
#include "clutterfly/environment/mission.h"
#include "clutterfly/io/flight_summary.h"
#include "clutterfly/io/compressed_trajectory.h"
#include "clutterfly/io/crazyswarm_csv.h"
#include "clutterfly/io/poly4d.h"
#include "clutterfly/io/plan_record.h"
#include "clutterfly/model/vehicle_yaml.h"
#include "clutterfly/planning/certificate.h"
#include "clutterfly/planning/dynamic_limits.h"
#include "clutterfly/report/report.h"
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
                      "Obstacles from this environment (course, YAML or URDF) instead of the source "
                      "recorded in TRAJ; the recorded mission (radius, bounds, start, goal, via) is "
                      "kept unless its flag is given");
  AddEnvironmentFlags(command, &source->flags);
}

std::optional<environment::Environment> EnvironmentFor(const io::TrajectoryRecord& record,
                                                       const EnvironmentSource& source,
                                                       bool required) {
  const bool recorded = record.environment && !record.environment->source.empty();
  if (source.spec.empty() && !recorded) {
    if (required) {
      throw CommandError(kBadInput, "the trajectory file records no environment; pass --env ENV "
                                    "(a course name, YAML or URDF file)");
    }
    return std::nullopt;
  }
  // The mission the plan was made for (radius, bounds, start, goal, via points) comes from the
  // file whether the obstacles come from the recorded source or from --env; a flag overrides it.
  environment::EnvironmentOverrides o = io::RecordedMission(record);
  const environment::EnvironmentOverrides user = ParseOverrides(source.flags);
  if (user.start) o.start = user.start;
  if (user.goal) o.goal = user.goal;
  if (user.waypoints) o.waypoints = user.waypoints;
  if (user.bounds) o.bounds = user.bounds;
  if (user.vehicle_radius) o.vehicle_radius = user.vehicle_radius;
  o.seeds = user.seeds;
  const environment::LoadOptions load = ParseLoadOptions(
      source.flags, record.environment ? record.environment->load_options : environment::LoadOptions{});
  return environment::LoadValidEnvironment(source.spec.empty() ? record.environment->source : source.spec, o,
                                           load);
}

nlohmann::ordered_json EnvironmentJson(const environment::Environment& env,
                                       const io::TrajectoryRecord& record) {
  using Json = nlohmann::ordered_json;
  Json via = Json::array();
  for (const auto& w : env.waypoints) via.push_back(JsonVector(w));
  const auto margin = record.planner.find("tracking_margin_m");
  return {{"name", env.name},
          {"vehicle_radius_m", env.vehicle_radius},
          {"bounds", {{"min", JsonVector(env.bounds.min())}, {"max", JsonVector(env.bounds.max())}}},
          {"start", JsonVector(env.start)},
          {"goal", JsonVector(env.goal)},
          {"via", via},
          {"tracking_margin_m", margin != record.planner.end() ? *margin : Json(nullptr)}};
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
  AddControllerFlag(command, &flags->controller);
}

void AddControllerFlag(CLI::App* command, std::string* controller) {
  command->add_option("--controller", *controller,
                      "Who tracks: tvlqr (off-board, the paper's), mellinger or pid (on board, "
                      "the uploaded poly4d through the Crazyflie's high-level commander)")
      ->capture_default_str()
      ->check(CLI::IsMember({"tvlqr", "mellinger", "pid"}));
}

simulation::TrackingController ControllerOf(const std::string& name) {
  const auto c = simulation::ParseTrackingController(name);
  if (!c) throw CommandError(kBadInput, "--controller: '" + name + "', expected tvlqr, mellinger or pid");
  return *c;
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
  std::optional<simulation::ObstacleClearance> clearance;
  if (env != nullptr) clearance.emplace(env->obstacles, env->vehicle_radius);
  simulation::FlightsOptions options;
  options.runs = flags.runs;
  options.seed = flags.seed;
  if (flags.ideal) options.simulation = simulation::SimulationOptions::Ideal();
  options.simulation.log_rate_hz = flags.log_rate_hz;
  options.controller = ControllerOf(flags.controller);
  auto render = [&](const simulation::FlightProgress& p) {
    using Event = simulation::FlightProgress::Event;
    switch (p.event) {
      case Event::kSynthesizing:
        progress.Stage(fmt::format("synthesizing TVLQR for {:.2f} s of flight",
                                   trajectory.total_duration()));
        break;
      case Event::kSynthesized:
        progress.Note("TVLQR: " + Seconds(p.synthesis_time));
        break;
      case Event::kRunStarted:
        progress.Stage(p.runs == 1 ? std::string("simulating the flight")
                                   : fmt::format("simulating run {}/{}", p.run + 1, p.runs));
        break;
      case Event::kRunProgress:
        progress.Fraction(p.simulated, p.total,
                          fmt::format("{:.1f} / {:.1f} s", p.simulated, p.total));
        break;
      case Event::kRunFinished: {
        progress.Finish();
        const simulation::TrackingMetrics& m = p.result->metrics;
        const bool diverged = p.result->status == simulation::SimulationStatus::kDiverged;
        progress.Note(fmt::format("max error {}, RMS {}, min clearance {}{}",
                                  Metres(m.max_position_error), Metres(m.rms_position_error),
                                  Metres(m.min_clearance), diverged ? ", DIVERGED" : ""));
        break;
      }
    }
  };
  Flights out;
  static_cast<simulation::FlightsResult&>(out) = simulation::FlyMonteCarlo(
      trajectory, vehicle, options, clearance ? &*clearance : nullptr, render);
  out.trajectory = trajectory;
  // A trajectory too aggressive for the model makes the Riccati integration diverge: that is an
  // outcome of the flight, not a bug.
  switch (out.status) {
    case simulation::FlightsStatus::kFlown:
      break;
    case simulation::FlightsStatus::kSingular:
      throw std::domain_error(out.message);
    case simulation::FlightsStatus::kTvlqrDiverged:
      throw CommandError(kFlightFailed, "the trajectory cannot be flown: " + out.message);
  }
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
  return io::FlightsSummaryJson(f, f.trajectory);
}

io::RestSplitChecks SplitChecksOf(const io::TrajectoryRecord& record,
                                  const environment::Environment& env) {
  if (record.regions.empty() || record.piece_regions.size() != static_cast<size_t>(record.trajectory.num_pieces())) {
    throw CommandError(kBadInput, "parts that end at rest and the compressed format are certified "
                                  "again before they are written, which needs the trajectory JSON "
                                  "written by 'clutterfly plan' (its regions and the region of every "
                                  "piece); this file has none");
  }
  return io::RestSplitChecksOf(record, env);
}

std::vector<std::string> EncodeFirmwareFiles(const trajectory::PiecewisePolynomial& trajectory,
                                             const FirmwareFiles& want,
                                             const std::function<io::RestSplitChecks()>& checks,
                                             std::vector<std::pair<std::string, std::string>>* files) {
  std::vector<std::string> notes;
  const int n = trajectory.num_pieces();
  const bool fits = n <= io::kPoly4dMaxPieces;
  if (!want.csv.empty() && !fits && !want.csv_split) {
    throw CommandError(
        kBadInput,
        fmt::format("--csv: the trajectory has {} pieces, but the Crazyflie's trajectory memory holds "
                    "at most {} (4096 bytes, 132 bytes a piece), so uploading this file would fail; "
                    "give --csv-split to write parts of at most {} pieces that each end at rest "
                    "(fly a part, upload the next while hovering, start it), or stream the full "
                    "state at 100 Hz from 'export --states' (docs/crazyswarm_csv.md)",
                    n, io::kPoly4dMaxPieces, io::kPoly4dMaxPieces));
  }
  const bool split_csv = !want.csv.empty() && !fits;
  const bool split_poly4d = !want.poly4d.empty() && !fits && want.poly4d_split;
  if (!want.poly4d.empty() && !fits && !want.poly4d_split) {
    (void)io::EncodePoly4d(trajectory);  // throws: the count and the remedy
  }
  std::optional<io::RestSplit> split;
  if (split_csv || split_poly4d) {
    split = io::SplitAtRest(trajectory, io::kPoly4dMaxPieces, checks());
    if (!split->certified) {
      throw CommandError(kCertificateFailed,
                         "splitting the trajectory into parts that end at rest failed, nothing "
                         "written: " + split->message);
    }
    std::string retimed;
    for (size_t k = 0; k < split->time_scales.size(); ++k) {
      if (split->time_scales[k] != 1.0) retimed += fmt::format(" part {} x{:.3g};", k + 1, split->time_scales[k]);
    }
    notes.push_back(fmt::format(
        "{} pieces split into {} parts of at most {} that end at rest, certified and within the "
        "limits{}",
        n, split->parts.size(), io::kPoly4dMaxPieces,
        retimed.empty() ? " (timing kept)" : " (slowed to stay within the limits:" + retimed + ")"));
  }
  auto emit = [&](const std::string& path, bool parts, auto encode) {
    if (path.empty()) return;
    if (!parts) {
      files->emplace_back(path, encode(trajectory));
      return;
    }
    for (size_t k = 0; k < split->parts.size(); ++k) {
      files->emplace_back(io::PartPath(path, static_cast<int>(k) + 1), encode(split->parts[k]));
    }
  };
  if (!want.compressed.empty()) {
    const io::RestSplitChecks c = checks();
    double scale = 1.0;
    std::string failure;
    for (int attempt = 0; attempt < 10; ++attempt) {
      const trajectory::PiecewisePolynomial timed =
          scale == 1.0 ? trajectory : trajectory.ScaledToDuration(scale * trajectory.total_duration());
      io::CompressedOptions options;  // rounded toward each piece's region
      options.regions = &c.regions;
      options.piece_regions = &c.piece_regions;
      std::string bytes = io::EncodeCompressedTrajectory(timed, options);
      const trajectory::PiecewisePolynomial decoded = io::DecodeCompressedTrajectory(bytes, want.compressed);
      // Contained in its regions (margin 0 at least): the plan's required margin less what the
      // rounding may take (1 mm per coordinate).
      planning::CertificateOptions co;
      co.margin = std::max(0.0, c.certificate_margin - std::sqrt(3.0) * 1e-3);
      const planning::CertificateReport cert = planning::CertifyTrajectory(
          decoded, c.piece_regions, c.regions, c.inflated_obstacles, c.bounds, co);
      if (!cert.certified) {
        throw CommandError(kCertificateFailed,
                           "--compressed: the trajectory rounded to the format's millimetres fails "
                           "the certificate, nothing written: " + cert.summary +
                           " (write parts that end at rest instead: --csv-split, --poly4d)");
      }
      const planning::DynamicLimitsReport proof = planning::ProveDynamicLimits(decoded, c.limits, 1e-9);
      if (proof.within) {
        files->emplace_back(want.compressed, std::move(bytes));
        notes.push_back(fmt::format(
            "compressed: {} pieces in {} of {} bytes, the rounded trajectory certified and within the "
            "limits{}",
            trajectory.num_pieces(), files->back().second.size(), io::kTrajectoryMemoryBytes,
            scale == 1.0 ? std::string() : fmt::format(" (slowed x{:.4g} for the rounding)", scale)));
        failure.clear();
        break;
      }
      failure = proof.summary;
      // Speed scales as 1 / scale and acceleration as 1 / scale^2; thrust and tilt approach
      // hover: slow by the larger overshoot, and a little more.
      const planning::DynamicLimits& l = c.limits;
      double factor = 1.002;
      if (std::isfinite(l.max_speed)) factor = std::max(factor, 1.002 * proof.max_speed / l.max_speed);
      if (std::isfinite(l.max_acceleration)) {
        factor = std::max(factor, 1.002 * std::sqrt(proof.max_acceleration / l.max_acceleration));
      }
      scale *= factor;
    }
    if (!failure.empty()) {
      throw CommandError(kCertificateFailed, "--compressed: the trajectory rounded to the format's "
                                             "milliseconds and millimetres stays outside the limits "
                                             "even slowed, nothing written: " + failure);
    }
  }
  emit(want.csv, split_csv, [](const trajectory::PiecewisePolynomial& t) { return io::FormatCrazyswarmCsv(t); });
  emit(want.poly4d, split_poly4d, [](const trajectory::PiecewisePolynomial& t) { return io::EncodePoly4d(t); });
  return notes;
}

std::string ReportAssetsOrThrow() {
  try {
    return report::FindReportAssets();
  } catch (const std::runtime_error& e) {
    throw CommandError(kBadInput, e.what());
  }
}

}  // namespace clutterfly::cli
