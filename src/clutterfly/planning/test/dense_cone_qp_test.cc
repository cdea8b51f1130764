#include "clutterfly/planning/dense_cone_qp.h"

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace clutterfly::planning {
namespace {

using optimization::QpProblem;
using optimization::QpStatus;
using optimization::SecondOrderCone;

optimization::SparseMatrix Sparse(const Eigen::MatrixXd& M) { return M.sparseView(); }

/** A random strictly feasible, bounded conic QP around x* (not its optimum): P positive definite,
equalities through x*, bounds and cones with x* inside by at least 0.05; some rows one-sided,
one with l == u. */
QpProblem RandomProblem(std::mt19937& rng, int n, int m_eq, int m_in, int cones, bool linear_objective) {
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> pos(0.05, 1.0);
  auto random = [&](int r, int c) {
    Eigen::MatrixXd M(r, c);
    for (int i = 0; i < r; ++i) {
      for (int j = 0; j < c; ++j) M(i, j) = g(rng);
    }
    return M;
  };
  const Eigen::VectorXd xs = random(n, 1);
  QpProblem p;
  const Eigen::MatrixXd B = random(n, n);
  Eigen::MatrixXd P = linear_objective ? Eigen::MatrixXd(1e-3 * Eigen::MatrixXd::Identity(n, n))
                                       : Eigen::MatrixXd(B.transpose() * B + 0.1 * Eigen::MatrixXd::Identity(n, n));
  p.P = Sparse(P);
  p.q = 10.0 * random(n, 1);
  const Eigen::MatrixXd A = random(m_eq, n);
  p.A = Sparse(A);
  p.b = A * xs;
  const Eigen::MatrixXd G = random(m_in, n);
  p.G = Sparse(G);
  p.l.resize(m_in);
  p.u.resize(m_in);
  const Eigen::VectorXd Gx = G * xs;
  for (int i = 0; i < m_in; ++i) {
    p.l(i) = i % 3 == 1 ? -std::numeric_limits<double>::infinity() : Gx(i) - pos(rng);
    p.u(i) = i % 3 == 2 ? std::numeric_limits<double>::infinity() : Gx(i) + pos(rng);
  }
  p.l(0) = p.u(0) = Gx(0);  // a row of G held as an equality
  for (int k = 0; k < cones; ++k) {
    const int rows = 2 + k % 3;
    SecondOrderCone c;
    const Eigen::MatrixXd C = random(rows, n);
    c.C = Sparse(C);
    Eigen::VectorXd v = 0.5 * random(rows, 1);
    v(0) = v.tail(rows - 1).norm() + pos(rng);
    c.d = v - C * xs;
    p.cones.push_back(c);
  }
  // Bounded: with a linear objective, box every variable.
  if (linear_objective) {
    const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
    Eigen::MatrixXd G2(m_in + n, n);
    G2 << G, I;
    p.G = Sparse(G2);
    p.l.conservativeResize(m_in + n);
    p.u.conservativeResize(m_in + n);
    for (int i = 0; i < n; ++i) {
      p.l(m_in + i) = xs(i) - 2.0;
      p.u(m_in + i) = xs(i) + 2.0;
    }
  }
  return p;
}

TEST(DenseConeQpTest, AgreesWithTheSparseHomogeneousSolverOnRandomConicQps) {
  std::mt19937 rng(7);
  int compared = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const bool linear = trial % 4 == 3;
    const QpProblem p = RandomProblem(rng, 8 + trial % 7, 1 + trial % 3, 10 + trial % 11, 1 + trial % 6, linear);
    optimization::QpOptions tight;
    tight.max_iterations = 200;
    const optimization::QpResult ref = optimization::SolveQp(p, tight);
    ASSERT_TRUE(ref.status == QpStatus::kOptimal || ref.status == QpStatus::kOptimalInaccurate)
        << "trial " << trial << ": " << ref.message;
    const bool exact = ref.status == QpStatus::kOptimal;
    const optimization::QpResult r = SolveDenseConeQp(p);
    ASSERT_EQ(r.status, QpStatus::kOptimal) << "trial " << trial;
    // Where the reference stopped at its reduced accuracy, ours must be no worse than it.
    const double tol = (exact ? 1e-6 : 1e-4) * (1.0 + std::abs(ref.objective));
    if (exact) {
      EXPECT_NEAR(r.objective, ref.objective, tol) << "trial " << trial;
    } else {
      EXPECT_LE(r.objective, ref.objective + tol) << "trial " << trial;
    }
    // Feasible in floating point: equalities, bounds, cones (to the tolerance's order).
    EXPECT_LT((Eigen::MatrixXd(p.A) * r.x - p.b).cwiseAbs().maxCoeff(), 1e-8) << "trial " << trial;
    const Eigen::VectorXd gx = p.G * r.x;
    for (Eigen::Index i = 0; i < gx.size(); ++i) {
      EXPECT_GE(gx(i), p.l(i) - 1e-6) << "trial " << trial << " row " << i;
      EXPECT_LE(gx(i), p.u(i) + 1e-6) << "trial " << trial << " row " << i;
    }
    for (const SecondOrderCone& c : p.cones) {
      const Eigen::VectorXd v = c.C * r.x + c.d;
      EXPECT_GE(v(0) - v.tail(v.size() - 1).norm(), -1e-6) << "trial " << trial;
    }
    if (!linear && exact) {
      // Strictly convex: the optimum is unique.
      EXPECT_LT((r.x - ref.x).cwiseAbs().maxCoeff(), 1e-4 * (1.0 + ref.x.cwiseAbs().maxCoeff())) << "trial " << trial;
    }
    ++compared;
  }
  EXPECT_EQ(compared, 40);
}

TEST(DenseConeQpTest, AKnownOptimumOnTheConesBoundary) {
  // minimize x + y subject to |(x, y)| <= 1: the optimum -sqrt(2) at (-1, -1) / sqrt(2).
  QpProblem p;
  p.P = optimization::SparseMatrix(2, 2);
  p.q = Eigen::Vector2d(1.0, 1.0);
  p.A = optimization::SparseMatrix(0, 2);
  p.b = Eigen::VectorXd(0);
  p.G = optimization::SparseMatrix(0, 2);
  p.l = p.u = Eigen::VectorXd(0);
  SecondOrderCone c;
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(3, 2);
  C(1, 0) = C(2, 1) = 1.0;
  c.C = Sparse(C);
  c.d = Eigen::Vector3d(1.0, 0.0, 0.0);
  p.cones.push_back(c);
  const optimization::QpResult r = SolveDenseConeQp(p);
  ASSERT_EQ(r.status, QpStatus::kOptimal);
  EXPECT_NEAR(r.x(0), -std::sqrt(0.5), 1e-7);
  EXPECT_NEAR(r.x(1), -std::sqrt(0.5), 1e-7);
}

TEST(DenseConeQpTest, AnInfeasibleProblemIsNeverOptimal) {
  // x >= 1 and x <= 0, and separately |x| <= -1 (a cone that holds nothing).
  QpProblem p;
  p.P = Sparse(Eigen::MatrixXd::Identity(1, 1));
  p.q = Eigen::VectorXd::Zero(1);
  p.A = optimization::SparseMatrix(0, 1);
  p.b = Eigen::VectorXd(0);
  p.G = Sparse(Eigen::MatrixXd::Ones(2, 1));
  p.l = Eigen::Vector2d(1.0, -std::numeric_limits<double>::infinity());
  p.u = Eigen::Vector2d(std::numeric_limits<double>::infinity(), 0.0);
  const QpStatus sp = SolveDenseConeQp(p).status;
  EXPECT_TRUE(sp != QpStatus::kOptimal && sp != QpStatus::kOptimalInaccurate) << optimization::ToString(sp);
  QpProblem q = p;
  q.G = optimization::SparseMatrix(0, 1);
  q.l = q.u = Eigen::VectorXd(0);
  SecondOrderCone c;
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(2, 1);
  C(1, 0) = 1.0;
  c.C = Sparse(C);
  c.d = Eigen::Vector2d(-1.0, 0.0);
  q.cones.push_back(c);
  const QpStatus sq = SolveDenseConeQp(q).status;
  EXPECT_TRUE(sq != QpStatus::kOptimal && sq != QpStatus::kOptimalInaccurate) << optimization::ToString(sq);
}

TEST(DenseConeQpTest, EqualitiesThatFixThePointAreCheckedAgainstTheInequalities) {
  // x = (1, 2) by the equalities; x_0 + x_1 <= u feasible for u = 4, not for u = 2.
  QpProblem p;
  p.P = Sparse(Eigen::MatrixXd::Identity(2, 2));
  p.q = Eigen::VectorXd::Zero(2);
  p.A = Sparse(Eigen::MatrixXd::Identity(2, 2));
  p.b = Eigen::Vector2d(1.0, 2.0);
  p.G = Sparse(Eigen::MatrixXd::Ones(1, 2));
  p.l = Eigen::VectorXd::Constant(1, -std::numeric_limits<double>::infinity());
  p.u = Eigen::VectorXd::Constant(1, 4.0);
  const optimization::QpResult r = SolveDenseConeQp(p);
  ASSERT_EQ(r.status, QpStatus::kOptimal);
  EXPECT_NEAR(r.x(0), 1.0, 1e-12);
  EXPECT_NEAR(r.x(1), 2.0, 1e-12);
  p.u(0) = 2.0;
  EXPECT_EQ(SolveDenseConeQp(p).status, QpStatus::kPrimalInfeasible);
}

TEST(DenseConeQpTest, SizesThatDisagreeAreNamed) {
  QpProblem p;
  p.P = optimization::SparseMatrix(2, 2);
  p.q = Eigen::VectorXd::Zero(2);
  p.A = optimization::SparseMatrix(1, 2);
  p.b = Eigen::VectorXd(0);
  p.G = optimization::SparseMatrix(0, 2);
  p.l = p.u = Eigen::VectorXd(0);
  EXPECT_THAT([&] { (void)SolveDenseConeQp(p); },
              ::testing::ThrowsMessage<std::invalid_argument>(::testing::HasSubstr("QpProblem.b")));
}

}  // namespace
}  // namespace clutterfly::planning
