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

}  // namespace clutterfly::planning
