#pragma once
/** @file
A dense linear-programming solver for the tiny LPs that geometry needs everywhere: a handful of
variables (3 or 4 in practice, at most kMaxLpVariables) and up to thousands of constraints.

It runs the two-phase revised simplex method on the dual problem
    maximize -b.y  subject to  A^T y = -c,  y >= 0,
whose basis is only n x n (n = number of variables), so every iteration costs one dense
matrix-vector product with A (O(m n)) plus an n x n factorization. The primal solution x is read
off the simplex multipliers. Dantzig pricing with a switch to Bland's rule after a run of
degenerate pivots rules out cycling. No randomness; the answer is a pure function of the input. */

#include <Eigen/Core>

namespace clutterfly::geometry {

/** The largest number of variables SolveSmallLp() accepts. */
inline constexpr int kMaxLpVariables = 8;

/** Outcome of SolveSmallLp(). */
enum class LpStatus {
  /** x is optimal: A x <= b + tolerance row by row, and no feasible direction improves c.x by
  more than the tolerance allows. */
  kOptimal,
  /** No x satisfies A x <= b (the minimum over x of max_i (a_i.x - b_i) exceeds the
  tolerance). x is the point that minimizes that maximum violation. */
  kInfeasible,
  /** The constraints are feasible and c.x is unbounded below on them. x is a feasible point. */
  kUnbounded,
  /** The pivot limit was reached (never seen in practice; reported rather than hidden). */
  kIterationLimit,
};

/** Human-readable name of a status ("optimal", "infeasible", "unbounded", "iteration limit"). */
const char* ToString(LpStatus status);

/** Options for SolveSmallLp(). */
struct LpOptions {
  /** Absolute feasibility and optimality tolerance, in the units of b. With unit-norm rows of A
  (as HPolytope keeps them) it is a distance in metres: an optimal x satisfies
  a_i.x <= b_i + tolerance. Must be positive. */
  double tolerance{1e-9};
  /** Pivot limit; 0 means the default 200 + 20 (m + n). */
  int max_iterations{0};
};

/** Result of SolveSmallLp(). */
struct LpResult {
  LpStatus status{LpStatus::kIterationLimit};
  /** Optimal point (kOptimal), a feasible point (kUnbounded), or the least-violating point
  (kInfeasible). Size n. */
  Eigen::VectorXd x;
  /** c.x at `x`. */
  double objective{0.0};
  /** max_i (a_i.x - b_i) at `x` (-infinity with no constraints). */
  double max_violation{0.0};
  /** Simplex pivots over all phases. */
  int iterations{0};
};

/** Minimizes c.x subject to A x <= b (x free, n = c.size() variables, m = A.rows() constraints).
Solver outcomes (infeasible, unbounded) are returned as statuses.
@throws std::invalid_argument if A is not m x n with b of size m, if n is 0 or larger than
kMaxLpVariables, if any entry is not finite, or if options are invalid. */
[[nodiscard]] LpResult SolveSmallLp(const Eigen::Ref<const Eigen::VectorXd>& c,
                                    const Eigen::Ref<const Eigen::MatrixXd>& A,
                                    const Eigen::Ref<const Eigen::VectorXd>& b,
                                    const LpOptions& options = {});

/** The smallest achievable maximum violation, min over x of max_i (a_i.x - b_i), capped below at
-cap (cap > 0): negative means {A x <= b} has an interior (with unit rows, -value is the radius of
the largest inscribed ball, up to cap), zero means it is flat, positive means it is empty. `x`
receives a minimizer. Always solvable (one LP with n + 1 variables).
@throws std::invalid_argument as SolveSmallLp() (A.cols() from 1 to kMaxLpVariables), or if cap is
not positive and finite. */
[[nodiscard]] double MinimumMaxViolation(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                         const Eigen::Ref<const Eigen::VectorXd>& b, double cap,
                                         Eigen::VectorXd* x = nullptr,
                                         const LpOptions& options = {});

}  // namespace clutterfly::geometry
