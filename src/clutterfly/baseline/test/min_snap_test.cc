#include "clutterfly/baseline/min_snap.h"

#include <cmath>
#include <random>

#include <Eigen/LU>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace clutterfly::baseline {
namespace {

using ::testing::HasSubstr;
using trajectory::PiecewisePolynomial;

std::vector<Eigen::Vector3d> RandomWaypoints(std::mt19937& rng, int n) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Eigen::Vector3d> w;
  for (int i = 0; i < n; ++i) w.emplace_back(u(rng), u(rng), u(rng));
  return w;
}

TEST(MinimumSnapTest, SingleSegmentIsTheClosedFormRestToRestPolynomial) {
  // Rest to rest in one degree-7 piece: p(s) = a + (b - a)(35 s^4 - 84 s^5 + 70 s^6 - 20 s^7).
  const Eigen::Vector3d a(0.1, 0.2, 0.3), b(1.0, -0.5, 0.8);
  const MinimumSnapResult r = MinimumSnapThroughWaypoints({a, b}, {2.0});
  ASSERT_EQ(r.trajectory.num_pieces(), 1);
  EXPECT_EQ(r.trajectory.degree(), 7);
  for (int i = 0; i <= 20; ++i) {
    const double s = i / 20.0;
    const double h = 35 * std::pow(s, 4) - 84 * std::pow(s, 5) + 70 * std::pow(s, 6) - 20 * std::pow(s, 7);
    EXPECT_TRUE(r.trajectory.Position(2.0 * s).isApprox(a + h * (b - a), 1e-10)) << s;
  }
}

TEST(MinimumSnapTest, InterpolatesRestsAtBothEndsAndIsC6) {
  std::mt19937 rng(4);
  const std::vector<Eigen::Vector3d> w = RandomWaypoints(rng, 6);
  const std::vector<double> T = DurationsFromNominalSpeed(w, 0.8);
  const MinimumSnapResult r = MinimumSnapThroughWaypoints(w, T);
  double t = 0.0;
  for (size_t i = 0; i < w.size(); ++i) {
    EXPECT_TRUE(r.trajectory.Position(t).isApprox(w[i], 1e-9)) << i;
    if (i + 1 < w.size()) t += T[i];
  }
  for (int order = 1; order <= 3; ++order) {
    EXPECT_LT(r.trajectory.Position(0.0, order).norm(), 1e-8) << order;
    EXPECT_LT(r.trajectory.Position(r.trajectory.total_duration(), order).norm(), 1e-7) << order;
  }
  // Optimality makes orders 4 to 6 continuous although only 1 to 4 are imposed (the
  // tolerance is loose because sixth derivatives of this path are of order 1e5 m/s^6).
  EXPECT_LT(r.trajectory.ContinuityError(6), 1e-5 * std::max(1.0, std::abs(r.trajectory.Position(T[0], 6).norm())));
}

TEST(MinimumSnapTest, EveryContinuityOrderGivesTheSameSpline) {
  // Order 6 leaves no freedom (a square interpolation system, no cost involved); orders 3 to 5
  // are genuine QPs. All must coincide.
  std::mt19937 rng(8);
  const std::vector<Eigen::Vector3d> w = RandomWaypoints(rng, 7);
  const std::vector<double> T = DurationsFromNominalSpeed(w, 1.3);
  MinimumSnapOptions o6;
  o6.continuity_order = 6;
  const MinimumSnapResult ref = MinimumSnapThroughWaypoints(w, T, o6);
  for (int order : {3, 4, 5}) {
    MinimumSnapOptions o;
    o.continuity_order = order;
    const MinimumSnapResult r = MinimumSnapThroughWaypoints(w, T, o);
    for (int j = 0; j < r.trajectory.num_pieces(); ++j) {
      EXPECT_TRUE(r.trajectory.control_points(j).isApprox(ref.trajectory.control_points(j), 1e-7))
          << order << " piece " << j;
    }
    EXPECT_NEAR(r.snap_cost, ref.snap_cost, 1e-7 * ref.snap_cost);
  }
}

TEST(MinimumSnapTest, SnapCostMatchesQuadrature) {
  std::mt19937 rng(9);
  const std::vector<Eigen::Vector3d> w = RandomWaypoints(rng, 4);
  const std::vector<double> T = DurationsFromNominalSpeed(w, 1.0);
  const MinimumSnapResult r = MinimumSnapThroughWaypoints(w, T);
  // Composite Simpson per piece on the fourth derivative from Evaluate().
  double quad = 0.0;
  for (int j = 0; j < r.trajectory.num_pieces(); ++j) {
    const int n = 2000;
    const double h = 1.0 / n;
    for (int i = 0; i <= n; ++i) {
      const double wgt = (i == 0 || i == n) ? 1 : (i % 2 ? 4 : 2);
      quad += wgt * h / 3 * T[j] * r.trajectory.EvaluatePiece(j, i * h, 4).head<3>().squaredNorm();
    }
  }
  EXPECT_NEAR(r.snap_cost, quad, 1e-8 * quad);
  EXPECT_NEAR(IntegratedSquaredSnap(r.trajectory), r.snap_cost, 1e-12 * quad);
}

// d^r/ds^r of s^k at s.
double MonoDer(int k, int r, double s) {
  if (k < r) return 0.0;
  double f = 1.0;
  for (int i = 0; i < r; ++i) f *= (k - i);
  return f * std::pow(s, k - r);
}

