#include "clutterfly/optimization/qp.h"
#include "clutterfly/optimization/test/qp_fixture.h"

#include <cmath>
#include <fstream>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "clutterfly/testing/test_utils.h"

namespace clutterfly::optimization {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
using Eigen::MatrixXd;
using Eigen::VectorXd;
using clutterfly::testing::RandomMatrix;

SparseMatrix Sparse(const MatrixXd& M) { return M.sparseView(); }

VectorXd RandomVector(std::mt19937& rng, int n) { return RandomMatrix(rng, n, 1); }

/** Random PSD matrix of the given rank. */
MatrixXd RandomPsd(std::mt19937& rng, int n, int rank) {
  const MatrixXd L = RandomMatrix(rng, n, rank);
  return L * L.transpose();
}

/** KKT conditions checked directly from the data (independent of the solver's internals). */
void ExpectKkt(const QpProblem& p, const QpResult& r, double tol) {
  ASSERT_EQ(r.status, QpStatus::kOptimal) << r.message;
  const VectorXd& x = r.x;
  VectorXd grad = p.P * x + p.q;
  if (p.A.rows() > 0) {
    EXPECT_LE((p.A * x - p.b).cwiseAbs().maxCoeff(), tol);
    grad += p.A.transpose() * r.y;
  }
  if (p.G.rows() > 0) {
    const VectorXd gx = p.G * x;
    for (int i = 0; i < gx.size(); ++i) {
      EXPECT_GE(gx[i], p.l[i] - tol) << "row " << i;
      EXPECT_LE(gx[i], p.u[i] + tol) << "row " << i;
      // Sign and complementarity.
      // Complementarity: a multiplier only where its bound is active.
      if (r.z[i] > 0) {
        EXPECT_LE(r.z[i] * (p.u[i] - gx[i]), tol) << "row " << i << " z " << r.z[i];
      }
      if (r.z[i] < 0) {
        EXPECT_LE(-r.z[i] * (gx[i] - p.l[i]), tol) << "row " << i << " z " << r.z[i];
      }
    }
    grad += p.G.transpose() * r.z;
  }
  EXPECT_LE(grad.cwiseAbs().maxCoeff(), tol * std::max(1.0, p.q.cwiseAbs().maxCoeff()));
}

using testing::ReadQpFixture;

TEST(QpTest, EqualityConstrainedMatchesDirectKktSolve) {
  std::mt19937 rng(1);
  for (int trial = 0; trial < 10; ++trial) {
    const int n = 8, m = 3;
    MatrixXd P = RandomPsd(rng, n, n) + 0.1 * MatrixXd::Identity(n, n);
    MatrixXd A = RandomMatrix(rng, m, n);
    VectorXd q = RandomVector(rng, n), b = RandomVector(rng, m);
    QpProblem p;
    p.P = Sparse(P);
    p.q = q;
    p.A = Sparse(A);
    p.b = b;
    p.G.resize(0, n);
    const QpResult r = SolveQp(p);
    ASSERT_EQ(r.status, QpStatus::kOptimal) << r.message;
    MatrixXd K = MatrixXd::Zero(n + m, n + m);
    K.topLeftCorner(n, n) = P;
    K.topRightCorner(n, m) = A.transpose();
    K.bottomLeftCorner(m, n) = A;
    VectorXd rhs(n + m);
    rhs << -q, b;
    const VectorXd sol = K.fullPivLu().solve(rhs);
    constexpr double kTol = 1e-7;
    EXPECT_LE((r.x - sol.head(n)).cwiseAbs().maxCoeff(), kTol);
    EXPECT_LE((r.y - sol.tail(m)).cwiseAbs().maxCoeff(), kTol);
  }
}

/** Brute force over active sets: for each subset of the (one-sided) inequality rows taken as
equalities, solve the equality-constrained KKT system and keep the best point that is primal
feasible. P is positive definite, so the optimum is unique and is one of those points. */
double BruteForceMinimum(const MatrixXd& P, const VectorXd& q, const MatrixXd& G,
                         const VectorXd& h, VectorXd* best_x) {
  const int n = static_cast<int>(q.size());
  const int m = static_cast<int>(h.size());
  double best = kInf;
  for (int mask = 0; mask < (1 << m); ++mask) {
    std::vector<int> act;
    for (int i = 0; i < m; ++i)
      if (mask & (1 << i)) act.push_back(i);
    const int k = static_cast<int>(act.size());
    if (k > n) continue;
    MatrixXd K = MatrixXd::Zero(n + k, n + k);
    K.topLeftCorner(n, n) = P;
    VectorXd rhs(n + k);
    rhs.head(n) = -q;
    for (int a = 0; a < k; ++a) {
      K.block(n + a, 0, 1, n) = G.row(act[a]);
      K.block(0, n + a, n, 1) = G.row(act[a]).transpose();
      rhs[n + a] = h[act[a]];
    }
    Eigen::FullPivLU<MatrixXd> lu(K);
    if (lu.rank() < n + k) continue;
    const VectorXd x = lu.solve(rhs).head(n);
    if (((G * x - h).array() > 1e-9).any()) continue;
    const double f = 0.5 * x.dot(P * x) + q.dot(x);
    if (f < best) {
      best = f;
      *best_x = x;
    }
  }
  return best;
}

TEST(QpTest, TinyInequalityQpsMatchActiveSetEnumeration) {
  std::mt19937 rng(2);
  for (int trial = 0; trial < 40; ++trial) {
    const int n = 3, m = 6;
    const MatrixXd P = RandomPsd(rng, n, n) + 0.05 * MatrixXd::Identity(n, n);
    const VectorXd q = 3.0 * RandomVector(rng, n);
    const MatrixXd G = RandomMatrix(rng, m, n);
    const VectorXd h = RandomVector(rng, m).cwiseAbs();  // x = 0 feasible
    VectorXd xb;
    const double fb = BruteForceMinimum(P, q, G, h, &xb);
    QpProblem p;
    p.P = Sparse(P);
    p.q = q;
    p.A.resize(0, n);
    p.G = Sparse(G);
    p.l = VectorXd::Constant(m, -kInf);
    p.u = h;
    const QpResult r = SolveQp(p);
    ASSERT_EQ(r.status, QpStatus::kOptimal) << "trial " << trial << ": " << r.message;
    constexpr double kTol = 1e-6;
    EXPECT_NEAR(r.objective, fb, kTol * std::max(1.0, std::abs(fb))) << "trial " << trial;
    EXPECT_LE((r.x - xb).cwiseAbs().maxCoeff(), 1e-5) << "trial " << trial;
  }
}

TEST(QpTest, RandomTwoSidedQpsSatisfyKkt) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 30, me = 5, mg = 40;
    const int rank = trial % 2 == 0 ? n : n / 3;  // singular P on odd trials
    const MatrixXd P = RandomPsd(rng, n, rank);
    const VectorXd q = RandomVector(rng, n);
    MatrixXd A = RandomMatrix(rng, me, n);
    MatrixXd G = RandomMatrix(rng, mg, n);
    for (int i = 0; i < G.rows(); ++i)
      for (int j = 0; j < G.cols(); ++j)
        if (U(rng) < 0.7) G(i, j) = 0.0;
    const VectorXd x0 = RandomVector(rng, n);
    QpProblem p;
    p.P = Sparse(P);
    p.q = q;
    p.A = Sparse(A);
    p.b = A * x0;
    p.G = Sparse(G);
    const VectorXd gx0 = G * x0;
    p.l.resize(mg);
    p.u.resize(mg);
    for (int i = 0; i < mg; ++i) {
      p.l[i] = U(rng) < 0.3 ? -kInf : gx0[i] - U(rng);
      p.u[i] = U(rng) < 0.3 ? kInf : gx0[i] + U(rng);
    }
    // Bound every variable so that a singular P cannot make the problem unbounded.
    MatrixXd Gb(mg + n, n);
    Gb << G, MatrixXd::Identity(n, n);
    p.G = Sparse(Gb);
    p.l.conservativeResize(mg + n);
    p.u.conservativeResize(mg + n);
    p.l.tail(n) = x0.array() - 5.0;
    p.u.tail(n) = x0.array() + 5.0;
    const QpResult r = SolveQp(p);
    SCOPED_TRACE("trial " + std::to_string(trial));
    ExpectKkt(p, r, 1e-6);
  }
}

