#pragma once
/** @file
IRIS: grows one convex obstacle-free region around a seed by alternating separating hyperplanes
and maximum-volume inscribed ellipsoids (Deits and Tedrake, "Computing large convex regions of
obstacle-free space through semidefinite programming", WAFR 2014). */

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "clutterfly/environment/environment.h"
#include "clutterfly/geometry/ellipsoid.h"
#include "clutterfly/geometry/hpolytope.h"
#include "clutterfly/regions/mvie.h"

namespace clutterfly::regions {

/** Options for InflateRegion(). */
struct IrisOptions {
  /** Stop once the ellipsoid volume grows by less than this fraction (iris-distro: 2 %). */
  double relative_volume_tolerance{2e-2};
  /** Upper bound on hyperplane/ellipsoid alternations; must be positive. */
  int max_iterations{100};
  /** If true, the region always contains the seed: an iteration whose hyperplanes would cut the
  seed off is discarded and the previous region returned (status kSeedConstraint). */
  bool require_seed_inside{true};
  /** Radius (metres) of the ball at the seed that defines the first normalized frame; it only
  sets the metric of the first hyperplane step and need not be obstacle-free. */
  double initial_radius{1e-2};
  /** Remove redundant faces from the final polytope (one small LP per face). */
  bool reduce_faces{true};
  /** Options of the ellipsoid step. */
  MvieOptions mvie{};
};

/** Why InflateRegion() stopped. */
enum class IrisStatus {
  kConverged,       ///< relative volume gain below the tolerance
  kIterationLimit,  ///< max_iterations reached
  kSeedConstraint,  ///< the next iteration would have excluded the seed; previous region kept
};
const char* ToString(IrisStatus status);

/** Result of InflateRegion(). */
struct IrisResult {
  /** The region {x : A x <= b}: bounds faces plus one separating plane per nearby obstacle. */
  geometry::HPolytope polytope;
  /** The maximum-volume ellipsoid inscribed in `polytope`. */
  geometry::Ellipsoid ellipsoid;
  int iterations{0};
  IrisStatus status{IrisStatus::kConverged};
  /** Ellipsoid volume (m^3) after each iteration. */
  std::vector<double> volumes;
};

/** Grows an obstacle-free polytope around `seed`.

Hyperplane step, in the normalized frame of the current ellipsoid {C u + d} (where it is the unit
ball): obstacles are visited nearest first (by their nearest vertex in that frame); for each one
not yet excluded, the exact closest point of its hull (Wolfe's algorithm) gives the tangent plane
of the scaled ellipsoid touching it, and every obstacle whose vertices ALL lie beyond that plane is
set aside. The world bounds are fixed faces. Ellipsoid step: SolveMvie() warm-started from the
previous ellipsoid.
@param obstacles the INFLATED obstacles (their `hull` vertices are used).
@param bounds world box (metres).
@throws std::invalid_argument if the seed is not finite, lies outside `bounds`, or lies inside
(or on the boundary of) an obstacle, naming the obstacle; or if an option is out of range. */
[[nodiscard]] IrisResult InflateRegion(const std::vector<environment::Obstacle>& obstacles,
                                       const Eigen::AlignedBox3d& bounds,
                                       const Eigen::Vector3d& seed,
                                       const IrisOptions& options = {});

/** One pass of tangent planes around a small ball at the seed (no ellipsoid iterations): the
baseline that shows what the IRIS iterations buy. Same errors as InflateRegion(). */
[[nodiscard]] geometry::HPolytope SinglePassRegion(
    const std::vector<environment::Obstacle>& obstacles, const Eigen::AlignedBox3d& bounds,
    const Eigen::Vector3d& seed, double initial_radius = 1e-2);

}  // namespace clutterfly::regions
