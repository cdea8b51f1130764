#include "clutterfly/trajectory/bernstein.h"

#include <cmath>
#include <complex>
#include <limits>
#include <random>
#include <stdexcept>
#include <utility>
#include <vector>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include "clutterfly/testing/test_utils.h"
#include "clutterfly/trajectory/polynomial_roots.h"

namespace clutterfly::trajectory {
namespace {

using clutterfly::testing::ExpectThrowsWith;
using clutterfly::testing::RandomMatrix;

// Independent reference arithmetic: polynomials in ascending monomial coefficients, in long
// double, built from Pascal's triangle and the definition B_{i,d} = C(d,i) s^i (1-s)^(d-i).
using Poly = std::vector<long double>;

long double Pascal(int n, int k) {
  if (k < 0 || k > n) return 0.0L;
  std::vector<long double> row{1.0L};
  for (int m = 1; m <= n; ++m) {
    std::vector<long double> next(m + 1, 1.0L);
    for (int j = 1; j < m; ++j) next[j] = row[j - 1] + row[j];
    row = std::move(next);
  }
  return row[k];
}

Poly Multiply(const Poly& a, const Poly& b) {
  Poly c(a.size() + b.size() - 1, 0.0L);
  for (size_t i = 0; i < a.size(); ++i) {
    for (size_t j = 0; j < b.size(); ++j) c[i + j] += a[i] * b[j];
  }
  return c;
}

/** Monomial coefficients of sum_i c_i B_{i,d}(s), by expanding s^i (1-s)^(d-i). */
Poly MonomialOf(const Eigen::VectorXd& c) {
  const int d = static_cast<int>(c.size()) - 1;
  Poly out(d + 1, 0.0L);
  for (int i = 0; i <= d; ++i) {
    Poly term{Pascal(d, i) * static_cast<long double>(c[i])};
    for (int k = 0; k < i; ++k) term = Multiply(term, {0.0L, 1.0L});
    for (int k = 0; k < d - i; ++k) term = Multiply(term, {1.0L, -1.0L});
    for (int k = 0; k <= d; ++k) out[k] += term[k];
  }
  return out;
}

Poly Differentiate(Poly p, int order) {
  for (int o = 0; o < order; ++o) {
    if (p.size() <= 1) return {0.0L};
    Poly q(p.size() - 1);
    for (size_t k = 1; k < p.size(); ++k) q[k - 1] = static_cast<long double>(k) * p[k];
    p = std::move(q);
  }
  return p;
}

long double Horner(const Poly& p, long double s) {
  long double v = 0.0L;
  for (size_t k = p.size(); k-- > 0;) v = v * s + p[k];
  return v;
}

/** Value of sum_i c_i B_{i,d} at s by the monomial reference. */
double Reference(const Eigen::VectorXd& c, double s, int order = 0) {
  return static_cast<double>(Horner(Differentiate(MonomialOf(c), order), s));
}

/** 20-node Gauss-Legendre on [0, 1] (Golub-Welsch): exact for integrands of degree <= 39. */
std::vector<std::pair<double, double>> GaussLegendre20() {
  constexpr int n = 20;
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(n, n);
  for (int i = 1; i < n; ++i) J(i, i - 1) = J(i - 1, i) = i / std::sqrt(4.0 * i * i - 1.0);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(J);
  std::vector<std::pair<double, double>> out;
  for (int i = 0; i < n; ++i) {
    const double v = es.eigenvectors()(0, i);
    out.emplace_back(0.5 * (es.eigenvalues()(i) + 1.0), v * v);  // weight 2 v^2 on [-1, 1], halved
  }
  return out;
}

Eigen::VectorXd UnitVector(int size, int i) {
  Eigen::VectorXd e = Eigen::VectorXd::Zero(size);
  e[i] = 1.0;
  return e;
}

// Relative tolerances: the toolkit runs in double on O(1) data of degree <= 11, whose
// intermediate values grow like C(11, 5) ~ 462 (Gram, monomial conversion) or 11!/4! (cost
// factors); 1e-10 leaves three orders of magnitude of room above that rounding.
constexpr double kTol = 1e-10;

TEST(BernsteinTest, BinomialAndFallingFactorialMatchPascalsTriangle) {
  for (int n = 0; n <= 40; ++n) {
    for (int k = -1; k <= n + 1; ++k) {
      EXPECT_EQ(Binomial(n, k), static_cast<double>(Pascal(n, k))) << n << " " << k;
    }
  }
  EXPECT_EQ(FallingFactorial(7, 0), 1.0);
  EXPECT_EQ(FallingFactorial(7, 3), 210.0);
  EXPECT_EQ(FallingFactorial(11, 11), std::tgamma(12.0));
  EXPECT_EQ(FallingFactorial(3, 4), 0.0);  // 3 * 2 * 1 * 0
}

TEST(BernsteinTest, MonomialConversionsMatchTheDefinition) {
  for (int d = 0; d <= 11; ++d) {
    const Eigen::MatrixXd to_monomial = BernsteinToMonomial(d);
    for (int i = 0; i <= d; ++i) {
      const Poly ref = MonomialOf(UnitVector(d + 1, i));
      for (int k = 0; k <= d; ++k) EXPECT_EQ(to_monomial(k, i), static_cast<double>(ref[k]));
    }
    const Eigen::MatrixXd round_trip = MonomialToBernstein(d) * to_monomial;
    EXPECT_LT((round_trip - Eigen::MatrixXd::Identity(d + 1, d + 1)).cwiseAbs().maxCoeff(), kTol)
        << "degree " << d;
  }
}

TEST(BernsteinTest, GramMatrixMatchesQuadrature) {
  const auto nodes = GaussLegendre20();
  for (int n = 0; n <= 11; ++n) {
    const Eigen::MatrixXd G = BernsteinGramMatrix(n);
    ASSERT_EQ(G.rows(), n + 1);
    for (int a = 0; a <= n; ++a) {
      for (int b = 0; b <= n; ++b) {
        double integral = 0.0;
        for (const auto& [s, w] : nodes) {
          integral += w * Reference(UnitVector(n + 1, a), s) * Reference(UnitVector(n + 1, b), s);
        }
        EXPECT_NEAR(G(a, b), integral, kTol) << n << " " << a << " " << b;
      }
    }
    EXPECT_NEAR(G.sum(), 1.0, kTol);  // the basis sums to one
  }
}

TEST(BernsteinTest, DerivativesMatchTheMonomialReference) {
  std::mt19937 rng(11);
  for (int d = 0; d <= 9; ++d) {
    const Eigen::MatrixXd P = RandomMatrix(rng, d + 1, 2);
    for (int order = 0; order <= d + 1; ++order) {
      const Eigen::MatrixXd DP = BernsteinDerivative(P, order);
      const Eigen::MatrixXd D = ForwardDifferenceMatrix(d, order);
      EXPECT_EQ(D.rows(), std::max(0, d - order + 1));
      for (int col = 0; col < 2; ++col) {
        const Eigen::VectorXd c = P.col(col);
        for (double s : {0.0, 0.3, 0.71, 1.0}) {
          const double ref = Reference(c, s, order);
          const double scale = 1.0 + std::abs(ref);
          EXPECT_NEAR(EvaluateBernstein(DP, s)[col], ref, kTol * scale) << d << " " << order;
          if (D.rows() > 0) {
            const Eigen::VectorXd via_matrix = FallingFactorial(d, order) * (D * c);
            EXPECT_NEAR(EvaluateBernsteinScalar(via_matrix, s), ref, kTol * scale);
          }
        }
      }
    }
  }
}

TEST(BernsteinTest, DerivativeRowsMatchReferenceAndFiniteDifferences) {
  std::mt19937 rng(3);
  for (int d = 0; d <= 9; ++d) {
    const Eigen::VectorXd c = RandomMatrix(rng, d + 1, 1).col(0);
    const Poly mono = MonomialOf(c);
    for (int order = 0; order <= d + 2; ++order) {
      for (bool at_end : {false, true}) {
        const double s0 = at_end ? 1.0 : 0.0;
        const Eigen::RowVectorXd w = BernsteinDerivativeRow(d, order, at_end);
        ASSERT_EQ(w.size(), d + 1);
        const double ref = Reference(c, s0, order);
        EXPECT_NEAR(w * c, ref, kTol * (1.0 + std::abs(ref))) << d << " " << order << " " << at_end;
        const Eigen::RowVectorXd diff = ForwardDifferenceRow(d, order, at_end);
        EXPECT_NEAR(FallingFactorial(d, order) * diff.dot(c), ref, kTol * (1.0 + std::abs(ref)));
        if (order > d) {
          EXPECT_EQ(w.cwiseAbs().maxCoeff(), 0.0);
        }
      }
    }
    // Central finite differences in long double (the polynomial extends past [0, 1]); step h
    // gives a truncation error of about h^2 |p'''| (first order) or h^2 |p''''| / 12 (second).
    constexpr long double h = 1e-4L;
    for (bool at_end : {false, true}) {
      const long double s0 = at_end ? 1.0L : 0.0L;
      const long double fd1 = (Horner(mono, s0 + h) - Horner(mono, s0 - h)) / (2 * h);
      const long double fd2 =
          (Horner(mono, s0 + h) - 2 * Horner(mono, s0) + Horner(mono, s0 - h)) / (h * h);
      EXPECT_NEAR(BernsteinDerivativeRow(d, 1, at_end) * c, static_cast<double>(fd1), 1e-4);
      EXPECT_NEAR(BernsteinDerivativeRow(d, 2, at_end) * c, static_cast<double>(fd2), 1e-3);
    }
  }
}

TEST(BernsteinTest, CostMatrixAndFactorMatchQuadrature) {
  std::mt19937 rng(2);
  const auto nodes = GaussLegendre20();
  for (int d = 0; d <= 11; ++d) {
    for (int order = 0; order <= d + 2; ++order) {
      const Eigen::VectorXd c = RandomMatrix(rng, d + 1, 1).col(0);
      double integral = 0.0;
      for (const auto& [s, w] : nodes) {
        const double v = Reference(c, s, order);
        integral += w * v * v;
      }
      const double scale = 1.0 + integral;
      const Eigen::MatrixXd Q = DerivativeCostMatrix(d, order);
      const Eigen::MatrixXd R = DerivativeCostFactor(d, order);
      ASSERT_EQ(Q.rows(), d + 1);
      ASSERT_EQ(R.cols(), d + 1);
      // Order above the degree: the derivative is identically zero, the factor has no rows.
      EXPECT_EQ(R.rows(), std::max(0, d - order + 1)) << d << " " << order;
      EXPECT_NEAR(c.dot(Q * c), integral, kTol * scale) << d << " " << order;
      EXPECT_NEAR((R * c).squaredNorm(), integral, kTol * scale) << d << " " << order;
      EXPECT_LT((R.transpose() * R - Q).cwiseAbs().maxCoeff(), kTol * (1.0 + Q.cwiseAbs().maxCoeff()));
    }
  }
}

TEST(BernsteinTest, DeCasteljauMatchesLongDoubleMonomials) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int d = 0; d <= 11; ++d) {
    const Eigen::MatrixXd P = RandomMatrix(rng, d + 1, 3);
    for (int trial = 0; trial < 20; ++trial) {
      const double s = trial == 0 ? 0.0 : trial == 1 ? 1.0 : unit(rng);
      const Eigen::VectorXd v = EvaluateBernstein(P, s);
      ASSERT_EQ(v.size(), 3);
      for (int col = 0; col < 3; ++col) {
        const double ref = Reference(P.col(col), s);
        EXPECT_NEAR(v[col], ref, 1e-13 * (1.0 + P.col(col).cwiseAbs().sum())) << d << " " << s;
        EXPECT_EQ(EvaluateBernsteinScalar(P.col(col), s), v[col]);
      }
    }
  }
}

