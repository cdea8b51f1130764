#include "clutterfly/geometry/hpolytope.h"

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include <Eigen/Dense>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/geometry/closest_point.h"
#include "clutterfly/geometry/vpolytope.h"
#include "random_polytopes.h"

namespace clutterfly::geometry {
namespace {

using ::testing::HasSubstr;

// Vertices come from qhull on the polar dual: coordinates carry round-off of order 1e-12
// relative to the polytope size (1 to 3 m here).
constexpr double kTol = 1e-9;

HPolytope UnitCube() {
  return HPolytope::FromBox(Eigen::AlignedBox3d(Eigen::Vector3d::Constant(-0.5),
                                                Eigen::Vector3d::Constant(0.5)));
}

TEST(HPolytope, ConstructorNormalizesRows) {
  Eigen::MatrixX3d A(2, 3);
  A << 2, 0, 0, 0, 3, 4;
  const HPolytope P(A, Eigen::Vector2d(4, 10));
  EXPECT_NEAR(P.A().row(0).norm(), 1.0, 1e-15);
  EXPECT_NEAR(P.b()[0], 2.0, 1e-15);
  EXPECT_NEAR(P.b()[1], 2.0, 1e-15);
  EXPECT_EQ(P.num_faces(), 2);
}

TEST(HPolytope, ConstructorThrows) {
  EXPECT_THAT([] { HPolytope(Eigen::MatrixX3d::Ones(3, 3), Eigen::VectorXd::Ones(2)); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("A has 3 rows but b has 2 entries")));
  Eigen::MatrixX3d A = Eigen::MatrixX3d::Ones(2, 3);
  A(1, 2) = std::numeric_limits<double>::infinity();
  EXPECT_THAT([&] { HPolytope(A, Eigen::VectorXd::Ones(2)); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("must be finite")));
  A.setOnes();
  A.row(1).setZero();
  EXPECT_THAT([&] { HPolytope(A, Eigen::VectorXd::Ones(2)); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("row 1 of A is zero")));
}

TEST(HPolytope, FromBoxFaceOrderAndThrows) {
  const HPolytope P = HPolytope::FromBox(
      Eigen::AlignedBox3d(Eigen::Vector3d(0, 1, 2), Eigen::Vector3d(3, 4, 5)));
  ASSERT_EQ(P.num_faces(), 6);
  EXPECT_EQ(P.A().row(0), Eigen::RowVector3d(1, 0, 0));
  EXPECT_EQ(P.A().row(3), Eigen::RowVector3d(0, -1, 0));
  EXPECT_EQ(P.b()[4], 5.0);
  EXPECT_EQ(P.b()[5], -2.0);
  EXPECT_THAT(
      [] {
        (void)HPolytope::FromBox(
            Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, NAN), Eigen::Vector3d(1, 1, 1)));
      },
      ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("must be finite")));
  EXPECT_THAT([] { (void)HPolytope::FromBox(Eigen::AlignedBox3d()); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("the box is empty")));
  EXPECT_THAT(
      [] {
        (void)HPolytope::FromBox(Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, 1),
                                                     Eigen::Vector3d(1, 1, 0)));
      },
      ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("the box is empty")));
}

TEST(HPolytope, ContainsAndMaxViolation) {
  const HPolytope P = UnitCube();
  EXPECT_TRUE(P.Contains(Eigen::Vector3d(0.5, 0, 0)));
  EXPECT_FALSE(P.Contains(Eigen::Vector3d(0.5 + 1e-9, 0, 0)));
  EXPECT_TRUE(P.Contains(Eigen::Vector3d(0.5 + 1e-9, 0, 0), 2e-9));
  EXPECT_NEAR(P.MaxViolation(Eigen::Vector3d(0.1, 0.2, 0)), -0.3, 1e-15);
  EXPECT_NEAR(P.MaxViolation(Eigen::Vector3d(2, 0, 0)), 1.5, 1e-15);
  EXPECT_EQ(HPolytope().MaxViolation(Eigen::Vector3d::Zero()),
            -std::numeric_limits<double>::infinity());
}

