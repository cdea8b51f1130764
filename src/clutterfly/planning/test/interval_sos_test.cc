#include "clutterfly/planning/interval_sos.h"

#include <cmath>
#include <random>
#include <stdexcept>

#include <Eigen/Eigenvalues>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/testing/test_utils.h"
#include "clutterfly/trajectory/bernstein.h"

namespace clutterfly::planning {
namespace {

using ::testing::HasSubstr;

using clutterfly::testing::Horner;

double EvalBernstein(const Eigen::VectorXd& b, double s) {
  const int d = static_cast<int>(b.size()) - 1;
  return Horner(trajectory::BernsteinToMonomial(d) * b, s);
}

/** Value of v(s)' G v(s) for the Bernstein basis v of degree h, computed independently. */
double GramValue(const Eigen::MatrixXd& G, double s) {
  const int h = static_cast<int>(G.rows()) - 1;
  Eigen::VectorXd v(h + 1);
  for (int i = 0; i <= h; ++i) {
    v(i) = trajectory::Binomial(h, i) * std::pow(s, i) * std::pow(1.0 - s, h - i);
  }
  return v.dot(G * v);
}

Eigen::MatrixXd RandomPsd(int n, std::mt19937& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixXd a(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) a(i, j) = g(rng);
  }
  return a * a.transpose();
}

TEST(IntervalSosBasisTest, SizesFollowThePaper) {
  // d = 3: two 2x2 blocks, 2 free parameters; d = 5: two 3x3 blocks, 6 free parameters.
  IntervalSosBasis b3(3);
  EXPECT_EQ(b3.sigma1_size(), 2);
  EXPECT_EQ(b3.sigma2_size(), 2);
  EXPECT_EQ(b3.num_free_parameters(), 2);
  IntervalSosBasis b5(5);
  EXPECT_EQ(b5.sigma1_size(), 3);
  EXPECT_EQ(b5.sigma2_size(), 3);
  EXPECT_EQ(b5.num_free_parameters(), 6);
  IntervalSosBasis b4(4);  // sigma1 degree 4 (3x3), sigma2 degree 2 (2x2)
  EXPECT_EQ(b4.sigma1_size(), 3);
  EXPECT_EQ(b4.sigma2_size(), 2);
  IntervalSosBasis b0(0);
  EXPECT_EQ(b0.sigma1_size(), 1);
  EXPECT_EQ(b0.sigma2_size(), 0);
}

TEST(IntervalSosBasisTest, CoefficientMapMatchesDirectEvaluation) {
  std::mt19937 rng(1);
  for (int d = 0; d <= 7; ++d) {
    IntervalSosBasis basis(d);
    const Eigen::MatrixXd g1 = RandomPsd(basis.sigma1_size(), rng);
    const Eigen::MatrixXd g2 = RandomPsd(basis.sigma2_size(), rng);
    const Eigen::VectorXd c = basis.Coefficients(g1, g2);
    for (double s : {0.0, 0.13, 0.5, 0.77, 1.0}) {
      double direct = 0.0;
      if (d % 2 == 1) {
        direct = s * GramValue(g1, s) + (1.0 - s) * GramValue(g2, s);
      } else {
        direct = GramValue(g1, s) + (d >= 2 ? s * (1.0 - s) * GramValue(g2, s) : 0.0);
      }
      EXPECT_NEAR(EvalBernstein(c, s), direct, 1e-10 * (1.0 + std::abs(direct)))
          << "d = " << d << ", s = " << s;
    }
    // T T^+ = I and T K = 0, K orthonormal.
    const Eigen::MatrixXd& T = basis.coefficient_map();
    EXPECT_LT((T * basis.particular_map() - Eigen::MatrixXd::Identity(d + 1, d + 1)).norm(), 1e-12);
    if (basis.num_free_parameters() > 0) {
      EXPECT_LT((T * basis.null_space()).norm(), 1e-12);
      const Eigen::MatrixXd& K = basis.null_space();
      EXPECT_LT((K.transpose() * K - Eigen::MatrixXd::Identity(K.cols(), K.cols())).norm(), 1e-12);
    }
  }
}

TEST(IntervalSosTest, SosMinimumEqualsExactMinimum) {
  // Markov-Lukacs: the SOS bound on [0, 1] is exact for univariate polynomials.
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int trial = 0; trial < 40; ++trial) {
    const int d = trial % 8;
    Eigen::VectorXd b(d + 1);
    for (int k = 0; k <= d; ++k) b(k) = g(rng);
    const SosMinimumResult sos = SosMinimumOnUnitInterval(b);
    ASSERT_EQ(sos.status, optimization::SdpStatus::kOptimal) << "trial " << trial;
    const double exact = trajectory::ExactMinimumOnUnitInterval(b).value;
    // CSDP relative gap 1e-8 on O(1) data.
    EXPECT_NEAR(sos.value, exact, 1e-6 * (1.0 + std::abs(exact))) << "trial " << trial << " d " << d;
    // The certificate reproduces q - gamma.
    IntervalSosBasis basis(d);
    const Eigen::VectorXd rebuilt = basis.Coefficients(sos.gram1, sos.gram2);
    EXPECT_LT((rebuilt - (b.array() - sos.value).matrix()).cwiseAbs().maxCoeff(), 1e-6);
  }
}

