#include "clutterfly/geometry/closest_point.h"

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include <Eigen/Dense>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/geometry/vpolytope.h"
#include "clutterfly/geometry/hpolytope.h"
#include "random_polytopes.h"

namespace clutterfly::geometry {
namespace {

using ::testing::HasSubstr;

// Wolfe's algorithm stops at a relative gap of 1e-12 on squared norms: distances agree with the
// brute force to about 1e-9 on unit-size data.
constexpr double kTol = 1e-9;

// Brute force: the nearest point of a hull to the origin is the nearest point of one of its
// faces, edges or vertices, i.e. the affine projection of the origin onto some subset of at most
// 3 points with non-negative barycentric weights (or the origin itself when inside).
double BruteForceDistance(const Eigen::Matrix3Xd& P) {
  const int n = static_cast<int>(P.cols());
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < n; ++i) best = std::min(best, P.col(i).norm());
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      const Eigen::Vector3d d = P.col(j) - P.col(i);
      const double t = -P.col(i).dot(d) / d.squaredNorm();
      if (t >= 0 && t <= 1) best = std::min(best, (P.col(i) + t * d).norm());
      for (int k = j + 1; k < n; ++k) {
        Eigen::Matrix<double, 3, 2> E;
        E << P.col(j) - P.col(i), P.col(k) - P.col(i);
        const Eigen::Matrix2d G = E.transpose() * E;
        if (std::abs(G.determinant()) < 1e-14) continue;
        const Eigen::Vector2d u = G.ldlt().solve(-E.transpose() * P.col(i));
        if (u.minCoeff() >= 0 && u.sum() <= 1) {
          best = std::min(best, (P.col(i) + E * u).norm());
        }
      }
    }
  }
  return best;
}

// Optimality certificate independent of the algorithm: x in the hull (weights) and every point
// p on the far side of the plane through x normal to x (p.x >= |x|^2).
void ExpectCertificate(const Eigen::Matrix3Xd& P, const MinimumNormPointResult& r) {
  ASSERT_GE(r.support_size, 1);
  ASSERT_LE(r.support_size, 4);
  Eigen::Vector3d combo = Eigen::Vector3d::Zero();
  double sum = 0.0;
  for (int i = 0; i < r.support_size; ++i) {
    EXPECT_GT(r.weights[i], 0.0);
    combo += r.weights[i] * P.col(r.support[i]);
    sum += r.weights[i];
  }
  EXPECT_NEAR(sum, 1.0, 1e-12);
  EXPECT_NEAR((combo - r.point).norm(), 0.0, 1e-12);
  const double xx = r.point.squaredNorm();
  const double scale = P.colwise().squaredNorm().maxCoeff();
  for (int j = 0; j < P.cols(); ++j) EXPECT_GE(P.col(j).dot(r.point), xx - 1e-11 * scale);
}

TEST(MinimumNormPoint, RandomCloudsMatchBruteForce) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> offset(-2.0, 2.0);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 1 + trial % 14;
    const Eigen::Vector3d centre(offset(rng), offset(rng), offset(rng));
    const Eigen::Matrix3Xd P = testing::RandomPoints(rng, n, 0.8, centre);
    const MinimumNormPointResult r = MinimumNormPoint(P);
    ExpectCertificate(P, r);
    // When the origin is inside the hull (n >= 4), the brute force over faces does not apply.
    const bool inside = n >= 4 && VPolytope(P).ToHPolytope().Contains(Eigen::Vector3d::Zero());
    if (inside) {
      EXPECT_NEAR(r.distance, 0.0, kTol) << "trial " << trial;
    } else {
      EXPECT_NEAR(r.distance, BruteForceDistance(P), kTol) << "trial " << trial;
    }
    EXPECT_NEAR(r.distance, r.point.norm(), 1e-15);
  }
}

TEST(MinimumNormPoint, OriginInsideGivesZero) {
  Eigen::Matrix3Xd P(3, 8);
  int c = 0;
  for (int i = 0; i < 8; ++i) {
    P.col(c++) = Eigen::Vector3d(i & 1 ? 1 : -1, i & 2 ? 1 : -1, i & 4 ? 1 : -1);
  }
  const MinimumNormPointResult r = MinimumNormPoint(P);
  EXPECT_NEAR(r.distance, 0.0, 1e-12);
}

TEST(MinimumNormPoint, DuplicateCoplanarAndCollinearPoints) {
  // A square in the plane z = 1, every corner repeated, plus its centre: nearest point (0, 0, 1).
  Eigen::Matrix3Xd square(3, 9);
  square << 1, 1, -1, -1, 1, 1, -1, -1, 0,  //
      1, -1, 1, -1, 1, -1, 1, -1, 0,        //
      1, 1, 1, 1, 1, 1, 1, 1, 1;
  MinimumNormPointResult r = MinimumNormPoint(square);
  EXPECT_NEAR((r.point - Eigen::Vector3d(0, 0, 1)).norm(), 0.0, 1e-12);
  ExpectCertificate(square, r);
  // Collinear points on the line x = 2, z = 0: nearest point (2, 0, 0).
  Eigen::Matrix3Xd line(3, 5);
  line << 2, 2, 2, 2, 2, -3, -1, 0.5, 2, 4, 0, 0, 0, 0, 0;
  r = MinimumNormPoint(line);
  EXPECT_NEAR((r.point - Eigen::Vector3d(2, 0, 0)).norm(), 0.0, 1e-12);
  // One point, and the same point twice.
  Eigen::Matrix3Xd one(3, 2);
  one << 1, 1, 2, 2, 3, 3;
  r = MinimumNormPoint(one);
  EXPECT_NEAR(r.distance, std::sqrt(14.0), 1e-12);
  EXPECT_EQ(r.support_size, 1);
}

