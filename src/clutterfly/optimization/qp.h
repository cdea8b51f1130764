#pragma once
/** @file
A convex quadratic program solver of our own: a homogeneous self-dual primal-dual interior point
method with Mehrotra's predictor-corrector, a sparse quasi-definite KKT factorization of our own
(sparse_ldl.h: up-looking LDL' with dynamic regularization and AMD ordering, refined
iteratively) and Ruiz equilibration.

The problem is

    minimize    1/2 x'P x + q'x
    subject to  A x = b,
                l <= G x <= u        (entries of l may be -inf, entries of u +inf),
                C_k x + d_k in Q     for each second-order cone k,

where Q = {(t, v) : t >= ||v||_2}. (The cones make it a conic QP; with none it is a plain QP.)

The homogeneous embedding follows the formulation of Clarabel (Goulart and Chen, "Clarabel: an
interior-point solver for conic programs with quadratic objectives", 2024) restricted to the
zero cone, the nonnegative orthant and second-order cones (Nesterov-Todd scaling, as in
Vandenberghe, "The CVXOPT linear and quadratic cone program solvers", 2010): it returns either an
optimal point or a certificate of primal or dual infeasibility, with no phase one and no big
constants. This module knows nothing of quadrotors. */

#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>

namespace clutterfly::optimization {

/** Column-major sparse matrix used throughout the optimization module. */
using SparseMatrix = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

/** One second-order cone constraint C x + d in {(t, v) : t >= ||v||}: the first row of C x + d
is t, the others v. C has at least one row. */
struct SecondOrderCone {
  SparseMatrix C;
  Eigen::VectorXd d;
};

/** The data of a convex QP (see the file comment). Sizes: P n x n, q n, A m_eq x n, b m_eq,
G m_in x n, l and u m_in. Empty A/b or G/l/u (0 rows) mean no such constraints. */
struct QpProblem {
  /** Symmetric positive semidefinite; both triangles must be stored (P == P' is checked). */
  SparseMatrix P;
  Eigen::VectorXd q;
  SparseMatrix A;
  Eigen::VectorXd b;
  SparseMatrix G;
  /** Lower bounds on G x; -infinity for none. A row with l == u is treated as an equality. */
  Eigen::VectorXd l;
  /** Upper bounds on G x; +infinity for none. */
  Eigen::VectorXd u;
  /** Second-order cone constraints (none for a plain QP). */
  std::vector<SecondOrderCone> cones;
  /** A bound the caller knows on every feasible point: |x_i| <= x_bound for all i, implied by
  the constraints (it is not imposed). +infinity (the default) if none is known. It decides
  when a Farkas certificate proves infeasibility (QpStatus::kPrimalInfeasible): with a finite
  bound, as soon as the certificate excludes every point of the cube |x_i| <= x_bound. */
  double x_bound{std::numeric_limits<double>::infinity()};