TEST(QpTest, LinearProgramWithEqualityRowsFromBounds) {
  // min -x0 - 2 x1  s.t.  x0 + x1 <= 4, x0 - x1 == 1 (given as l == u), 0 <= x <= 3.
  QpProblem p;
  p.P.resize(2, 2);
  p.q = VectorXd(2);
  p.q << -1, -2;
  MatrixXd G(4, 2);
  G << 1, 1, 1, -1, 1, 0, 0, 1;
  p.G = Sparse(G);
  p.l = VectorXd(4);
  p.u = VectorXd(4);
  p.l << -kInf, 1, 0, 0;
  p.u << 4, 1, 3, 3;
  const QpResult r = SolveQp(p);
  ASSERT_EQ(r.status, QpStatus::kOptimal) << r.message;
  EXPECT_NEAR(r.x[0], 2.5, 1e-7);
  EXPECT_NEAR(r.x[1], 1.5, 1e-7);
  EXPECT_NEAR(r.objective, -5.5, 1e-7);
  ExpectKkt(p, r, 1e-7);
}

TEST(QpTest, PrimalInfeasibleBoundsGiveFarkasCertificate) {
  // x0 + x1 >= 3 with 0 <= x <= 1.
  QpProblem p;
  p.P = Sparse(MatrixXd::Identity(2, 2));
  p.q = VectorXd::Zero(2);
  MatrixXd G(3, 2);
  G << 1, 1, 1, 0, 0, 1;
  p.G = Sparse(G);
  p.l = VectorXd(3);
  p.u = VectorXd(3);
  p.l << 3, 0, 0;
  p.u << kInf, 1, 1;
  const QpResult r = SolveQp(p);
  ASSERT_EQ(r.status, QpStatus::kPrimalInfeasible) << r.message;
  const VectorXd& z = r.infeasibility_z;
  EXPECT_LE((p.G.transpose() * z).cwiseAbs().maxCoeff(), 1e-7);
  double support = 0.0;  // b'y + u'z+ - l'z-, must be negative
  for (int i = 0; i < z.size(); ++i) {
    if (z[i] > 0) support += p.u[i] * z[i];
    if (z[i] < 0) support += p.l[i] * z[i];
  }
  EXPECT_LT(support, -1e-3);
}

TEST(QpTest, PrimalInfeasibleEqualities) {
  QpProblem p;
  p.P = Sparse(MatrixXd::Identity(2, 2));
  p.q = VectorXd::Zero(2);
  MatrixXd A(2, 2);
  A << 1, 1, 2, 2;
  p.A = Sparse(A);
  p.b = VectorXd(2);
  p.b << 1, 3;
  p.G.resize(0, 2);
  const QpResult r = SolveQp(p);
  ASSERT_EQ(r.status, QpStatus::kPrimalInfeasible) << r.message;
  EXPECT_LE((p.A.transpose() * r.infeasibility_y).cwiseAbs().maxCoeff(), 1e-7);
  EXPECT_LT(p.b.dot(r.infeasibility_y), -1e-3);
}