TEST(BernsteinTest, SplitReproducesBothRestrictions) {
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int d = 0; d <= 9; ++d) {
    const Eigen::MatrixXd P = RandomMatrix(rng, d + 1, 2);
    for (double at : {0.5, 0.2, unit(rng), 1.0}) {
      const BernsteinSplit split = SplitBernstein(P, at);
      ASSERT_EQ(split.left.rows(), d + 1);
      ASSERT_EQ(split.right.rows(), d + 1);
      for (double u : {0.0, 0.25, 0.6, 1.0}) {
        for (int col = 0; col < 2; ++col) {
          const double left_ref = Reference(P.col(col), at * u);
          const double right_ref = Reference(P.col(col), at + (1.0 - at) * u);
          EXPECT_NEAR(EvaluateBernstein(split.left, u)[col], left_ref, 1e-12) << d << " " << at;
          EXPECT_NEAR(EvaluateBernstein(split.right, u)[col], right_ref, 1e-12) << d << " " << at;
        }
      }
    }
  }
}

TEST(BernsteinTest, SplitAtOneHalfIsTheAveragingTriangle) {
  // The certificate's error bound assumes (x + y) / 2 per entry: bit for bit the same numbers.
  std::mt19937 rng(8);
  const Eigen::VectorXd c = RandomMatrix(rng, 8, 1).col(0);
  Eigen::VectorXd w = c, left(8), right(8);
  for (int k = 0; k < 8; ++k) {
    left[k] = w[0];
    right[7 - k] = w[7 - k];
    for (int i = 0; i < 7 - k; ++i) w[i] = 0.5 * (w[i] + w[i + 1]);
  }
  const BernsteinSplit split = SplitBernstein(c, 0.5);
  EXPECT_TRUE(split.left.col(0) == left);
  EXPECT_TRUE(split.right.col(0) == right);
}

