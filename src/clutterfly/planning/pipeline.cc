#include "clutterfly/planning/pipeline.h"

#include <chrono>

namespace clutterfly::planning {

PipelineResult PlanThroughEnvironment(const environment::Environment& environment,
                                      const PipelineOptions& options) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  PipelineResult out;
  out.inflated_obstacles =
      environment::InflateObstacles(environment.obstacles, environment.vehicle_radius);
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