// Relaxations from a 100-obstacle string field whose active bounds reach s ~ 1e-8 with data
// spanning 1e-14 .. 3e5: computing ds there from the cone row let its rounding error point s
// out of the orthant, and the steps shrank 100-fold per iteration to "no progress".
TEST(QpTest, StringFieldRelaxationSatisfiesKktFromScratch) {
  const QpProblem p = ReadQpFixture("qp_string_field_node.txt");
  const QpResult r = SolveQp(p);
  ASSERT_EQ(r.status, QpStatus::kOptimal) << r.message;
  const VectorXd& x = r.x;
  double bound = std::max(1.0, p.b.cwiseAbs().maxCoeff());
  for (int i = 0; i < p.l.size(); ++i) {
    if (std::isfinite(p.l[i])) bound = std::max(bound, std::abs(p.l[i]));
    if (std::isfinite(p.u[i])) bound = std::max(bound, std::abs(p.u[i]));
  }
  EXPECT_LE((p.A * x - p.b).cwiseAbs().maxCoeff(), 1e-7 * bound);
  const VectorXd gx = p.G * x;
  double support = 0.0;  // sup over l <= w <= u of z'w
  for (int i = 0; i < gx.size(); ++i) {
    EXPECT_GE(gx[i], p.l[i] - 1e-7 * bound) << "row " << i;
    EXPECT_LE(gx[i], p.u[i] + 1e-7 * bound) << "row " << i;
    if (r.z[i] > 0) {
      ASSERT_TRUE(std::isfinite(p.u[i])) << "row " << i;
      support += p.u[i] * r.z[i];
    }
    if (r.z[i] < 0) {
      ASSERT_TRUE(std::isfinite(p.l[i])) << "row " << i;
      support += p.l[i] * r.z[i];
    }
  }
  const VectorXd Px = p.P * x;
  const VectorXd Aty = p.A.transpose() * r.y;
  const VectorXd Gtz = p.G.transpose() * r.z;
  const double scale = std::max({1.0, p.q.cwiseAbs().maxCoeff(), Px.cwiseAbs().maxCoeff(),
                                 Aty.cwiseAbs().maxCoeff(), Gtz.cwiseAbs().maxCoeff()});
  EXPECT_LE((Px + p.q + Aty + Gtz).cwiseAbs().maxCoeff(), 1e-7 * scale);
  // Weak duality closes: the Lagrangian dual value at (y, z) equals the primal objective.
  const double primal = 0.5 * x.dot(Px) + p.q.dot(x);
  const double dual = -0.5 * x.dot(Px) - p.b.dot(r.y) - support;
  EXPECT_NEAR(primal, dual, 1e-7 * std::max(1.0, std::abs(primal)));
  EXPECT_NEAR(primal, r.objective, 1e-9 * std::max(1.0, std::abs(primal)));
}

TEST(QpTest, InfeasibleStringFieldRelaxationGivesFarkasCertificate) {
  const QpProblem p = ReadQpFixture("qp_string_field_infeasible.txt");
  const QpResult r = SolveQp(p);
  ASSERT_EQ(r.status, QpStatus::kPrimalInfeasible) << r.message;
  const VectorXd& y = r.infeasibility_y;
  const VectorXd& z = r.infeasibility_z;
  // b'y + u'max(z, 0) - l'max(-z, 0) < 0 with A'y + G'z = 0 proves that no x exists.
  double support = p.b.dot(y);
  double terms = p.b.cwiseProduct(y).cwiseAbs().sum();
  for (int i = 0; i < z.size(); ++i) {
    if (z[i] > 0) {
      ASSERT_TRUE(std::isfinite(p.u[i])) << "row " << i;
      support += p.u[i] * z[i];
      terms += std::abs(p.u[i] * z[i]);
    }
    if (z[i] < 0) {
      ASSERT_TRUE(std::isfinite(p.l[i])) << "row " << i;
      support += p.l[i] * z[i];
      terms += std::abs(p.l[i] * z[i]);
    }
  }
  EXPECT_LT(support, -1e-3 * terms);
  // A feasible x would satisfy (A'y + G'z)'x <= support < 0, so ||x||_inf >= -support /
  // ||A'y + G'z||_1: require that to be 1000 times the largest bound of the problem.
  const VectorXd residual = p.A.transpose() * y + p.G.transpose() * z;
  double reach = 1.0;
  for (int i = 0; i < p.l.size(); ++i) {
    if (std::isfinite(p.l[i])) reach = std::max(reach, std::abs(p.l[i]));
    if (std::isfinite(p.u[i])) reach = std::max(reach, std::abs(p.u[i]));
  }
  EXPECT_LE(residual.cwiseAbs().sum() * reach, 1e-3 * -support);
}

/** What a Farkas certificate of `r` proves, recomputed here in long double from the data:
-beta / ||A'y + G'z||_1 (no feasible point within that max-norm radius), or 0 if the
certificate selects an infinite bound or beta >= 0. */
long double ProvenRadius(const QpProblem& p, const QpResult& r) {
  const int n = p.num_variables();
  std::vector<long double> res(n, 0.0L);
  long double beta = 0.0L;
  for (int k = 0; k < p.A.outerSize(); ++k) {
    for (SparseMatrix::InnerIterator it(p.A, k); it; ++it) {
      res[k] += static_cast<long double>(it.value()) * r.infeasibility_y[it.row()];
    }
  }
  for (int k = 0; k < p.G.outerSize(); ++k) {
    for (SparseMatrix::InnerIterator it(p.G, k); it; ++it) {
      res[k] += static_cast<long double>(it.value()) * r.infeasibility_z[it.row()];
    }
  }
  for (int i = 0; i < p.b.size(); ++i) {
    beta += static_cast<long double>(p.b[i]) * r.infeasibility_y[i];
  }
  for (int i = 0; i < p.l.size(); ++i) {
    const double z = r.infeasibility_z[i];
    if (z == 0.0) continue;
    const double bound = z > 0 ? p.u[i] : p.l[i];
    if (!std::isfinite(bound)) return 0.0L;
    beta += static_cast<long double>(bound) * z;
  }
  long double norm = 0.0L;
  for (long double v : res) norm += std::fabs(v);
  if (!(beta < 0.0L)) return 0.0L;
  return norm > 0.0L ? -beta / norm : std::numeric_limits<long double>::infinity();
}

// The radius the solver reports is what the certificate proves, checked independently.
TEST(QpTest, InfeasibilityRadiusIsProvenByTheCertificate) {
  for (const char* name : {"qp_string_field_infeasible.txt", "qp_dense_forest_infeasible_small.txt",
                           "qp_dense_forest_infeasible_large.txt"}) {
    const QpProblem p = ReadQpFixture(name);
    const QpResult r = SolveQp(p);
    ASSERT_EQ(r.status, QpStatus::kPrimalInfeasible) << name << ": " << r.message;
    EXPECT_GT(r.infeasibility_radius, 0.0) << name;
    EXPECT_LE(r.infeasibility_radius, ProvenRadius(p, r)) << name;
    // Without x_bound the verdict needs 1 / (2 infeasibility_tolerance) in the 1-norm.
    EXPECT_GE(r.infeasibility_radius_l1, 0.5 / QpOptions{}.infeasibility_tolerance) << name;
  }
}

