#pragma once
/** @file
Automatic free-space segmentation: IRIS regions grown from explicit seeds (start, goal,
waypoints, user seeds) and from the seeding heuristic of Deits and Tedrake (ICRA 2015): the next
seed is the free point farthest from every obstacle and every region grown so far. */

#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "clutterfly/environment/environment.h"
#include "clutterfly/regions/iris.h"
#include "clutterfly/regions/region_set.h"

namespace clutterfly::regions {

/** A seed given by the caller. */
struct Seed {
  Eigen::Vector3d point{0, 0, 0};
  /** "start", "goal", "waypoint" or "user" (kept in Region::seed_kind). */
  std::string kind{"user"};
};

/** Progress of SegmentFreeSpace(), reported after every batch of regions. */
struct SegmentationProgress {
  int regions{0};
  /** Fraction of the free space (Monte-Carlo estimate) inside some region. */
  double coverage{0.0};
  /** True once the regions holding the explicit seeds form one connected graph. */
  bool connected{false};
};

/** Options for SegmentFreeSpace(). */
struct SegmentationOptions {
  /** Stop once this fraction of the free space is covered (and the explicit seeds' regions are
  connected); in (0, 1]. */
  double coverage_target{0.8};
  /** Never more regions than this; must be >= the number of explicit seeds. */
  int max_regions{40};
  /** Heuristic seeds chosen per round (regions of a round grow in parallel). Fixed so that the
  result does not depend on the thread count. */
  int seeds_per_round{2};
  /** Worker threads for growing regions; 0 = hardware concurrency. The result is the same for
  every value. */
  int num_threads{0};
  /** Monte-Carlo samples for the coverage estimate and the candidate seeds. */
  int samples{4000};
  /** Seed of the sampler (std::mt19937). */
  unsigned random_seed{1};
  /** Options of every InflateRegion() call. */
  IrisOptions iris{};
  /** Overlap depth (metres) below which two regions do not count as neighbours. */
  double min_overlap_depth{1e-4};
  /** Called after every batch (from the calling thread). */
  std::function<void(const SegmentationProgress&)> progress;
};

/** Grows regions in `bounds` around the INFLATED `obstacles`: first one per explicit seed (in
parallel), then heuristic seeds in rounds: among seeded free sample points not covered by any
region, the ones farthest from every obstacle and region (distance lower-bounded by the largest
face violation) become seeds, until the coverage target is met with the explicit seeds' regions
connected, or max_regions is reached. While the explicit seeds' regions are not connected,
candidates are drawn only from points that no region covers, which extends coverage into the
gaps between components.
@throws std::invalid_argument if an explicit seed lies inside an obstacle or outside the bounds
(naming the seed's kind and the obstacle), or if an option is out of range. */
[[nodiscard]] RegionSet SegmentFreeSpace(const std::vector<environment::Obstacle>& obstacles,
                                         const Eigen::AlignedBox3d& bounds,
                                         const std::vector<Seed>& seeds,
                                         const SegmentationOptions& options = {});

/** The explicit seeds of an environment: start, goal, waypoints, user seeds (in that order). */
std::vector<Seed> SeedsOf(const environment::Environment& environment);

}  // namespace clutterfly::regions