TEST(HPolytope, RoundTripOnRandomPolytopes) {
  std::mt19937 rng(31);
  for (int trial = 0; trial < 40; ++trial) {
    const HPolytope H = testing::RandomHPolytope(rng, 8 + trial);
    const VPolytope V = H.ToVPolytope();
    // Every vertex lies in H and on at least 3 of its faces.
    for (int j = 0; j < V.num_vertices(); ++j) {
      const Eigen::Vector3d v = V.vertices().col(j);
      EXPECT_LE(H.MaxViolation(v), kTol);
      const Eigen::VectorXd slack = H.b() - H.A() * v;
      EXPECT_GE((slack.array().abs() < 1e-8).count(), 3);
    }
    const HPolytope H2 = V.ToHPolytope();
    const VPolytope V2 = H2.ToVPolytope();
    // Compare as sets: each vertex set lies in the other's inequalities.
    for (int j = 0; j < V2.num_vertices(); ++j) EXPECT_LE(H.MaxViolation(V2.vertices().col(j)), kTol);
    for (int j = 0; j < V.num_vertices(); ++j) EXPECT_LE(H2.MaxViolation(V.vertices().col(j)), kTol);
    EXPECT_EQ(V.num_vertices(), V2.num_vertices());
    // qhull's facets are exactly the irredundant faces.
    EXPECT_EQ(H2.num_faces(), H.ReduceRedundant().num_faces());
    EXPECT_NEAR(H.Volume(), V.Volume(), 1e-9);
    EXPECT_NEAR(H2.Volume(), V.Volume(), 1e-9);
  }
}

TEST(HPolytope, VolumeMatchesMonteCarlo) {
  std::mt19937 rng(32);
  const HPolytope H = testing::RandomHPolytope(rng, 12);
  const Eigen::AlignedBox3d box = H.BoundingBox();
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int samples = 100000;
  int hits = 0;
  for (int s = 0; s < samples; ++s) {
    const Eigen::Vector3d x =
        box.min() + box.sizes().cwiseProduct(Eigen::Vector3d(u(rng), u(rng), u(rng)));
    hits += H.Contains(x) ? 1 : 0;
  }
  // Binomial standard error below 0.5 %; allow 2 %.
  EXPECT_NEAR(box.volume() * hits / samples / H.Volume(), 1.0, 0.02);
}

TEST(HPolytope, InflatingUnitCube) {
  for (double r : {0.0, 0.01, 0.06, 0.5}) {
    const HPolytope inflated = UnitCube().Inflated(r);
    const VPolytope V = inflated.ToVPolytope();
    ASSERT_EQ(V.num_vertices(), 8);
    for (int j = 0; j < 8; ++j) {
      EXPECT_NEAR(V.vertices().col(j).cwiseAbs().maxCoeff(), 0.5 + r, kTol);
      EXPECT_NEAR(V.vertices().col(j).cwiseAbs().minCoeff(), 0.5 + r, kTol);
    }
    EXPECT_NEAR(inflated.Volume(), std::pow(1.0 + 2.0 * r, 3), 1e-9);
    // Contains the Minkowski sum: a point at distance r from a corner, along the diagonal.
    EXPECT_TRUE(inflated.Contains(Eigen::Vector3d::Constant(0.5 + r / std::sqrt(3.0)), 1e-12));
  }
  EXPECT_THAT([] { (void)UnitCube().Inflated(-0.1); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("distance is -0.1")));
  EXPECT_THAT([] { (void)UnitCube().Inflated(NAN); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("expected a finite value >= 0")));
}

TEST(HPolytope, InflationContainsMinkowskiSumOfRandomPolytopes) {
  std::mt19937 rng(33);
  for (int trial = 0; trial < 10; ++trial) {
    const HPolytope H = testing::RandomHPolytope(rng, 10);
    const double r = 0.1;
    const HPolytope inflated = H.Inflated(r);
    const VPolytope V = H.ToVPolytope();
    for (int s = 0; s < 500; ++s) {
      const int j = static_cast<int>(rng() % V.num_vertices());
      const Eigen::Vector3d y = V.vertices().col(j) + r * testing::RandomUnitVector(rng);
      EXPECT_TRUE(inflated.Contains(y, 1e-12));
    }
  }
}

// Brute force Chebyshev ball: the LP optimum has 4 tight constraints a_i.x + r = b_i.
HPolytope::Ball BruteForceChebyshev(const HPolytope& H) {
  HPolytope::Ball best{Eigen::Vector3d::Zero(), -std::numeric_limits<double>::infinity()};
  const int m = H.num_faces();
  for (int i = 0; i < m; ++i)
    for (int j = i + 1; j < m; ++j)
      for (int k = j + 1; k < m; ++k)
        for (int l = k + 1; l < m; ++l) {
          Eigen::Matrix4d M;
          Eigen::Vector4d rhs;
          const int idx[4] = {i, j, k, l};
          for (int t = 0; t < 4; ++t) {
            M.block<1, 3>(t, 0) = H.A().row(idx[t]);
            M(t, 3) = 1.0;
            rhs[t] = H.b()[idx[t]];
          }
          if (std::abs(M.determinant()) < 1e-10) continue;
          const Eigen::Vector4d z = M.partialPivLu().solve(rhs);
          if (H.MaxViolation(z.head<3>()) + z[3] <= 1e-9 && z[3] > best.radius) {
            best = {z.head<3>(), z[3]};
          }
        }
  return best;
}

