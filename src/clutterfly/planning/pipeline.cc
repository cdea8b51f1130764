#include "clutterfly/planning/pipeline.h"

#include <chrono>
#include <cmath>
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
    out.regions = regions::SegmentFreeSpace(out.inflated_obstacles, environment.bounds,
                                            regions::SeedsOf(environment), options.segmentation);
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
  out.total_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return out;
}

}  // namespace clutterfly::planning
