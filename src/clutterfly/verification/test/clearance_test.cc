#include "clutterfly/verification/clearance.h"

#include <cmath>
#include <numbers>
#include <random>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/environment/environment.h"
#include "clutterfly/geometry/hpolytope.h"
#include "clutterfly/geometry/vpolytope.h"
#include "clutterfly/testing/test_utils.h"
#include "clutterfly/verification/sampled_check.h"

namespace clutterfly::verification {
namespace {

using ::testing::HasSubstr;
using clutterfly::testing::BoxPoints;
using trajectory::PiecewisePolynomial;

PiecewisePolynomial Segment(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double duration,
                            int degree) {
  Eigen::MatrixXd P(2, 3);
  P.row(0) = a.transpose();
  P.row(1) = b.transpose();
  return PiecewisePolynomial({duration}, {P}).Elevated(degree);
}

double PointBoxDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& lo,
                        const Eigen::Vector3d& hi) {
  return (lo - p).cwiseMax(p - hi).cwiseMax(Eigen::Vector3d::Zero()).norm();
}

// Independent reference: the distance from a point moving on a line to a box is convex in the
// line parameter, so ternary search finds its minimum to rounding.
double LineBoxDistance(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& lo,
                       const Eigen::Vector3d& hi) {
  double l = 0.0, r = 1.0;
  for (int i = 0; i < 300; ++i) {
    const double m1 = l + (r - l) / 3, m2 = r - (r - l) / 3;
    if (PointBoxDistance(a + m1 * (b - a), lo, hi) <= PointBoxDistance(a + m2 * (b - a), lo, hi)) {
      r = m2;
    } else {
      l = m1;
    }
  }
  return PointBoxDistance(a + 0.5 * (l + r) * (b - a), lo, hi);
}

TEST(ClearanceTest, LinesPastABoxHaveTheExactClearance) {
  // The bounds are proven to 1e-9 m; the reference is exact to about 1e-15 m.
  constexpr double kTol = 1e-9;
  const Eigen::Vector3d lo(-0.1, -0.1, -0.1), hi(0.1, 0.1, 0.1);
  const Eigen::Matrix3Xd box = BoxPoints(lo, hi);
  struct Case {
    Eigen::Vector3d a, b;
  };
  const std::vector<Case> cases = {
      {{-1, 0.3, 0}, {1, 0.3, 0}},          // parallel to a face: constant distance 0.2
      {{-1, 0.3, 0.25}, {1, 0.3, 0.25}},    // parallel to an edge: sqrt(0.2^2 + 0.15^2)
      {{-1, -0.5, 0.4}, {1, 0.9, -0.3}},    // skew
      {{0.5, 0.5, -1}, {0.3, 0.2, 1}},      // past a vertical edge region
      {{-1, -1, -1}, {1, 1, 1.3}},          // through the box: 0
  };
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Case> all = cases;
  for (int i = 0; i < 40; ++i) {
    all.push_back({{u(rng), u(rng), u(rng)}, {u(rng), u(rng), u(rng)}});
  }
  for (size_t i = 0; i < all.size(); ++i) {
    const double expected = LineBoxDistance(all[i].a, all[i].b, lo, hi);
    for (int degree : {1, 5}) {
      const ClearanceResult r = CheckClearance(Segment(all[i].a, all[i].b, 2.0, degree), {box}, 0.05);
      EXPECT_LE(r.min_distance_lower, expected + kTol) << i;
      EXPECT_GE(r.min_distance_upper, expected - kTol) << i;
      EXPECT_LE(r.min_distance_upper - r.min_distance_lower, 1e-9 + 1e-12) << i;
      EXPECT_EQ(r.worst_obstacle, 0);
      EXPECT_EQ(r.verdict, expected >= 0.05 + kTol ? ClearanceVerdict::kClear
                                                    : ClearanceVerdict::kPenetrates)
          << i;
    }
  }
  EXPECT_NEAR(LineBoxDistance(cases[1].a, cases[1].b, lo, hi), std::hypot(0.2, 0.15), 1e-12);
}

// Polynomial helpers for the exact 2-D reference below (ascending powers of s).
Eigen::VectorXd PolyMul(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  Eigen::VectorXd c = Eigen::VectorXd::Zero(a.size() + b.size() - 1);
  for (int i = 0; i < a.size(); ++i) {
    for (int j = 0; j < b.size(); ++j) c[i + j] += a[i] * b[j];
  }
  return c;
}
Eigen::VectorXd PolyDer(const Eigen::VectorXd& a) {
  if (a.size() <= 1) return Eigen::VectorXd::Zero(1);
  Eigen::VectorXd d(a.size() - 1);
  for (int k = 1; k < a.size(); ++k) d[k - 1] = k * a[k];
  return d;
}
double PolyEval(const Eigen::VectorXd& a, double s) {
  double v = 0.0;
  for (int k = static_cast<int>(a.size()) - 1; k >= 0; --k) v = v * s + a[k];
  return v;
}

// Exact least distance from a planar polynomial curve that stays outside a convex polygon
// (counter-clockwise vertices) to the polygon, through the real roots of polynomials: for each
// vertex the critical points of the squared distance, for each edge the critical points of the
// signed distance to its line inside the edge's slab and the slab's boundary crossings.
double CurvePolygonDistance(const PiecewisePolynomial& curve,
                            const std::vector<Eigen::Vector2d>& polygon) {
  double best = std::numeric_limits<double>::infinity();
  const Eigen::MatrixXd M = trajectory::BernsteinToMonomial(curve.degree());
  for (int j = 0; j < curve.num_pieces(); ++j) {
    const Eigen::VectorXd cx = M * curve.control_points(j).col(0);
    const Eigen::VectorXd cy = M * curve.control_points(j).col(1);
    for (size_t i = 0; i < polygon.size(); ++i) {
      const Eigen::Vector2d v0 = polygon[i], v1 = polygon[(i + 1) % polygon.size()];
      Eigen::VectorXd dx = cx, dy = cy;
      dx[0] -= v0.x();
      dy[0] -= v0.y();
      const Eigen::VectorXd f = PolyMul(dx, dx) + PolyMul(dy, dy);
      std::vector<double> cand = trajectory::RealRootsInInterval(PolyDer(f), 0, 1);
      cand.push_back(0);
      cand.push_back(1);
      for (double s : cand) best = std::min(best, std::sqrt(std::max(0.0, PolyEval(f, s))));
      const Eigen::Vector2d e = v1 - v0;
      const Eigen::Vector2d n = Eigen::Vector2d(e.y(), -e.x()).normalized();
      const Eigen::VectorXd g = n.x() * dx + n.y() * dy;
      const Eigen::VectorXd tau = (e.x() * dx + e.y() * dy) / e.squaredNorm();
      Eigen::VectorXd tau1 = tau;
      tau1[0] -= 1.0;
      std::vector<double> edge_cand = trajectory::RealRootsInInterval(PolyDer(g), 0, 1);
      for (const auto& poly : {g, tau, tau1}) {
        const auto roots = trajectory::RealRootsInInterval(poly, 0, 1);
        edge_cand.insert(edge_cand.end(), roots.begin(), roots.end());
      }
      edge_cand.push_back(0);
      edge_cand.push_back(1);
      for (double s : edge_cand) {
        const double t = PolyEval(tau, s);
        if (t >= -1e-12 && t <= 1 + 1e-12) best = std::min(best, std::abs(PolyEval(g, s)));
      }
    }
  }
  return best;
}

// A closed loop of four cubic Bezier quarter-arcs approximating a circle of radius R about the
// z axis at height z, raised to degree 5 (the reference works for whatever curve this is).
PiecewisePolynomial CircleLoop(double R, double z, const Eigen::Vector2d& centre) {
  constexpr double kKappa = 0.5522847498;
  std::vector<Eigen::MatrixXd> pieces;
  for (int q = 0; q < 4; ++q) {
    const double a0 = q * std::numbers::pi / 2, a1 = a0 + std::numbers::pi / 2;
    const Eigen::Vector2d p0(std::cos(a0), std::sin(a0)), p3(std::cos(a1), std::sin(a1));
    const Eigen::Vector2d t0(-std::sin(a0), std::cos(a0)), t1(-std::sin(a1), std::cos(a1));
    Eigen::MatrixXd P(4, 3);
    const Eigen::Vector2d pts[4] = {p0, p0 + kKappa * t0, p3 - kKappa * t1, p3};
    for (int i = 0; i < 4; ++i) P.row(i) << centre.x() + R * pts[i].x(), centre.y() + R * pts[i].y(), z;
    pieces.push_back(P);
  }
  return PiecewisePolynomial({0.5, 0.5, 0.5, 0.5}, pieces).Elevated(5);
}

TEST(ClearanceTest, CircleAroundACylinderPrismHasTheExactClearance) {
  // Reference roots are accurate to about 1e-12 in s; the check proves 1e-9 m.
  constexpr double kTol = 2e-9;
  for (int sides : {6, 8, 16}) {
    for (double R : {0.2, 0.35}) {
      const double rho = 0.1;
      const Eigen::Vector2d c(0.03, -0.02);  // off-centre so the closest feature varies
      std::vector<Eigen::Vector2d> polygon;
      Eigen::Matrix3Xd prism(3, 2 * sides);
      for (int i = 0; i < sides; ++i) {
        const double a = 2 * std::numbers::pi * (i + 0.3) / sides;
        polygon.emplace_back(rho * std::cos(a), rho * std::sin(a));
        prism.col(2 * i) << polygon.back(), -1.0;
        prism.col(2 * i + 1) << polygon.back(), 1.0;
      }
      const PiecewisePolynomial loop = CircleLoop(R, 0.2, c);
      const double expected = CurvePolygonDistance(loop, polygon);
      const ClearanceResult r = CheckClearance(loop, {prism}, 0.06);
      EXPECT_NEAR(r.min_distance_lower, expected, kTol) << sides << " " << R;
      EXPECT_NEAR(r.min_distance_upper, expected, kTol) << sides << " " << R;
      EXPECT_EQ(r.verdict, ClearanceVerdict::kClear);
      EXPECT_FALSE(r.limit_reached);
      // The answer lies between R - rho - |c| and R + |c| - rho cos(pi / sides).
      EXPECT_GT(expected, R - rho - c.norm() - 0.01);
      // Radius just above the clearance: the same check proves penetration.
      const ClearanceResult p = CheckClearance(loop, {prism}, expected + 1e-6);
      EXPECT_EQ(p.verdict, ClearanceVerdict::kPenetrates);
      EXPECT_NEAR(loop.Position(p.worst_time).x(), p.worst_point.x(), 1e-12);
    }
  }
}

// A pole (5 cm half-width box) and a curve whose closest approach to its face is exactly
// `closest` at s = 1/2: y(s) = 0.05 + closest + 4 (s - 1/2)^2, x(s) from -1 to 1.
PiecewisePolynomial GrazingCurve(double closest) {
  // Bernstein control points of degree 2: y has B-coefficients (y(0), 2 y(1/2) - (y0 + y1)/2, y(1)).
  const double y0 = 0.05 + closest + 1.0, yh = 0.05 + closest;
  Eigen::MatrixXd P(3, 3);
  P << -1, y0, 0.5,  //
      0, 2 * yh - y0, 0.5,  //
      1, y0, 0.5;
  return PiecewisePolynomial({1.0}, {P}).Elevated(5);
}

TEST(ClearanceTest, AGrazeByOneMillimetreIsCaught) {
  const Eigen::Matrix3Xd pole = BoxPoints(Eigen::Vector3d(-0.05, -0.05, 0), Eigen::Vector3d(0.05, 0.05, 1));
  constexpr double kRadius = 0.06;
  const PiecewisePolynomial graze = GrazingCurve(kRadius - 1e-3);
  const ClearanceResult r = CheckClearance(graze, {pole}, kRadius);
  EXPECT_EQ(r.verdict, ClearanceVerdict::kPenetrates);
  EXPECT_NEAR(r.min_distance_upper, kRadius - 1e-3, 1e-9);
  EXPECT_NEAR(r.worst_time, 0.5, 1e-3);
  EXPECT_NEAR(r.clearance_upper(), -1e-3, 1e-9);
  // A sampled check at 20 samples does not see it: the nearest sample is about 3 mm farther away.
  SampledCheckOptions coarse;
  coarse.samples_per_piece = 20;
  const SampledClearanceResult sampled = SampleClearanceFcl(graze, {pole}, kRadius, coarse);
  EXPECT_FALSE(sampled.collision);
  EXPECT_GT(sampled.min_distance, kRadius);
  // One millimetre the other way is proven clear.
  const ClearanceResult clear = CheckClearance(GrazingCurve(kRadius + 1e-3), {pole}, kRadius);
  EXPECT_EQ(clear.verdict, ClearanceVerdict::kClear);
  EXPECT_NEAR(clear.min_distance_lower, kRadius + 1e-3, 1e-9);
  // A graze below the tolerance is reported as such, not as clear.
  ClearanceOptions loose;
  loose.distance_tolerance = 1e-3;
  const ClearanceResult graze_tol = CheckClearance(GrazingCurve(kRadius + 1e-4), {pole}, kRadius, loose);
  EXPECT_NE(graze_tol.verdict, ClearanceVerdict::kPenetrates);
  EXPECT_LE(graze_tol.min_distance_lower, kRadius + 1e-4);
}

TEST(ClearanceTest, InflatedCornersAreConservativeTheTrueCheckIsNot) {
  // True obstacle: the unit cube. Inflated as the paper does (faces out by r): [-r, 1 + r]^3.
  constexpr double kRadius = 0.1;
  const Eigen::Matrix3Xd cube = BoxPoints(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones());
  // A line through the inflated box's edge region, x + y = 2.18, past the cube's edge (1, 1, z).
  const PiecewisePolynomial line = Segment({1.29, 0.89, 0.5}, {0.89, 1.29, 0.5}, 1.0, 3);
  const ClearanceResult exact = CheckClearance(line, {cube}, kRadius);
  EXPECT_EQ(exact.verdict, ClearanceVerdict::kClear);
  EXPECT_NEAR(exact.min_distance_lower, 0.18 / std::sqrt(2.0), 1e-9);
  HalfspaceObstacle inflated;
  inflated.A.resize(6, 3);
  inflated.b.resize(6);
  inflated.A << 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1;
  inflated.b << 1 + kRadius, kRadius, 1 + kRadius, kRadius, 1 + kRadius, kRadius;
  EXPECT_TRUE(SampleInsideHalfspaces(line, {inflated}).collision);
}

TEST(ClearanceTest, MultipleObstaclesAndPiecesReportTheWorstOne) {
  std::vector<Eigen::Matrix3Xd> obstacles;
  for (int i = 0; i < 10; ++i) {
    const double x = 0.2 * i;
    obstacles.push_back(BoxPoints(Eigen::Vector3d(x, 0.3 + 0.01 * i, 0), Eigen::Vector3d(x + 0.05, 0.4, 1)));
  }
  // Three segments along y = 0.1 at z = 0.5; obstacle 0 is nearest (0.2 away).
  std::vector<Eigen::MatrixXd> pieces;
  for (int j = 0; j < 3; ++j) {
    Eigen::MatrixXd P(2, 3);
    P << 0.7 * j, 0.1, 0.5, 0.7 * (j + 1), 0.1, 0.5;
    pieces.push_back(P);
  }
  const PiecewisePolynomial path({1.0, 1.0, 1.0}, pieces);
  const ClearanceResult r = CheckClearance(path, obstacles, 0.05);
  EXPECT_NEAR(r.min_distance_lower, 0.2, 1e-9);
  EXPECT_EQ(r.worst_obstacle, 0);
  EXPECT_EQ(r.worst_piece, 0);
  EXPECT_EQ(r.verdict, ClearanceVerdict::kClear);
  // No obstacles: clear, infinite distance.
  const ClearanceResult none = CheckClearance(path, std::vector<Eigen::Matrix3Xd>{}, 0.05);
  EXPECT_EQ(none.verdict, ClearanceVerdict::kClear);
  EXPECT_EQ(none.worst_obstacle, -1);
  EXPECT_TRUE(std::isinf(none.min_distance_lower));
}

TEST(ClearanceTest, ObstacleAndVPolytopeOverloadsAgreeWithPointSets) {
  const Eigen::Matrix3Xd box = BoxPoints(Eigen::Vector3d(0.4, 0.4, 0), Eigen::Vector3d(0.6, 0.6, 1));
  const geometry::VPolytope v(box);
  const environment::Obstacle obstacle{"box", v, v.ToHPolytope()};
  const PiecewisePolynomial line = Segment({0, 0.3, 0.5}, {1, 0.3, 0.5}, 1.0, 3);
  const ClearanceResult a = CheckClearance(line, {box}, 0.06);
  const ClearanceResult b = CheckClearance(line, std::vector<geometry::VPolytope>{v}, 0.06);
  const ClearanceResult c = CheckClearance(line, std::vector<environment::Obstacle>{obstacle}, 0.06);
  EXPECT_NEAR(a.min_distance_lower, 0.1, 1e-9);
  EXPECT_EQ(a.min_distance_lower, b.min_distance_lower);
  EXPECT_EQ(a.min_distance_lower, c.min_distance_lower);
  EXPECT_EQ(c.verdict, ClearanceVerdict::kClear);
}

TEST(ClearanceTest, StopWhenDecidedGivesTheSameVerdictWithLessWork) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int fewer = 0;
  long total_fast = 0, total_full = 0;
  for (int trial = 0; trial < 60; ++trial) {
    std::vector<Eigen::Matrix3Xd> obstacles;
    for (int k = 0; k < 6; ++k) {
      const Eigen::Vector3d c(u(rng), u(rng), u(rng));
      obstacles.push_back(BoxPoints(c.array() - 0.04, c.array() + 0.04));
    }
    Eigen::MatrixXd P(6, 3);
    for (int i = 0; i < 6; ++i) P.row(i) << u(rng), u(rng), u(rng);
    const PiecewisePolynomial curve({1.0}, {P});
    const ClearanceResult full = CheckClearance(curve, obstacles, 0.05);
    ClearanceOptions quick;
    quick.stop_when_decided = true;
    const ClearanceResult fast = CheckClearance(curve, obstacles, 0.05, quick);
    if (full.verdict != ClearanceVerdict::kUndecided) {
      EXPECT_EQ(fast.verdict, full.verdict) << trial;
    }
    EXPECT_LE(fast.min_distance_lower, full.min_distance_upper + 1e-12);
    EXPECT_GE(fast.min_distance_upper, full.min_distance_lower - 1e-12);
    fewer += fast.nodes < full.nodes;
    total_fast += fast.nodes;
    total_full += full.nodes;
  }
  EXPECT_GT(fewer, 10);
  EXPECT_LT(total_fast, total_full);
}

