#pragma once
// Test-only: the maximum-volume inscribed ellipsoid by DSDP (Benson, Ye and Zhang's dual-scaling
// SDP solver, Debian libdsdp-dev), an answer independent of SolveMvie().

#include <string>

#include <Eigen/Core>

namespace clutterfly::regions::testing {

struct DsdpMvieResult {
  /** True if DSDP reported convergence with both problems feasible. */
  bool ok{false};
  std::string message;
  Eigen::Matrix3d C{Eigen::Matrix3d::Zero()};
  Eigen::Vector3d d{Eigen::Vector3d::Zero()};
  /** log det C of the returned C (symmetrized). */
  double log_det{0.0};
  /** DSDP's objective t = (det C)^(1/3) bound: the geometric mean of diag(Z). */
  double geometric_mean{0.0};
};

/** max log det C s.t. ||C a_i|| + a_i.d <= b_i, written as the standard SDP (Ben-Tal and
Nemirovski, "Lectures on Modern Convex Optimization", section 4.2): maximize t subject to
  [[C, Z], [Z^T, diag(Z)]] >= 0 with Z lower triangular      (so det C >= prod diag(Z)),
  t <= (Z00 Z11 Z22 t)^(1/4), as a tower of 2 x 2 blocks:
    [[Z00, s1], [s1, Z11]] >= 0,  [[Z22, s2], [s2, t]] >= 0,  [[s1, t], [t, s2]] >= 0,
  and, for every face, the 4 x 4 arrow block [[(b - a.d) I, C a], [(C a)^T, b - a.d]] >= 0
  (equivalent to ||C a|| <= b - a.d).
At the optimum t^3 = det C. Rows of A need not be normalized. */
DsdpMvieResult SolveMvieWithDsdp(const Eigen::MatrixX3d& A, const Eigen::VectorXd& b,
                                 double gap_tolerance = 1e-10);

}  // namespace clutterfly::regions::testing
