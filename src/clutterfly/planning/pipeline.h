#pragma once
/** @file
The whole planning pipeline in one call: environment -> inflated obstacles -> IRIS regions ->
assignment -> polish -> certificate, with the time of every stage. Used by the CLI, the demo and
the benchmarks. */

#include <functional>
#include <string>
#include <vector>

#include "clutterfly/environment/environment.h"
#include "clutterfly/planning/planner.h"
#include "clutterfly/regions/region_set.h"
#include "clutterfly/regions/seeding.h"

namespace clutterfly::planning {

struct PipelineOptions {
  regions::SegmentationOptions segmentation{};
  PlannerOptions planner{};
  /** Tracking allowance (metres, >= 0): obstacles are inflated by the vehicle radius plus this
  for the regions and the certificate, so a vehicle that tracks within it does not touch the
  true obstacles (measured tracking error at 1 m/s on the courses: 5 to 9 mm). 0 is the paper's
  inflation by the radius alone. */
  double tracking_margin{0.0};
  /** If non-null, these regions are used instead of segmenting (e.g. loaded from a file). */
  const regions::RegionSet* regions{nullptr};
};

struct PipelineResult {
  std::vector<environment::Obstacle> inflated_obstacles;
  regions::RegionSet regions;
  /** The segmentation's report (coverage, regions per stage, whether it connected the route),
  its `regions` moved into `regions` above; default (all zero) when regions were given. */
  regions::SegmentationResult segmentation;
  PlanResult plan;
  double inflation_seconds{0.0};
  double segmentation_seconds{0.0};
  /** Inflation + segmentation + assignment + polish + certificate. */
  double total_seconds{0.0};
};

/** Runs the pipeline on a validated environment (environment::ValidateEnvironment()). When the
plan is infeasible and the segmentation did not connect the route, the plan's message says so,
with the regions grown against the cap and the coverage, since more regions (or samples) are
then the remedy, not more pieces.
@throws std::invalid_argument from the stages on bad input (e.g. a seed inside an obstacle),
or if tracking_margin is negative or not finite. */
[[nodiscard]] PipelineResult PlanThroughEnvironment(const environment::Environment& environment,
                                                    const PipelineOptions& options = {});

}  // namespace clutterfly::planning