  int num_variables() const { return static_cast<int>(q.size()); }
};

/** Outcome of SolveQp(). */
enum class QpStatus {
  kOptimal,           ///< residuals and duality gap within tolerance
  kOptimalInaccurate, ///< stopped early (numerics or iteration limit) at a point that meets
                      ///< the reduced tolerance QpOptions::inaccurate_tolerance
  kPrimalInfeasible,  ///< proven: certificate in QpResult::infeasibility_y / infeasibility_z,
                      ///< checked on the data with rounding-error bounds (see
                      ///< QpResult::infeasibility_radius)
  kDualInfeasible,    ///< unbounded below; direction in QpResult::unbounded_direction
  kCutoff,           ///< the optimum is proven >= QpOptions::cutoff (needs a finite
                      ///< QpProblem::x_bound); the bound in QpResult::dual_objective
  kMaxIterations,     ///< iteration limit reached; x, y, z hold the last iterate
  kNumericalError,    ///< factorization failure or no progress; x, y, z hold the last iterate
};
std::string ToString(QpStatus status);

/** Settings of SolveQp(); every field must be positive where it is a tolerance or a count. */
struct QpOptions {
  /** Iteration limit (>= 1). */
  int max_iterations{100};
  /** Primal and dual residuals must be below tol * (1 + scale of the terms) (infinity norm). */
  double feasibility_tolerance{1e-8};
  /** |primal objective - dual objective| <= tol * max(1, min(|primal|, |dual|)). */
  double gap_tolerance{1e-8};
  /** Relative residual a certificate of infeasibility may have when the problem states no
  x_bound: then kPrimalInfeasible means that no feasible point has ||x||_1 <= 1 /
  (2 infeasibility_tolerance) (5e7 by default; see QpResult::infeasibility_radius). */
  double infeasibility_tolerance{1e-8};
  /** Reduced tolerance (residuals and gap, relative) for kOptimalInaccurate. */
  double inaccurate_tolerance{1e-5};
  /** Ruiz equilibration passes (0 disables scaling). */
  int equilibration_iterations{10};
  /** Static regularization of the KKT matrix after scaling (primal +r, dual -r). */
  double regularization{1e-8};
  /** Iterative refinement steps per KKT solve (>= 0). */
  int refinement_steps{3};
  /** Refinement stops once the residual is below this times max(1, |rhs|) (> 0). 1e-10 is
  100 times below the feasibility tolerance and saved 28 % of the QP work on the forest course
  against 1e-14, which was rarely met; a caller that retries a failed solve can ask for more. */
  double refinement_tolerance{1e-10};
  /** Fraction of the step to the boundary that is taken, in (0, 1). */
  double step_fraction{0.99};
  /** With a finite QpProblem::x_bound: stop with kCutoff as soon as the iterate proves that
  every feasible point costs at least this (a branch-and-bound's incumbent: the node can be
  pruned). The bound is the dual value at the iterate less ||dual residual||_1 * x_bound (for
  feasible x, f(x) >= L(x) >= that, L convex with the iterate's gradient), computed with
  rounding-error bounds as the Farkas check is. +infinity (the default): never. Ignored
  without x_bound. */
  double cutoff{std::numeric_limits<double>::infinity()};
};

/** An initial guess (for example the solution of a closely related problem). Empty vectors are
ignored; a non-empty vector must have the size of the corresponding quantity. The solver moves
the guess into the interior, so any finite values are accepted. */
struct QpWarmStart {
  Eigen::VectorXd x;
  Eigen::VectorXd y;
  Eigen::VectorXd z;
};

/** Solution and diagnostics. Multipliers follow the convention of the Lagrangian
1/2 x'Px + q'x + y'(A x - b) + z'(G x - w) - sum_k w_k'(C_k x + d_k): at optimality
P x + q + A'y + G'z - sum_k C_k'w_k = 0 with z_i >= 0 where the upper bound of row i is active,
z_i <= 0 where the lower bound is, and w_k in Q with w_k'(C_k x + d_k) = 0. */
struct QpResult {
  QpStatus status{QpStatus::kNumericalError};
  Eigen::VectorXd x;
  Eigen::VectorXd y;
  Eigen::VectorXd z;
  /** Multipliers w_k of the cones (one vector per cone). */
  std::vector<Eigen::VectorXd> cone_duals;
  /** 1/2 x'Px + q'x at x (meaningful when optimal). */
  double objective{0.0};
  /** Dual objective -1/2 x'Px - b'y - (support of [l, u] at z) at the returned point: a lower
  bound on the optimum up to the dual residual; min(objective, dual_objective) is the safer
  bound when tolerances are loose. kCutoff: the proven lower bound (>= QpOptions::cutoff). */
  double dual_objective{0.0};
  /** Infinity norms of A x - b and of the violation of l <= G x <= u and of the cones, and of
  the stationarity residual, at the returned point. */
  double primal_residual{0.0};
  double dual_residual{0.0};
  /** |primal - dual objective| at the returned point. */
  double duality_gap{0.0};
  int iterations{0};
  /** kPrimalInfeasible: A'y + G'z - sum C_k'w_k ~ 0 and b'y + u'max(z, 0) - l'max(-z, 0) +
  sum d_k'w_k < 0 with w_k in Q (Farkas). */
  Eigen::VectorXd infeasibility_y;
  Eigen::VectorXd infeasibility_z;
  std::vector<Eigen::VectorXd> infeasibility_cone;
  /** kPrimalInfeasible: what the certificate proves, computed from the problem's data with
  bounds on the rounding errors of every sum (Higham's gamma_n): with r = A'y + G'z - sum
  C_k'w_k and beta = b'y + u'max(z, 0) - l'max(-z, 0) + sum d_k'w_k (< 0), every feasible x
  has r'x <= beta, so no feasible point has max_i |x_i| <= infeasibility_radius =
  -beta / ||r||_1, nor ||x||_1 <= infeasibility_radius_l1 = -beta / ||r||_inf (both with the
  error bounds taken against the certificate). The status is returned only when
  infeasibility_radius >= QpProblem::x_bound or, with no x_bound, when
  infeasibility_radius_l1 >= 1 / (2 infeasibility_tolerance). */
  double infeasibility_radius{0.0};
  double infeasibility_radius_l1{0.0};
  /** kDualInfeasible: d with P d ~ 0, A d ~ 0, G d inside the recession cone of [l, u],
  C_k d in Q and q'd < 0. */
  Eigen::VectorXd unbounded_direction;
  std::string message;
};

/** Solves the QP.
@throws std::invalid_argument if sizes disagree (the message names the field, e.g. "QpProblem.A
has 4 columns; expected 3 (the size of q)"), if any entry is not finite (except infinite l and u
entries of the right sign), if l_i > u_i, if P is not symmetric, if an option is out of range or
if a warm-start vector has the wrong size, or if a cone has no rows, a d of the wrong size or C
with the wrong number of columns.
P must be positive semidefinite; that is not checked (an indefinite P gives kNumericalError or a
wrong status). */
[[nodiscard]] QpResult SolveQp(const QpProblem& problem, const QpOptions& options = {},
                               const QpWarmStart& warm_start = {});

}  // namespace clutterfly::optimization