// With the bound the planner states for these nodes (every variable within 10: twice the
// largest coordinate of the regions in the planner's local frame), the verdict comes as soon
// as the certificate excludes that cube, which is sooner than the relative test's, and still
// proven.
TEST(QpTest, StatedBoundProvesDenseForestNodesInfeasibleSooner) {
  for (const char* name : {"qp_dense_forest_infeasible_small.txt",
                           "qp_dense_forest_infeasible_large.txt"}) {
    QpProblem p = ReadQpFixture(name);
    const QpResult plain = SolveQp(p);
    p.x_bound = 10.0;
    const QpResult bounded = SolveQp(p);
    ASSERT_EQ(plain.status, QpStatus::kPrimalInfeasible) << name;
    ASSERT_EQ(bounded.status, QpStatus::kPrimalInfeasible) << name;
    EXPECT_LT(bounded.iterations, plain.iterations) << name;
    EXPECT_GE(bounded.infeasibility_radius, 10.0) << name;
    EXPECT_GE(ProvenRadius(p, bounded), 10.0) << name;
  }
}

// Feasible problems whose feasible points all lie far out: x0 = 1, x0 - eps x1 = 0 (so x1 =
// 1 / eps), once with equalities and once with inequality rows. Whatever the solver answers,
// a verdict of infeasibility must not claim a radius that contains the feasible point.
TEST(QpTest, InfeasibilityVerdictNeverExcludesAFeasiblePoint) {
  for (double eps : {1e-6, 1e-8, 1e-9, 1e-10, 1e-12}) {
    for (bool rows : {false, true}) {
      for (double stated : {kInf, 4.0 / eps}) {
        QpProblem p;
        p.P = Sparse(MatrixXd::Identity(2, 2) * 1e-3);
        p.q = VectorXd::Zero(2);
        MatrixXd M(2, 2);
        M << 1, 0, 1, -eps;
        if (rows) {
          p.G = Sparse(M);
          p.l = VectorXd(2);
          p.l << 1, -1e-9;
          p.u = VectorXd(2);
          p.u << 1 + 1e-9, 1e-9;
        } else {
          p.A = Sparse(M);
          p.b = VectorXd(2);
          p.b << 1, 0;
        }
        p.x_bound = stated;
        const QpResult r = SolveQp(p);
        // The feasible point (1, 1 / eps) (in rows: (1, (1 - 1e-9) / eps) is feasible too).
        const double far = 1.0 / eps;
        if (r.status == QpStatus::kPrimalInfeasible) {
          EXPECT_LT(r.infeasibility_radius, far) << eps << " " << rows;
          EXPECT_LT(r.infeasibility_radius_l1, 1 + far) << eps << " " << rows;
          EXPECT_LT(r.infeasibility_radius, stated) << eps << " " << rows;
        }
      }
    }
  }
}

// Two points in the plane, one in [0, 1]^2 and one in [1 + delta, 2] x [0, 1], required to be
// equal: infeasible by delta (down to a tenth of a micrometre in metres), with the first
// attempt's options of the assignment. Proven with and without a stated bound.
TEST(QpTest, InfeasibleByAMicrometreIsProven) {
  for (double delta : {1e-3, 1e-5, 1e-6, 1e-7}) {
    for (double stated : {kInf, 10.0}) {
      QpProblem p;
      p.P = Sparse(MatrixXd::Identity(6, 6) * 1e-3);
      p.q = VectorXd::Constant(6, 1e-3);
      MatrixXd A = MatrixXd::Zero(2, 6);
      A(0, 0) = 1;
      A(0, 2) = -1;
      A(1, 1) = 1;
      A(1, 3) = -1;
      p.A = Sparse(A);
      p.b = VectorXd::Zero(2);
      p.G = Sparse(MatrixXd::Identity(6, 6));
      p.l = VectorXd(6);
      p.u = VectorXd(6);
      p.l << 0, 0, 1 + delta, 0, -1, -1;
      p.u << 1, 1, 2, 1, 1, 1;
      p.x_bound = stated;  // true: every row bounds its variable by 2
      QpOptions o;
      o.max_iterations = 50;
      o.regularization = 1e-7;
      o.refinement_steps = 1;
      const QpResult r = SolveQp(p, o);
      ASSERT_EQ(r.status, QpStatus::kPrimalInfeasible)
          << delta << " " << stated << ": " << r.message;
      EXPECT_GE(ProvenRadius(p, r), std::isfinite(stated) ? stated : 0.0) << delta;
    }
  }
}