TEST(BernsteinTest, ElevationKeepsThePolynomial) {
  std::mt19937 rng(9);
  for (int d = 0; d <= 6; ++d) {
    const Eigen::MatrixXd P = RandomMatrix(rng, d + 1, 2);
    for (int up : {d, d + 1, 7, 11}) {
      const Eigen::MatrixXd Q = ElevateBernstein(P, up);
      ASSERT_EQ(Q.rows(), up + 1);
      for (double s : {0.0, 0.13, 0.5, 0.87, 1.0}) {
        for (int col = 0; col < 2; ++col) {
          EXPECT_NEAR(Reference(Q.col(col), s), Reference(P.col(col), s), 1e-12) << d << " " << up;
        }
      }
    }
  }
}

TEST(BernsteinTest, ExactMinimumMatchesDenseSampling) {
  std::mt19937 rng(4);
  for (int trial = 0; trial < 80; ++trial) {
    const Eigen::VectorXd b = RandomMatrix(rng, 1 + trial % 10, 1).col(0);
    const IntervalMinimum m = ExactMinimumOnUnitInterval(b);
    const Poly mono = MonomialOf(b);
    long double sampled = std::numeric_limits<long double>::infinity();
    constexpr int kSamples = 20000;
    for (int i = 0; i <= kSamples; ++i) {
      sampled = std::min(sampled, Horner(mono, static_cast<long double>(i) / kSamples));
    }
    // Never above a sample, and within the sampling error O(h^2 |q''|) below them.
    EXPECT_LE(m.value, static_cast<double>(sampled) + 1e-12) << "trial " << trial;
    EXPECT_GE(m.value, static_cast<double>(sampled) - 1e-6) << "trial " << trial;
    EXPECT_GE(m.argmin, 0.0);
    EXPECT_LE(m.argmin, 1.0);
    EXPECT_NEAR(Reference(b, m.argmin), m.value, 1e-12);
  }
}

