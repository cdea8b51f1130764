#pragma once
/** @file
Automatic free-space segmentation: IRIS regions grown from explicit seeds (start, goal,
waypoints, user seeds), from the seeding heuristic of Deits and Tedrake ("Efficient mixed-integer
planning for UAVs in cluttered environments", ICRA 2015: the next seed is the free point
farthest from every obstacle and every region grown so far), and where the route between start
and goal is not connected through the intersection graph, along a free path across the gaps.

Stages (docs/regions.md describes them):
1. Explicit seeds: one region per seed, grown in parallel (independent of each other).
2. Coverage: rounds of seeds_per_round heuristic seeds grown in parallel, keeping room for stage 3
   while the route is broken. Candidates are the free Monte-Carlo samples that no region covers;
   a candidate's score is a lower bound on its distance to the nearest obstacle and region (the
   largest face violation); within a round the chosen seeds count as balls of their score. Stops
   at coverage_target, at the region budget, or when no candidate is left.
3. Route connection: the route is start, waypoints (in order), goal. For consecutive route points
   in different components of the intersection graph, a lazy probabilistic roadmap over the free
   samples (edges checked exactly against the inflated obstacles when the search uses them) gives
   a free path, or where its samples miss a passage, an A* over a voxel grid of surely-free cells
   (free_space_grid.h) over the bounds, and where its cells are too coarse, over the route
   points' neighbourhood (coarse to fine); walking it, the first point of every stretch no region covers and the
   point after every step between points covered by no common component become seeds, grown in
   parallel rounds, until the route is connected or no seed is left, within max_repair_regions,
   and past it (up to max_route_regions) while a free path is known. A route left broken is
   checked on the grid's possibly-free cells: route_proven_disconnected says no free path exists.
4. Coverage again with the rest of the region budget.
The result depends on the options only, never on num_threads: rounds are fixed in size and each
round's regions are stored by seed index whatever thread grew them. */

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
  /** "start", "goal", "waypoint" or "user" (kept in Region::seed_kind). The route that stage 2
  connects is the first "start", the "waypoint" seeds in the order given, and the first "goal";
  "user" seeds need not be connected. */
  std::string kind{"user"};
};

/** Which stage SegmentFreeSpace() is in. */
enum class SegmentationStage { kExplicitSeeds, kConnectingRoute, kCoverage, kDone };
/** "explicit seeds", "connecting route", "coverage", "done". */
const char* ToString(SegmentationStage stage);

/** Progress of SegmentFreeSpace(), reported after every batch of regions (from the calling
thread). */
struct SegmentationProgress {
  /** Regions grown so far. */
  int regions{0};
  /** Fraction of the free space (Monte-Carlo estimate) inside some region. */
  double coverage{0.0};
  /** True once consecutive route points (start, waypoints, goal) are connected in the
  intersection graph (true when there is no route). */
  bool connected{false};
  SegmentationStage stage{SegmentationStage::kExplicitSeeds};
  /** SegmentationOptions::max_regions, for rendering a fraction. */
  int max_regions{0};
};

/** Options for SegmentFreeSpace(). */
struct SegmentationOptions {
  /** Stop the coverage stages once this fraction of the free space is covered; in (0, 1]. */
  double coverage_target{0.8};
  /** Never more regions than this; must be >= 1 and >= the number of explicit seeds. */
  int max_regions{40};
  /** Heuristic seeds chosen per round (regions of a round grow in parallel); >= 1. Fixed so that
  the result does not depend on the thread count. */
  int seeds_per_round{2};
  /** Worker threads for growing regions; 0 = hardware concurrency; >= 0. The result is the
  same for every value. */
  int num_threads{0};
  /** Monte-Carlo samples in the bounds (>= 1): the coverage estimate, the heuristic's
  candidates and the roadmap's nodes. */
  int samples{4000};
  /** Seed of the sampler (std::mt19937). */
  unsigned random_seed{1};
  /** Options of every InflateRegion() call. */
  IrisOptions iris{};
  /** Overlap depth (metres, >= 0) below which two regions do not count as neighbours. */
  double min_overlap_depth{1e-4};
  /** Run stage 3 (connect the route through the intersection graph). */
  bool connect_route{true};
  /** Most regions stage 3 may add (>= 0); they also count towards max_regions. */
  int max_repair_regions{12};
  /** Once a free path for a broken leg of the route is known, stage 3 goes on past
  max_repair_regions and max_regions, up to this many regions in all (0: never past them):
  through dense clutter a route needs many small regions, and stopping early would call a
  reachable goal unreachable. */
  int max_route_regions{400};
  /** Most cells (>= 8) of the voxel grids (free_space_grid.h) that find a path where the
  roadmap's samples miss a passage, and prove a broken route disconnected. */
  int grid_cells{1000000};
  /** Called after every batch (from the calling thread); may be empty. */
  std::function<void(const SegmentationProgress&)> progress;
};

