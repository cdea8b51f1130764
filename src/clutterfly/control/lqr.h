#pragma once
/** @file
Infinite-horizon LQR through a continuous algebraic Riccati equation (CARE) solver of our own:

  A^T S + S A - S B R^{-1} B^T S + Q = 0,   K = R^{-1} B^T S,   u = -K x.

The stabilizing S is the graph of the stable invariant subspace of the Hamiltonian
H = [A, -B R^{-1} B^T; -Q, -A^T]. It is found with the matrix sign function (Newton iteration
with determinant scaling; Roberts 1971, Byers 1987): the stable subspace is the null space of
sign(H) + I, which gives S by a least-squares solve. S is then polished by Newton-Kleinman
steps (Kleinman 1968), each solving a Lyapunov equation, until the relative residual is below
tolerance. */

#include <Eigen/Core>

namespace clutterfly::control {

/** Options of SolveContinuousAlgebraicRiccati(). */
struct CareOptions {
  /** Sign-function iterations before giving up; > 0. */
  int max_sign_iterations{100};
  /** Relative change (1-norm) at which the sign iteration stops; > 0. */
  double sign_tolerance{1e-12};
  /** Newton-Kleinman polishing steps at most; >= 0. */
  int max_newton_iterations{10};
  /** Target relative residual (ResidualOfCare()); > 0. */
  double residual_tolerance{1e-11};
};

/** Outcome of a CARE solve. */
struct CareResult {
  /** True if S is symmetric, stabilizing (A - B K Hurwitz) and the residual met the target (or
  stopped improving within 1e3 times of it). */
  bool converged{false};
  Eigen::MatrixXd S;
  /** ResidualOfCare() of S. */
  double residual{0.0};
  /** Largest real part of the eigenvalues of A - B R^{-1} B^T S (negative when stabilizing). */
  double closed_loop_max_real{0.0};
  int sign_iterations{0};
  int newton_iterations{0};
};

/** ||A^T S + S A - S B R^-1 B^T S + Q||_F divided by (||Q||_F + ||A^T S + S A||_F +
||S B R^-1 B^T S||_F), so that a value near machine precision means S solves the CARE. */
double ResidualOfCare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                      const Eigen::MatrixXd& R, const Eigen::MatrixXd& S);

/** Solves the CARE for its stabilizing solution. Not stabilizable/detectable pairs give
converged = false (the Hamiltonian has imaginary-axis eigenvalues), not an exception.
@throws std::invalid_argument if sizes disagree (A n x n, B n x m, Q n x n, R m x m), Q is not
symmetric positive semidefinite, R not symmetric positive definite, an entry is not finite, or
an option is out of range. */
CareResult SolveContinuousAlgebraicRiccati(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                           const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                                           const CareOptions& options = {});

/** Solves A^T X + X A + C = 0 (C symmetric) by the Kronecker form; exact for small n (n <= 40).
@throws std::invalid_argument if sizes disagree or n > 40. */
Eigen::MatrixXd SolveContinuousLyapunov(const Eigen::MatrixXd& A, const Eigen::MatrixXd& C);

/** Infinite-horizon LQR. */
struct LqrResult {
  bool converged{false};
  /** m x n gain, u = -K x. */
  Eigen::MatrixXd K;
  /** Cost-to-go matrix. */
  Eigen::MatrixXd S;
  double residual{0.0};
  double closed_loop_max_real{0.0};
};

/** K and S of the infinite-horizon LQR for x' = A x + B u, cost int x^T Q x + u^T R u.
@throws as SolveContinuousAlgebraicRiccati(). */
LqrResult LinearQuadraticRegulator(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                   const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                                   const CareOptions& options = {});

}  // namespace clutterfly::control
