#pragma once
/** @file
Distance between the convex hulls of two finite point sets in R^3, with a rigorous lower bound:
the Gilbert-Johnson-Keerthi algorithm (Gilbert, Johnson and Keerthi, IEEE J. Robotics and
Automation 1988) on the Minkowski difference conv(A) - conv(B), with Johnson's sub-algorithm done
by enumerating the faces of the current simplex (at most 15), which cannot fail on degenerate
simplices.

Written apart from the planner and from geometry/: the verification module must not share code
with what it checks. */

#include <limits>

#include <Eigen/Core>

namespace clutterfly::verification {

/** Options for DistanceBetweenHulls(). */
struct HullDistanceOptions {
  /** Stop once upper - lower <= absolute_tolerance + relative_tolerance * upper (metres). */
  double absolute_tolerance{1e-12};
  double relative_tolerance{1e-10};
  /** Stop as soon as the lower bound exceeds this (metres): callers that only need "farther
  than x" save the remaining iterations. */
  double stop_above{std::numeric_limits<double>::infinity()};
  /** Upper bound on GJK iterations; must be positive. The bounds are valid whenever it stops. */
  int max_iterations{128};
};

/** Bounds on dist(conv(A), conv(B)) and a pair of witness points. */
struct HullDistance {
  /** Rigorous lower bound (metres, >= 0): every point of A - B has norm >= lower, by the
  supporting half-space of the Minkowski difference found last (up to floating-point rounding,
  about 1e-16 relative to the coordinates). 0 when the hulls may touch or overlap. */
  double lower{0.0};
  /** |point_a - point_b| (metres): an achieved distance, so an upper bound. */
  double upper{std::numeric_limits<double>::infinity()};
  /** Points of conv(A) and conv(B) (metres) at distance `upper`. */
  Eigen::Vector3d point_a{Eigen::Vector3d::Zero()};
  Eigen::Vector3d point_b{Eigen::Vector3d::Zero()};
  /** GJK iterations used. */
  int iterations{0};
};

/** Distance between conv(a) and conv(b), points one per column (metres). Interior points are
allowed. Cost per iteration: one pass over each point set.
@throws std::invalid_argument if either set has no point, an entry is not finite, or an option is
out of range (tolerances negative or not finite, max_iterations not positive). */
[[nodiscard]] HullDistance DistanceBetweenHulls(const Eigen::Ref<const Eigen::Matrix3Xd>& a,
                                                const Eigen::Ref<const Eigen::Matrix3Xd>& b,
                                                const HullDistanceOptions& options = {});

namespace internal {
/** As DistanceBetweenHulls() without argument checks, for the inner loops of this module. */
HullDistance DistanceBetweenHullsUnchecked(const Eigen::Ref<const Eigen::Matrix3Xd>& a,
                                           const Eigen::Ref<const Eigen::Matrix3Xd>& b,
                                           const HullDistanceOptions& options);
}  // namespace internal

}  // namespace clutterfly::verification