/** What SegmentFreeSpaceWithReport() returns. */
struct SegmentationResult {
  RegionSet regions;
  /** Monte-Carlo estimate of the fraction of free space covered, over `free_samples` samples. */
  double coverage{0.0};
  int free_samples{0};
  /** Consecutive route points are connected in the intersection graph (true without a route). */
  bool route_connected{false};
  /** The route is not connected and cannot be: route points disconnected_leg and
  disconnected_leg + 1 lie in different components of the free space (proven on the voxel
  grid of free_space_grid.h: no free path joins them, whatever regions were grown). */
  bool route_proven_disconnected{false};
  int disconnected_leg{-1};
  /** Regions kept per stage (explicit_regions + repair_regions + heuristic_regions ==
  regions.size()). */
  int explicit_regions{0};
  int repair_regions{0};
  int heuristic_regions{0};
  /** Heuristic and repair regions left out because they lay inside another region (two seeds
  of one batch growing the same region, or a later region swallowing an earlier one). */
  int contained_regions{0};
};

/** Grows regions in `bounds` around the INFLATED `obstacles` (see the file comment for the
stages).
@throws std::invalid_argument if an explicit seed is not finite, lies outside the bounds, or lies
inside an obstacle (naming the seed's kind, its index and the obstacle); if the bounds are not a
finite box of positive size; or if an option is out of range (naming it). */
[[nodiscard]] SegmentationResult SegmentFreeSpaceWithReport(
    const std::vector<environment::Obstacle>& obstacles, const Eigen::AlignedBox3d& bounds,
    const std::vector<Seed>& seeds, const SegmentationOptions& options = {});

/** As above, on obstacles prepared once (ObstacleSet: vertices, spheres, half-spaces and the
tree), so that many segmentations of one big map share that O(n log n) preparation; what is left
grows with the obstacles near the regions grown, not with all of them. */
[[nodiscard]] SegmentationResult SegmentFreeSpaceWithReport(const ObstacleSet& obstacles,
                                                            const Eigen::AlignedBox3d& bounds,
                                                            const std::vector<Seed>& seeds,
                                                            const SegmentationOptions& options = {});

/** SegmentFreeSpaceWithReport(...).regions. */
[[nodiscard]] RegionSet SegmentFreeSpace(const std::vector<environment::Obstacle>& obstacles,
                                         const Eigen::AlignedBox3d& bounds,
                                         const std::vector<Seed>& seeds,
                                         const SegmentationOptions& options = {});

/** The environment's obstacles inflated by its vehicle radius, its bounds and SeedsOf() it.
@throws as the main overload, and std::invalid_argument if the vehicle radius is negative. */
[[nodiscard]] SegmentationResult SegmentFreeSpaceWithReport(
    const environment::Environment& environment, const SegmentationOptions& options = {});

/** The explicit seeds of an environment: start, goal, waypoints (in order), then user seeds. So
regions 0 and 1 of the result are the start's and the goal's. */
std::vector<Seed> SeedsOf(const environment::Environment& environment);

}  // namespace clutterfly::regions
