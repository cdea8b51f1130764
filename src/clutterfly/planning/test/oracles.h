#pragma once
/** @file
Independent answers for the sos tests: a monomial-basis KKT solver for equality-constrained
minimum-derivative chains (with optional point constraints on faces), dense sampling of face
slack, and helpers to build box-region instances. Written apart from the module's code on
purpose (different basis, different method). */

#include <vector>

#include <Eigen/Core>

#include "clutterfly/geometry/hpolytope.h"
#include "clutterfly/planning/chain_spec.h"

namespace clutterfly::planning::testing {

/** a.p_j(s) = rhs, imposed as an equality in the KKT oracle. */
struct PointConstraint {
  int piece;
  double s;
  Eigen::Vector3d a;
  double rhs;
};

struct KktResult {
  bool solved{false};
  /** (d+1) x 3 Bernstein control points per piece. */
  std::vector<Eigen::MatrixXd> control_points;
  double cost{0.0};
  /** Multipliers of the point constraints (>= 0 at a minimum of "a.p(s) <= rhs"). */
  Eigen::VectorXd point_multipliers;
};

/** Minimizes the spec's cost subject to continuity, breakpoint constraints (velocity and
acceleration zero at the first and last breakpoint unless given) and the point constraints, by
one KKT linear solve in the monomial basis. */
KktResult SolveChainKkt(const ChainSpec& spec, const std::vector<PointConstraint>& points = {});

/** Smallest value of b - a.p(s) over a uniform grid of `samples`+1 points on [0, 1]. */
double SampledSlack(const Eigen::MatrixXd& control_points, const Eigen::Vector3d& a, double b,
                    int samples = 4000);

/** Local minima (s, value) of b - a.p(s) on [0, 1] with value <= threshold (grid + refinement). */
std::vector<std::pair<double, double>> LowSlackPoints(const Eigen::MatrixXd& control_points,
                                                      const Eigen::Vector3d& a, double b,
                                                      double threshold);

/** Box region [lo, hi]. */
geometry::HPolytope Box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi);

/** Position at rest at breakpoint k. */
BreakpointConstraint At(int k, const Eigen::Vector3d& p);

}  // namespace clutterfly::planning::testing
