#pragma once
/** @file
The guarantee at scale (issue 7, item 4): seeded random planning problems (random forests and
string fields from the environment module's generators, start and goal drawn in the free space),
any planner run on each, and every trajectory it returns checked by CheckClearance() against the
TRUE obstacles and the vehicle radius, and by CheckWithinBounds(). The planner is passed in as a
function, so this module never depends on it. */

#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "clutterfly/environment/environment.h"
#include "clutterfly/trajectory/piecewise_polynomial.h"
#include "clutterfly/verification/clearance.h"

namespace clutterfly::verification {

/** The planning problem number `seed`: even seeds a forest of 3 to 30 poles, odd seeds a field
of 2 to 12 strings (environment/random_fields.h), vehicle radius uniform in [0.03, 0.07] m, and
start and goal drawn uniformly in the bounds until both are at least 5 mm outside every inflated
obstacle and at least half the bounds' diagonal apart (the generator's own start and goal if 2000
draws fail). Deterministic. Name: "forest<N>_<seed>" or "strings<N>_<seed>". */
[[nodiscard]] environment::Environment RandomPlanningProblem(std::uint32_t seed);

/** What the planner under test answered. */
struct PlannerAnswer {
  /** True if it returned a trajectory as a success (it claims the trajectory is safe). */
  bool returned_trajectory{false};
  trajectory::PiecewisePolynomial trajectory;
  /** Its status word, and the explanation a user would see when it returns nothing. */
  std::string status;
  std::string explanation;
};

/** Options for CheckPlannerOnRandomProblems(). */
struct PropertyCheckOptions {
  /** Numerical slack (metres, >= 0): a returned trajectory passes if its proven least distance
  to the true obstacles is at least radius - clearance_tolerance. */
  double clearance_tolerance{1e-6};
  /** Options of the exact check. */
  ClearanceOptions exact_check{};
  /** Descriptions of violations kept in the report (the counts are always complete). */
  int max_reported_violations{20};
  /** Called after each problem (for progress); may be empty. */
  std::function<void(std::uint32_t seed, const environment::Environment&, const PlannerAnswer&)>
      on_problem;
};

/** Counts over the problems. */
struct PropertyReport {
  int problems{0};
  int trajectories{0};
  /** Returned trajectories proven to come closer than radius - tolerance to a true obstacle. */
  int penetrations{0};
  /** Returned trajectories whose check could not prove clearance to the tolerance. */
  int unproven{0};
  /** Returned trajectories that leave the bounds by more than the tolerance. */
  int out_of_bounds{0};
  /** Problems without a trajectory, and those among them with an empty status or explanation. */
  int failures{0};
  int unexplained_failures{0};
  /** Least proven clearance (min_distance_lower - radius, metres) over returned trajectories. */
  double min_clearance{std::numeric_limits<double>::infinity()};
  /** Failures by status word. */
  std::vector<std::pair<std::string, int>> failure_statuses;
  /** The first violations, one line each (seed, what, numbers). */
  std::vector<std::string> violations;

  /** True if nothing was violated. */
  bool ok() const { return penetrations == 0 && unproven == 0 && out_of_bounds == 0 && unexplained_failures == 0; }
};

/** Runs `planner` on RandomPlanningProblem(first_seed + i) for i in [0, count) and checks every
answer. A planner that throws std::invalid_argument on a problem counts as an explained failure
with status "rejected" and the exception's message as explanation.
@throws std::invalid_argument if count < 0 or clearance_tolerance is negative. */
[[nodiscard]] PropertyReport CheckPlannerOnRandomProblems(
    int count, std::uint32_t first_seed,
    const std::function<PlannerAnswer(const environment::Environment&)>& planner,
    const PropertyCheckOptions& options = {});

}  // namespace clutterfly::verification
