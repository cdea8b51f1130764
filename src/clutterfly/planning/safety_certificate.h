#pragma once
/** @file
The planner's safety certificate, independent of the optimizer that produced the trajectory:
every piece stays inside its region for all t, every used region is disjoint from every
inflated obstacle and inside the world bounds. */

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "clutterfly/environment/environment.h"
#include "clutterfly/geometry/hpolytope.h"
#include "clutterfly/trajectory/piecewise_polynomial.h"

namespace clutterfly::planning {

/** Options for CertifyTrajectory(). */
struct SafetyCertificateOptions {
  /** Round-off allowance (metres) on the face polynomials: a piece passes a face when its exact
  minimum of b - a.p(s) over [0, 1] is >= -tolerance. */
  double tolerance{1e-9};
  /** Region-obstacle overlap allowed (metres; depth of the intersection): round-off only. */
  double overlap_tolerance{1e-9};
};

/** One failed check. */
struct SafetyViolation {
  /** "piece-face", "region-obstacle", "region-bounds" or "input". */
  std::string kind;
  int piece{-1};
  int region{-1};
  int face{-1};
  /** Obstacle name for "region-obstacle". */
  std::string obstacle;
  /** Normalized time s in [0, 1] of the worst point, for "piece-face". */
  double s{0.0};
  /** How far past the constraint (metres, > 0). */
  double amount{0.0};
};

/** Outcome of CertifyTrajectory(). */
struct SafetyReport {
  bool certified{false};
  int pieces_checked{0};
  int faces_checked{0};
  int region_obstacle_pairs_checked{0};
  /** Smallest slack over every piece and face of its region (metres; min_s b - a.p(s)). */
  double min_face_slack{0.0};
  std::vector<SafetyViolation> violations;
  /** One line: "certified: ..." or the first violation. */
  std::string summary;
};

/** Proves (or refutes) that `trajectory` is safe:
1. for every piece j and every face (a, b) of regions[piece_regions[j]], q(s) = b - a.p_j(s) >= 0
   on [0, 1], proved by Bernstein subdivision (the smallest coefficient bounds q from below on
   each half-interval, halving until every bound is >= -tolerance or a point below -tolerance
   is found); the exact minimum (sos::ExactMinimumOnUnitInterval: end points and real roots of
   q') is reported as the slack and must pass too, so a missed root cannot pass on its own;
2. every used region is disjoint from every inflated obstacle (an LP: no point lies in both with
   depth above overlap_tolerance), independent of how the regions were built;
3. every used region lies inside `bounds` (its vertices, by LP on each bound face).
The trajectory's first three outputs are the position; durations do not matter (containment is
a property of the path).
@throws std::invalid_argument if piece_regions has the wrong size or an index is out of range. */
[[nodiscard]] SafetyReport CertifyTrajectory(
    const trajectory::PiecewisePolynomial& trajectory, const std::vector<int>& piece_regions,
    const std::vector<geometry::HPolytope>& regions,
    const std::vector<environment::Obstacle>& inflated_obstacles,
    const Eigen::AlignedBox3d& bounds, const SafetyCertificateOptions& options = {});

}  // namespace clutterfly::planning
