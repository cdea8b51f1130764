#pragma once
/** @file
Unconstrained minimum-snap polynomial through waypoints (Mellinger and Kumar, ICRA 2011; Richter,
Bry and Roy, ISRR 2013): one degree-7 piece per segment, positions fixed at the waypoints, the
vehicle at rest at both ends, interior derivatives free. Nothing keeps the polynomial out of
obstacles: that is what makes it the sampling-based baseline. */

#include <vector>

#include <Eigen/Core>

#include "clutterfly/trajectory/piecewise_polynomial.h"

namespace clutterfly::baseline {

/** Options for MinimumSnapThroughWaypoints(). */
struct MinimumSnapOptions {
  /** Derivatives 1..continuity_order are continuous at interior waypoints (their values free);
  in [3, 6]. Any value in that range gives the same optimum, the C^6 degree-7 spline: the snap
  functional needs C^3, and optimality makes orders 4 to 6 continuous by itself (tested). */
  int continuity_order{4};
};

/** Result of MinimumSnapThroughWaypoints(). */
struct MinimumSnapResult {
  /** Degree 7, one piece per segment, dim 3, durations as given (seconds). */
  trajectory::PiecewisePolynomial trajectory;
  /** Integral over time of the squared norm of the fourth derivative (m^2 / s^7). */
  double snap_cost{0.0};
};

/** Minimum-snap trajectory through `waypoints` (metres, at least 2, consecutive ones distinct
is not required) with segment `durations` (seconds, one per segment, > 0): velocity,
acceleration and jerk zero at both ends. Solved as one equality-constrained QP through its KKT
system (sparse LU).
@throws std::invalid_argument if there are fewer than 2 waypoints, durations.size() !=
waypoints.size() - 1, a duration is not positive and finite, a waypoint is not finite, or
continuity_order is outside [3, 6]. */
[[nodiscard]] MinimumSnapResult MinimumSnapThroughWaypoints(
    const std::vector<Eigen::Vector3d>& waypoints, const std::vector<double>& durations,
    const MinimumSnapOptions& options = {});

/** Segment durations from lengths at a nominal speed: max(|w_{j+1} - w_j| / speed, min_duration)
seconds. @throws std::invalid_argument if speed or min_duration is not positive and finite. */
[[nodiscard]] std::vector<double> DurationsFromNominalSpeed(
    const std::vector<Eigen::Vector3d>& waypoints, double speed, double min_duration = 1e-2);

/** Integral over time of |d^4 p / dt^4|^2 for the first three outputs of any piecewise
polynomial (m^2 / s^7), exactly (Gram matrix of the Bernstein basis); 0 for degree < 4.
@throws std::invalid_argument if the trajectory has fewer than 3 outputs. */
[[nodiscard]] double IntegratedSquaredSnap(const trajectory::PiecewisePolynomial& trajectory);

}  // namespace clutterfly::baseline
