#include "clutterfly/optimization/sparse_ldl.h"

#include <random>
#include <stdexcept>
#include <string>

#include <Eigen/Dense>
#include <gtest/gtest.h>

namespace clutterfly::optimization {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

/** A random sparse quasi-definite matrix [H A'; A -D] with H positive definite, D positive. */
MatrixXd RandomQuasiDefinite(std::mt19937& rng, int n, int m, double density) {
  std::normal_distribution<double> N(0, 1);
  std::uniform_real_distribution<double> U(0, 1);
  MatrixXd L = MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      if (U(rng) < density) L(i, j) = N(rng);
  MatrixXd H = L * L.transpose() + MatrixXd::Identity(n, n);
  MatrixXd A = MatrixXd::Zero(m, n);
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < n; ++j)
      if (U(rng) < density) A(i, j) = N(rng);
  MatrixXd K = MatrixXd::Zero(n + m, n + m);
  K.topLeftCorner(n, n) = H;
  K.topRightCorner(n, m) = A.transpose();
  K.bottomLeftCorner(m, n) = A;
  K.bottomRightCorner(m, m) = -0.1 * MatrixXd::Identity(m, m);
  return K;
}

TEST(QuasiDefiniteLdlTest, SolvesLikeDenseLu) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 10; ++trial) {
    const int n = 30, m = 12;
    const MatrixXd K = RandomQuasiDefinite(rng, n, m, 0.1);
    const Eigen::SparseMatrix<double> S = K.sparseView();
    Eigen::VectorXi signs = Eigen::VectorXi::Ones(n + m);
    signs.tail(m).setConstant(-1);
    QuasiDefiniteLdl ldl;
    ldl.Analyze(S);
    EXPECT_EQ(ldl.Factorize(S, signs, 1e-13, 1e-7), 0);
    std::normal_distribution<double> N(0, 1);
    VectorXd b(n + m);
    for (int i = 0; i < n + m; ++i) b[i] = N(rng);
    VectorXd x = b;
    ldl.Solve(x);
    const VectorXd ref = K.fullPivLu().solve(b);
    EXPECT_LE((x - ref).cwiseAbs().maxCoeff(), 1e-9 * std::max(1.0, ref.cwiseAbs().maxCoeff()));
  }
}

TEST(QuasiDefiniteLdlTest, ReplacesWrongSignPivotsAndCountsThem) {
  // diag(1, 0) with expected signs (+, -): the zero pivot is replaced by -delta.
  Eigen::SparseMatrix<double> P(2, 2);  // with an explicit zero on the diagonal
  P.insert(0, 0) = 1.0;
  P.insert(1, 1) = 0.0;
  P.makeCompressed();
  QuasiDefiniteLdl ldl;
  ldl.Analyze(P);
  Eigen::VectorXi signs(2);
  signs << 1, -1;
  EXPECT_EQ(ldl.Factorize(P, signs, 1e-13, 1e-3), 1);
  VectorXd b(2);
  b << 2, 1;
  ldl.Solve(b);
  EXPECT_NEAR(b[0], 2.0, 1e-12);
  EXPECT_NEAR(b[1], -1e3, 1e-6);
}

TEST(QuasiDefiniteLdlTest, ThrowsOnMisuse) {
  QuasiDefiniteLdl ldl;
  Eigen::SparseMatrix<double> R(2, 3);
  try {
    ldl.Analyze(R);
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("the matrix is 2x3; expected a square matrix"),
              std::string::npos);
  }
  Eigen::SparseMatrix<double> I(2, 2);
  I.setIdentity();
  try {
    (void)ldl.Factorize(I, Eigen::VectorXi::Ones(2), 1e-13, 1e-7);
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("call Analyze() first"), std::string::npos);
  }
  ldl.Analyze(I);
  try {
    (void)ldl.Factorize(I, Eigen::VectorXi::Ones(3), 1e-13, 1e-7);
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("expected a 2x2 matrix and as many signs"),
              std::string::npos);
  }
  // A matrix with another pattern (here one more nonzero) than the analyzed one.
  Eigen::SparseMatrix<double> J(2, 2);
  J.insert(0, 0) = 2.0;
  J.insert(1, 0) = 0.5;
  J.insert(0, 1) = 0.5;
  J.insert(1, 1) = 2.0;
  J.makeCompressed();
  try {
    (void)ldl.Factorize(J, Eigen::VectorXi::Ones(2), 1e-13, 1e-7);
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("does not have the analyzed pattern (4 nonzeros; "
                                         "analyzed 2)"),
              std::string::npos);
  }
}

