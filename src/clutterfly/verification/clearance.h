#pragma once
/** @file
Exact collision check of a piecewise polynomial trajectory against convex obstacles, written
apart from the planner's certificate.

The planner proves that every piece stays inside its IRIS region, which avoids the obstacles
inflated by the vehicle radius. This module checks the trajectory against the TRUE obstacles
directly: it bounds, for the vehicle centre p(t) and obstacles O_k,

  m = min over t in [0, T] and k of dist(p(t), O_k)          (metres)

from below and above by branch and bound over Bernstein subdivision. A sub-piece lies in the
convex hull of its control points, so dist(hull, O_k) (GJK, hull_distance.h) bounds it from
below; points on the curve (the sub-piece's end and middle points) bound m from above. The vehicle
(a ball of radius r about p) is clear of every obstacle iff m >= r; it penetrates iff m < r.

See docs/verification.md for the argument and the accuracy of the bounds. */

#include <limits>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "clutterfly/trajectory/piecewise_polynomial.h"

namespace clutterfly::environment {
struct Obstacle;
}
namespace clutterfly::geometry {
class VPolytope;
}

namespace clutterfly::verification {

/** Options for CheckClearance(). */
struct ClearanceOptions {
  /** Refine until the bounds on the minimum distance m are this close (metres); > 0. */
  double distance_tolerance{1e-9};
  /** Sub-pieces are not split below this length of normalized piece time s in [0, 1]; in
  (0, 1). A sub-piece left unsplit keeps its hull bound (the result stays rigorous; it sets
  `limit_reached`). */
  double min_interval{1e-10};
  /** Cap on the sub-pieces examined over the whole trajectory; > 0. */
  int max_nodes{2'000'000};
  /** Stop as soon as the verdict is proven (m >= radius or m < radius). The bounds stay valid
  but may then be far apart; leave false to get m to `distance_tolerance`. */
  bool stop_when_decided{false};
};

/** What CheckClearance() proved. */
enum class ClearanceVerdict {
  /** m >= radius: no point of the vehicle ball enters any obstacle's interior. */
  kClear,
  /** m < radius: at `worst_time` the ball overlaps an obstacle (by at least radius - upper). */
  kPenetrates,
  /** radius lies between the bounds: m is within the tolerance of the radius (a graze), or a
  limit stopped the refinement first (see `limit_reached`). */
  kUndecided,
};

/** "clear", "penetrates", "undecided". */
std::string_view ToString(ClearanceVerdict verdict);

/** Result of CheckClearance(). Distances in metres, times in seconds. */
struct ClearanceResult {
  ClearanceVerdict verdict{ClearanceVerdict::kUndecided};
  /** Rigorous bounds on m, the least distance from the trajectory (vehicle centre, first three
  outputs) to any obstacle; 0 where the centre enters an obstacle. Both +infinity if there is no
  obstacle. */
  double min_distance_lower{std::numeric_limits<double>::infinity()};
  double min_distance_upper{std::numeric_limits<double>::infinity()};
  /** The vehicle radius the verdict refers to. */
  double radius{0.0};
  /** Global time of the curve point at distance `min_distance_upper`, its piece, the point
  (vehicle centre) and the nearest point of the obstacle; obstacle index -1 if none. */
  double worst_time{0.0};
  int worst_piece{0};
  int worst_obstacle{-1};
  Eigen::Vector3d worst_point{Eigen::Vector3d::Zero()};
  Eigen::Vector3d worst_obstacle_point{Eigen::Vector3d::Zero()};
  /** Sub-pieces examined. */
  int nodes{0};
  /** True if `min_interval` or `max_nodes` stopped a refinement before the tolerance. */
  bool limit_reached{false};

  /** min_distance_lower - radius: a lower bound on the clearance of the vehicle surface. */
  double clearance_lower() const { return min_distance_lower - radius; }
  double clearance_upper() const { return min_distance_upper - radius; }
};

/** Bounds the least distance from `trajectory` (its first three outputs, the vehicle centre in
metres) to the convex hulls of `obstacles` (one 3 x n_k point set per obstacle, metres; interior
points allowed) and decides whether a ball of `radius` (metres) about the centre stays clear.
Obstacles are the TRUE obstacles, not inflated ones.
@throws std::invalid_argument if the trajectory is empty or has fewer than 3 outputs, the radius
is negative or not finite, an obstacle has no point or a non-finite coordinate (naming its
index), or an option is out of range (naming it). */
[[nodiscard]] ClearanceResult CheckClearance(const trajectory::PiecewisePolynomial& trajectory,
                                             const std::vector<Eigen::Matrix3Xd>& obstacles,
                                             double radius, const ClearanceOptions& options = {});

/** As above, for the environment's obstacles (their `hull` vertices). */
[[nodiscard]] ClearanceResult CheckClearance(const trajectory::PiecewisePolynomial& trajectory,
                                             const std::vector<environment::Obstacle>& obstacles,
                                             double radius, const ClearanceOptions& options = {});

/** As above, for V-polytopes. */
[[nodiscard]] ClearanceResult CheckClearance(const trajectory::PiecewisePolynomial& trajectory,
                                             const std::vector<geometry::VPolytope>& obstacles,
                                             double radius, const ClearanceOptions& options = {});

/** Result of CheckWithinBounds(). */
struct BoundsCheckResult {
  /** True if every coordinate stays in the box for all t (up to `tolerance`). */
  bool inside{true};
  /** Largest excursion outside the box over all t and axes (metres; <= 0 when inside: minus the
  least margin). Exact up to root-finding accuracy. */
  double max_violation{-std::numeric_limits<double>::infinity()};
  /** Global time (seconds) and axis (0, 1, 2) of that excursion. */
  double worst_time{0.0};
  int worst_axis{0};
};

/** Exact check that the first three outputs stay in `bounds` (metres) for all t: each
coordinate's extremes on each piece from the real roots of its derivative.
@throws std::invalid_argument if the trajectory is empty or has fewer than 3 outputs, the box is
empty or not finite, or tolerance is negative. */
[[nodiscard]] BoundsCheckResult CheckWithinBounds(const trajectory::PiecewisePolynomial& trajectory,
                                                  const Eigen::AlignedBox3d& bounds,
                                                  double tolerance = 1e-9);

}  // namespace clutterfly::verification