TEST(BernsteinTest, ExactMinimumFindsKnownInteriorMinima) {
  // q(s) = (s - 0.3)^2 + 0.1: minimum 0.1 at 0.3.
  const Eigen::Vector3d quadratic_monomial(0.09 + 0.1, -0.6, 1.0);
  const IntervalMinimum m2 = ExactMinimumOnUnitInterval(MonomialToBernstein(2) * quadratic_monomial);
  EXPECT_NEAR(m2.value, 0.1, 1e-14);
  EXPECT_NEAR(m2.argmin, 0.3, 1e-12);
  // q(s) = (s - 0.7)^4 - 1 elevated to degree 7: a flat (fourfold) minimum at 0.7. The flat
  // bottom makes the argument uncertain by about (1e-16)^(1/4); the value is still exact.
  Eigen::VectorXd quartic = Eigen::VectorXd::Zero(5);
  for (int k = 0; k <= 4; ++k) quartic[k] = Pascal(4, k) * std::pow(-0.7, 4 - k);
  quartic[0] -= 1.0;
  const Eigen::VectorXd b = ElevateBernstein(MonomialToBernstein(4) * quartic, 7);
  const IntervalMinimum m4 = ExactMinimumOnUnitInterval(b);
  EXPECT_NEAR(m4.value, -1.0, 1e-12);
  EXPECT_NEAR(m4.argmin, 0.7, 1e-3);
  // Monotone: the minimum is at an end.
  const IntervalMinimum end = ExactMinimumOnUnitInterval(Eigen::Vector4d(3.0, 2.0, 1.5, -1.0));
  EXPECT_EQ(end.value, -1.0);
  EXPECT_EQ(end.argmin, 1.0);
}

