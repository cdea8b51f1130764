#include "clutterfly/geometry/lp.h"

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include <Eigen/Dense>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "random_polytopes.h"

namespace clutterfly::geometry {
namespace {

using ::testing::HasSubstr;

// Optimal values are compared against a brute-force vertex enumeration solved with a separate
// LU per vertex; both carry round-off of order 1e-12 on unit-size data.
constexpr double kTol = 1e-8;

Eigen::MatrixXd UnitCubeA() {
  Eigen::MatrixXd A(6, 3);
  A << 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1;
  return A;
}

TEST(SolveSmallLp, CubeCorner) {
  const Eigen::MatrixXd A = UnitCubeA();
  Eigen::VectorXd b(6);
  b << 1, 0, 1, 0, 1, 0;  // [0, 1]^3
  const LpResult r = SolveSmallLp(Eigen::Vector3d(1, -2, 3), A, b);
  ASSERT_EQ(r.status, LpStatus::kOptimal);
  EXPECT_NEAR(r.x[0], 0.0, kTol);
  EXPECT_NEAR(r.x[1], 1.0, kTol);
  EXPECT_NEAR(r.x[2], 0.0, kTol);
  EXPECT_NEAR(r.objective, -2.0, kTol);
  EXPECT_LE(r.max_violation, 1e-12);
}

TEST(SolveSmallLp, Infeasible) {
  Eigen::MatrixXd A(2, 1);
  A << 1, -1;
  const LpResult r = SolveSmallLp(Eigen::VectorXd::Ones(1), A, Eigen::Vector2d(0, -1));
  EXPECT_EQ(r.status, LpStatus::kInfeasible);
  // The least-violating point of x <= 0, x >= 1 is x = 0.5, violating both by 0.5.
  EXPECT_NEAR(r.x[0], 0.5, kTol);
  EXPECT_NEAR(r.max_violation, 0.5, kTol);
  EXPECT_STREQ(ToString(r.status), "infeasible");
}

TEST(SolveSmallLp, InfeasibleWithUnboundedObjectiveDirection) {
  // x + y <= -1 and x + y >= 1 while minimizing x - y (dual infeasible as well).
  Eigen::MatrixXd A(2, 2);
  A << 1, 1, -1, -1;
  const LpResult r = SolveSmallLp(Eigen::Vector2d(1, -1), A, Eigen::Vector2d(-1, -1));
  EXPECT_EQ(r.status, LpStatus::kInfeasible);
}

TEST(SolveSmallLp, ZeroRowWithNegativeOffsetIsInfeasible) {
  Eigen::MatrixXd A(2, 2);
  A << 0, 0, 1, 0;
  const LpResult r = SolveSmallLp(Eigen::Vector2d(-1, 0), A, Eigen::Vector2d(-1e-3, 1));
  EXPECT_EQ(r.status, LpStatus::kInfeasible);
}

TEST(SolveSmallLp, Unbounded) {
  Eigen::MatrixXd A(1, 3);
  A << -1, 0, 0;  // x >= 0
  const LpResult r = SolveSmallLp(Eigen::Vector3d(-1, 0, 0), A, Eigen::VectorXd::Zero(1));
  EXPECT_EQ(r.status, LpStatus::kUnbounded);
  EXPECT_LE(r.max_violation, 1e-9);
}

TEST(SolveSmallLp, NoConstraints) {
  const Eigen::MatrixXd A(0, 3);
  EXPECT_EQ(SolveSmallLp(Eigen::Vector3d(0, 1, 0), A, Eigen::VectorXd(0)).status,
            LpStatus::kUnbounded);
  EXPECT_EQ(SolveSmallLp(Eigen::Vector3d::Zero(), A, Eigen::VectorXd(0)).status,
            LpStatus::kOptimal);
}

TEST(SolveSmallLp, RankDeficientConstraints) {
  // Only x and y are constrained; z is free.
  Eigen::MatrixXd A(4, 3);
  A << 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0;
  const Eigen::Vector4d b(1, 1, 2, 2);
  const LpResult flat = SolveSmallLp(Eigen::Vector3d(1, 1, 0), A, b);
  ASSERT_EQ(flat.status, LpStatus::kOptimal);
  EXPECT_NEAR(flat.objective, -3.0, kTol);
  EXPECT_EQ(SolveSmallLp(Eigen::Vector3d(1, 1, 1e-3), A, b).status, LpStatus::kUnbounded);
}

TEST(SolveSmallLp, FlatFeasibleSet) {
  // x = 1 written as two inequalities, y in [0, 2], z in [0, 3].
  Eigen::MatrixXd A = UnitCubeA();
  Eigen::VectorXd b(6);
  b << 1, -1, 2, 0, 3, 0;
  const LpResult r = SolveSmallLp(Eigen::Vector3d(1, -1, -1), A, b);
  ASSERT_EQ(r.status, LpStatus::kOptimal);
  EXPECT_NEAR(r.objective, 1.0 - 2.0 - 3.0, kTol);
}

TEST(SolveSmallLp, HighlyDegenerateApex) {
  // 200 planes through the apex (0, 0, 1) of a cone; minimize -z: the apex is optimal and
  // degenerate (200 active constraints for 3 variables).
  std::mt19937 rng(7);
  const int m = 200;
  Eigen::MatrixXd A(m + 1, 3);
  Eigen::VectorXd b(m + 1);
  for (int i = 0; i < m; ++i) {
    const double angle = 2.0 * M_PI * i / m;
    A.row(i) = Eigen::Vector3d(std::cos(angle), std::sin(angle), 1.0).normalized().transpose();
    b[i] = A(i, 2) * 1.0;
  }
  A.row(m) = Eigen::Vector3d(0, 0, -1).transpose();
  b[m] = 0.0;
  const LpResult r = SolveSmallLp(Eigen::Vector3d(0, 0, -1), A, b);
  ASSERT_EQ(r.status, LpStatus::kOptimal);
  EXPECT_NEAR(r.x[2], 1.0, kTol);
  EXPECT_NEAR(r.x.head<2>().norm(), 0.0, kTol);
}

// Brute force for bounded 3-variable LPs: every vertex is the solution of 3 tight rows.
double BruteForceMinimum(const Eigen::Vector3d& c, const Eigen::MatrixXd& A,
                         const Eigen::VectorXd& b) {
  double best = std::numeric_limits<double>::infinity();
  const int m = static_cast<int>(A.rows());
  for (int i = 0; i < m; ++i) {
    for (int j = i + 1; j < m; ++j) {
      for (int k = j + 1; k < m; ++k) {
        Eigen::Matrix3d M;
        M << A.row(i), A.row(j), A.row(k);
        if (std::abs(M.determinant()) < 1e-10) continue;
        const Eigen::Vector3d x = M.partialPivLu().solve(Eigen::Vector3d(b[i], b[j], b[k]));
        if ((A * x - b).maxCoeff() <= 1e-9) best = std::min(best, c.dot(x));
      }
    }
  }
  return best;
}

TEST(SolveSmallLp, RandomBoundedLpsMatchVertexEnumeration) {
  std::mt19937 rng(20240601);
  for (int trial = 0; trial < 60; ++trial) {
    const int m = 6 + trial % 25;
    const HPolytope P = testing::RandomHPolytope(rng, m, testing::RandomPoints(rng, 1).col(0));
    const Eigen::Vector3d c = testing::RandomUnitVector(rng);
    const LpResult r = SolveSmallLp(c, P.A(), P.b());
    ASSERT_EQ(r.status, LpStatus::kOptimal) << "trial " << trial;
    EXPECT_NEAR(r.objective, BruteForceMinimum(c, P.A(), P.b()), kTol) << "trial " << trial;
    EXPECT_LE(r.max_violation, 1e-9);
  }
}

TEST(SolveSmallLp, RandomInfeasibleLps) {
  // Two random polytopes far apart: their combined constraints are infeasible.
  std::mt19937 rng(99);
  for (int trial = 0; trial < 20; ++trial) {
    const HPolytope P = testing::RandomHPolytope(rng, 10);
    const HPolytope Q = testing::RandomHPolytope(rng, 10, Eigen::Vector3d(10, 0, 0));
    const HPolytope both = P.Intersection(Q);
    const LpResult r = SolveSmallLp(testing::RandomUnitVector(rng), both.A(), both.b());
    EXPECT_EQ(r.status, LpStatus::kInfeasible);
    EXPECT_GT(r.max_violation, 1.0);
  }
}

TEST(SolveSmallLp, ManyConstraintsFourVariables) {
  // Chebyshev-ball LP of a random 2000-face polytope: compare with the known insphere bound.
  std::mt19937 rng(5);
  const int m = 2000;
  Eigen::MatrixXd A(m, 4);
  Eigen::VectorXd b(m);
  for (int i = 0; i < m; ++i) {
    A.block<1, 3>(i, 0) = testing::RandomUnitVector(rng).transpose();
    A(i, 3) = 1.0;
    b[i] = 1.0;  // every face tangent to the unit sphere: the Chebyshev ball is that sphere
  }
  const LpResult r = SolveSmallLp(Eigen::Vector4d(0, 0, 0, -1), A, b);
  ASSERT_EQ(r.status, LpStatus::kOptimal);
  EXPECT_NEAR(r.x[3], 1.0, kTol);
  EXPECT_NEAR(r.x.head<3>().norm(), 0.0, 1e-6);
}

TEST(MinimumMaxViolation, CubeAndEmptySet) {
  const Eigen::MatrixXd A = UnitCubeA();
  Eigen::VectorXd b(6);
  b << 1, 0, 1, 0, 1, 0;
  Eigen::VectorXd x;
  EXPECT_NEAR(MinimumMaxViolation(A, b, 10.0, &x), -0.5, kTol);
  EXPECT_NEAR((x - Eigen::Vector3d::Constant(0.5)).norm(), 0.0, kTol);
  EXPECT_NEAR(MinimumMaxViolation(A, b, 0.25), -0.25, kTol);  // capped
  b[1] = -2.0;  // x >= 2 and x <= 1
  EXPECT_NEAR(MinimumMaxViolation(A, b, 1.0), 0.5, kTol);
}

TEST(SolveSmallLp, ThrowsOnBadInput) {
  const Eigen::MatrixXd A = UnitCubeA();
  const Eigen::VectorXd b = Eigen::VectorXd::Ones(6);
  EXPECT_THAT([&] { (void)SolveSmallLp(Eigen::Vector3d::Ones(), A, Eigen::VectorXd::Ones(5)); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("A has 6 rows but b has 5 entries")));
  EXPECT_THAT([&] { (void)SolveSmallLp(Eigen::Vector2d::Ones(), A, b); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("A has 3 columns but c has 2 entries")));
  EXPECT_THAT([&] { (void)SolveSmallLp(Eigen::VectorXd::Ones(9), Eigen::MatrixXd(0, 9),
                                       Eigen::VectorXd(0)); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("9 variables; expected 1 to 8")));
  Eigen::MatrixXd bad = A;
  bad(2, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT([&] { (void)SolveSmallLp(Eigen::Vector3d::Ones(), bad, b); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("must be finite")));
  EXPECT_THAT(
      [&] {
        (void)SolveSmallLp(Eigen::Vector3d(std::numeric_limits<double>::infinity(), 0, 0), A, b);
      },
      ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("c must be finite")));
  LpOptions options;
  options.tolerance = 0.0;
  EXPECT_THAT([&] { (void)SolveSmallLp(Eigen::Vector3d::Ones(), A, b, options); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("options.tolerance is 0")));
  options = {};
  options.max_iterations = -1;
  EXPECT_THAT([&] { (void)SolveSmallLp(Eigen::Vector3d::Ones(), A, b, options); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("options.max_iterations is -1")));
  EXPECT_THAT([&] { (void)MinimumMaxViolation(A, b, 0.0); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("cap is 0")));
}

TEST(SolveSmallLp, IterationLimitIsReported) {
  std::mt19937 rng(3);
  const HPolytope P = testing::RandomHPolytope(rng, 40);
  LpOptions options;
  options.max_iterations = 1;
  const LpResult r = SolveSmallLp(Eigen::Vector3d(1, 1, 1), P.A(), P.b(), options);
  EXPECT_EQ(r.status, LpStatus::kIterationLimit);
  EXPECT_STREQ(ToString(r.status), "iteration limit");
}

}  // namespace
}  // namespace clutterfly::geometry