TEST(MinimumNormPoint, NearlyDegenerateFacet) {
  // Many points on a sphere cap seen head-on: the nearest point is on a tiny facet.
  std::mt19937 rng(4);
  Eigen::Matrix3Xd P(3, 300);
  for (int j = 0; j < 300; ++j) {
    Eigen::Vector3d u = testing::RandomUnitVector(rng);
    u.z() = std::abs(u.z()) + 0.5;
    P.col(j) = Eigen::Vector3d(0, 0, -3) + 2.0 * u.normalized();
  }
  const MinimumNormPointResult r = MinimumNormPoint(P);
  ExpectCertificate(P, r);
  EXPECT_NEAR(r.distance, BruteForceDistance(P), kTol);
}

TEST(ClosestPointInHull, MatchesShiftedMinimumNormPoint) {
  std::mt19937 rng(12);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Matrix3Xd P = testing::RandomPoints(rng, 10);
    const Eigen::Vector3d q = 3.0 * testing::RandomUnitVector(rng);
    const MinimumNormPointResult a = ClosestPointInHull(P, q);
    const MinimumNormPointResult b = MinimumNormPoint(P.colwise() - q);
    EXPECT_NEAR(a.distance, b.distance, 1e-12);
    EXPECT_NEAR((a.point - (b.point + q)).norm(), 0.0, 1e-12);
  }
}

TEST(MinimumNormPointInFrame, MatchesExplicitlyTransformedPoints) {
  std::mt19937 rng(14);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Matrix3Xd P = testing::RandomPoints(rng, 3 + trial % 20, 0.5, testing::RandomUnitVector(rng));
    Eigen::Matrix3d M;
    for (int i = 0; i < 9; ++i) M(i) = u(rng);
    M += 2.0 * Eigen::Matrix3d::Identity();
    const Eigen::Vector3d c = 0.3 * testing::RandomUnitVector(rng);
    const MinimumNormPointResult a = MinimumNormPointInFrame(P, M, c);
    const Eigen::Matrix3Xd T = M * (P.colwise() - c);
    const MinimumNormPointResult b = MinimumNormPoint(T);
    EXPECT_NEAR(a.distance, b.distance, 1e-12) << "trial " << trial;
    EXPECT_NEAR((a.point - b.point).norm(), 0.0, 1e-12);
    ExpectCertificate(T, a);
  }
  EXPECT_THAT([] { (void)MinimumNormPointInFrame(Eigen::Matrix3Xd::Zero(3, 1), Eigen::Matrix3d::Constant(NAN),
                                                 Eigen::Vector3d::Zero()); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("M and c must be finite")));
}

TEST(HullDistance, MatchesExplicitMinkowskiDifference) {
  std::mt19937 rng(13);
  for (int trial = 0; trial < 100; ++trial) {
    const Eigen::Matrix3Xd P = testing::RandomPoints(rng, 2 + trial % 6, 0.5);
    const Eigen::Matrix3Xd Q =
        testing::RandomPoints(rng, 4 + trial % 9, 0.7, 1.5 * testing::RandomUnitVector(rng));
    Eigen::Matrix3Xd D(3, P.cols() * Q.cols());
    for (int i = 0; i < P.cols(); ++i) {
      for (int k = 0; k < Q.cols(); ++k) D.col(i * Q.cols() + k) = P.col(i) - Q.col(k);
    }
    const HullDistanceResult r = HullDistance(P, Q);
    EXPECT_NEAR(r.distance, MinimumNormPoint(D).distance, kTol) << "trial " << trial;
    EXPECT_NEAR((r.point_p - r.point_q).norm(), r.distance, 1e-12);
    EXPECT_NEAR(ClosestPointInHull(P, r.point_p).distance, 0.0, 1e-9);
    EXPECT_NEAR(ClosestPointInHull(Q, r.point_q).distance, 0.0, 1e-9);
  }
}

TEST(HullDistance, SegmentToBox) {
  // Unit box [0,1]^3; segment from (2, 0.5, 3) to (2, 0.5, -3) passes 1 m from the +x face.
  Eigen::Matrix3Xd box(3, 8);
  for (int i = 0; i < 8; ++i) box.col(i) = Eigen::Vector3d(i & 1, (i >> 1) & 1, (i >> 2) & 1);
  Eigen::Matrix3Xd segment(3, 2);
  segment << 2, 2, 0.5, 0.5, 3, -3;
  EXPECT_NEAR(HullDistance(segment, box).distance, 1.0, 1e-12);
  // A diagonal segment passing near the edge x = 1, y = 1.
  segment << 2, 1, 1, 2, 0.5, 0.5;
  EXPECT_NEAR(HullDistance(segment, box).distance, std::sqrt(0.5) * 1.0, 1e-12);
}

TEST(MinimumNormPoint, ThrowsOnBadInput) {
  EXPECT_THAT([] { (void)MinimumNormPoint(Eigen::Matrix3Xd(3, 0)); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("no points")));
  Eigen::Matrix3Xd P = Eigen::Matrix3Xd::Zero(3, 2);
  P(1, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT([&] { (void)MinimumNormPoint(P); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("must be finite")));
  EXPECT_THAT([&] { (void)ClosestPointInHull(Eigen::Matrix3Xd::Zero(3, 1),
                                             Eigen::Vector3d::Constant(NAN)); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("query must be finite")));
  EXPECT_THAT([&] { (void)HullDistance(Eigen::Matrix3Xd(3, 0), Eigen::Matrix3Xd::Zero(3, 1)); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("HullDistance (P)")));
}

}  // namespace
}  // namespace clutterfly::geometry