TEST(ClearanceTest, NodeCapKeepsTheBoundsValid) {
  const Eigen::Matrix3Xd pole = BoxPoints(Eigen::Vector3d(-0.05, -0.05, 0), Eigen::Vector3d(0.05, 0.05, 1));
  ClearanceOptions capped;
  capped.max_nodes = 1;  // the root only: its hull bound is all there is
  const ClearanceResult r = CheckClearance(GrazingCurve(0.059), {pole}, 0.06, capped);
  EXPECT_TRUE(r.limit_reached);
  EXPECT_LE(r.min_distance_lower, 0.059 + 1e-12);
  EXPECT_GE(r.min_distance_upper, 0.059 - 1e-12);
}

TEST(ClearanceTest, ThrowsOnBadArguments) {
  const Eigen::Matrix3Xd box = BoxPoints(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones());
  const PiecewisePolynomial line = Segment({2, 0, 0}, {2, 1, 0}, 1.0, 1);
  using Msg = std::invalid_argument;
  EXPECT_THAT([&] { (void)CheckClearance(PiecewisePolynomial(), {box}, 0.1); },
              ::testing::ThrowsMessage<Msg>(HasSubstr("trajectory has no piece")));
  const PiecewisePolynomial planar({1.0}, {Eigen::MatrixXd::Zero(2, 2)});
  EXPECT_THAT([&] { (void)CheckClearance(planar, {box}, 0.1); },
              ::testing::ThrowsMessage<Msg>(HasSubstr("trajectory has 2 outputs; expected at least 3")));
  EXPECT_THAT([&] { (void)CheckClearance(line, {box}, -0.1); },
              ::testing::ThrowsMessage<Msg>(HasSubstr("radius = -0.1")));
  EXPECT_THAT([&] { (void)CheckClearance(line, {box, Eigen::Matrix3Xd(3, 0)}, 0.1); },
              ::testing::ThrowsMessage<Msg>(HasSubstr("obstacle 1 has no point")));
  Eigen::Matrix3Xd nan_box = box;
  nan_box(2, 2) = std::numeric_limits<double>::infinity();
  EXPECT_THAT([&] { (void)CheckClearance(line, {nan_box}, 0.1); },
              ::testing::ThrowsMessage<Msg>(HasSubstr("obstacle 0 has a non-finite coordinate")));
  ClearanceOptions o;
  o.distance_tolerance = 0;
  EXPECT_THAT([&] { (void)CheckClearance(line, {box}, 0.1, o); },
              ::testing::ThrowsMessage<Msg>(HasSubstr("distance_tolerance")));
  o = {};
  o.min_interval = 1.0;
  EXPECT_THAT([&] { (void)CheckClearance(line, {box}, 0.1, o); },
              ::testing::ThrowsMessage<Msg>(HasSubstr("min_interval")));
  o = {};
  o.max_nodes = 0;
  EXPECT_THAT([&] { (void)CheckClearance(line, {box}, 0.1, o); },
              ::testing::ThrowsMessage<Msg>(HasSubstr("max_nodes = 0")));
  EXPECT_THAT([&] { (void)CheckWithinBounds(PiecewisePolynomial(), Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones())); },
              ::testing::ThrowsMessage<Msg>(HasSubstr("CheckWithinBounds: trajectory has no piece")));
  EXPECT_THAT([&] { (void)CheckWithinBounds(line, Eigen::AlignedBox3d()); },
              ::testing::ThrowsMessage<Msg>(HasSubstr("bounds are empty")));
  EXPECT_THAT([&] { (void)CheckWithinBounds(line, Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones()), -1); },
              ::testing::ThrowsMessage<Msg>(HasSubstr("tolerance = -1")));
  EXPECT_EQ(ToString(ClearanceVerdict::kClear), "clear");
  EXPECT_EQ(ToString(ClearanceVerdict::kPenetrates), "penetrates");
  EXPECT_EQ(ToString(ClearanceVerdict::kUndecided), "undecided");
}

