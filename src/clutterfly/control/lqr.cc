#include "clutterfly/control/lqr.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/QR>

namespace clutterfly::control {
namespace {

std::string Size(const Eigen::MatrixXd& M) {
  return std::to_string(M.rows()) + " x " + std::to_string(M.cols());
}

void CheckInputs(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                 const Eigen::MatrixXd& R) {
  const Eigen::Index n = A.rows(), m = B.cols();
  auto fail = [](const std::string& what) {
    throw std::invalid_argument("SolveContinuousAlgebraicRiccati: " + what);
  };
  if (n == 0 || A.cols() != n) fail("A must be square and non-empty, got " + Size(A));
  if (B.rows() != n || m == 0) fail("B must be " + std::to_string(n) + " x m, got " + Size(B));
  if (Q.rows() != n || Q.cols() != n) {
    fail("Q must be " + std::to_string(n) + " x " + std::to_string(n) + ", got " + Size(Q));
  }
  if (R.rows() != m || R.cols() != m) {
    fail("R must be " + std::to_string(m) + " x " + std::to_string(m) + ", got " + Size(R));
  }
  if (!A.allFinite() || !B.allFinite() || !Q.allFinite() || !R.allFinite()) {
    fail("an entry of A, B, Q or R is not finite");
  }
  const double qs = std::max(Q.cwiseAbs().maxCoeff(), 1e-300);
  if ((Q - Q.transpose()).cwiseAbs().maxCoeff() > 1e-10 * qs) fail("Q is not symmetric");
  const double qmin = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(Q).eigenvalues()(0);
  if (qmin < -1e-10 * qs) {
    fail("Q is not positive semidefinite (smallest eigenvalue " + std::to_string(qmin) + ")");
  }
  const double rs = std::max(R.cwiseAbs().maxCoeff(), 1e-300);
  if ((R - R.transpose()).cwiseAbs().maxCoeff() > 1e-10 * rs) fail("R is not symmetric");
  Eigen::LLT<Eigen::MatrixXd> llt(R);
  if (llt.info() != Eigen::Success) fail("R is not positive definite");
}

double MaxRealEigenvalue(const Eigen::MatrixXd& M) {
  const Eigen::VectorXcd ev = M.eigenvalues();
  double worst = -std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < ev.size(); ++i) worst = std::max(worst, ev(i).real());
  return worst;
}

}  // namespace

double ResidualOfCare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                      const Eigen::MatrixXd& R, const Eigen::MatrixXd& S) {
  const Eigen::MatrixXd lin = A.transpose() * S + S * A;
  const Eigen::MatrixXd BtS = B.transpose() * S;
  const Eigen::MatrixXd quad = BtS.transpose() * R.llt().solve(BtS);
  const Eigen::MatrixXd res = lin - quad + Q;
  const double scale = Q.norm() + lin.norm() + quad.norm();
  return scale > 0.0 ? res.norm() / scale : res.norm();
}

Eigen::MatrixXd SolveContinuousLyapunov(const Eigen::MatrixXd& A, const Eigen::MatrixXd& C) {
  const Eigen::Index n = A.rows();
  if (A.cols() != n || C.rows() != n || C.cols() != n) {
    throw std::invalid_argument("SolveContinuousLyapunov: A and C must be n x n, got " + Size(A) +
                                " and " + Size(C));
  }
  if (n > 40) {
    throw std::invalid_argument("SolveContinuousLyapunov: n = " + std::to_string(n) +
                                ": expected n <= 40 (dense Kronecker form)");
  }
  // vec(A^T X + X A) = (I kron A^T + A^T kron I) vec(X).
  const Eigen::Index N = n * n;
  Eigen::MatrixXd L = Eigen::MatrixXd::Zero(N, N);
  for (Eigen::Index j = 0; j < n; ++j) {
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::Index row = i + j * n;  // X(i, j)
      for (Eigen::Index k = 0; k < n; ++k) {
        L(row, k + j * n) += A(k, i);  // (A^T X)(i, j) = sum_k A(k, i) X(k, j)
        L(row, i + k * n) += A(k, j);  // (X A)(i, j) = sum_k X(i, k) A(k, j)
      }
    }
  }
  const Eigen::VectorXd rhs = -Eigen::Map<const Eigen::VectorXd>(C.data(), N);
  const Eigen::VectorXd x = L.partialPivLu().solve(rhs);
  Eigen::MatrixXd X = Eigen::Map<const Eigen::MatrixXd>(x.data(), n, n);
  return 0.5 * (X + X.transpose());
}

