#pragma once
/** @file
Fixed-assignment polish: with every piece's region fixed, the minimum-snap chain of degree-d
pieces with sum-of-squares containment (paper eq. 13-15), solved by CSDP. */

#include <vector>

#include <Eigen/Core>

#include "clutterfly/geometry/hpolytope.h"
#include "clutterfly/sos/polynomial_program.h"

namespace clutterfly::sos {

struct PolishOptions {
  /** Relative duality-gap target passed to CSDP. */
  double relative_gap{1e-8};
  /** Containment margin (metres): each face polynomial must satisfy b - a.p(s) >= margin. A
  small positive margin keeps the exact certificate valid despite solver round-off. */
  double margin{1e-6};
};

struct PolishResult {
  SolveStatus status{SolveStatus::kNumericalError};
  /** One (degree+1) x 3 matrix of Bernstein control points per piece (s in [0, 1]). */
  std::vector<Eigen::MatrixXd> control_points;
  /** The objective value (sum of integrals of squared cost derivative). */
  double cost{0.0};
  /** Smallest eigenvalue over all Gram matrices at the solution (>= -tolerance when valid). */
  double min_gram_eigenvalue{0.0};
  /** Wall time of the solve (seconds). */
  double solve_seconds{0.0};
  std::string message;
};

/** Solves the polish. `regions[j]` is the region of piece j (size must equal spec.num_pieces).
@throws std::invalid_argument on inconsistent sizes or indices (message names the field). */
[[nodiscard]] PolishResult SolveSosPolish(const ChainSpec& spec,
                                          const std::vector<geometry::HPolytope>& regions,
                                          const PolishOptions& options = {});

}  // namespace clutterfly::sos
