#include "clutterfly/planning/pipeline.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <utility>
#include <stdexcept>
#include <string>

namespace clutterfly::planning {

PipelineResult PlanThroughEnvironment(const environment::Environment& environment,
                                      const PipelineOptions& options) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  PipelineResult out;
  if (!(options.tracking_margin >= 0.0) || !std::isfinite(options.tracking_margin)) {
    throw std::invalid_argument("PlanThroughEnvironment: tracking_margin must be a finite "
                                "distance >= 0 (metres), got " +
                                std::to_string(options.tracking_margin));
  }
  out.inflated_obstacles = environment::InflateObstacles(
      environment.obstacles, environment.vehicle_radius + options.tracking_margin);
  const auto t1 = Clock::now();
  out.inflation_seconds = std::chrono::duration<double>(t1 - t0).count();
  if (options.regions != nullptr) {
    out.regions = *options.regions;
  } else {
    out.segmentation = regions::SegmentFreeSpaceWithReport(
        out.inflated_obstacles, environment.bounds, regions::SeedsOf(environment),
        options.segmentation);
    out.regions = std::move(out.segmentation.regions);
    out.segmentation.regions = regions::RegionSet();
  }
  out.segmentation_seconds = std::chrono::duration<double>(Clock::now() - t1).count();
  PlanningProblem problem;
  problem.start = environment.start;
  problem.goal = environment.goal;
  problem.waypoints = environment.waypoints;
  problem.regions = &out.regions;
  problem.inflated_obstacles = out.inflated_obstacles;
  problem.bounds = environment.bounds;
  out.plan = PlanTrajectory(problem, options.planner);
  if (options.regions == nullptr && out.plan.status == PlanStatus::kInfeasible &&
      !out.segmentation.route_connected) {
    char note[200];
    std::snprintf(note, sizeof(note),
                  " (the segmentation did not connect the route: %d of at most %d regions, "
                  "%.0f %% of free space covered; more regions or samples may connect it)",
                  out.regions.size(), options.segmentation.max_regions,
                  100.0 * out.segmentation.coverage);
    out.plan.message += note;
  }
  out.total_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return out;
}

PlanSettingsError::PlanSettingsError(std::string field, std::string detail)
    : std::invalid_argument(field + ": " + detail), field_(std::move(field)), detail_(std::move(detail)) {}

PipelineOptions PipelineOptionsOf(const PlanSettings& s) {
  if (!(s.time_limit > 0.0)) throw PlanSettingsError("time_limit", "expected a positive number of seconds");
  if (!(s.gap >= 0.0)) throw PlanSettingsError("gap", "expected a relative gap >= 0");
  if (s.pieces < 0) throw PlanSettingsError("pieces", "expected 0 (automatic) or a positive count");
  if (s.threads < 0) throw PlanSettingsError("threads", "expected 0 (all cores) or a positive count");
  if (!(s.require_margin >= 0.0) || !std::isfinite(s.require_margin)) {
    throw PlanSettingsError("require_margin", "expected a distance >= 0 in metres");
  }
  if (!(s.tracking_margin >= 0.0) || !std::isfinite(s.tracking_margin)) {
    throw PlanSettingsError("tracking_margin", "expected a distance >= 0 in metres");
  }
  if (s.mode != "tight" && s.mode != "paper") {
    throw PlanSettingsError("mode", "'" + s.mode + "', expected 'tight' or 'paper'");
  }
  if (s.branching != "spread" && s.branching != "most-ambiguous") {
    throw PlanSettingsError("branching", "'" + s.branching + "', expected 'spread' or 'most-ambiguous'");
  }
  PipelineOptions po;
  po.tracking_margin = s.tracking_margin;
  po.segmentation.max_regions = s.max_regions;
  po.segmentation.coverage_target = s.coverage;
  po.segmentation.num_threads = s.threads;
  po.planner.formulation = s.mode == "paper" ? Formulation::kPaper : Formulation::kTight;
  po.planner.num_pieces = s.pieces;
  po.planner.threads = s.threads;
  po.planner.tight_branching =
      s.branching == "spread" ? AssignmentBranching::kSpread : AssignmentBranching::kMostAmbiguous;
  po.planner.relative_gap = s.gap;
  po.planner.time_limit = s.time_limit;
  po.planner.certificate_margin = s.require_margin;
  return po;
}

trajectory::PiecewisePolynomial TimedTrajectory(const trajectory::PiecewisePolynomial& unit_time,
                                                const PlanSettings& settings) {
  return settings.duration ? unit_time.ScaledToDuration(*settings.duration)
                           : unit_time.ScaledToPeakSpeed(settings.speed ? *settings.speed : kDefaultPeakSpeed);
}

}  // namespace clutterfly::planning