CareResult SolveContinuousAlgebraicRiccati(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                           const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                                           const CareOptions& options) {
  CheckInputs(A, B, Q, R);
  if (options.max_sign_iterations <= 0 || !(options.sign_tolerance > 0.0) ||
      options.max_newton_iterations < 0 || !(options.residual_tolerance > 0.0)) {
    std::ostringstream msg;
    msg << "SolveContinuousAlgebraicRiccati: options out of range (max_sign_iterations = "
        << options.max_sign_iterations << " expected > 0, sign_tolerance = "
        << options.sign_tolerance << " expected > 0, max_newton_iterations = "
        << options.max_newton_iterations << " expected >= 0, residual_tolerance = "
        << options.residual_tolerance << " expected > 0)";
    throw std::invalid_argument(msg.str());
  }
  const Eigen::Index n = A.rows();
  const Eigen::LLT<Eigen::MatrixXd> Rllt(R);
  const Eigen::MatrixXd G = B * Rllt.solve(B.transpose());  // B R^-1 B^T
  CareResult result;

  // Matrix sign function of the Hamiltonian.
  Eigen::MatrixXd Z(2 * n, 2 * n);
  Z << A, -G, -Q, -A.transpose();
  bool sign_ok = false;
  bool scaling = true;  // determinant scaling speeds up the start, hinders the quadratic finish
  for (int it = 0; it < options.max_sign_iterations; ++it) {
    result.sign_iterations = it + 1;
    Eigen::PartialPivLU<Eigen::MatrixXd> lu(Z);
    double log_det = 0.0;
    const Eigen::MatrixXd& U = lu.matrixLU();
    for (Eigen::Index i = 0; i < 2 * n; ++i) log_det += std::log(std::abs(U(i, i)));
    if (!std::isfinite(log_det)) break;  // singular: eigenvalue on the imaginary axis
    const double c = scaling ? std::exp(-log_det / static_cast<double>(2 * n)) : 1.0;
    const Eigen::MatrixXd Zinv = lu.inverse();
    const Eigen::MatrixXd Znew = 0.5 * (c * Z + Zinv / c);
    if (!Znew.allFinite()) break;
    const double change = (Znew - Z).cwiseAbs().colwise().sum().maxCoeff();
    const double size = Znew.cwiseAbs().colwise().sum().maxCoeff();
    Z = Znew;
    if (change < 1e-2 * size) scaling = false;
    if (change <= options.sign_tolerance * size) {
      sign_ok = true;
      break;
    }
  }
  if (!sign_ok) {
    result.converged = false;
    result.S = Eigen::MatrixXd::Zero(n, n);
    result.residual = std::numeric_limits<double>::infinity();
    result.closed_loop_max_real = std::numeric_limits<double>::infinity();
    return result;
  }
  // (sign(H) + I) [I; S] = 0.
  Eigen::MatrixXd W = Z;
  W.diagonal().array() += 1.0;
  Eigen::MatrixXd lhs(2 * n, n), rhs(2 * n, n);
  lhs << W.topRightCorner(n, n), W.bottomRightCorner(n, n);
  rhs << -W.topLeftCorner(n, n), -W.bottomLeftCorner(n, n);
  Eigen::MatrixXd S = lhs.colPivHouseholderQr().solve(rhs);
  S = 0.5 * (S + S.transpose());

  // Newton-Kleinman polishing.
  double residual = ResidualOfCare(A, B, Q, R, S);
  for (int it = 0; it < options.max_newton_iterations && residual > options.residual_tolerance;
       ++it) {
    const Eigen::MatrixXd K = Rllt.solve(B.transpose() * S);
    const Eigen::MatrixXd Ak = A - B * K;
    if (MaxRealEigenvalue(Ak) >= 0.0) break;
    const Eigen::MatrixXd C = Q + K.transpose() * R * K;
    const Eigen::MatrixXd Snew = SolveContinuousLyapunov(Ak, C);
    const double r_new = ResidualOfCare(A, B, Q, R, Snew);
    result.newton_iterations = it + 1;
    if (!(r_new < residual)) break;
    S = Snew;
    residual = r_new;
  }
  result.S = S;
  result.residual = residual;
  result.closed_loop_max_real = MaxRealEigenvalue(A - G * S);
  result.converged = S.allFinite() && result.closed_loop_max_real < 0.0 &&
                     residual <= 1e3 * options.residual_tolerance;
  return result;
}

LqrResult LinearQuadraticRegulator(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                   const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                                   const CareOptions& options) {
  const CareResult care = SolveContinuousAlgebraicRiccati(A, B, Q, R, options);
  LqrResult out;
  out.converged = care.converged;
  out.S = care.S;
  out.K = R.llt().solve(B.transpose() * care.S);
  out.residual = care.residual;
  out.closed_loop_max_real = care.closed_loop_max_real;
  return out;
}

}  // namespace clutterfly::control