// Random 2-D polygons (6 random half-planes inside the box |x_i| <= 1, given as rows, so
// x_bound = 1 is true): a verdict of infeasibility is checked against every vertex of the
// arrangement (a nonempty bounded polygon has one), an optimum against the rows.
TEST(QpTest, RandomPolygonsInfeasibleExactlyWhenNoVertexIsFeasible) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> angle(0.0, 2.0 * M_PI), offset(-0.9, 0.6);
  int infeasible = 0, feasible = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const int m = 6;
    MatrixXd G(m + 2, 2);
    VectorXd u(m + 2), l(m + 2);
    for (int i = 0; i < m; ++i) {
      const double a = angle(rng);
      G.row(i) << std::cos(a), std::sin(a);
      u[i] = offset(rng);
      l[i] = -kInf;
    }
    G.row(m) << 1, 0;
    G.row(m + 1) << 0, 1;
    l.tail(2).setConstant(-1.0);
    u.tail(2).setConstant(1.0);
    QpProblem p;
    p.P = Sparse(MatrixXd::Identity(2, 2));
    p.q = RandomVector(rng, 2);
    p.G = Sparse(G);
    p.l = l;
    p.u = u;
    p.x_bound = (trial % 2 == 0) ? 1.0 : kInf;
    const QpResult r = SolveQp(p);
    // Lines of the arrangement: a'x = u_i for the half-planes, x_i = +-1 for the box.
    std::vector<std::pair<Eigen::Vector2d, double>> lines;
    for (int i = 0; i < m; ++i) lines.push_back({G.row(i).transpose(), u[i]});
    for (int d = 0; d < 2; ++d) {
      for (double s : {-1.0, 1.0}) lines.push_back({Eigen::Vector2d::Unit(d), s});
    }
    bool vertex_feasible = false;
    for (size_t a = 0; a < lines.size() && !vertex_feasible; ++a) {
      for (size_t b = a + 1; b < lines.size() && !vertex_feasible; ++b) {
        Eigen::Matrix2d M;
        M << lines[a].first.transpose(), lines[b].first.transpose();
        if (std::abs(M.determinant()) < 1e-9) continue;
        const Eigen::Vector2d x = M.inverse() * Eigen::Vector2d(lines[a].second, lines[b].second);
        const VectorXd gx = G * x;
        bool ok = true;
        for (int i = 0; i < m + 2; ++i) ok = ok && gx[i] <= u[i] + 1e-12 && gx[i] >= l[i] - 1e-12;
        vertex_feasible = ok;
      }
    }
    if (r.status == QpStatus::kPrimalInfeasible) {
      ++infeasible;
      EXPECT_FALSE(vertex_feasible) << "trial " << trial;
      EXPECT_GE(r.infeasibility_radius, trial % 2 == 0 ? 1.0 : 0.0) << "trial " << trial;
    } else {
      ASSERT_EQ(r.status, QpStatus::kOptimal) << "trial " << trial << ": " << r.message;
      ++feasible;
      EXPECT_TRUE(vertex_feasible) << "trial " << trial;
      const VectorXd gx = G * r.x;
      for (int i = 0; i < m + 2; ++i) EXPECT_LE(gx[i], u[i] + 1e-7) << "trial " << trial;
    }
  }
  // Both verdicts occur (the offsets were chosen so).
  EXPECT_GT(infeasible, 20);
  EXPECT_GT(feasible, 20);
}

// The fixture writer reads back bit for bit (the reader is the one the other tests use).
TEST(QpTest, FixtureWriterRoundTrips) {
  const QpProblem p = ReadQpFixture("qp_string_field_infeasible.txt");
  const clutterfly::testing::TempDirectory dir;
  const std::string path = dir.File("qp.txt");
  testing::WriteQpFixture(p, path, "written by FixtureWriterRoundTrips");
  const QpProblem q = testing::ReadQpFixtureFile(path);
  auto same = [](const SparseMatrix& a, const SparseMatrix& b) {
    return a.rows() == b.rows() && a.cols() == b.cols() &&
           MatrixXd(a).cwiseEqual(MatrixXd(b)).all();
  };
  EXPECT_TRUE(same(p.P, q.P));
  EXPECT_TRUE(same(p.A, q.A));
  EXPECT_TRUE(same(p.G, q.G));
  EXPECT_TRUE(p.q.cwiseEqual(q.q).all());
  EXPECT_TRUE(p.b.cwiseEqual(q.b).all());
  EXPECT_TRUE(p.l.cwiseEqual(q.l).all());  // -inf == -inf
  EXPECT_TRUE(p.u.cwiseEqual(q.u).all());
}

// Random box-constrained QPs (|x_i| <= 1 as rows, so x_bound = 1 is true), each solved in full
// first: a cutoff below the optimum may stop the solve early with a bound between the cutoff and
// the optimum; a cutoff above it never stops it, and the solve is then the same to the bit (the
// test only observes the iterates). Without x_bound the cutoff is ignored.
TEST(QpTest, CutoffStopsOnlyBelowTheOptimumWithAProvenBound) {
  std::mt19937 rng(8);
  int stopped = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const int n = 6, m = 4;
    QpProblem p;
    p.P = Sparse(RandomPsd(rng, n, n) + 0.1 * MatrixXd::Identity(n, n));
    p.q = 3.0 * RandomVector(rng, n);
    MatrixXd G(n + m, n);
    G << MatrixXd::Identity(n, n), RandomMatrix(rng, m, n);
    p.G = Sparse(G);
    p.l = VectorXd::Constant(n + m, -1.0);
    p.u = VectorXd::Constant(n + m, 1.0);
    p.l.tail(m).setConstant(-0.5);
    p.u.tail(m) = RandomVector(rng, m).cwiseAbs() + VectorXd::Constant(m, 0.1);
    p.x_bound = 1.0;
    const QpResult full = SolveQp(p);
    ASSERT_EQ(full.status, QpStatus::kOptimal) << "trial " << trial << ": " << full.message;
    const double f = full.objective, scale = std::max(1.0, std::abs(f));
    for (double below : {1.0, 1e-2, 1e-4}) {
      QpOptions o;
      o.cutoff = f - below * scale;
      const QpResult r = SolveQp(p, o);
      if (r.status == QpStatus::kCutoff) {
        ++stopped;
        EXPECT_GE(r.dual_objective, o.cutoff) << "trial " << trial;
        EXPECT_LE(r.dual_objective, f + 1e-7 * scale) << "trial " << trial;
        EXPECT_LE(r.iterations, full.iterations) << "trial " << trial;
      } else {
        EXPECT_EQ(r.status, QpStatus::kOptimal) << "trial " << trial;
      }
    }
    for (double above : {1e-6, 1.0}) {
      QpOptions o;
      o.cutoff = f + above * scale;
      const QpResult r = SolveQp(p, o);
      ASSERT_EQ(r.status, QpStatus::kOptimal) << "trial " << trial << " cutoff above by " << above;
      EXPECT_EQ(r.objective, full.objective);
      EXPECT_EQ(r.iterations, full.iterations);
    }
    QpProblem unbounded = p;
    unbounded.x_bound = kInf;
    QpOptions o;
    o.cutoff = f - scale;
    EXPECT_EQ(SolveQp(unbounded, o).status, QpStatus::kOptimal);
  }
  EXPECT_GT(stopped, 20);  // the cutoffs below the optimum do stop solves
}

