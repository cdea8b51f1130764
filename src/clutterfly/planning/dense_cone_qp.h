#pragma once
/** @file
A dense interior point for small conic quadratic programs: the time allocation's trials
(time_allocation.h), which have 30 to 90 variables, 15 to 50 of them left after the breakpoint
equalities, and several hundred inequality rows and small second-order cones.

The problem is optimization::QpProblem's (optimization/qp.h):
    minimize 1/2 x'P x + q'x  subject to  A x = b,  l <= G x <= u,  C_k x + d_k in Q.
The equalities (and rows of G with l == u) are eliminated first: x = x0 + Z y with x0 the
least-norm solution and Z an orthonormal basis of their null space (column-pivoted QR of A').
What is left, minimize 1/2 y'P~y + q~'y subject to h - G~ y in K (K the product of the
nonnegative orthant and the cones), is solved by the primal-dual path-following method of CVXOPT's
coneqp (Vandenberghe, "The CVXOPT linear and quadratic cone program solvers", 2010): infeasible
start, Nesterov-Todd scaling, Mehrotra's predictor-corrector, and the Newton system reduced to the
dense normal matrix P~ + G~' W^-2 G~ of the free variables, factorized by Cholesky. Each linear
row and each cone block is scaled to unit norm and the objective to unit size beforehand.

The sparse homogeneous solver of optimization/qp.h factorizes a KKT matrix of order n + rows at
every iteration; here the matrix has the order of the free variables (about 15 to 50), so an
iteration is one product of the scaled rows with themselves. Unlike that solver it has no
certificate of infeasibility: an infeasible or badly posed problem runs to max_iterations (or
stalls) and is reported kMaxIterations or kNumericalError, never optimal (kOptimalInaccurate
only within inaccurate_tolerance of feasibility and optimality). The time allocation treats
both as an infeasible trial, as it did the sparse solver's unsettled trials, and checks
every accepted chain's control points again in floating point; the plan is then certified and
its limits proven as always (planner.cc), so nothing here is trusted for the guarantee.

Deterministic; allocates per call; prints nothing. */

#include "clutterfly/optimization/qp.h"

namespace clutterfly::planning {

struct DenseConeQpOptions {
  /** Iteration limit (>= 1). */
  int max_iterations{50};
  /** Relative primal and dual residuals (infinity norm, of the scaled problem) at which the
  iterate is optimal, with the gap s'z <= gap_tolerance * max(1, |objective|) (CVXOPT's
  defaults are 1e-7 and 1e-6). */
  double tolerance{1e-8};
  double gap_tolerance{1e-7};
  /** Stopped by max_iterations or by numerics, an iterate within this (residuals and gap, as
  above) is returned kOptimalInaccurate, as optimization::QpOptions::inaccurate_tolerance. */
  double inaccurate_tolerance{1e-5};
  /** Fraction of the step to the cone's boundary taken, in (0, 1). */
  double step_fraction{0.99};
};

/** Solves `problem` (its fields as optimization::SolveQp expects them; validated only as far as
the sizes). Returns QpResult with status kOptimal (x, objective, iterations),
kOptimalInaccurate (stopped short within DenseConeQpOptions::inaccurate_tolerance), kMaxIterations
or kNumericalError (x the last iterate, not to be used), or kPrimalInfeasible only where the
equalities leave no freedom and their solution breaks an inequality; y, z, cone_duals and the
infeasibility fields are left empty.
@throws std::invalid_argument when the sizes disagree (the message names the field). */
[[nodiscard]] optimization::QpResult SolveDenseConeQp(const optimization::QpProblem& problem,
                                                      const DenseConeQpOptions& options = {});

}  // namespace clutterfly::planning