TEST(BoundsCheckTest, FindsTheExactExcursionBetweenSamples) {
  // x(s) = 4 s (1 - s) peaks at 1 at s = 1/2; y and z inside.
  Eigen::MatrixXd P(3, 3);
  P << 0, 0.5, 0.5,  //
      2, 0.5, 0.5,   //
      0, 0.5, 0.5;
  const PiecewisePolynomial arc({2.0}, {P});
  const Eigen::AlignedBox3d box(Eigen::Vector3d(-0.1, 0, 0), Eigen::Vector3d(0.9, 1, 1));
  const BoundsCheckResult r = CheckWithinBounds(arc, box);
  EXPECT_FALSE(r.inside);
  EXPECT_NEAR(r.max_violation, 0.1, 1e-12);
  EXPECT_NEAR(r.worst_time, 1.0, 1e-9);
  EXPECT_EQ(r.worst_axis, 0);
  // Inside a larger box: the least margin is 0.1 (x reaches 0 at the ends, box from -0.1).
  const BoundsCheckResult ok = CheckWithinBounds(arc, Eigen::AlignedBox3d(Eigen::Vector3d(-0.1, 0, 0), Eigen::Vector3d(1.2, 1, 1)));
  EXPECT_TRUE(ok.inside);
  EXPECT_NEAR(ok.max_violation, -0.1, 1e-12);
  // Dense sampling never exceeds the exact excursion.
  for (int i = 0; i <= 1000; ++i) {
    const Eigen::Vector3d p = arc.Position(2.0 * i / 1000);
    EXPECT_LE(p.x() - 0.9, r.max_violation + 1e-12);
  }
}

}  // namespace
}  // namespace clutterfly::verification