TEST(HPolytope, ChebyshevBallMatchesBruteForce) {
  std::mt19937 rng(34);
  for (int trial = 0; trial < 25; ++trial) {
    const HPolytope H = testing::RandomHPolytope(rng, 4 + trial % 8);
    const HPolytope::Ball ball = H.ChebyshevBall();
    const HPolytope::Ball brute = BruteForceChebyshev(H);
    EXPECT_NEAR(ball.radius, brute.radius, 1e-9) << "trial " << trial;
    EXPECT_NEAR(-H.MaxViolation(ball.center), ball.radius, 1e-12);
  }
  const HPolytope::Ball cube = UnitCube().ChebyshevBall();
  EXPECT_NEAR(cube.radius, 0.5, 1e-12);
  EXPECT_NEAR(cube.center.norm(), 0.0, 1e-12);
  // A half-space admits arbitrarily large balls; an empty set has a negative radius.
  Eigen::MatrixX3d A(1, 3);
  A << 0, 0, 1;
  EXPECT_TRUE(std::isinf(HPolytope(A, Eigen::VectorXd::Zero(1)).ChebyshevBall().radius));
  const HPolytope empty = UnitCube().Intersection(UnitCube().Inflated(0.0).Intersection(
      HPolytope::FromBox(Eigen::AlignedBox3d(Eigen::Vector3d(2, 2, 2), Eigen::Vector3d(3, 3, 3)))));
  EXPECT_LT(empty.ChebyshevBall().radius, 0.0);
  // A slab is unbounded but its largest ball is finite.
  Eigen::MatrixX3d S(2, 3);
  S << 0, 0, 1, 0, 0, -1;
  EXPECT_NEAR(HPolytope(S, Eigen::Vector2d(1, 1)).ChebyshevBall().radius, 1.0, 1e-12);
}

TEST(HPolytope, EmptyAndBoundedPredicates) {
  EXPECT_FALSE(UnitCube().IsEmpty());
  EXPECT_TRUE(UnitCube().IsBounded());
  EXPECT_FALSE(HPolytope().IsEmpty());
  EXPECT_FALSE(HPolytope().IsBounded());
  const HPolytope far = HPolytope::FromBox(
      Eigen::AlignedBox3d(Eigen::Vector3d(2, 0, 0), Eigen::Vector3d(3, 1, 1)));
  EXPECT_TRUE(UnitCube().Intersection(far).IsEmpty());
  EXPECT_FALSE(UnitCube().Intersection(far).IsBounded());
  // A flat box (zero thickness) is not empty.
  const HPolytope flat = HPolytope::FromBox(
      Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 1, 0)));
  EXPECT_FALSE(flat.IsEmpty());
  // Five faces of a cube: unbounded.
  const HPolytope open(UnitCube().A().topRows(5), UnitCube().b().head(5));
  EXPECT_FALSE(open.IsBounded());
}

TEST(HPolytope, IntersectsMatchesHullDistance) {
  std::mt19937 rng(35);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int intersecting = 0;
  for (int trial = 0; trial < 80; ++trial) {
    // Small random polytopes (hulls of random points) at random separations.
    const VPolytope P(testing::RandomPoints(rng, 8, 0.5));
    const VPolytope Q(testing::RandomPoints(rng, 8, 0.5, (0.2 + 1.3 * u(rng)) *
                                                              testing::RandomUnitVector(rng)));
    const bool brute = HullDistance(P.vertices(), Q.vertices()).distance > 1e-9;
    const bool intersects = P.ToHPolytope().Intersects(Q.ToHPolytope());
    EXPECT_EQ(intersects, !brute) << "trial " << trial;
    intersecting += intersects ? 1 : 0;
  }
  EXPECT_GT(intersecting, 10);  // both outcomes exercised
  EXPECT_LT(intersecting, 70);
}

