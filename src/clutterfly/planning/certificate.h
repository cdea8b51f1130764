#pragma once
/** @file
The planner's safety certificate, independent of the optimizers that produced the trajectory.
It proves, for a chain of polynomial pieces in Bernstein form and the region assigned to each:
1. every piece stays inside its region, at least `margin` inside every face, for all s in
   [0, 1]: for each face (a, b) the Bernstein coefficients b - a.P_i of q(s) = b - a.p(s) bound q
   from below (convex hull property); where the smallest one is not enough the interval is split
   at 1/2 by de Casteljau's algorithm, down to `max_depth` levels. Every bound carries an explicit
   floating-point allowance (the rounding of forming the coefficients, plus one rounding per
   average per level), so a pass is a proof in real arithmetic. A coefficient at an end of an
   interval is a value of q: below the target there, the violation is real and is reported;
2. every region used is disjoint from every inflated obstacle (an LP: no point lies in both
   deeper than overlap_tolerance), however the regions were built;
3. every region used lies inside the world bounds.
The exact minimum of each q (end points and the real roots of q', trajectory/bernstein.h) is
reported as the slack, beside the proven lower bound. Durations do not matter: containment is a
property of the path. */

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "clutterfly/environment/environment.h"
#include "clutterfly/geometry/hpolytope.h"
#include "clutterfly/trajectory/piecewise_polynomial.h"

namespace clutterfly::planning {

/** Options of CertifyTrajectory(). */
struct CertificateOptions {
  /** Distance (metres, >= 0) every piece must keep inside every face of its region; 0 allows
  touching the faces (which already keep the inflation from every obstacle). */
  double margin{0.0};
  /** Region-obstacle overlap allowed (metres; depth of the intersection): round-off only. */
  double overlap_tolerance{1e-9};
  /** Subdivision levels at most (intervals of width 2^-max_depth); >= 0. */
  int max_depth{40};
};

/** One failed check. */
struct CertificateViolation {
  enum class Kind {
    kPieceFace,       ///< a piece comes closer than the margin to (or crosses) a face
    kRegionObstacle,  ///< a used region overlaps an inflated obstacle
    kRegionBounds,    ///< a used region leaves the world bounds
  };
  Kind kind{Kind::kPieceFace};
  int piece{-1};
  int region{-1};
  int face{-1};
  /** Obstacle name for kRegionObstacle. */
  std::string obstacle;
  /** Normalized time s in [0, 1] of the worst point, for kPieceFace. */
  double s{0.0};
  /** How far past the requirement (metres, > 0); 0 for kRegionObstacle. */
  double amount{0.0};
};
/** "piece-face", "region-obstacle", "region-bounds". */
const char* ToString(CertificateViolation::Kind kind);

/** Outcome of CertifyTrajectory(). */
struct CertificateReport {
  /** True only if every check passed. */
  bool certified{false};
  /** The margin that was proven (CertificateOptions::margin). */
  double margin{0.0};
  int pieces_checked{0};
  int faces_checked{0};
  int region_obstacle_pairs_checked{0};
  /** Smallest exact slack over every piece and face of its region (metres; min_s b - a.p(s));
  +infinity when no face was checked. */
  double min_face_slack{0.0};
  /** Smallest proven lower bound of that slack (metres; rounding allowance subtracted). */
  double proven_min_face_slack{0.0};
  std::vector<CertificateViolation> violations;
  /** One line: "certified: ..." or "NOT certified (...)" with the first violation. */
  std::string summary;
};

/** Proves (or refutes) that `trajectory` (first three outputs: the position) is safe, as the
file comment says: piece j in regions[piece_regions[j]], the used regions disjoint from
`inflated_obstacles` and inside `bounds`.
@throws std::invalid_argument if piece_regions has the wrong size or an index out of range, the
trajectory has fewer than three outputs, or an option is out of range (naming it). */
[[nodiscard]] CertificateReport CertifyTrajectory(
    const trajectory::PiecewisePolynomial& trajectory, const std::vector<int>& piece_regions,
    const std::vector<geometry::HPolytope>& regions,
    const std::vector<environment::Obstacle>& inflated_obstacles,
    const Eigen::AlignedBox3d& bounds, const CertificateOptions& options = {});

}  // namespace clutterfly::planning