TEST(QpTest, ThrowsOnBadBound) {
  QpProblem p;
  p.P = Sparse(MatrixXd::Identity(2, 2));
  p.q = VectorXd::Zero(2);
  {
    QpOptions o;
    o.cutoff = std::nan("");
    try {
      (void)SolveQp(p, o);
      ADD_FAILURE() << "no throw for a NaN cutoff";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("QpOptions.cutoff"), std::string::npos) << e.what();
    }
  }
  for (double bad : {0.0, -1.0, std::nan("")}) {
    p.x_bound = bad;
    try {
      (void)SolveQp(p);
      ADD_FAILURE() << "no throw for x_bound " << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("QpProblem.x_bound"), std::string::npos) << e.what();
    }
  }
}

TEST(QpTest, UnboundedLpAndQpGiveDirection) {
  {  // min -x0 s.t. x0 >= 0, x1 in [0, 1].
    QpProblem p;
    p.P.resize(2, 2);
    p.q = VectorXd(2);
    p.q << -1, 0;
    p.G = Sparse(MatrixXd::Identity(2, 2));
    p.l = VectorXd::Zero(2);
    p.u = VectorXd(2);
    p.u << kInf, 1;
    const QpResult r = SolveQp(p);
    ASSERT_EQ(r.status, QpStatus::kDualInfeasible) << r.message;
    const VectorXd& d = r.unbounded_direction;
    EXPECT_LT(p.q.dot(d), -1e-3);
    EXPECT_GE(d[0], -1e-9);
    EXPECT_NEAR(d[1], 0.0, 1e-7);
  }
  {  // min (x0 - x1)^2 - x0 - x1: unbounded along (1, 1).
    QpProblem p;
    MatrixXd P(2, 2);
    P << 2, -2, -2, 2;
    p.P = Sparse(P);
    p.q = VectorXd(2);
    p.q << -1, -1;
    p.G.resize(0, 2);
    const QpResult r = SolveQp(p);
    ASSERT_EQ(r.status, QpStatus::kDualInfeasible) << r.message;
    const VectorXd& d = r.unbounded_direction;
    EXPECT_LE((p.P * d).cwiseAbs().maxCoeff(), 1e-6);
    EXPECT_LT(p.q.dot(d), -1e-3);
  }
}