TEST(HPolytope, IntersectsToleranceSemantics) {
  const HPolytope a = HPolytope::FromBox(
      Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 1, 1)));
  const HPolytope touching = HPolytope::FromBox(
      Eigen::AlignedBox3d(Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(2, 1, 1)));
  EXPECT_FALSE(a.Intersects(touching));
  EXPECT_TRUE(a.Intersects(touching, -1e-9));
  // Overlap of 0.02 m in x: the intersection holds a ball of radius 0.01 m.
  const HPolytope overlapping = HPolytope::FromBox(
      Eigen::AlignedBox3d(Eigen::Vector3d(0.98, 0, 0), Eigen::Vector3d(2, 1, 1)));
  EXPECT_TRUE(a.Intersects(overlapping));
  EXPECT_TRUE(a.Intersects(overlapping, 0.009));
  EXPECT_FALSE(a.Intersects(overlapping, 0.011));
  EXPECT_TRUE(a.Intersects(HPolytope()));
}

// Brute-force distance from x to a bounded polytope: the nearest point lies on some face; project
// onto every face plane and pair of planes and triple (vertex), keep feasible projections.
double BruteForceDistance(const HPolytope& H, const Eigen::Vector3d& x) {
  if (H.Contains(x)) return 0.0;
  double best = std::numeric_limits<double>::infinity();
  const int m = H.num_faces();
  auto consider = [&](const Eigen::Vector3d& y) {
    if (H.MaxViolation(y) <= 1e-9) best = std::min(best, (y - x).norm());
  };
  for (int i = 0; i < m; ++i) {
    const Eigen::Vector3d a = H.A().row(i).transpose();
    consider(x - (a.dot(x) - H.b()[i]) * a);
    for (int j = i + 1; j < m; ++j) {
      Eigen::Matrix<double, 2, 3> N;
      N << H.A().row(i), H.A().row(j);
      const Eigen::Matrix2d G = N * N.transpose();
      if (std::abs(G.determinant()) < 1e-12) continue;
      const Eigen::Vector2d lambda = G.ldlt().solve(N * x - Eigen::Vector2d(H.b()[i], H.b()[j]));
      consider(x - N.transpose() * lambda);
    }
  }
  const VPolytope V = H.ToVPolytope();
  for (int j = 0; j < V.num_vertices(); ++j) consider(V.vertices().col(j));
  return best;
}

TEST(HPolytope, DistanceMatchesWolfeAndBruteForce) {
  std::mt19937 rng(36);
  for (int trial = 0; trial < 40; ++trial) {
    const HPolytope H = testing::RandomHPolytope(rng, 6 + trial % 10);
    const VPolytope V = H.ToVPolytope();
    for (int s = 0; s < 5; ++s) {
      const Eigen::Vector3d x = (0.5 + 3.0 * (s / 4.0)) * testing::RandomUnitVector(rng);
      const double d = H.Distance(x);
      EXPECT_NEAR(d, V.Closest(x).distance, 1e-8) << "trial " << trial;
      EXPECT_NEAR(d, BruteForceDistance(H, x), 1e-8) << "trial " << trial;
    }
  }
  // Unbounded sets: a half-space and a wedge.
  Eigen::MatrixX3d A(1, 3);
  A << 0, 0, 1;
  EXPECT_NEAR(HPolytope(A, Eigen::VectorXd::Zero(1)).Distance(Eigen::Vector3d(5, 5, 2)), 2.0,
              1e-12);
  Eigen::MatrixX3d W(2, 3);
  W << 1, 0, 0, 0, 1, 0;
  EXPECT_NEAR(HPolytope(W, Eigen::Vector2d::Zero()).Distance(Eigen::Vector3d(3, 4, 7)), 5.0,
              1e-12);
  EXPECT_EQ(UnitCube().Distance(Eigen::Vector3d(0.1, 0.2, 0.3)), 0.0);
}

TEST(HPolytope, DistanceThrowsOnEmpty) {
  const HPolytope empty = UnitCube().Intersection(HPolytope::FromBox(
      Eigen::AlignedBox3d(Eigen::Vector3d(2, 2, 2), Eigen::Vector3d(3, 3, 3))));
  EXPECT_THAT([&] { (void)empty.Distance(Eigen::Vector3d(5, 5, 5)); },
              ::testing::ThrowsMessage<std::logic_error>(HasSubstr("the polytope is empty")));
}