// A feasible competitor built piece by piece: a degree-7 Hermite interpolant of given positions
// and derivatives 1..3 at every knot (C^3 by construction).
PiecewisePolynomial Hermite(const std::vector<Eigen::Vector3d>& w, const std::vector<double>& T,
                            const std::vector<Eigen::Matrix3d>& knot_derivs) {
  std::vector<Eigen::MatrixXd> pieces;
  for (size_t j = 0; j + 1 < w.size(); ++j) {
    Eigen::Matrix<double, 8, 8> M;
    Eigen::Matrix<double, 8, 3> rhs;
    for (int r = 0; r < 4; ++r) {
      for (int k = 0; k < 8; ++k) {
        M(r, k) = MonoDer(k, r, 0.0);
        M(4 + r, k) = MonoDer(k, r, 1.0);
      }
      const double scale = std::pow(T[j], r);  // physical to normalized time
      rhs.row(r) = r == 0 ? w[j].transpose() : Eigen::RowVector3d(scale * knot_derivs[j].row(r - 1));
      rhs.row(4 + r) = r == 0 ? w[j + 1].transpose() : Eigen::RowVector3d(scale * knot_derivs[j + 1].row(r - 1));
    }
    const Eigen::Matrix<double, 8, 3> c = M.fullPivLu().solve(rhs);
    pieces.push_back(trajectory::MonomialToBernstein(7) * c);
  }
  return PiecewisePolynomial(T, pieces);
}

TEST(MinimumSnapTest, NoFeasibleCompetitorHasLessSnap) {
  std::mt19937 rng(12);
  const std::vector<Eigen::Vector3d> w = RandomWaypoints(rng, 5);
  const std::vector<double> T = DurationsFromNominalSpeed(w, 1.0);
  const MinimumSnapResult opt = MinimumSnapThroughWaypoints(w, T);
  // The optimum's own knot derivatives reproduce it (checks the competitor construction).
  std::vector<Eigen::Matrix3d> own(w.size());
  double t = 0.0;
  for (size_t i = 0; i < w.size(); ++i) {
    for (int r = 1; r <= 3; ++r) own[i].row(r - 1) = opt.trajectory.Position(t, r).transpose();
    if (i + 1 < w.size()) t += T[i];
  }
  EXPECT_NEAR(IntegratedSquaredSnap(Hermite(w, T, own)), opt.snap_cost, 1e-6 * opt.snap_cost);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    std::vector<Eigen::Matrix3d> d = own;
    const double size = trial < 25 ? 1e-3 : 0.5;
    for (size_t i = 1; i + 1 < w.size(); ++i) {  // ends stay at rest
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) d[i](r, c) += size * n(rng) * std::pow(10.0, r);
      }
    }
    EXPECT_GE(IntegratedSquaredSnap(Hermite(w, T, d)), opt.snap_cost * (1 - 1e-9)) << trial;
  }
}

TEST(MinimumSnapTest, ThrowsOnBadArguments) {
  using Msg = std::invalid_argument;
  const Eigen::Vector3d a(0, 0, 0), b(1, 0, 0);
  EXPECT_THAT([&] { (void)MinimumSnapThroughWaypoints({a}, {}); },
              ::testing::ThrowsMessage<Msg>(HasSubstr("1 waypoints; expected at least 2")));
  EXPECT_THAT([&] { (void)MinimumSnapThroughWaypoints({a, b}, {1.0, 2.0}); },
              ::testing::ThrowsMessage<Msg>(HasSubstr("2 durations for 2 waypoints; expected 1")));
  EXPECT_THAT([&] { (void)MinimumSnapThroughWaypoints({a, b}, {0.0}); },
              ::testing::ThrowsMessage<Msg>(HasSubstr("durations[0] = 0")));
  EXPECT_THAT([&] { (void)MinimumSnapThroughWaypoints({a, Eigen::Vector3d(NAN, 0, 0)}, {1.0}); },
              ::testing::ThrowsMessage<Msg>(HasSubstr("waypoint 1 is not finite")));
  MinimumSnapOptions o;
  o.continuity_order = 2;
  EXPECT_THAT([&] { (void)MinimumSnapThroughWaypoints({a, b}, {1.0}, o); },
              ::testing::ThrowsMessage<Msg>(HasSubstr("continuity_order = 2")));
  EXPECT_THAT([&] { (void)DurationsFromNominalSpeed({a, b}, 0.0); },
              ::testing::ThrowsMessage<Msg>(HasSubstr("speed = 0")));
  EXPECT_THAT([&] { (void)DurationsFromNominalSpeed({a, b}, 1.0, -1.0); },
              ::testing::ThrowsMessage<Msg>(HasSubstr("min_duration = -1")));
  const PiecewisePolynomial planar({1.0}, {Eigen::MatrixXd::Zero(6, 2)});
  EXPECT_THAT([&] { (void)IntegratedSquaredSnap(planar); },
              ::testing::ThrowsMessage<Msg>(HasSubstr("2 outputs; expected at least 3")));
}

TEST(MinimumSnapTest, DurationsFollowLengths) {
  const std::vector<double> T = DurationsFromNominalSpeed(
      {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(2, 0, 0), Eigen::Vector3d(2, 0, 0)}, 4.0, 0.05);
  ASSERT_EQ(T.size(), 2u);
  EXPECT_DOUBLE_EQ(T[0], 0.5);
  EXPECT_DOUBLE_EQ(T[1], 0.05);
}

}  // namespace
}  // namespace clutterfly::baseline