TEST(QuasiDefiniteLdlTest, RefactorizesNewValuesOnTheAnalyzedPattern) {
  // As an interior point method does: one Analyze(), then factorizations of matrices with the
  // same pattern and other values (here the -D block changes by orders of magnitude, as the
  // barrier's does). Each solve is checked against a dense LU of that matrix.
  std::mt19937 rng(11);
  std::normal_distribution<double> N(0, 1);
  const int n = 40, m = 25;
  const MatrixXd K0 = RandomQuasiDefinite(rng, n, m, 0.08);
  Eigen::VectorXi signs = Eigen::VectorXi::Ones(n + m);
  signs.tail(m).setConstant(-1);
  QuasiDefiniteLdl ldl;
  ldl.Analyze(K0.sparseView());
  for (int trial = 0; trial < 6; ++trial) {
    MatrixXd K = K0;
    for (int i = 0; i < m; ++i) K(n + i, n + i) = -std::pow(10.0, -4 + trial + N(rng));
    const Eigen::SparseMatrix<double> S = K0.sparseView();
    Eigen::SparseMatrix<double> T = S;  // the analyzed pattern, K's values
    for (int k = 0; k < T.outerSize(); ++k) {
      for (Eigen::SparseMatrix<double>::InnerIterator it(T, k); it; ++it) {
        it.valueRef() = K(it.row(), it.col());
      }
    }
    EXPECT_EQ(ldl.Factorize(T, signs, 1e-13, 1e-7), 0);
    VectorXd b(n + m);
    for (int i = 0; i < n + m; ++i) b[i] = N(rng);
    VectorXd x = b;
    ldl.Solve(x);
    const VectorXd ref = K.fullPivLu().solve(b);
    EXPECT_LE((x - ref).cwiseAbs().maxCoeff(), 1e-8 * std::max(1.0, ref.cwiseAbs().maxCoeff()))
        << "trial " << trial;
  }
}

TEST(QuasiDefiniteLdlTest, TwoRightHandSidesEqualTwoSolvesBitForBit) {
  std::mt19937 rng(7);
  std::normal_distribution<double> N(0, 1);
  for (int trial = 0; trial < 5; ++trial) {
    const int n = 35, m = 20;
    const MatrixXd K = RandomQuasiDefinite(rng, n, m, 0.1);
    const Eigen::SparseMatrix<double> S = K.sparseView();
    Eigen::VectorXi signs = Eigen::VectorXi::Ones(n + m);
    signs.tail(m).setConstant(-1);
    QuasiDefiniteLdl ldl;
    ldl.Analyze(S);
    ASSERT_GE(ldl.Factorize(S, signs, 1e-13, 1e-7), 0);
    VectorXd a(n + m), b(n + m);
    for (int i = 0; i < n + m; ++i) {
      a[i] = N(rng);
      b[i] = 1e6 * N(rng);
    }
    VectorXd a1 = a, b1 = b, a2 = a, b2 = b;
    ldl.Solve(a1);
    ldl.Solve(b1);
    ldl.Solve(a2, b2);
    for (int i = 0; i < n + m; ++i) {
      EXPECT_EQ(a1[i], a2[i]) << "trial " << trial << " entry " << i;
      EXPECT_EQ(b1[i], b2[i]) << "trial " << trial << " entry " << i;
    }
    // And both solve the system (dense LU as the reference).
    const Eigen::FullPivLU<MatrixXd> lu(K);
    const VectorXd ra = lu.solve(a), rb = lu.solve(b);
    EXPECT_LE((a2 - ra).cwiseAbs().maxCoeff(), 1e-9 * std::max(1.0, ra.cwiseAbs().maxCoeff()));
    EXPECT_LE((b2 - rb).cwiseAbs().maxCoeff(), 1e-9 * std::max(1.0, rb.cwiseAbs().maxCoeff()));
  }
}

}  // namespace
}  // namespace clutterfly::optimization
