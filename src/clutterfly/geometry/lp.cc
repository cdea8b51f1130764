#include "clutterfly/geometry/lp.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/LU>

namespace clutterfly::geometry {
namespace {

// Basis matrices have at most kMaxLpVariables + 1 rows (MinimumMaxViolation adds one variable);
// fixed maximum sizes keep the factorizations off the heap.
constexpr int kMaxCore = kMaxLpVariables + 1;
using SmallMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxCore, kMaxCore>;
using SmallVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxCore, 1>;

// Consecutive degenerate pivots after which pricing switches to Bland's rule (no cycling).
constexpr int kBlandAfter = 12;
// Entries of B^{-1} a_q below this (relative to the largest) are treated as zero in ratio tests.
constexpr double kRelativePivotTolerance = 1e-10;

enum class CoreStatus { kOptimal, kDualInfeasible, kDualUnbounded, kIterationLimit };

struct CoreResult {
  CoreStatus status{CoreStatus::kIterationLimit};
  Eigen::VectorXd x;
  int iterations{0};
};

// Two-phase revised simplex on the dual  min b.y  s.t.  S A^T y = -S c, y >= 0, where the
// diagonal sign matrix S makes the right-hand side non-negative. Artificial variable k is the
// unit column e_k. Structural column j is S a_j, artificial column m + k is e_k.
CoreResult SolveCore(const Eigen::Ref<const Eigen::VectorXd>& c,
                     const Eigen::Ref<const Eigen::MatrixXd>& A,
                     const Eigen::Ref<const Eigen::VectorXd>& b, double tol, int max_iterations) {
  const int m = static_cast<int>(A.rows());
  const int n = static_cast<int>(c.size());
  SmallVector s(n), r(n);
  for (int k = 0; k < n; ++k) {
    s[k] = c[k] > 0 ? -1.0 : 1.0;
    r[k] = -c[k] * s[k];
  }
  std::vector<int> basis(n);
  std::vector<char> in_basis(m + n, 0);
  for (int k = 0; k < n; ++k) {
    basis[k] = m + k;
    in_basis[m + k] = 1;
  }
  auto column = [&](int id, auto&& col) {
    if (id < m) {
      col = s.cwiseProduct(A.row(id).transpose());
    } else {
      col.setZero();
      col[id - m] = 1.0;
    }
  };

  CoreResult result;
  Eigen::VectorXd reduced(m);
  SmallMatrix B(n, n);
  SmallVector yB(n), costB(n), pi(n), w(n), col(n);
  Eigen::VectorXd x(n);
  const double c_scale = 1.0 + c.cwiseAbs().sum();
  int phase = 1;
  int degenerate_run = 0;
  while (true) {
    for (int k = 0; k < n; ++k) column(basis[k], B.col(k));
    const Eigen::PartialPivLU<SmallMatrix> lu(B);
    yB = lu.solve(r);
    for (int k = 0; k < n; ++k) {
      const int id = basis[k];
      costB[k] = phase == 1 ? (id >= m ? 1.0 : 0.0) : (id >= m ? 0.0 : b[id]);
    }
    pi = lu.transpose().solve(costB);
    x = s.cwiseProduct(pi);
    // Reduced cost of structural j: cost_j - pi.(S a_j) = cost_j - a_j.x.
    if (phase == 1) {
      reduced.noalias() = -A * x;
    } else {
      reduced = b;
      reduced.noalias() -= A * x;
    }

    const bool bland = degenerate_run >= kBlandAfter;
    int entering = -1;
    double best = -tol;
    for (int j = 0; j < m; ++j) {
      if (in_basis[j] || reduced[j] >= -tol) continue;
      if (bland) {
        entering = j;
        break;
      }
      if (reduced[j] < best) {
        best = reduced[j];
        entering = j;
      }
    }
    if (phase == 1 && (entering < 0 || !bland)) {
      for (int k = 0; k < n; ++k) {
        if (in_basis[m + k]) continue;
        const double dk = 1.0 - pi[k];
        if (dk < best) {
          best = dk;
          entering = m + k;
          if (bland) break;
        }
      }
    }

    if (entering < 0) {
      if (phase == 2) {
        result.status = CoreStatus::kOptimal;
        result.x = x;
        return result;
      }
      double infeasibility = 0.0;
      for (int k = 0; k < n; ++k) {
        if (basis[k] >= m) infeasibility += std::max(yB[k], 0.0);
      }
      if (infeasibility > tol * c_scale) {
        result.status = CoreStatus::kDualInfeasible;
        return result;
      }
      // Drive artificial variables (at zero) out of the basis where a structural column can
      // replace them; those that remain sit on redundant rows and never move again.
      for (int k = 0; k < n; ++k) {
        if (basis[k] < m) continue;
        for (int kk = 0; kk < n; ++kk) column(basis[kk], B.col(kk));
        const Eigen::PartialPivLU<SmallMatrix> lu_k(B);
        SmallVector ek = SmallVector::Zero(n);
        ek[k] = 1.0;
        const SmallVector rho = lu_k.transpose().solve(ek);
        // (B^{-1} S a_j)_k = rho.(S a_j) = a_j.(S rho) for every structural j at once.
        reduced.noalias() = A * s.cwiseProduct(rho);
        int best_j = -1;
        double best_abs = 1e-9;
        for (int j = 0; j < m; ++j) {
          if (!in_basis[j] && std::abs(reduced[j]) > best_abs) {
            best_abs = std::abs(reduced[j]);
            best_j = j;
          }
        }
        if (best_j >= 0) {
          in_basis[basis[k]] = 0;
          basis[k] = best_j;
          in_basis[best_j] = 1;
        }
      }
      phase = 2;
      degenerate_run = 0;
      continue;
    }

    column(entering, col);
    w = lu.solve(col);
    const double w_scale = std::max(1.0, w.cwiseAbs().maxCoeff());
    int leaving = -1;
    double best_ratio = std::numeric_limits<double>::infinity();
    for (int k = 0; k < n; ++k) {
      if (w[k] <= kRelativePivotTolerance * w_scale) continue;
      const double ratio = std::max(yB[k], 0.0) / w[k];
      bool take = false;
      if (leaving < 0 || ratio < best_ratio - 1e-14 * (1.0 + best_ratio)) {
        take = true;
      } else if (ratio <= best_ratio + 1e-14 * (1.0 + best_ratio)) {
        take = bland ? basis[k] < basis[leaving] : w[k] > w[leaving];
      }
      if (take) {
        leaving = k;
        best_ratio = ratio;
      }
    }
    if (leaving < 0) {
      // Phase 1 is bounded below by zero, so a ray there can only be round-off.
      result.status =
          phase == 2 ? CoreStatus::kDualUnbounded : CoreStatus::kIterationLimit;
      result.x = x;
      return result;
    }
    degenerate_run = best_ratio <= 1e-13 ? degenerate_run + 1 : 0;
    in_basis[basis[leaving]] = 0;
    basis[leaving] = entering;
    in_basis[entering] = 1;
    if (++result.iterations > max_iterations) {
      result.status = CoreStatus::kIterationLimit;
      result.x = x;
      return result;
    }
  }
}

void CheckInputs(const Eigen::Ref<const Eigen::MatrixXd>& A,
                 const Eigen::Ref<const Eigen::VectorXd>& b, const LpOptions& options,
                 const char* what) {
  if (A.rows() != b.size()) {
    throw std::invalid_argument(std::string(what) + ": A has " + std::to_string(A.rows()) +
                                " rows but b has " + std::to_string(b.size()) +
                                " entries; expected equal");
  }
  if (!A.allFinite() || !b.allFinite()) {
    throw std::invalid_argument(std::string(what) + ": A and b must be finite");
  }
  if (!(options.tolerance > 0.0) || !std::isfinite(options.tolerance)) {
    throw std::invalid_argument(std::string(what) + ": options.tolerance is " +
                                std::to_string(options.tolerance) + "; expected > 0");
  }
  if (options.max_iterations < 0) {
    throw std::invalid_argument(std::string(what) + ": options.max_iterations is " +
                                std::to_string(options.max_iterations) + "; expected >= 0");
  }
}

int IterationLimit(const LpOptions& options, Eigen::Index m, Eigen::Index n) {
  return options.max_iterations > 0 ? options.max_iterations
                                     : static_cast<int>(200 + 20 * (m + n));
}

double MaxViolationAt(const Eigen::Ref<const Eigen::MatrixXd>& A,
                      const Eigen::Ref<const Eigen::VectorXd>& b, const Eigen::VectorXd& x) {
  if (A.rows() == 0) return -std::numeric_limits<double>::infinity();
  return (A * x - b).maxCoeff();
}

double MinimumMaxViolationUnchecked(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                    const Eigen::Ref<const Eigen::VectorXd>& b, double cap,
                                    Eigen::VectorXd* x, const LpOptions& options,
                                    int* iterations) {
  const Eigen::Index m = A.rows();
  const Eigen::Index n = A.cols();
  // min t  s.t.  a_i.x - t <= b_i,  -t <= cap. Its dual always has the feasible point y0 = 1.
  Eigen::MatrixXd A_aug(m + 1, n + 1);
  A_aug.topLeftCorner(m, n) = A;
  A_aug.topRightCorner(m, 1).setConstant(-1.0);
  A_aug.bottomLeftCorner(1, n).setZero();
  A_aug(m, n) = -1.0;
  Eigen::VectorXd b_aug(m + 1);
  b_aug.head(m) = b;
  b_aug[m] = cap;
  Eigen::VectorXd c_aug = Eigen::VectorXd::Zero(n + 1);
  c_aug[n] = 1.0;
  const CoreResult core =
      SolveCore(c_aug, A_aug, b_aug, options.tolerance, IterationLimit(options, m + 1, n + 1));
  if (iterations != nullptr) *iterations += core.iterations;
  Eigen::VectorXd xt = core.x.size() == n + 1 ? core.x : Eigen::VectorXd::Zero(n + 1);
  if (x != nullptr) *x = xt.head(n);
  // Report the violation actually attained (exact for the returned point).
  return std::max(MaxViolationAt(A, b, xt.head(n)), -cap);
}

}  // namespace

const char* ToString(LpStatus status) {
  switch (status) {
    case LpStatus::kOptimal:
      return "optimal";
    case LpStatus::kInfeasible:
      return "infeasible";
    case LpStatus::kUnbounded:
      return "unbounded";
    case LpStatus::kIterationLimit:
      return "iteration limit";
  }
  return "unknown";
}

LpResult SolveSmallLp(const Eigen::Ref<const Eigen::VectorXd>& c,
                      const Eigen::Ref<const Eigen::MatrixXd>& A,
                      const Eigen::Ref<const Eigen::VectorXd>& b, const LpOptions& options) {
  const Eigen::Index n = c.size();
  if (n < 1 || n > kMaxLpVariables) {
    throw std::invalid_argument("SolveSmallLp: " + std::to_string(n) +
                                " variables; expected 1 to " + std::to_string(kMaxLpVariables));
  }
  if (A.cols() != n) {
    throw std::invalid_argument("SolveSmallLp: A has " + std::to_string(A.cols()) +
                                " columns but c has " + std::to_string(n) +
                                " entries; expected equal");
  }
  if (!c.allFinite()) throw std::invalid_argument("SolveSmallLp: c must be finite");
  CheckInputs(A, b, options, "SolveSmallLp");

  LpResult result;
  const CoreResult core =
      SolveCore(c, A, b, options.tolerance, IterationLimit(options, A.rows(), n));
  result.iterations = core.iterations;
  if (core.status == CoreStatus::kOptimal) {
    result.status = LpStatus::kOptimal;
    result.x = core.x;
  } else if (core.status == CoreStatus::kIterationLimit) {
    result.status = LpStatus::kIterationLimit;
    result.x = core.x.size() == n ? core.x : Eigen::VectorXd::Zero(n);
  } else {
    // The dual is unbounded (primal infeasible) or infeasible (primal infeasible or unbounded):
    // one always-solvable LP on the violation decides and gives the point to report.
    Eigen::VectorXd x;
    const double violation = MinimumMaxViolationUnchecked(A, b, 1.0, &x, options,
                                                          &result.iterations);
    result.x = x;
    if (violation > options.tolerance) {
      result.status = LpStatus::kInfeasible;
    } else {
      result.status =
          core.status == CoreStatus::kDualInfeasible ? LpStatus::kUnbounded : LpStatus::kInfeasible;
    }
  }
  result.objective = c.dot(result.x);
  result.max_violation = MaxViolationAt(A, b, result.x);
  return result;
}

double MinimumMaxViolation(const Eigen::Ref<const Eigen::MatrixXd>& A,
                           const Eigen::Ref<const Eigen::VectorXd>& b, double cap,
                           Eigen::VectorXd* x, const LpOptions& options) {
  if (A.cols() < 1 || A.cols() > kMaxLpVariables) {
    throw std::invalid_argument("MinimumMaxViolation: " + std::to_string(A.cols()) +
                                " variables; expected 1 to " + std::to_string(kMaxLpVariables));
  }
  if (!(cap > 0.0) || !std::isfinite(cap)) {
    throw std::invalid_argument("MinimumMaxViolation: cap is " + std::to_string(cap) +
                                "; expected a finite value > 0");
  }
  CheckInputs(A, b, options, "MinimumMaxViolation");
  return MinimumMaxViolationUnchecked(A, b, cap, x, options, nullptr);
}

}  // namespace clutterfly::geometry
