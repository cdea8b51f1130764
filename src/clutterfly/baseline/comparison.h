#pragma once
/** @file
The baseline comparison of issue 7: the RRT* + minimum-snap pipeline and any other planner (ours,
passed in as a function so this module does not depend on the planner) run on the same
environments, every returned trajectory checked exactly against the true obstacles
(verification/clearance.h). Used by bench/baseline_bench.cc and by `clutterfly bench`. */

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "clutterfly/baseline/rrt_star_min_snap.h"
#include "clutterfly/environment/environment.h"
#include "clutterfly/trajectory/piecewise_polynomial.h"
#include "clutterfly/verification/clearance.h"

namespace clutterfly::baseline {

/** What a planner under comparison returns for one environment. */
struct PlannerOutcome {
  /** The planner's own status word ("optimal", "infeasible", ...). */
  std::string status;
  /** The trajectory it returned, if any. */
  std::optional<trajectory::PiecewisePolynomial> trajectory;
  /** Wall-clock planning time (seconds). */
  double planning_seconds{0.0};
};

/** A planner under comparison: called once per environment (it is assumed deterministic). */
struct NamedPlanner {
  std::string name;
  std::function<PlannerOutcome(const environment::Environment&)> plan;
};

/** One run: a planner on an environment (with a seed for the baseline). */
struct ComparisonRun {
  std::string planner;
  std::string environment;
  /** Baseline seed; 0 for deterministic planners. */
  unsigned seed{0};
  std::string status;
  /** A trajectory was returned (for the baseline: status "success"; a smoothed trajectory that
  still collides at its own samples counts as a failure). */
  bool has_trajectory{false};
  double planning_seconds{0.0};
  /** CPU seconds of the calling thread during planning (the planners are single-threaded; on a
  loaded machine this is steadier than wall-clock time). */
  double planning_cpu_seconds{0.0};
  /** Baseline only: sum over legs of the time to RRT*'s first solution (NaN otherwise). */
  double first_solution_seconds{std::numeric_limits<double>::quiet_NaN()};
  /** Baseline only: midpoints its sampled refinement inserted. */
  int refinements{0};
  /** Integral of |snap|^2 (m^2 / s^7) after scaling the trajectory to `reference_speed`
  (peak speed), so that planners with different time allocations compare; NaN if none. */
  double snap_cost{std::numeric_limits<double>::quiet_NaN()};
  /** Path length (metres) by dense sampling; NaN if none. */
  double path_length{std::numeric_limits<double>::quiet_NaN()};
  /** Exact check against the true obstacles and the vehicle radius. */
  verification::ClearanceResult exact;
  /** radius - min_distance_upper when it penetrates (metres, > 0), else 0. */
  double penetration_depth{0.0};
  /** Exact bounds check. */
  bool inside_bounds{true};
  /** Baseline only: the exact check of the RRT* polyline itself (before smoothing). */
  std::optional<verification::ClearanceResult> exact_polyline;
};

/** Options for RunComparison(). */
struct ComparisonOptions {
  /** Seeds of the baseline per environment: first_seed, first_seed + 1, ... */
  int baseline_runs{10};
  unsigned first_seed{1};
  RrtStarMinSnapOptions baseline{};
  /** Planner name of the baseline's runs. */
  std::string baseline_name{"rrt*+min-snap"};
  /** Peak speed (m/s, > 0) every trajectory is scaled to before its snap cost is taken. */
  double reference_speed{1.0};
  /** Options of the exact check of every returned trajectory. */
  verification::ClearanceOptions exact_check{};
  /** Called after each run (for progress); may be empty. */
  std::function<void(const ComparisonRun&)> on_run;
};

/** Runs the baseline (`baseline_runs` seeds) and every planner in `others` (once) on each
environment and checks every returned trajectory exactly.
@throws std::invalid_argument if baseline_runs < 0 or reference_speed is not positive, or as
PlanRrtStarMinSnap() for an environment it rejects (start inside an inflated obstacle...). */
[[nodiscard]] std::vector<ComparisonRun> RunComparison(
    const std::vector<environment::Environment>& environments,
    const std::vector<NamedPlanner>& others, const ComparisonOptions& options = {});

/** Aggregate of the runs of one planner on one environment (or on all, environment "all"). */
struct ComparisonSummary {
  std::string planner;
  std::string environment;
  int runs{0};
  /** Runs that returned a trajectory. */
  int trajectories{0};
  /** Returned trajectories that the exact check proves penetrating (and undecided ones). */
  int penetrating{0};
  int undecided{0};
  /** Baseline only: RRT* polylines (of the returned trajectories) that penetrate. */
  int polyline_penetrating{0};
  /** Deepest penetration (metres) and the least proven clearance (min_distance_lower - radius,
  metres) over the returned trajectories. */
  double max_penetration_depth{0.0};
  double min_clearance{std::numeric_limits<double>::quiet_NaN()};
  /** Medians over runs (planning time) and over returned trajectories (snap cost, length). */
  double median_planning_seconds{std::numeric_limits<double>::quiet_NaN()};
  double median_planning_cpu_seconds{std::numeric_limits<double>::quiet_NaN()};
  double median_first_solution_seconds{std::numeric_limits<double>::quiet_NaN()};
  double median_snap_cost{std::numeric_limits<double>::quiet_NaN()};
  double median_path_length{std::numeric_limits<double>::quiet_NaN()};

  /** penetrating / trajectories (0 if none). */
  double penetration_rate() const { return trajectories ? double(penetrating) / trajectories : 0.0; }
};

/** Per planner and environment, in first-seen order, then per planner over all environments. */
[[nodiscard]] std::vector<ComparisonSummary> SummarizeComparison(
    const std::vector<ComparisonRun>& runs);

/** A Markdown table of the summaries. */
[[nodiscard]] std::string FormatComparisonMarkdown(const std::vector<ComparisonSummary>& summaries);

}  // namespace clutterfly::baseline
