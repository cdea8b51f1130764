#pragma once
/** @file
The problem data shared by the sum-of-squares programs of this module: a chain of N polynomial
pieces in R^3 on normalized time s in [0, 1], each assigned to one convex region, with boundary
conditions. The planner (planning module) builds these; this module knows nothing of IRIS.

Durations: with ChainSpec::durations empty every piece lasts one unit of normalized time and
all derivatives below are with respect to s (the paper's setting, today's planner). With
durations T_j (seconds) piece j covers physical time [t_j, t_j + T_j] (t_j the sum of the
earlier durations) with local parameter s = (t - t_j) / T_j: continuity, breakpoint derivatives
and the cost are then in physical time (see ChainSpec::durations). */

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "clutterfly/geometry/hpolytope.h"

namespace clutterfly::planning {

/** A position (and optionally velocity/acceleration) imposed at breakpoint k of the chain
(k = 0 is the start of piece 0, k = N the end of piece N-1). Derivatives are with respect to
normalized time s (each piece lasts 1 unit before time scaling), as in the paper, or with
respect to physical time (m/s, m/s^2) when ChainSpec::durations is given. */
struct BreakpointConstraint {
  int breakpoint{0};
  Eigen::Vector3d position{0, 0, 0};
  /** If set, imposed; at k = 0 and k = N they default to zero (start and end at rest). */
  std::optional<Eigen::Vector3d> velocity;
  std::optional<Eigen::Vector3d> acceleration;
};

/** Chain data common to the paper's MISOCP and the fixed-assignment polish. */
struct ChainSpec {
  /** Number of pieces N (>= 1). */
  int num_pieces{1};
  /** Polynomial degree d of every piece (3 for the paper's MISOCP, 5 for the polish). */
  int degree{5};
  /** Derivatives 0..continuity_order are continuous at interior breakpoints (paper: d - 1). */
  int continuity_order{4};
  /** The cost is sum_j integral_0^1 ||p_j^(cost_derivative)(s)||^2 ds (paper: min(d, 4)); with
  durations the integral over physical time, sum_j T_j^(1 - 2k) integral_0^1 ||d^k p_j/ds^k||^2 ds
  (k = cost_derivative). */
  int cost_derivative{4};
  /** Seconds per piece, each positive and finite; empty (default): unit pieces in normalized
  time, exactly the program without durations. Given, the chain is a clamped B-spline in
  physical time with knots at the cumulative durations, so continuity of derivatives
  0..continuity_order holds in physical time, and breakpoint velocities and accelerations are
  in physical time. */
  std::vector<double> durations;
  /** Start (breakpoint 0), goal (breakpoint N) and any waypoints at interior breakpoints. */
  std::vector<BreakpointConstraint> constraints;
};

/** Status of a convex or mixed-integer SOS solve. */
enum class SolveStatus {
  kOptimal,         ///< solved to the requested tolerance (MIP: gap closed)
  kFeasible,        ///< a feasible solution, optimality not proven (MIP: gap open at limit)
  kInfeasible,      ///< proven infeasible
  kTimeLimit,       ///< stopped by the time limit with no feasible solution
  kNumericalError,  ///< the SDP solver failed
};
std::string ToString(SolveStatus status);

}  // namespace clutterfly::planning
