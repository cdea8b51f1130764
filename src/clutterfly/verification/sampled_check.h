#pragma once
/** @file
Collision checks of a trajectory at samples only: what sampling-based pipelines do, and, through
FCL (the Flexible Collision Library, Debian libfcl-dev), a second, independent implementation
used to cross-check the exact check of clearance.h. A sampled check can miss a collision between
samples; CheckClearance() cannot. */

#include <limits>
#include <vector>

#include <Eigen/Core>

#include "clutterfly/trajectory/piecewise_polynomial.h"

namespace clutterfly::verification {

/** Options for the sampled checks. */
struct SampledCheckOptions {
  /** Samples per piece, uniform in normalized time s in [0, 1], both ends included; >= 2. */
  int samples_per_piece{200};
};

/** Result of SampleClearanceFcl(). Distances in metres, times in seconds. */
struct SampledClearanceResult {
  /** True if at some sample FCL reports that the ball of the radius about the centre collides
  with an obstacle. */
  bool collision{false};
  /** Samples at which it collides, and the first such time. */
  int colliding_samples{0};
  double first_collision_time{std::numeric_limits<double>::quiet_NaN()};
  /** Least centre-to-obstacle distance over the samples that do not collide (FCL's sphere to
  convex distance plus the radius); +infinity if every sample collides or there is no obstacle. */
  double min_distance{std::numeric_limits<double>::infinity()};
  /** Time and obstacle of `min_distance`. */
  double worst_time{0.0};
  int worst_obstacle{-1};
  /** Samples examined. */
  int samples{0};
};

/** Sweeps a sphere of `radius` (metres, > 0) along `trajectory` (first three outputs) at
samples and asks FCL for collision and distance against each obstacle, given as the convex hull of
its points (3 x n, metres). The hull's faces are found here by brute force (O(n^4) per obstacle,
meant for obstacles of up to a few dozen vertices).
@throws std::invalid_argument if the trajectory is empty or has fewer than 3 outputs, the radius is
not positive and finite, an obstacle has fewer than 4 affinely independent points or a non-finite
coordinate, or samples_per_piece < 2. */
[[nodiscard]] SampledClearanceResult SampleClearanceFcl(
    const trajectory::PiecewisePolynomial& trajectory,
    const std::vector<Eigen::Matrix3Xd>& obstacles, double radius,
    const SampledCheckOptions& options = {});

/** Result of SampleInsideHalfspaces(). */
struct SampledContainmentResult {
  /** True if some sample lies strictly inside some obstacle {x : A x < b}. */
  bool collision{false};
  int colliding_samples{0};
  double first_collision_time{std::numeric_limits<double>::quiet_NaN()};
  int first_collision_obstacle{-1};
  int samples{0};
};

/** One obstacle in half-space form {x : A x <= b} (rows need not be unit). */
struct HalfspaceObstacle {
  Eigen::MatrixX3d A;
  Eigen::VectorXd b;
};

/** The check sampling-based planners use: is the centre at each sample strictly inside an
(inflated) obstacle? `inside_tolerance` (metres, >= 0): a sample counts as inside only if every
face is violated by more than it, i.e. max_i (A_i x - b_i) < -inside_tolerance.
@throws std::invalid_argument if the trajectory is empty or has fewer than 3 outputs, an obstacle's
A and b disagree in size, or samples_per_piece < 2. */
[[nodiscard]] SampledContainmentResult SampleInsideHalfspaces(
    const trajectory::PiecewisePolynomial& trajectory,
    const std::vector<HalfspaceObstacle>& obstacles, double inside_tolerance = 0.0,
    const SampledCheckOptions& options = {});

namespace internal {
/** Extreme points and outward-oriented polygonal faces of conv(points) (brute force): faces as
index lists into `vertices`, counter-clockwise seen from outside.
@throws std::invalid_argument if the points are fewer than 4, affinely dependent or not finite. */
struct HullFaces {
  Eigen::Matrix3Xd vertices;
  std::vector<std::vector<int>> faces;
};
HullFaces ComputeHullFaces(const Eigen::Matrix3Xd& points);
}  // namespace internal

}  // namespace clutterfly::verification
