#pragma once
/** @file
Dynamic limits of a flat-output trajectory and their proof for all t. The limits are on the
position's derivatives in physical time and on the mass-normalized collective thrust vector
f(t) = a(t) + g e_z of a quadrotor (differential flatness: the thrust axis is f / |f|):
    |v(t)| <= max_speed,   |a(t)| <= max_acceleration,
    min_thrust <= |f(t)| <= max_thrust,   tilt(t) = angle(f(t), e_z) <= max_tilt.
ProveDynamicLimits() bounds each quantity over every piece by Bernstein subdivision of the
squared norms (polynomials in s whose Bernstein coefficients bound them: convex hull property),
refining the sub-interval of the largest bound until it is within `tolerance` of a value the
polynomial attains; the reported maxima are rigorous upper bounds (lower bounds for the thrust
floor), never samples. */

#include <limits>
#include <string>
#include <vector>

#include "clutterfly/trajectory/piecewise_polynomial.h"

namespace clutterfly::planning {

/** Limits (SI units). An infinite limit is not imposed. */
struct DynamicLimits {
  /** m/s, > 0. */
  double max_speed{std::numeric_limits<double>::infinity()};
  /** m/s^2 (norm of the acceleration), > 0. */
  double max_acceleration{std::numeric_limits<double>::infinity()};
  /** Mass-normalized collective thrust |a + g e_z|, m/s^2: 0 <= min_thrust < g < max_thrust. */
  double min_thrust{0.0};
  double max_thrust{std::numeric_limits<double>::infinity()};
  /** Angle between the thrust axis and the vertical, radians, in (0, pi/2]. */
  double max_tilt{std::numeric_limits<double>::infinity()};
  /** m/s^2, > 0. */
  double gravity{9.81};
};

/** @throws std::invalid_argument naming the field if a limit is NaN or out of its range (a
thrust floor at or above g cannot hold hover; a ceiling at or below g cannot either). */
void ValidateDynamicLimits(const DynamicLimits& limits);

/** Proven extremes of one trajectory (first three outputs: position). */
struct DynamicLimitsReport {
  /** True when every finite limit holds for all t (the bounds below within their limits). */
  bool within{false};
  /** Rigorous upper bounds over all t of |v|, |a|, |f| and the tilt (radians). */
  double max_speed{0.0};
  double max_acceleration{0.0};
  double max_thrust{0.0};
  double max_tilt{0.0};
  /** Rigorous lower bound over all t of |f|. */
  double min_thrust{0.0};
  /** The limits checked. */
  DynamicLimits limits;
  /** "within limits: ..." or the first limit exceeded with its bound. */
  std::string summary;
};

/** Proves the extremes of `trajectory` to within `tolerance` (relative to each quantity's scale,
> 0) and checks them against `limits`.
@throws std::invalid_argument on an empty trajectory, fewer than 3 outputs, or invalid limits or
tolerance. */
[[nodiscard]] DynamicLimitsReport ProveDynamicLimits(
    const trajectory::PiecewisePolynomial& trajectory, const DynamicLimits& limits,
    double tolerance = 1e-6);

/** The fastest uniform retime of a trajectory within limits. */
struct UniformRetime {
  /** `trajectory` with every duration multiplied by `scale`. */
  trajectory::PiecewisePolynomial trajectory;
  double scale{1.0};
  /** The proof for the retimed trajectory (report.within is true). */
  DynamicLimitsReport report;
  /** The limit that sets the scale: "max_speed", "max_acceleration", "max_thrust",
  "min_thrust" or "max_tilt" (empty when no finite limit binds: the trajectory is returned as
  it is). */
  std::string binding;
};

/** The smallest time scale k (durations times k) at which ProveDynamicLimits() finds the
trajectory within `limits`: speed and acceleration bounds scale exactly as 1/k and 1/k^2, so k
starts where both hold; thrust and tilt tend to g e_z as k grows (within any valid limits), so k is
then doubled until they hold and bisected back to 1e-6 relative. Without a finite limit the
trajectory is returned unscaled.
@throws std::invalid_argument as ProveDynamicLimits(). */
[[nodiscard]] UniformRetime FastestUniformRetime(const trajectory::PiecewisePolynomial& trajectory,
                                                 const DynamicLimits& limits,
                                                 double tolerance = 1e-9);

}  // namespace clutterfly::planning