TEST(QpTest, WarmStartFromSolutionConvergesToSameAnswerInFewerIterations) {
  std::mt19937 rng(4);
  const int n = 40, mg = 80;
  const MatrixXd P = RandomPsd(rng, n, n) + 0.1 * MatrixXd::Identity(n, n);
  const VectorXd q = 5.0 * RandomVector(rng, n);
  const MatrixXd G = RandomMatrix(rng, mg, n);
  QpProblem p;
  p.P = Sparse(P);
  p.q = q;
  p.G = Sparse(G);
  p.l = VectorXd::Constant(mg, -1.0);
  p.u = VectorXd::Constant(mg, 1.0);
  const QpResult cold = SolveQp(p);
  ASSERT_EQ(cold.status, QpStatus::kOptimal);
  // Perturb the data slightly, as a parent node's solution relates to its child's.
  p.u[0] = 0.9;
  const QpResult ref = SolveQp(p);
  const QpResult warm = SolveQp(p, {}, {cold.x, cold.y, cold.z});
  ASSERT_EQ(warm.status, QpStatus::kOptimal) << warm.message;
  EXPECT_LE((warm.x - ref.x).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT(warm.iterations, ref.iterations);
}

TEST(QpTest, ThrowsOnBadInput) {
  QpProblem p;
  p.P = Sparse(MatrixXd::Identity(2, 2));
  p.q = VectorXd::Zero(3);
  auto expect_throw = [](const QpProblem& prob, const std::string& what,
                         const QpOptions& o = {}, const QpWarmStart& w = {}) {
    try {
      (void)SolveQp(prob, o, w);
      ADD_FAILURE() << "no throw, expected: " << what;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  expect_throw(p, "QpProblem.P is 2x2; expected 3x3");
  p.q = VectorXd::Zero(2);
  p.A = Sparse(MatrixXd::Ones(1, 3));
  p.b = VectorXd::Zero(1);
  expect_throw(p, "QpProblem.A has 3 columns; expected 2");
  p.A = Sparse(MatrixXd::Ones(1, 2));
  p.b = VectorXd::Zero(2);
  expect_throw(p, "QpProblem.b has 2 entries; expected 1");
  p.b = VectorXd::Zero(1);
  p.G = Sparse(MatrixXd::Ones(2, 2));
  p.l = VectorXd::Zero(1);
  p.u = VectorXd::Ones(2);
  expect_throw(p, "QpProblem.l has 1 entries; expected 2");
  p.l = VectorXd::Zero(2);
  p.u = VectorXd::Ones(3);
  expect_throw(p, "QpProblem.u has 3 entries; expected 2");
  p.u = VectorXd::Ones(2);
  p.G = Sparse(MatrixXd::Ones(2, 3));
  expect_throw(p, "QpProblem.G has 3 columns; expected 2");
  p.G = Sparse(MatrixXd::Ones(2, 2));
  p.u[1] = -1.0;
  expect_throw(p, "QpProblem row 1 has l = 0.000000 > u = -1.000000");
  p.u[1] = 1.0;
  p.l[0] = kInf;
  expect_throw(p, "QpProblem.l(0) is inf; expected a finite number or -infinity");
  p.l[0] = 0.0;
  p.u[0] = -kInf;
  expect_throw(p, "QpProblem.u(0) is -inf; expected a finite number or +infinity");
  p.u[0] = 1.0;
  p.q[1] = std::nan("");
  expect_throw(p, "QpProblem.q(1) is nan");
  p.q[1] = 0.0;
  MatrixXd asym(2, 2);
  asym << 1, 0.5, 0, 1;
  p.P = Sparse(asym);
  expect_throw(p, "QpProblem.P is not symmetric");
  p.P = Sparse(MatrixXd::Identity(2, 2));
  QpOptions o;
  o.max_iterations = 0;
  expect_throw(p, "QpOptions.max_iterations is 0; expected >= 1", o);
  o = {};
  o.feasibility_tolerance = -1;
  expect_throw(p, "QpOptions.feasibility_tolerance is -1.000000", o);
  o = {};
  o.gap_tolerance = 0;
  expect_throw(p, "QpOptions.gap_tolerance", o);
  o = {};
  o.infeasibility_tolerance = 0;
  expect_throw(p, "QpOptions.infeasibility_tolerance", o);
  o = {};
  o.inaccurate_tolerance = 0;
  expect_throw(p, "QpOptions.inaccurate_tolerance", o);
  o = {};
  o.regularization = 0;
  expect_throw(p, "QpOptions.regularization", o);
  o = {};
  o.equilibration_iterations = -1;
  expect_throw(p, "QpOptions.equilibration_iterations is -1", o);
  o = {};
  o.refinement_steps = -1;
  expect_throw(p, "QpOptions.refinement_steps is -1", o);
  o = {};
  o.step_fraction = 1.0;
  expect_throw(p, "QpOptions.step_fraction is 1.000000; expected a number in (0, 1)", o);
  QpWarmStart w;
  w.x = VectorXd::Zero(5);
  expect_throw(p, "QpWarmStart.x has 5 entries; expected 2 or none", {}, w);
  w.x = VectorXd::Zero(2);
  w.y = VectorXd::Zero(3);
  expect_throw(p, "QpWarmStart.y has 3 entries; expected 1 or none", {}, w);
  w.y = VectorXd::Zero(1);
  w.z = VectorXd::Zero(7);
  expect_throw(p, "QpWarmStart.z has 7 entries; expected 2 or none", {}, w);
  w.z = VectorXd::Zero(2);
  w.x[0] = kInf;
  expect_throw(p, "QpWarmStart.x(0) is not finite", {}, w);
}

TEST(QpTest, UnconstrainedAndEmptyProblems) {
  QpProblem p;
  p.P = Sparse(2.0 * MatrixXd::Identity(3, 3));
  p.q = VectorXd::Ones(3);
  const QpResult r = SolveQp(p);
  ASSERT_EQ(r.status, QpStatus::kOptimal) << r.message;
  EXPECT_LE((r.x + 0.5 * VectorXd::Ones(3)).cwiseAbs().maxCoeff(), 1e-8);
}

SecondOrderCone Cone(const MatrixXd& C, const VectorXd& d) {
  SecondOrderCone k;
  k.C = Sparse(C);
  k.d = d;
  return k;
}

TEST(QpConeTest, EuclideanNormOfFixedVector) {
  // min t  s.t. ||(x1, x2)|| <= t, x1 = 1, x2 = 1: t = sqrt(2).
  QpProblem p;
  p.P.resize(3, 3);
  p.q = VectorXd::Zero(3);
  p.q[0] = 1;
  MatrixXd A(2, 3);
  A << 0, 1, 0, 0, 0, 1;
  p.A = Sparse(A);
  p.b = VectorXd::Ones(2);
  p.G.resize(0, 3);
  p.cones.push_back(Cone(MatrixXd::Identity(3, 3), VectorXd::Zero(3)));
  const QpResult r = SolveQp(p);
  ASSERT_EQ(r.status, QpStatus::kOptimal) << r.message;
  EXPECT_NEAR(r.x[0], std::sqrt(2.0), 1e-7);
  EXPECT_LE(r.dual_residual, 1e-7);
}

TEST(QpConeTest, PerspectiveOfSquare) {
  // min t  s.t. t y >= x^2 as (t + y, t - y, 2x) in Q, y = 0.5, x = 1: t = 2.
  QpProblem p;
  p.P.resize(3, 3);
  p.q = VectorXd::Zero(3);
  p.q[0] = 1;  // variables (t, y, x)
  MatrixXd A(2, 3);
  A << 0, 1, 0, 0, 0, 1;
  p.A = Sparse(A);
  p.b = VectorXd(2);
  p.b << 0.5, 1.0;
  p.G.resize(0, 3);
  MatrixXd C(3, 3);
  C << 1, 1, 0, 1, -1, 0, 0, 0, 2;
  p.cones.push_back(Cone(C, VectorXd::Zero(3)));
  const QpResult r = SolveQp(p);
  ASSERT_EQ(r.status, QpStatus::kOptimal) << r.message;
  EXPECT_NEAR(r.x[0], 2.0, 1e-7);
}

/** Trust-region subproblem min ||M x - c||^2 s.t. ||x|| <= rho, solved independently by
bisection on the multiplier of x(l) = (M'M + l I)^{-1} M'c. */
VectorXd TrustRegion(const MatrixXd& M, const VectorXd& c, double rho) {
  const int n = static_cast<int>(M.cols());
  auto x_of = [&](double l) {
    return VectorXd((M.transpose() * M + l * MatrixXd::Identity(n, n)).ldlt().solve(M.transpose() * c));
  };
  VectorXd x = x_of(0.0);
  if (x.norm() <= rho) return x;
  double lo = 0.0, hi = 1.0;
  while (x_of(hi).norm() > rho) hi *= 2;
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    (x_of(mid).norm() > rho ? lo : hi) = mid;
  }
  return x_of(hi);
}

TEST(QpConeTest, TrustRegionSubproblemsMatchMultiplierBisection) {
  std::mt19937 rng(21);
  for (int trial = 0; trial < 15; ++trial) {
    const int n = 6, m = 9;
    const MatrixXd M = RandomMatrix(rng, m, n);
    const VectorXd c = 3.0 * RandomVector(rng, m);
    const double rho = 0.3 + 0.2 * trial;
    const VectorXd ref = TrustRegion(M, c, rho);
    // Variables x (n) then t; the cone (t = rho constant, x): C = [0 I], d = (rho, 0).
    QpProblem p;
    const MatrixXd H = 2.0 * M.transpose() * M;
    p.P = Sparse(H);
    p.q = -2.0 * M.transpose() * c;
    p.A.resize(0, n);
    p.G.resize(0, n);
    MatrixXd C = MatrixXd::Zero(n + 1, n);
    C.bottomRows(n) = MatrixXd::Identity(n, n);
    VectorXd d = VectorXd::Zero(n + 1);
    d[0] = rho;
    p.cones.push_back(Cone(C, d));
    const QpResult r = SolveQp(p);
    ASSERT_EQ(r.status, QpStatus::kOptimal) << "trial " << trial << ": " << r.message;
    // Objective to the solver's gap tolerance; the point only to about its square root.
    const double fref = (M * ref - c).squaredNorm() - c.squaredNorm();
    EXPECT_NEAR(r.objective, fref, 1e-7 * std::max(1.0, std::abs(fref))) << "trial " << trial;
    EXPECT_LE((r.x - ref).cwiseAbs().maxCoeff(), 1e-4) << "trial " << trial;
    // Complementarity and dual feasibility of the cone multiplier.
    const VectorXd& w = r.cone_duals[0];
    EXPECT_GE(w[0] - w.tail(n).norm(), -1e-8);
    EXPECT_NEAR(w.dot(C * r.x + d), 0.0, 1e-6);
    EXPECT_LE(r.dual_residual, 1e-6);
  }
}

TEST(QpConeTest, RandomConicQpsSatisfyKkt) {
  std::mt19937 rng(22);
  for (int trial = 0; trial < 10; ++trial) {
    const int n = 12;
    QpProblem p;
    p.P = Sparse(RandomPsd(rng, n, n / 2));
    p.q = RandomVector(rng, n);
    const VectorXd x0 = RandomVector(rng, n);
    MatrixXd A = RandomMatrix(rng, 2, n);
    p.A = Sparse(A);
    p.b = A * x0;
    p.G = Sparse(MatrixXd::Identity(n, n));
    p.l = x0.array() - 3.0;
    p.u = x0.array() + 3.0;
    for (int k = 0; k < 3; ++k) {
      const MatrixXd C = RandomMatrix(rng, 4, n);
      VectorXd d = RandomVector(rng, 4);
      const VectorXd v = C * x0 + d;  // make x0 strictly feasible
      d[0] += v.tail(3).norm() - v[0] + 1.0;
      p.cones.push_back(Cone(C, d));
    }
    const QpResult r = SolveQp(p);
    ASSERT_EQ(r.status, QpStatus::kOptimal) << "trial " << trial << ": " << r.message;
    EXPECT_LE(r.primal_residual, 1e-7);
    EXPECT_LE(r.dual_residual, 1e-6);
    for (size_t k = 0; k < p.cones.size(); ++k) {
      const VectorXd& w = r.cone_duals[k];
      const VectorXd v = p.cones[k].C * r.x + p.cones[k].d;
      EXPECT_GE(w[0] - w.tail(3).norm(), -1e-8);
      EXPECT_GE(v[0] - v.tail(3).norm(), -1e-7);
      EXPECT_NEAR(w.dot(v), 0.0, 1e-6);
    }
  }
}

TEST(QpConeTest, InfeasibleAndUnboundedCones) {
  {  // (x0, x1) in Q and x0 <= -1.
    QpProblem p;
    p.P.resize(2, 2);
    p.q = VectorXd::Zero(2);
    p.A.resize(0, 2);
    MatrixXd G(1, 2);
    G << 1, 0;
    p.G = Sparse(G);
    p.l = VectorXd::Constant(1, -kInf);
    p.u = VectorXd::Constant(1, -1.0);
    p.cones.push_back(Cone(MatrixXd::Identity(2, 2), VectorXd::Zero(2)));
    const QpResult r = SolveQp(p);
    ASSERT_EQ(r.status, QpStatus::kPrimalInfeasible) << r.message;
    const VectorXd& w = r.infeasibility_cone[0];
    EXPECT_GE(w[0] - std::abs(w[1]), -1e-9);
    const VectorXd res = p.G.transpose() * r.infeasibility_z - w;
    EXPECT_LE(res.cwiseAbs().maxCoeff(), 1e-7);
    EXPECT_LT(p.u[0] * std::max(0.0, r.infeasibility_z[0]), -1e-3);
  }
  {  // min -x0 with (x0, x1) in Q.
    QpProblem p;
    p.P.resize(2, 2);
    p.q = VectorXd(2);
    p.q << -1, 0;
    p.A.resize(0, 2);
    p.G.resize(0, 2);
    p.cones.push_back(Cone(MatrixXd::Identity(2, 2), VectorXd::Zero(2)));
    const QpResult r = SolveQp(p);
    ASSERT_EQ(r.status, QpStatus::kDualInfeasible) << r.message;
    const VectorXd& d = r.unbounded_direction;
    EXPECT_LT(p.q.dot(d), -1e-3);
    EXPECT_GE(d[0] - std::abs(d[1]), -1e-7);
  }
}

TEST(QpConeTest, ThrowsOnBadCones) {
  QpProblem p;
  p.P = Sparse(MatrixXd::Identity(2, 2));
  p.q = VectorXd::Zero(2);
  auto expect_throw = [](const QpProblem& prob, const std::string& what) {
    try {
      (void)SolveQp(prob);
      ADD_FAILURE() << "no throw, expected: " << what;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  p.cones.push_back(Cone(MatrixXd::Zero(0, 2), VectorXd::Zero(0)));
  expect_throw(p, "QpProblem.cones[0].C has no rows; expected at least 1");
  p.cones[0] = Cone(MatrixXd::Identity(3, 3), VectorXd::Zero(3));
  expect_throw(p, "QpProblem.cones[0].C has 3 columns; expected 2 (the size of q)");
  p.cones[0] = Cone(MatrixXd::Identity(2, 2), VectorXd::Zero(3));
  expect_throw(p, "QpProblem.cones[0].d has 3 entries; expected 2 (the rows of C)");
  p.cones[0] = Cone(MatrixXd::Identity(2, 2), VectorXd::Constant(2, std::nan("")));
  expect_throw(p, "QpProblem.cones[0].d(0) is nan");
}

}  // namespace
}  // namespace clutterfly::optimization
