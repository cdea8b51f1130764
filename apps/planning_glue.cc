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
#include "clutterfly/regions/region_set_io.h"
#include "clutterfly/regions/seeding.h"
#include "clutterfly/trajectory/piecewise_polynomial.h"

namespace clutterfly::cli {
namespace {

using Json = nlohmann::ordered_json;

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
  command->add_option("--max-tilt", flags->max_tilt,
                      "Tilt limit (degrees from vertical), proven for all t (default: none beyond the thrust)");
  command->add_option("--max-jerk", flags->max_jerk,
                      "Jerk limit (m/s^3, norm), proven for all t (default: none)");
  command->add_option("--max-body-rate", flags->max_body_rate,
                      "Body-rate limit (rad/s), proven for all t through the jerk, the thrust floor "
                      "and the tilt; 'inf': none. Default 10: without it the time allocation makes "
                      "pieces the motors and attitude loop cannot follow (docs/planning.md)");
  command->add_option("--thrust-margin", flags->thrust_margin,
                      "Fraction of the rotors' collective thrust range kept free at each end for "
                      "attitude control; the rest bounds |a + g| for all t")
      ->capture_default_str();
  command->add_flag("--time-allocation", flags->time_allocation,
                   "Make the pieces' durations decisions after the polish (total time + --time-weight "
                   "x snap, every limit imposed and proven): faster than the uniform timing, at the "
                   "price of ten to twenty small second-order cone programs");
  command->add_option("--time-allocation-method", flags->time_allocation_method,
                      "With --time-allocation: 'descent' (second-order cone programs) or 'sos-search' "
                      "(SOS polishes, slower; the first method)")
      ->capture_default_str();
  command->add_flag("--time-allocation-split", flags->time_allocation_split,
                    "With --time-allocation: split every piece in two first (the same path, each half "
                    "in its piece's region): twice the pieces, often shorter durations, a larger program");
  command->add_option("--time-allocation-degree", flags->time_allocation_degree_elevation,
                      "With --time-allocation: raise every piece's degree by this much first (0 to 4; "
                      "the continuity kept, so each piece gets free control points): shorter "
                      "durations, a larger program")
      ->capture_default_str()
      ->check(CLI::Range(0, 4));
  command->add_option("--time-weight", flags->time_weight,
                      "With --time-allocation: weight of the snap cost against the total time")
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
                      "Threads for the inflation, growing regions and the branch-and-bound (0: all cores)")
      ->capture_default_str();
  command->add_option("--tracking-margin", flags->tracking_margin,
                      "Plan and certify against obstacles inflated by the vehicle radius plus this "
                      "allowance for tracking error (m; 0: the radius alone, as in the paper)")
      ->capture_default_str();
  command->add_option("--require-margin", flags->require_margin,
                      "Certificate: every piece keeps this distance (m) from the faces of its region, "
                      "beyond the inflation")
      ->capture_default_str();
  AddInflationFlags(command, &flags->inflation, &flags->inflation_tolerance);
}

void AddInflationFlags(CLI::App* command, std::string* method, double* tolerance) {
  command->add_option("--inflation", *method,
                      "Obstacle inflation: 'bevel' (face, edge and corner planes: every point within "
                      "the radius x (1 + --inflation-tolerance) of the obstacle) or 'faces' (the "
                      "paper's face shifting: a box's corners reach 1.73 x the radius)")
      ->capture_default_str()
      ->check(CLI::IsMember({"bevel", "faces"}));
  command->add_option("--inflation-tolerance", *tolerance,
                      "Bevel: the gap to the exact offset allowed, as a fraction of the radius (0.01 "
                      "to 1; smaller keeps more free space with more planes per obstacle)")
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
    case planning::PlanStatus::kRouteNotConnected: return kRouteNotConnected;
  }
  return kInternalError;
}

PlanOutcome RunPlan(const environment::Environment& env, const std::string& source,
                    const PlanFlags& requested, Progress& progress) {
  PlanFlags flags = requested;
  if (!flags.vehicle_file.empty()) {
    const model::VehicleParameters vehicle = model::LoadVehicle(flags.vehicle_file);
    const model::ThrustRange range = model::CollectiveThrustRange(vehicle);
    flags.vehicle_min_thrust = range.min;
    flags.vehicle_max_thrust = range.max;
    flags.gravity = vehicle.gravity;
  }
  planning::PipelineOptions po;
  try {
    po = planning::PipelineOptionsOf(flags);
    (void)planning::DynamicLimitsOf(flags);  // bad limits fail before the long work
  } catch (const planning::PlanSettingsError& e) {
    // The settings' member names as the flags spell them: time_limit -> --time-limit.
    std::string flag = "--" + e.field();
    std::replace(flag.begin(), flag.end(), '_', '-');
    if (e.field() == "vehicle") {
      flag = flags.vehicle_file.empty() ? "the default Crazyflie" : "--vehicle " + flags.vehicle_file;
    }
    throw std::invalid_argument(flag + ": " + e.detail());
  }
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
  po.segmentation.progress = [&progress, &flags](const regions::SegmentationProgress& p) {
    progress.Fraction(p.coverage, flags.coverage,
                      fmt::format("{} regions, {:.0f} % covered{}", p.regions, 100 * p.coverage,
                                  p.connected ? ", connected" : ""));
  };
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
    // Face shifting reaches sqrt 3 times the distance at a box's corners: name the remedy.
    const std::string faces = flags.inflation == "faces"
                                  ? "; '--inflation bevel' keeps more room at edges and corners"
                                  : "";
    if (flags.tracking_margin <= 0.0 && faces.empty()) throw;
    // A start, goal or waypoint in the margin band is free at the radius but not at the radius
    // plus the margin: say so, with the way out.
    throw std::invalid_argument(fmt::format(
        "{} (obstacles inflated by the vehicle radius plus a {} tracking margin with '--inflation {}'; "
        "a smaller --tracking-margin, or 0, plans closer to them{})",
        e.what(), Metres(flags.tracking_margin), flags.inflation, faces));
  }
  progress.Finish();
  const planning::PlanResult& plan = r.plan;
  PlanOutcome out;
  out.status = plan.status;
  out.record = io::PlanRecordOf(r, env, io::PlanRecordContextOf(source, flags));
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
      // within the limits or as the user asked, and prove the limits either way.
      planning::TimedPlan timed = planning::TimePlan(plan.trajectory, flags);
      if (!timed.within) {
        out.status = planning::PlanStatus::kInfeasible;
        out.message = "infeasible: " + timed.message;
        out.record.piece_regions.clear();
        break;
      }
      out.record.trajectory = std::move(timed.trajectory);
      out.record.limits = io::LimitsRecordOf(timed.proof, timed.binding);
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
    case planning::PlanStatus::kRouteNotConnected:
      out.message = "route not connected: " + plan.message;
      break;
  }
  return out;
}

}  // namespace clutterfly::cli
