#pragma once
/** @file
Dynamic limits of a flat-output trajectory and their proof for all t. The limits are on the
position's derivatives in physical time and on the mass-normalized collective thrust vector
f(t) = a(t) + g e_z of a quadrotor (differential flatness: the thrust axis is f / |f|):
    |v(t)| <= max_speed,   |a(t)| <= max_acceleration,
    min_thrust <= |f(t)| <= max_thrust,   tilt(t) = angle(f(t), e_z) <= max_tilt,
    |j(t)| <= max_jerk,   |omega(t)| <= max_body_rate.
The body rate follows from the jerk: f z_b = a + g e_z, so j = d/dt (|f| z_b) = |f|' z_b +
|f| omega x z_b, and the roll and pitch rates (the part of omega normal to z_b) have norm
|j - (j.z_b) z_b| / |f| <= |j| / |f| =: W. The body's yaw rate r = omega . z_b depends on the
heading convention; in the flatness map's (flatness/flatness.h: x_b = u / |u|, u = y_c x z_b,
y_c = (-sin psi, cos psi, 0); ZYX Euler angles, r = psi' cos(pitch) cos(roll) - pitch' sin(roll))
it is r = y_b . du/dt / |u| = psi' (z_w . z_b) / |u|^2 + alpha (z_b . y_c) / |u| with
alpha = x_b . dz_b/dt, so |r| <= |psi'| / cos(tilt) + W tan(tilt), using |u|^2 = 1 - (z_b . y_c)^2
>= cos^2(tilt). It is not psi' (z_w . z_b) (Mellinger and Kumar's formula for their x_c
convention): with psi constant a rolled vehicle that pitches yaws in its own frame. So
|omega| <= sqrt(W^2 + (max|psi'| / cos(theta) + W tan(theta))^2), theta the proven maximum tilt,
psi the fourth output (0 when there is none): rigorous, and infinite once theta may reach pi/2.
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
  /** Jerk (norm of the third derivative of the position), m/s^3, > 0. */
  double max_jerk{std::numeric_limits<double>::infinity()};
  /** Body rate |omega| (rad/s, > 0), bounded through the jerk and the thrust floor as the file
  comment says; a finite limit needs min_thrust > 0 (without a thrust floor no jerk bound limits
  the rate). */
  double max_body_rate{std::numeric_limits<double>::infinity()};
  /** m/s^2, > 0. */
  double gravity{9.81};
};

/** @throws std::invalid_argument naming the field if a limit is NaN or out of its range (a
thrust floor at or above g cannot hold hover; a ceiling at or below g cannot either; a finite
max_body_rate without a positive min_thrust). */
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
  /** Rigorous upper bounds over all t of |j| (m/s^3), of |psi'| (rad/s; 0 without a yaw
  output) and of |omega| (rad/s: sqrt(W^2 + (max_yaw_rate / cos(max_tilt) + W tan(max_tilt))^2),
  W = max_jerk / min_thrust (file comment); +infinity when the proven thrust floor is 0 or the
  proven tilt reaches pi/2). */
  double max_jerk{0.0};
  double max_yaw_rate{0.0};
  double max_body_rate{0.0};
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
  "min_thrust", "max_tilt", "max_jerk" or "max_body_rate" (empty when no finite limit binds: the trajectory is returned as
  it is). */
  std::string binding;
};

/** The smallest time scale k (durations times k) at which ProveDynamicLimits() finds the
trajectory within `limits`: speed, acceleration and jerk bounds scale exactly as 1/k, 1/k^2 and
1/k^3, so k starts where they hold; thrust and tilt tend to g e_z and the body rate to 0 as k
grows (within any valid limits), so k is then doubled until they hold and bisected back to 1e-6 relative. Without a finite limit the
trajectory is returned unscaled.
@throws std::invalid_argument as ProveDynamicLimits(). */
[[nodiscard]] UniformRetime FastestUniformRetime(const trajectory::PiecewisePolynomial& trajectory,
                                                 const DynamicLimits& limits,
                                                 double tolerance = 1e-9);

}  // namespace clutterfly::planning
