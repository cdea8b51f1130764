#include "clutterfly/trajectory/piecewise_polynomial.h"

#include <cmath>
#include <random>
#include <stdexcept>

#include <gtest/gtest.h>

namespace clutterfly::trajectory {
namespace {

constexpr double kTol = 1e-9;

PiecewisePolynomial RandomTrajectory(std::mt19937& rng, int pieces, int degree, int dim) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), dur(0.3, 2.0);
  std::vector<double> durations;
  std::vector<Eigen::MatrixXd> cps;
  for (int j = 0; j < pieces; ++j) {
    durations.push_back(dur(rng));
    Eigen::MatrixXd P(degree + 1, dim);
    for (int r = 0; r < P.rows(); ++r)
      for (int c = 0; c < P.cols(); ++c) P(r, c) = u(rng);
    cps.push_back(P);
  }
  return PiecewisePolynomial(durations, cps);
}

// Independent evaluation of monomial coefficients (Horner) for the derivative of given order.
double EvalMonomial(const Eigen::VectorXd& a, double tau, int order) {
  double v = 0;
  for (int k = order; k < a.size(); ++k) {
    double f = 1;
    for (int q = 0; q < order; ++q) f *= (k - q);
    v += f * a[k] * std::pow(tau, k - order);
  }
  return v;
}

TEST(PiecewisePolynomialTest, MonomialCoefficientsMatchBernsteinEvaluation) {
  std::mt19937 rng(1);
  for (int degree : {0, 1, 3, 5, 7}) {
    const PiecewisePolynomial traj = RandomTrajectory(rng, 3, degree, 4);
    for (int j = 0; j < traj.num_pieces(); ++j) {
      const Eigen::MatrixXd a = traj.MonomialCoefficients(j);
      for (double s : {0.0, 0.13, 0.5, 0.77, 1.0}) {
        const double tau = s * traj.duration(j);
        for (int order = 0; order <= std::min(degree, 4); ++order) {
          const Eigen::VectorXd v = traj.EvaluatePiece(j, s, order);
          for (int c = 0; c < 4; ++c) {
            EXPECT_NEAR(v[c], EvalMonomial(a.col(c), tau, order), 1e-8 * (1 + std::abs(v[c])))
                << "degree " << degree << " order " << order;
          }
        }
      }
    }
  }
}

TEST(PiecewisePolynomialTest, FromMonomialRoundTrips) {
  std::mt19937 rng(2);
  const PiecewisePolynomial traj = RandomTrajectory(rng, 4, 7, 4);
  std::vector<Eigen::MatrixXd> coeffs;
  for (int j = 0; j < traj.num_pieces(); ++j) coeffs.push_back(traj.MonomialCoefficients(j));
  const PiecewisePolynomial back = PiecewisePolynomial::FromMonomial(traj.durations(), coeffs);
  for (int j = 0; j < traj.num_pieces(); ++j) {
    EXPECT_LT((back.control_points(j) - traj.control_points(j)).cwiseAbs().maxCoeff(), 1e-9);
  }
}

TEST(PiecewisePolynomialTest, DerivativeMatchesFiniteDifference) {
  std::mt19937 rng(3);
  const PiecewisePolynomial traj = RandomTrajectory(rng, 2, 5, 3);
  constexpr double h = 1e-6;
  for (double t : {0.1, 0.4, traj.duration(0) + 0.2}) {
    const Eigen::VectorXd fd = (traj.Evaluate(t + h) - traj.Evaluate(t - h)) / (2 * h);
    EXPECT_LT((fd - traj.Evaluate(t, 1)).norm(), 1e-6);
  }
}

TEST(PiecewisePolynomialTest, ElevationPreservesValues) {
  std::mt19937 rng(4);
  const PiecewisePolynomial traj = RandomTrajectory(rng, 2, 3, 3);
  const PiecewisePolynomial up = traj.Elevated(7);
  EXPECT_EQ(up.degree(), 7);
  for (double t = 0; t < traj.total_duration(); t += 0.05) {
    EXPECT_LT((up.Evaluate(t) - traj.Evaluate(t)).norm(), kTol);
    EXPECT_LT((up.Evaluate(t, 2) - traj.Evaluate(t, 2)).norm(), 1e-7);
  }
}

TEST(PiecewisePolynomialTest, PeakSpeedMatchesDenseSampling) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    const PiecewisePolynomial traj = RandomTrajectory(rng, 3, 5, 3);
    // Sample each piece on its own closed interval: random pieces are not continuous, so the
    // end of a piece is not reachable through global time.
    double sampled = 0;
    for (int j = 0; j < traj.num_pieces(); ++j) {
      for (int i = 0; i <= 100000; ++i) {
        sampled = std::max(sampled, traj.EvaluatePiece(j, i / 100000.0, 1).norm());
      }
    }
    const double exact = traj.PeakSpeed();
    EXPECT_GE(exact, sampled - 1e-9);
    EXPECT_NEAR(exact, sampled, 1e-4 * exact);
  }
}

TEST(PiecewisePolynomialTest, ScalingToPeakSpeed) {
  std::mt19937 rng(6);
  const PiecewisePolynomial traj = RandomTrajectory(rng, 3, 5, 3);
  const PiecewisePolynomial fast = traj.ScaledToPeakSpeed(2.5);
  EXPECT_NEAR(fast.PeakSpeed(), 2.5, 1e-9);
  EXPECT_LT((fast.Evaluate(fast.total_duration()) - traj.Evaluate(traj.total_duration())).norm(),
            kTol);
  EXPECT_THROW(traj.ScaledToPeakSpeed(-1.0), std::invalid_argument);
}

TEST(PiecewisePolynomialTest, ContinuityErrorDetectsJumps) {
  Eigen::MatrixXd a(2, 1), b(2, 1);
  a << 0, 1;
  b << 1, 3;  // continuous in value, slope 1 then 2 per unit s
  const PiecewisePolynomial traj({1.0, 1.0}, {a, b});
  EXPECT_LT(traj.ContinuityError(0), kTol);
  EXPECT_NEAR(traj.ContinuityError(1), 1.0, kTol);
}

TEST(PiecewisePolynomialTest, RejectsBadInput) {
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(4, 3);
  EXPECT_THROW(PiecewisePolynomial({-1.0}, {a}), std::invalid_argument);
  EXPECT_THROW(PiecewisePolynomial({1.0, 2.0}, {a}), std::invalid_argument);
  Eigen::MatrixXd bad = a;
  bad(1, 1) = std::nan("");
  try {
    PiecewisePolynomial({1.0}, {bad});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("non-finite"), std::string::npos);
  }
}

TEST(RootsTest, FindsRootsInInterval) {
  // (x - 0.2)(x - 0.5)(x - 2) = x^3 - 2.7x^2 + 1.5x - 0.2
  Eigen::VectorXd c(4);
  c << -0.2, 1.5, -2.7, 1.0;
  const auto r = RealRootsInInterval(c, 0.0, 1.0);
  ASSERT_EQ(r.size(), 2u);
  EXPECT_NEAR(r[0], 0.2, 1e-12);
  EXPECT_NEAR(r[1], 0.5, 1e-12);
}

}  // namespace
}  // namespace clutterfly::trajectory
