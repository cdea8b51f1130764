#include "planning_glue.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <thread>

#include <fmt/format.h>

#include "clutterfly/environment/environment.h"
#include "clutterfly/geometry/hpolytope.h"
#include "clutterfly/planning/pipeline.h"
#include "clutterfly/io/plan_record.h"
#include "clutterfly/model/vehicle.h"
#include "clutterfly/model/vehicle_yaml.h"
#include "clutterfly/planning/dynamic_limits.h"
#include "clutterfly/regions/region_set_io.h"
#include "clutterfly/regions/seeding.h"
#include "clutterfly/trajectory/piecewise_polynomial.h"

namespace clutterfly::cli {
namespace {

using Json = nlohmann::ordered_json;

/** The limits of the flags, validated; messages name the flag. */
planning::DynamicLimits LimitsOf(const PlanFlags& flags) {
  auto positive = [](double v, const char* flag, const char* unit) {
    if (!(v > 0.0) || !std::isfinite(v)) {
      throw std::invalid_argument(fmt::format("{}: expected a positive number of {}, got {}", flag, unit, v));
    }
  };
  planning::DynamicLimits l;
  positive(flags.max_speed, "--max-speed", "m/s");
  l.max_speed = flags.max_speed;
  // --speed V times the plan to a peak speed of V: the speed limit is then V, up to the
  // proof's tolerance on the peak the retime put exactly at V.
  if (flags.speed) l.max_speed = std::max(l.max_speed, *flags.speed * (1.0 + 1e-6));
  if (flags.max_acceleration) {
    positive(*flags.max_acceleration, "--max-acceleration", "m/s^2");
    l.max_acceleration = *flags.max_acceleration;
  }
  if (flags.max_tilt_deg) {
    if (!(*flags.max_tilt_deg > 0.0 && *flags.max_tilt_deg <= 90.0)) {
      throw std::invalid_argument(fmt::format("--max-tilt: expected an angle in (0, 90] degrees, got {}",
                                              *flags.max_tilt_deg));
    }
    l.max_tilt = *flags.max_tilt_deg * M_PI / 180.0;
  }
  if (!(flags.thrust_margin >= 0.0 && flags.thrust_margin < 0.5)) {
    throw std::invalid_argument(fmt::format(
        "--thrust-margin: expected a fraction in [0, 0.5) of the rotors' thrust range, got {}",
        flags.thrust_margin));
  }
  const model::VehicleParameters vehicle =
      flags.vehicle_file.empty() ? model::VehicleParameters{} : model::LoadVehicle(flags.vehicle_file);
  const model::ThrustRange range = model::CollectiveThrustRange(vehicle);
  const double reserve = flags.thrust_margin * (range.max - range.min);
  l.gravity = vehicle.gravity;
  l.min_thrust = range.min + reserve;
  l.max_thrust = range.max - reserve;
  const std::string which = flags.vehicle_file.empty() ? "the default Crazyflie" : "--vehicle " + flags.vehicle_file;
  if (l.min_thrust >= l.gravity || l.max_thrust <= l.gravity) {
    throw std::invalid_argument(fmt::format(
        "{}: its rotors give a collective thrust of {:.3g} to {:.3g} m/s^2, {:.3g} to {:.3g} with "
        "--thrust-margin {}: the vehicle could not hold hover (g = {:.3g} m/s^2)",
        which, range.min, range.max, l.min_thrust, l.max_thrust, flags.thrust_margin, l.gravity));
  }
  return l;
}

io::LimitsRecord LimitsRecordOf(const planning::DynamicLimitsReport& r, const std::string& binding) {
  io::LimitsRecord rec;
  rec.max_speed = r.limits.max_speed;
  rec.max_acceleration = r.limits.max_acceleration;
  rec.min_thrust = r.limits.min_thrust;
  rec.max_thrust = r.limits.max_thrust;
  rec.max_tilt = r.limits.max_tilt;
  rec.binding = binding;
  rec.proven_max_speed = r.max_speed;
  rec.proven_max_acceleration = r.max_acceleration;
  rec.proven_min_thrust = r.min_thrust;
  rec.proven_max_thrust = r.max_thrust;
  rec.proven_max_tilt = r.max_tilt;
  return rec;
}

}  // namespace

void AddPlanFlags(CLI::App* command, PlanFlags* flags) {
  auto* speed = command->add_option("--speed", flags->speed,
                                    "Retime the plan uniformly to this peak speed (m/s) instead of the "
                                    "fastest uniform timing within the limits; the limits are still proven");
  command->add_option("--duration", flags->duration, "Retime the plan uniformly to this total duration (s)")
      ->excludes(speed);
  command->add_option("--max-speed", flags->max_speed, "Speed limit (m/s), proven for all t")->capture_default_str();
  command->add_option("--max-acceleration", flags->max_acceleration,
                      "Acceleration limit (m/s^2, norm), proven for all t (default: none beyond the thrust)");
  command->add_option("--max-tilt", flags->max_tilt_deg,
                      "Tilt limit (degrees from vertical), proven for all t (default: none beyond the thrust)");
  command->add_option("--thrust-margin", flags->thrust_margin,
                      "Fraction of the rotors' collective thrust range kept free at each end for "
                      "attitude control; the rest bounds |a + g| for all t")
      ->capture_default_str();
  command->add_option("--vehicle", flags->vehicle_file,
                      "Vehicle YAML (docs/vehicle_format.md) whose rotor limits bound the thrust "
                      "(default: the paper's Crazyflie)");
  command->add_option("--pieces", flags->pieces, "Number of pieces (0: chosen from the region graph)")
      ->capture_default_str();
  command->add_option("--mode", flags->mode,
                      "Formulation: 'tight' (convex hull over the region graph) or 'paper' (the "
                      "paper's big-M SOS MISOCP, degree 3)")
      ->capture_default_str()
      ->check(CLI::IsMember({"tight", "paper"}));
  command->add_option("--branching", flags->branching,
                      "Tight mode: split the piece whose region copies lie farthest apart into two "
                      "groups ('spread'), or fix/forbid the most ambiguous piece's likeliest region "
                      "('most-ambiguous')")
      ->capture_default_str()
      ->check(CLI::IsMember({"spread", "most-ambiguous"}));
  command->add_option("--time-limit", flags->time_limit, "Branch-and-bound time limit (s)")->capture_default_str();
  command->add_option("--gap", flags->gap, "Stop at this relative optimality gap")->capture_default_str();
  command->add_option("--regions", flags->regions_file, "Reuse regions saved by 'clutterfly regions -o'");
  command->add_option("--max-regions", flags->max_regions, "Most IRIS regions to grow")->capture_default_str();
  command->add_option("--coverage", flags->coverage, "Stop growing regions at this free-space coverage")
      ->capture_default_str();
  command->add_option("--threads", flags->threads,
                      "Threads for growing regions and for the branch-and-bound (0: all cores)")
      ->capture_default_str();
  command->add_option("--tracking-margin", flags->tracking_margin,
                      "Plan and certify against obstacles inflated by the vehicle radius plus this "
                      "allowance for tracking error (m; 0: the radius alone, as in the paper)")
      ->capture_default_str();
  command->add_option("--require-margin", flags->require_margin,
                      "Certificate: every piece keeps this distance (m) from the faces of its region, "
                      "beyond the inflation")
      ->capture_default_str();
}

int ExitCodeOf(planning::PlanStatus status) {
  switch (status) {
    case planning::PlanStatus::kOptimal:
    case planning::PlanStatus::kFeasible: return kSuccess;
    case planning::PlanStatus::kInfeasible: return kInfeasible;
    case planning::PlanStatus::kTimeLimit: return kTimeLimit;
    case planning::PlanStatus::kCertificateFailed: return kCertificateFailed;
    case planning::PlanStatus::kNumericalError: return kInternalError;
  }
  return kInternalError;
}

PlanOutcome RunPlan(const environment::Environment& env, const std::string& source,
                    const PlanFlags& flags, Progress& progress) {
  if (!(flags.time_limit > 0.0)) throw std::invalid_argument("--time-limit: expected a positive number of seconds");
  if (!(flags.gap >= 0.0)) throw std::invalid_argument("--gap: expected a relative gap >= 0");
  if (flags.pieces < 0) throw std::invalid_argument("--pieces: expected 0 (automatic) or a positive count");
  if (flags.threads < 0) throw std::invalid_argument("--threads: expected 0 (all cores) or a positive count");
  if (!(flags.require_margin >= 0.0) || !std::isfinite(flags.require_margin)) {
    throw std::invalid_argument("--require-margin: expected a distance >= 0 in metres");
  }
  if (!(flags.tracking_margin >= 0.0) || !std::isfinite(flags.tracking_margin)) {
    throw std::invalid_argument("--tracking-margin: expected a distance >= 0 in metres");
  }
  if (flags.mode != "tight" && flags.mode != "paper") {
    throw std::invalid_argument("--mode: '" + flags.mode + "', expected 'tight' or 'paper'");
  }
  if (flags.branching != "spread" && flags.branching != "most-ambiguous") {
    throw std::invalid_argument("--branching: '" + flags.branching +
                                "', expected 'spread' or 'most-ambiguous'");
  }
  const planning::DynamicLimits limits = LimitsOf(flags);  // bad limits fail before the long work
  planning::PipelineOptions po;
  std::optional<regions::RegionSet> loaded;
  if (!flags.regions_file.empty()) {
    loaded = regions::LoadRegionSet(flags.regions_file);
    po.regions = &*loaded;
    progress.Stage(fmt::format("using {} regions from {}", loaded->size(), flags.regions_file));
  } else {
    progress.Stage(fmt::format("growing IRIS regions ({} obstacles inflated by {} + {} tracking margin)",
                               env.obstacles.size(), Metres(env.vehicle_radius),
                               Metres(flags.tracking_margin)));
  }
  po.tracking_margin = flags.tracking_margin;
  po.segmentation.max_regions = flags.max_regions;
  po.segmentation.coverage_target = flags.coverage;
  po.segmentation.num_threads = flags.threads;
  po.segmentation.progress = [&progress, &flags](const regions::SegmentationProgress& p) {
    progress.Fraction(p.coverage, flags.coverage,
                      fmt::format("{} regions, {:.0f} % covered{}", p.regions, 100 * p.coverage,
                                  p.connected ? ", connected" : ""));
  };
  po.planner.formulation = flags.mode == "paper" ? planning::Formulation::kPaper : planning::Formulation::kTight;
  po.planner.num_pieces = flags.pieces;
  po.planner.threads = flags.threads;
  po.planner.tight_branching = flags.branching == "spread" ? planning::AssignmentBranching::kSpread
                                                           : planning::AssignmentBranching::kMostAmbiguous;
  po.planner.relative_gap = flags.gap;
  po.planner.time_limit = flags.time_limit;
  po.planner.certificate_margin = flags.require_margin;
  std::string stage;
  po.planner.progress = [&](const planning::PlanProgress& p) {
    if (p.stage != stage) {
      stage = p.stage;
      progress.Stage(stage == "assignment"
                         ? fmt::format("assigning pieces to regions ({} formulation, limit {})", flags.mode,
                                       Seconds(flags.time_limit))
                         : stage);
    }
    if (stage == "assignment") {
      progress.Fraction(std::min(p.bnb.elapsed_seconds, flags.time_limit), flags.time_limit,
                        fmt::format("{} nodes, gap {}", p.bnb.nodes_explored,
                                    std::isfinite(p.bnb.gap) ? fmt::format("{:.2g} %", 100 * p.bnb.gap) : "-"));
    }
  };
  planning::PipelineResult r;
  try {
    r = planning::PlanThroughEnvironment(env, po);
  } catch (const std::invalid_argument& e) {
    if (flags.tracking_margin <= 0.0) throw;
    // A start, goal or waypoint in the margin band is free at the radius but not at the radius
    // plus the margin: say so, with the way out.
    throw std::invalid_argument(fmt::format(
        "{} (obstacles inflated by the vehicle radius plus a {} tracking margin; a smaller "
        "--tracking-margin, or 0, plans closer to them)",
        e.what(), Metres(flags.tracking_margin)));
  }
  progress.Finish();
  const planning::PlanResult& plan = r.plan;
  io::PlanRecordContext context;
  context.source = source;
  context.formulation = po.planner.formulation;
  context.tracking_margin = flags.tracking_margin;
  context.certificate_margin = flags.require_margin;
  context.regions_file = flags.regions_file;
  PlanOutcome out;
  out.status = plan.status;
  out.record = io::PlanRecordOf(r, env, context);
  out.stats = plan.stats;
  out.regions = std::move(r.regions);
  out.regions_seconds = r.inflation_seconds + r.segmentation_seconds;
  out.plan_seconds = plan.stats.assignment.seconds + plan.stats.polish.seconds;
  out.certificate_seconds = plan.stats.certificate_seconds;
  out.total_seconds = r.total_seconds;
  progress.Note(fmt::format("{} regions, {}: {} in {}", out.regions.size(), planning::ToString(plan.status),
                            plan.message.empty() ? "done" : plan.message, Seconds(r.total_seconds)));
  switch (plan.status) {
    case planning::PlanStatus::kOptimal:
    case planning::PlanStatus::kFeasible: {
      // The planner returns unit-duration pieces: time the path, the fastest uniform timing
      // within the limits, or as the user asked, and prove the limits either way.
      if (flags.duration || flags.speed) {
        const trajectory::PiecewisePolynomial timed = flags.duration
                                                          ? plan.trajectory.ScaledToDuration(*flags.duration)
                                                          : plan.trajectory.ScaledToPeakSpeed(*flags.speed);
        const planning::DynamicLimitsReport proof = planning::ProveDynamicLimits(timed, limits, 1e-9);
        if (!proof.within) {
          out.status = planning::PlanStatus::kInfeasible;
          out.message = fmt::format(
              "infeasible: the plan timed to {} is outside the limits ({}); a longer --duration or "
              "lower --speed, or neither (the fastest uniform timing within the limits)",
              flags.duration ? fmt::format("--duration {} s", *flags.duration)
                             : fmt::format("--speed {} m/s", *flags.speed),
              proof.summary);
          out.record.trajectory = trajectory::PiecewisePolynomial();
          out.record.piece_regions.clear();
          break;
        }
        out.record.trajectory = timed;
        out.record.limits = LimitsRecordOf(proof, "");
      } else {
        const planning::UniformRetime fastest = planning::FastestUniformRetime(plan.trajectory, limits);
        out.record.trajectory = fastest.trajectory;
        out.record.limits = LimitsRecordOf(fastest.report, fastest.binding);
      }
      break;
    }
    case planning::PlanStatus::kInfeasible:
      out.message = "infeasible: " + plan.message;
      if (flags.tracking_margin > 0.0) {
        out.message += fmt::format(" (obstacles were inflated by the radius plus a {} tracking "
                                   "margin; --tracking-margin 0 plans against the radius alone)",
                                   Metres(flags.tracking_margin));
      }
      break;
    case planning::PlanStatus::kTimeLimit:
      out.message = fmt::format("the time limit ({}) passed without a certified trajectory{}",
                                Seconds(flags.time_limit), plan.message.empty() ? "" : ": " + plan.message);
      break;
    case planning::PlanStatus::kCertificateFailed:
      out.message = "certificate failed: " + plan.certificate.summary;
      if (flags.require_margin > 0.0) {
        out.message += fmt::format(" (--require-margin {}: every piece must keep that far inside "
                                   "every face of its region)", Metres(flags.require_margin));
      }
      break;
    case planning::PlanStatus::kNumericalError:
      out.message = "planner: numerical failure without a solution: " + plan.message;
      break;
  }
  return out;
}

}  // namespace clutterfly::cli