TEST(PolynomialRootsTest, FindsTheRootsOfAKnownProduct) {
  // (x - 0.2)(x - 0.5)(x - 0.9)(x + 2)(x^2 + 1): four real roots, three of them in [0, 1].
  Poly p{1.0L};
  for (long double r : {0.2L, 0.5L, 0.9L, -2.0L}) p = Multiply(p, {-r, 1.0L});
  p = Multiply(p, {1.0L, 0.0L, 1.0L});
  Eigen::VectorXd c(p.size());
  for (size_t k = 0; k < p.size(); ++k) c[k] = static_cast<double>(p[k]);
  const std::vector<double> roots = RealRootsInInterval(c, 0.0, 1.0);
  ASSERT_EQ(roots.size(), 3u);
  EXPECT_NEAR(roots[0], 0.2, 1e-12);
  EXPECT_NEAR(roots[1], 0.5, 1e-12);
  EXPECT_NEAR(roots[2], 0.9, 1e-12);
  EXPECT_EQ(RealRootsInInterval(c, -3.0, 1.0).size(), 4u);
  EXPECT_TRUE(RealRootsInInterval(Eigen::Vector3d(1.0, 0.0, 0.0), 0.0, 1.0).empty());
  EXPECT_TRUE(RealRootsInInterval(Eigen::VectorXd(), 0.0, 1.0).empty());

  EXPECT_EQ(EffectiveDegree(c, 1e-13), 6);
  EXPECT_EQ(EffectiveDegree(Eigen::Vector4d(1.0, 2.0, 1e-20, 0.0), 1e-13), 1);
  EXPECT_EQ(EffectiveDegree(Eigen::Vector3d::Zero(), 1e-13), 0);
  const Eigen::VectorXcd z = CompanionRoots(c, 6);
  int real = 0;
  for (int i = 0; i < z.size(); ++i) real += std::abs(z[i].imag()) < 1e-9 ? 1 : 0;
  EXPECT_EQ(real, 4);
  EXPECT_NEAR(PolishRoot(c, 6, 0.2 + 1e-6, 4, 1e-2), 0.2, 1e-13);
  EXPECT_EQ(PolishRoot(c, 6, 0.2 + 1e-6, 0, 1e-2), 0.2 + 1e-6);  // no steps allowed
}

TEST(BernsteinTest, ThrowsOnBadArguments) {
  ExpectThrowsWith([] { (void)BernsteinGramMatrix(-1); }, "BernsteinGramMatrix: n must be >= 0, got -1");
  ExpectThrowsWith([] { (void)ForwardDifferenceMatrix(-1, 0); },
                   "ForwardDifferenceMatrix: degree and order must be >= 0, got -1 and 0");
  ExpectThrowsWith([] { (void)ForwardDifferenceRow(2, -1, true); },
                   "ForwardDifferenceRow: degree and order must be >= 0, got 2 and -1");
  ExpectThrowsWith([] { (void)DerivativeCostMatrix(3, -2); },
                   "DerivativeCostMatrix: degree and order must be >= 0, got 3 and -2");
  ExpectThrowsWith([] { (void)DerivativeCostFactor(-1, 0); },
                   "DerivativeCostFactor: degree and order must be >= 0, got -1 and 0");
  ExpectThrowsWith([] { (void)BernsteinDerivativeRow(-3, 1, false); },
                   "BernsteinDerivativeRow: degree and order must be >= 0, got -3 and 1");
  ExpectThrowsWith([] { (void)EvaluateBernstein(Eigen::MatrixXd(0, 3), 0.5); },
                   "EvaluateBernstein: expected at least one control point");
  ExpectThrowsWith([] { (void)EvaluateBernsteinScalar(Eigen::VectorXd(), 0.5); },
                   "EvaluateBernsteinScalar: expected at least one control point");
  ExpectThrowsWith([] { (void)SplitBernstein(Eigen::MatrixXd(0, 1), 0.5); },
                   "SplitBernstein: expected at least one control point");
  ExpectThrowsWith([] { (void)ElevateBernstein(Eigen::MatrixXd::Zero(4, 1), 2); },
                   "ElevateBernstein: new degree 2 is below the current degree 3");
  ExpectThrowsWith([] { (void)ElevateBernstein(Eigen::MatrixXd(0, 1), 2); },
                   "ElevateBernstein: expected at least one control point");
  ExpectThrowsWith([] { (void)ExactMinimumOnUnitInterval(Eigen::VectorXd()); },
                   "ExactMinimumOnUnitInterval: empty coefficient vector");
  ExpectThrowsWith([] { (void)EffectiveDegree(Eigen::VectorXd(), 1e-13); },
                   "EffectiveDegree: empty coefficient vector");
  ExpectThrowsWith([] { (void)CompanionRoots(Eigen::Vector3d(1.0, 2.0, 0.0), 2); },
                   "CompanionRoots: degree 2 with 3 coefficients");
  ExpectThrowsWith([] { (void)CompanionRoots(Eigen::Vector3d(1.0, 2.0, 3.0), 3); },
                   "CompanionRoots: degree 3 with 3 coefficients");
  ExpectThrowsWith([] { (void)PolishRoot(Eigen::Vector3d(1.0, 2.0, 3.0), 3, 0.0, 1, 1.0); },
                   "PolishRoot: degree 3 with 3 coefficients");
}

}  // namespace
}  // namespace clutterfly::trajectory