TEST(HPolytope, BoundingBoxOfRotatedCube) {
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const HPolytope cube = UnitCube();
  const HPolytope rotated(cube.A() * R.transpose(), cube.b() + cube.A() * R.transpose() *
                                                                   Eigen::Vector3d(1, 2, 3));
  const VPolytope V = rotated.ToVPolytope();
  const Eigen::AlignedBox3d box = rotated.BoundingBox();
  EXPECT_NEAR((box.min() - V.BoundingBox().min()).norm(), 0.0, kTol);
  EXPECT_NEAR((box.max() - V.BoundingBox().max()).norm(), 0.0, kTol);
  EXPECT_NEAR(rotated.Volume(), 1.0, 1e-9);
  Eigen::MatrixX3d A(1, 3);
  A << 0, 0, 1;
  EXPECT_THAT([&] { (void)HPolytope(A, Eigen::VectorXd::Zero(1)).BoundingBox(); },
              ::testing::ThrowsMessage<std::logic_error>(HasSubstr("unbounded")));
  const HPolytope empty = cube.Intersection(cube.Inflated(0.0).Intersection(HPolytope::FromBox(
      Eigen::AlignedBox3d(Eigen::Vector3d(2, 2, 2), Eigen::Vector3d(3, 3, 3)))));
  EXPECT_THAT([&] { (void)empty.BoundingBox(); },
              ::testing::ThrowsMessage<std::logic_error>(HasSubstr("empty")));
}

TEST(HPolytope, ReduceRedundantRemovesImpliedFaces) {
  const HPolytope cube = UnitCube();
  Eigen::MatrixX3d A(10, 3);
  Eigen::VectorXd b(10);
  A.topRows(6) = cube.A();
  b.head(6) = cube.b();
  A.row(6) = cube.A().row(0);  // duplicate
  b[6] = cube.b()[0];
  A.row(7) = cube.A().row(2);  // parallel, farther out
  b[7] = 3.0;
  A.row(8) = Eigen::RowVector3d(1, 1, 1).normalized();  // touches only the corner
  b[8] = 1.5 / std::sqrt(3.0);
  A.row(9) = Eigen::RowVector3d(1, 1, 0).normalized();  // cuts an edge: not redundant
  b[9] = 0.9 / std::sqrt(2.0);
  const HPolytope reduced = HPolytope(A, b).ReduceRedundant();
  EXPECT_EQ(reduced.num_faces(), 7);
  EXPECT_NEAR(reduced.Volume(), HPolytope(A, b).Volume(), 1e-12);
  // The empty set is returned unchanged.
  const HPolytope empty = cube.Intersection(HPolytope::FromBox(
      Eigen::AlignedBox3d(Eigen::Vector3d(2, 2, 2), Eigen::Vector3d(3, 3, 3))));
  EXPECT_EQ(empty.ReduceRedundant().num_faces(), 12);
}

TEST(HPolytope, ToVPolytopeThrows) {
  const HPolytope empty = UnitCube().Intersection(HPolytope::FromBox(
      Eigen::AlignedBox3d(Eigen::Vector3d(2, 2, 2), Eigen::Vector3d(3, 3, 3))));
  EXPECT_THAT([&] { (void)empty.ToVPolytope(); },
              ::testing::ThrowsMessage<std::logic_error>(HasSubstr("the polytope is empty")));
  const HPolytope open(UnitCube().A().topRows(5), UnitCube().b().head(5));
  EXPECT_THAT([&] { (void)open.ToVPolytope(); },
              ::testing::ThrowsMessage<std::logic_error>(HasSubstr("unbounded")));
  // Many faces but all normals in one plane: an infinite prism.
  Eigen::MatrixX3d prism(8, 3);
  for (int i = 0; i < 8; ++i) prism.row(i) << std::cos(i * M_PI / 4), std::sin(i * M_PI / 4), 0;
  EXPECT_THAT([&] { (void)HPolytope(prism, Eigen::VectorXd::Ones(8)).ToVPolytope(); },
              ::testing::ThrowsMessage<std::logic_error>(HasSubstr("unbounded")));
  EXPECT_THAT([&] { (void)HPolytope().Volume(); },
              ::testing::ThrowsMessage<std::logic_error>(HasSubstr("unbounded")));
  const HPolytope flat = HPolytope::FromBox(
      Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 1, 0)));
  EXPECT_THAT([&] { (void)flat.ToVPolytope(); },
              ::testing::ThrowsMessage<std::logic_error>(HasSubstr("lower-dimensional")));
}

}  // namespace
}  // namespace clutterfly::geometry
