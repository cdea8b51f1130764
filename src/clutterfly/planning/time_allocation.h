#pragma once
/** @file
Time allocation: the durations of the pieces of a fixed-assignment chain as decisions,
    minimize over T > 0:  J(T) = sum_j T_j + w * snap(T)
where snap(T) is the optimum of the polish (polish.h) with the durations fixed at T and the
dynamic limits (dynamic_limits.h) as constraints: rest-to-rest, the waypoints' positions kept,
containment by sum of squares. J is not convex in T jointly with the chain, but each evaluation
is one convex program; the search over T is a derivative-free method over a sequence of them:

 1. Initial shape. One polish with unit pieces and no limits; piece j gets
    T0_j = max(v_j / max_speed, sqrt(a_j / a_budget)), with v_j and a_j the largest velocity and
    acceleration control points of that unit-time piece and a_budget the acceleration that
    thrust and tilt leave around hover: T0_j is the piece's length over max_speed when speed
    binds (for rest-to-rest quintics the velocity control points are the differences of the
    path's control points). Without finite limits, T0_j = 1.
 2. Common scale. Uniform slowing T -> alpha T keeps every limit (velocity scales by 1/alpha,
    acceleration by 1/alpha^2, and the thrust and tilt sets are star-shaped around hover), the
    containment and the waypoints, so feasibility is monotone in alpha: a bracket by doubling or
    halving, then bisection in log alpha to the relative precision scale_tolerance, gives the
    fastest feasible common scale. The snap of a uniformly scaled chain scales as
    alpha^(1-2k), which gives the best common scale for the weight w in closed form; it is
    tried when it is slower than the fastest feasible one.
 3. Refinement. Compass search in log T (Kolda, Lewis and Torczon, "Optimization by direct
    search", SIAM Review 45(3), 2003): each piece in turn is made e^-delta times shorter, or
    else e^delta times longer, and the move is kept when J decreases; infeasible trials count
    as J = +infinity (the extreme barrier of Audet and Dennis, SIAM J. Optim. 17(1), 2006).
    delta halves after a sweep without a move; the search ends when delta < min_step or the
    budget of SDP solves is spent. Finite differences of J in T (Mellinger and Kumar,
    ICRA 2011; Richter, Bry and Roy, ISRR 2013) would need the same N solves per step and are
    unreliable where a limit is active, where J has a kink.
Every step is deterministic; each polish starts from the best chain so far as its hint
(PolishOptions::hint), which saves lazy-face rounds. */

#include <string>
#include <vector>

#include <Eigen/Core>

#include "clutterfly/geometry/hpolytope.h"
#include "clutterfly/planning/chain_spec.h"
#include "clutterfly/planning/dynamic_limits.h"
#include "clutterfly/planning/polish.h"

namespace clutterfly::planning {

/** Which constraint keeps a time allocation from being feasible. */
enum class BindingLimit {
  kNone,          ///< feasible
  kRegions,       ///< the chain does not fit its regions even without limits
  kSpeed,         ///< DynamicLimits::max_speed
  kAcceleration,  ///< DynamicLimits::max_acceleration
  kMaxThrust,     ///< DynamicLimits::max_thrust
  kMinThrust,     ///< DynamicLimits::min_thrust
  kTilt,          ///< DynamicLimits::max_tilt
  kSeveral,       ///< no single limit relaxed makes it feasible
};
std::string ToString(BindingLimit limit);

struct TimeAllocationOptions {
  /** w in J = sum_j T_j + w * snap, s per unit of the cost (s^(2k) / m^2 for k =
  spec.cost_derivative); >= 0 and finite. */
  double time_weight{1e-3};
  /** The limits imposed in every polish (PolishOptions::limits is overwritten with these). */
  DynamicLimits limits;
  /** Settings of each polish (margin, solver, ...); hint and limits are set by AllocateTime(). */
  PolishOptions polish;
  /** No polish is started once this many SDP solves are spent (>= 1); the last polish may add
  its lazy-face rounds. */
  int max_sdp_solves{40};
  /** Relative precision of the bisection on the common scale (> 0). */
  double scale_tolerance{1e-3};
  /** Compass search: first and last step in log T (0 < min_step <= initial_step). */
  double initial_step{0.25};
  double min_step{0.02};
  /** Seconds (> 0): no allocation with a longer total duration is tried; a problem whose limits
  need more is reported infeasible. */
  double max_total_duration{1000.0};
};

struct TimeAllocationResult {
  /** kFeasible: durations found that satisfy every limit (J locally minimized by the compass
  search, not proven optimal); kInfeasible: none within max_total_duration (binding_limit says
  which limit binds); kNumericalError: every polish failed. */
  SolveStatus status{SolveStatus::kNumericalError};
  /** Seconds per piece. */
  std::vector<double> durations;
  /** (d+1) x 3 Bernstein control points per piece, s in [0, 1] (piece j lasts durations[j]). */
  std::vector<Eigen::MatrixXd> control_points;
  /** J = sum_j T_j + w * snap (seconds), and the snap term alone (physical units). */
  double cost{0.0};
  double snap{0.0};
  /** The best common-scale allocation of step 2 (seconds per piece) and its J (seconds), where
  the refinement starts: cost <= scaled_cost. */
  std::vector<double> scaled_durations;
  double scaled_cost{0.0};
  /** The fastest feasible common scale (seconds per piece), from the bisection. */
  std::vector<double> fastest_scaled_durations;
  /** Total SDP solves and polishes (each polish is one or more SDP solves). */
  int sdp_solves{0};
  int polishes{0};
  /** True when the compass search ended on min_step (not on the budget). */
  bool converged{false};
  BindingLimit binding_limit{BindingLimit::kNone};
  std::string message;
};

/** Allocates the durations of the pieces of `spec` (its durations are ignored) in `regions`
(one per piece) under `options.limits`, as described in the file comment.
@throws std::invalid_argument on an invalid spec or regions (as SolveSosPolish), invalid limits,
a spec.cost_derivative < 1, or an option out of its documented range (the message names it). */
[[nodiscard]] TimeAllocationResult AllocateTime(const ChainSpec& spec,
                                                const std::vector<geometry::HPolytope>& regions,
                                                const TimeAllocationOptions& options = {});

}  // namespace clutterfly::planning
