#include "clutterfly/planning/chain_basis.h"

#include <cmath>
#include <random>
#include <stdexcept>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/trajectory/piecewise_polynomial.h"

namespace clutterfly::planning {
namespace {

using ::testing::HasSubstr;

double Horner(const Eigen::VectorXd& c, double s) {
  double v = 0.0;
  for (int k = static_cast<int>(c.size()) - 1; k >= 0; --k) v = v * s + c(k);
  return v;
}

/** order-th derivative (w.r.t. s) of the Bernstein polynomial P at s, through monomials. */
double Derivative(const Eigen::VectorXd& P, int order, double s) {
  const int d = static_cast<int>(P.size()) - 1;
  Eigen::VectorXd m = trajectory::BernsteinToMonomial(d) * P;
  for (int o = 0; o < order; ++o) {
    Eigen::VectorXd dm = Eigen::VectorXd::Zero(std::max<Eigen::Index>(1, m.size() - 1));
    for (int k = 1; k < m.size(); ++k) dm(k - 1) = k * m(k);
    m = dm;
  }
  return Horner(m, s);
}

/** Nodes and weights on [0, 1] by Golub-Welsch (eigenvalues of the Jacobi matrix). */
std::vector<std::pair<double, double>> GaussLegendre16() {
  constexpr int n = 16;
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(n, n);
  for (int i = 1; i < n; ++i) J(i, i - 1) = J(i - 1, i) = i / std::sqrt(4.0 * i * i - 1.0);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(J);
  std::vector<std::pair<double, double>> out;
  for (int i = 0; i < n; ++i) {
    const double x = es.eigenvalues()(i);
    const double w = 2.0 * es.eigenvectors()(0, i) * es.eigenvectors()(0, i);
    out.emplace_back(0.5 * (x + 1.0), 0.5 * w);
  }
  return out;
}

TEST(ChainBasisTest, ContinuityHoldsExactlyToOrderR) {
  std::mt19937 rng(1);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int d : {3, 5, 7}) {
    for (int r = 0; r < d; ++r) {
      const int N = 4;
      ChainBasis basis(N, d, r);
      EXPECT_EQ(basis.num_coefficients(), N * (d + 1) - (N - 1) * (r + 1));
      Eigen::VectorXd c(basis.num_coefficients());
      for (int i = 0; i < c.size(); ++i) c(i) = g(rng);
      std::vector<Eigen::VectorXd> P;
      for (int j = 0; j < N; ++j) {
        P.push_back(basis.piece_map(j) * c.segment(basis.first_coefficient(j), d + 1));
      }
      for (int j = 0; j + 1 < N; ++j) {
        for (int o = 0; o <= r; ++o) {
          const double left = Derivative(P[j], o, 1.0);
          const double right = Derivative(P[j + 1], o, 0.0);
          EXPECT_NEAR(left, right, 1e-9 * (1.0 + std::abs(left))) << d << " " << r << " " << o;
          // The row helper agrees with the monomial computation.
          EXPECT_NEAR(BernsteinDerivativeRow(d, o, true) * P[j], left, 1e-9 * (1.0 + std::abs(left)));
        }
        // Order r+1 generically jumps: the basis is no smaller than the C^r space.
        EXPECT_GT(std::abs(Derivative(P[j], r + 1, 1.0) - Derivative(P[j + 1], r + 1, 0.0)), 1e-6);
      }
    }
  }
}

TEST(ChainBasisTest, PartitionOfUnityAndFullRank) {
  for (int d : {3, 5}) {
    const int N = 6;
    const int r = d - 1;
    ChainBasis basis(N, d, r);
    const Eigen::VectorXd ones = Eigen::VectorXd::Ones(basis.num_coefficients());
    Eigen::MatrixXd stacked = Eigen::MatrixXd::Zero(N * (d + 1), basis.num_coefficients());
    for (int j = 0; j < N; ++j) {
      const Eigen::VectorXd p = basis.piece_map(j) * ones.segment(basis.first_coefficient(j), d + 1);
      EXPECT_LT((p.array() - 1.0).abs().maxCoeff(), 1e-12);
      stacked.block(j * (d + 1), basis.first_coefficient(j), d + 1, d + 1) = basis.piece_map(j);
    }
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(stacked);
    EXPECT_EQ(qr.rank(), basis.num_coefficients());
  }
}

TEST(ChainBasisTest, CostFactorMatchesQuadrature) {
  std::mt19937 rng(2);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int d = 1; d <= 7; ++d) {
    for (int order = 0; order <= d + 1; ++order) {
      Eigen::VectorXd P(d + 1);
      for (int i = 0; i <= d; ++i) P(i) = g(rng);
      const Eigen::MatrixXd R = DerivativeCostFactor(d, order);
      const double factor_value = R.rows() == 0 ? 0.0 : (R * P).squaredNorm();
      // Gauss-Legendre with 16 nodes on [0, 1]: exact for the degree <= 14 integrands here.
      double integral = 0.0;
      for (const auto& [s, w] : GaussLegendre16()) {
        const double v = order > d ? 0.0 : Derivative(P, order, s);
        integral += w * v * v;
      }
      EXPECT_NEAR(factor_value, integral, 1e-8 * (1.0 + integral)) << d << " " << order;
    }
  }
  EXPECT_NEAR(BernsteinGramMatrix(4).sum(), 1.0, 1e-14);
}

TEST(ChainBasisTest, ThrowsOnBadArguments) {
  EXPECT_THAT([] { ChainBasis b(0, 3, 2); },
              testing::ThrowsMessage<std::invalid_argument>(HasSubstr("num_pieces must be >= 1, got 0")));
  EXPECT_THAT([] { ChainBasis b(2, 0, 0); },
              testing::ThrowsMessage<std::invalid_argument>(HasSubstr("degree must be >= 1")));
  EXPECT_THAT([] { ChainBasis b(2, 3, 3); },
              testing::ThrowsMessage<std::invalid_argument>(HasSubstr("continuity_order must be in [0, degree-1] = [0, 2], got 3")));
  EXPECT_THAT([] { (void)BernsteinGramMatrix(-1); },
              testing::ThrowsMessage<std::invalid_argument>(HasSubstr("n must be >= 0")));
  EXPECT_THAT([] { (void)DerivativeCostFactor(-1, 0); },
              testing::ThrowsMessage<std::invalid_argument>(HasSubstr("must be >= 0")));
}

}  // namespace
}  // namespace clutterfly::planning
