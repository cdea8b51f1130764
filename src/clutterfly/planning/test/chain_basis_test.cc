#include "clutterfly/planning/chain_basis.h"

#include <cmath>
#include <random>
#include <stdexcept>

#include <Eigen/QR>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/testing/test_utils.h"
#include "clutterfly/trajectory/bernstein.h"

namespace clutterfly::planning {
namespace {

using ::testing::HasSubstr;

using clutterfly::testing::Horner;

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

/** Bernstein control points of every piece for standard normal B-spline coefficients. */
std::vector<Eigen::VectorXd> RandomPieces(const ChainBasis& basis, std::mt19937& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::VectorXd c(basis.num_coefficients());
  for (int i = 0; i < c.size(); ++i) c(i) = g(rng);
  std::vector<Eigen::VectorXd> P;
  for (int j = 0; j < basis.num_pieces(); ++j) {
    P.push_back(basis.piece_map(j) * c.segment(basis.first_coefficient(j), basis.degree() + 1));
  }
  return P;
}

TEST(ChainBasisTest, ContinuityHoldsExactlyToOrderR) {
  std::mt19937 rng(1);
  for (int d : {3, 5, 7}) {
    for (int r = 0; r < d; ++r) {
      const int N = 4;
      ChainBasis basis(N, d, r);
      EXPECT_EQ(basis.num_coefficients(), N * (d + 1) - (N - 1) * (r + 1));
      const std::vector<Eigen::VectorXd> P = RandomPieces(basis, rng);
      for (int j = 0; j + 1 < N; ++j) {
        for (int o = 0; o <= r; ++o) {
          const double left = Derivative(P[j], o, 1.0);
          const double right = Derivative(P[j + 1], o, 0.0);
          EXPECT_NEAR(left, right, 1e-9 * (1.0 + std::abs(left))) << d << " " << r << " " << o;
          // The row helper agrees with the monomial computation.
          EXPECT_NEAR(trajectory::BernsteinDerivativeRow(d, o, true) * P[j], left, 1e-9 * (1.0 + std::abs(left)));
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

TEST(ChainBasisTest, DurationsGiveContinuityInPhysicalTime) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(0.2, 3.0);
  for (int d : {3, 5, 7}) {
    const int r = d - 1;
    const int N = 4;
    std::vector<double> T;
    for (int j = 0; j < N; ++j) T.push_back(u(rng));
    ChainBasis basis(N, d, r, T);
    const std::vector<Eigen::VectorXd> P = RandomPieces(basis, rng);
    for (int j = 0; j + 1 < N; ++j) {
      for (int o = 0; o <= r; ++o) {
        // d^o/dt^o = T^-o d^o/ds^o on each side.
        const double left = Derivative(P[j], o, 1.0) / std::pow(T[j], o);
        const double right = Derivative(P[j + 1], o, 0.0) / std::pow(T[j + 1], o);
        EXPECT_NEAR(left, right, 1e-8 * (1.0 + std::abs(left))) << d << " " << j << " " << o;
      }
    }
  }
}

TEST(ChainBasisTest, UnitDurationsAreTheUnitBasisExactly) {
  for (int d : {3, 5}) {
    const ChainBasis unit(5, d, d - 1);
    const ChainBasis ones(5, d, d - 1, std::vector<double>(5, 1.0));
    for (int j = 0; j < 5; ++j) EXPECT_EQ(unit.piece_map(j), ones.piece_map(j));
  }
}

TEST(ChainBasisTest, ThrowsOnBadArguments) {
  EXPECT_THAT([] { ChainBasis b(2, 3, 2, {1.0}); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("durations must be empty or have num_pieces = 2 entries, got 1")));
  EXPECT_THAT([] { ChainBasis b(2, 3, 2, {1.0, -0.5}); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("durations[1] must be positive and finite, got -0.5")));
  EXPECT_THAT([] { ChainBasis b(0, 3, 2); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("num_pieces must be >= 1, got 0")));
  EXPECT_THAT([] { ChainBasis b(2, 0, 0); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("degree must be >= 1")));
  EXPECT_THAT([] { ChainBasis b(2, 3, 3); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("continuity_order must be in [0, degree-1] = [0, 2], got 3")));
}

}  // namespace
}  // namespace clutterfly::planning
