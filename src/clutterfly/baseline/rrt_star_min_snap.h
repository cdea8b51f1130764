#pragma once
/** @file
The sampling-based baseline the paper compares itself with (its related work: Richter, Bry and
Roy, "Polynomial trajectory planning for aggressive quadrotor flight in dense indoor
environments", ISRR 2013): RRT* (OMPL, Debian libompl-dev) finds a collision-free polyline for
the vehicle centre among the obstacles inflated by the vehicle radius, then an unconstrained
minimum-snap polynomial is fitted through its waypoints, and collisions are looked for only at
samples, as such planners do (midpoints are inserted into segments whose samples collide, up to a
cap). The exact check of verification/clearance.h then says whether the smoothed trajectory
really stays clear of the true obstacles.

Not re-entrant: OMPL's seed and message handler are process-wide. */

#include <limits>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "clutterfly/baseline/min_snap.h"
#include "clutterfly/environment/environment.h"
#include "clutterfly/trajectory/piecewise_polynomial.h"
#include "clutterfly/verification/clearance.h"

namespace clutterfly::baseline {

/** Options for PlanRrtStarMinSnap(). */
struct RrtStarMinSnapOptions {
  /** Seed of every random choice (OMPL's sampler and planner); the same seed and a binding
  `max_iterations` give the same result. */
  unsigned seed{1};
  /** RRT* wall-clock budget per leg (start -> waypoint -> ... -> goal), seconds; > 0. RRT* is
  anytime: it keeps improving until the budget or the iteration cap ends it. */
  double time_limit{1.0};
  /** RRT* iteration cap per leg (deterministic); 0 for no cap (then only time_limit binds). */
  int max_iterations{5000};
  /** Longest RRT* extension (metres); 0 lets OMPL choose (a fifth of the bounds' diagonal). */
  double range{0.0};
  /** Probability of sampling the goal; in [0, 1]. */
  double goal_bias{0.05};
  /** RRT* rewiring factor (OMPL's default 1.1); > 0. */
  double rewire_factor{1.1};
  /** Collision checking resolution as a fraction of the bounds' diagonal (OMPL's default 0.01):
  motions and the smoothed trajectory are checked at samples this far apart; in (0, 1). */
  double collision_resolution{0.01};
  /** Greedy line-of-sight pruning of the RRT* polyline (keep a waypoint only where the straight
  segment from the last kept one collides at samples), as Richter et al. do before smoothing. */
  bool prune_waypoints{true};
  /** Nominal speed for segment durations (m/s; > 0). */
  double nominal_speed{1.0};
  /** Rounds of midpoint insertion into segments whose samples collide; >= 0. */
  int max_refinements{10};
  /** Options of the minimum-snap fit. */
  MinimumSnapOptions min_snap{};
  /** Options of the exact checks of the result. */
  verification::ClearanceOptions exact_check{};
};

/** How the baseline ended. */
enum class RrtStarMinSnapStatus {
  /** A smoothed trajectory whose samples are all collision-free (it may still collide between
  samples: see `exact`). */
  kSuccess,
  /** RRT* found no path within its budget for some leg (`failed_leg`). */
  kNoPath,
  /** After `max_refinements` rounds the smoothed trajectory still collides at some samples. */
  kSmoothingCollides,
};

/** "success", "no_path", "smoothing_collides". */
std::string_view ToString(RrtStarMinSnapStatus status);

/** Result of PlanRrtStarMinSnap(). */
struct RrtStarMinSnapResult {
  RrtStarMinSnapStatus status{RrtStarMinSnapStatus::kNoPath};
  /** Leg (0 = start to first waypoint or goal) where RRT* failed; -1 otherwise. */
  int failed_leg{-1};
  /** RRT*'s polyline (metres), legs concatenated, start to goal. */
  std::vector<Eigen::Vector3d> rrt_path;
  /** Waypoints the polynomial passes through: pruned, plus inserted midpoints. */
  std::vector<Eigen::Vector3d> waypoints;
  /** The RRT* polyline as a degree-1 trajectory at the nominal speed. */
  trajectory::PiecewisePolynomial polyline;
  /** The smoothed minimum-snap trajectory (degree 7), empty if status is kNoPath. */
  trajectory::PiecewisePolynomial trajectory;
  /** Integral of |snap|^2 over the trajectory (m^2 / s^7). */
  double snap_cost{std::numeric_limits<double>::quiet_NaN()};
  /** Length of the RRT* polyline (metres). */
  double rrt_path_length{std::numeric_limits<double>::quiet_NaN()};
  /** Wall-clock seconds: RRT* (all legs, set-up included), smoothing with refinement, total. */
  double rrt_seconds{0.0};
  double smoothing_seconds{0.0};
  double planning_seconds{0.0};
  /** Sum over legs of the wall-clock seconds to each leg's first RRT* solution: what RRT*
  would take if it stopped there (it keeps improving until its budget ends). */
  double first_solution_seconds{std::numeric_limits<double>::quiet_NaN()};
  /** RRT* tree vertices, summed over legs. */
  int rrt_vertices{0};
  /** Midpoints inserted by the refinement. */
  int refinements{0};
  /** Samples of the final trajectory that collide with an inflated obstacle or leave the
  bounds (0 on success). */
  int colliding_samples{0};
  /** Exact check of `trajectory` against the TRUE obstacles and the vehicle radius: does the
  smoothed trajectory really penetrate? (Left at its defaults if status is kNoPath.) */
  verification::ClearanceResult exact;
  /** The same for the RRT* polyline itself. */
  verification::ClearanceResult exact_polyline;
  /** Exact check that the trajectory stays in the bounds. */
  verification::BoundsCheckResult bounds;
};

/** Runs the baseline on `environment` (true obstacles, bounds, vehicle radius, start, goal and
waypoints in order).
@throws std::invalid_argument if the start, a waypoint or the goal lies outside the bounds or
inside an inflated obstacle (naming which), the vehicle radius is not positive and finite, an
obstacle has no half-space form, or an option is out of range (naming it). */
[[nodiscard]] RrtStarMinSnapResult PlanRrtStarMinSnap(const environment::Environment& environment,
                                                      const RrtStarMinSnapOptions& options = {});

}  // namespace clutterfly::baseline