/** Feasibility of "q >= margin on [0, 1]" through AddIntervalNonnegativity. */
optimization::SdpStatus CertifyNonnegative(const Eigen::VectorXd& b) {
  const int d = static_cast<int>(b.size()) - 1;
  IntervalSosBasis basis(d);
  optimization::SdpProblem p;
  std::vector<optimization::AffineExpr> coeffs;
  for (int k = 0; k <= d; ++k) coeffs.emplace_back(b(k));
  AddIntervalNonnegativity(&p, basis, coeffs);
  return p.Solve().status;
}

TEST(IntervalSosTest, NonnegativeCertifiedNegativeRejected) {
  // Polynomials positive on [0, 1] although some Bernstein coefficients are negative, and
  // polynomials with a dip below zero inside (0, 1): the certificate must separate them.
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(0.1, 0.9);
  int separated = 0;
  for (int trial = 0; trial < 24; ++trial) {
    const int d = 3 + trial % 4;  // 3..6
    const double r = u(rng);
    // q(s) = (s - r)^2 * w(s) + c with w > 0: minimum near r equals c.
    for (double c : {0.02, -0.02}) {
      Eigen::VectorXd mono = Eigen::VectorXd::Zero(d + 1);
      mono(0) = r * r;
      mono(1) = -2.0 * r;
      mono(2) = 1.0;
      // times (1 + s^(d-2)) keeps degree d, positive on [0, 1]
      Eigen::VectorXd w = Eigen::VectorXd::Zero(d + 1);
      w(0) = 1.0;
      w(d - 2) += 1.0;
      Eigen::VectorXd prod = Eigen::VectorXd::Zero(d + 1);
      for (int i = 0; i <= 2; ++i) {
        for (int j = 0; j + i <= d; ++j) prod(i + j) += mono(i) * w(j);
      }
      prod(0) += c;
      const Eigen::VectorXd bern = trajectory::MonomialToBernstein(d) * prod;
      const double exact = trajectory::ExactMinimumOnUnitInterval(bern).value;
      const optimization::SdpStatus st = CertifyNonnegative(bern);
      if (exact > 0) {
        EXPECT_EQ(st, optimization::SdpStatus::kOptimal) << "d " << d << " exact min " << exact;
        if (bern.minCoeff() < 0) ++separated;
      } else {
        EXPECT_EQ(st, optimization::SdpStatus::kInfeasible) << "d " << d << " exact min " << exact;
      }
    }
  }
  // Some of the positive cases are not provable by Bernstein coefficients alone.
  EXPECT_GT(separated, 0);
}

TEST(IntervalSosTest, ThrowsOnBadInput) {
  EXPECT_THAT([] { IntervalSosBasis b(-1); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("degree must be in [0, 20]")));
  EXPECT_THAT([] { IntervalSosBasis b(21); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("got 21")));
  IntervalSosBasis b3(3);
  EXPECT_THAT([&] { (void)b3.Coefficients(Eigen::MatrixXd::Zero(3, 3), Eigen::MatrixXd::Zero(2, 2)); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("sizes 2 and 2")));
  optimization::SdpProblem p;
  EXPECT_THAT([&] { AddIntervalNonnegativity(&p, b3, std::vector<optimization::AffineExpr>(3)); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("expected 4")));
  EXPECT_THAT([] { (void)SosMinimumOnUnitInterval(Eigen::VectorXd()); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("empty")));
  EXPECT_THAT([] { (void)SosMinimumOnUnitInterval(Eigen::VectorXd::Constant(3, NAN)); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("not finite")));
}

}  // namespace
}  // namespace clutterfly::planning
