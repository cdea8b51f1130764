#include "clutterfly/verification/sampled_check.h"

#include <random>
#include <set>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/testing/test_utils.h"
#include "clutterfly/verification/clearance.h"

namespace clutterfly::verification {
namespace {

using ::testing::HasSubstr;
using clutterfly::testing::BoxPoints;
using trajectory::PiecewisePolynomial;

void ExpectValidHull(const Eigen::Matrix3Xd& points, const internal::HullFaces& hull) {
  // Euler: V - E + F = 2, each edge shared by exactly two faces, in opposite directions.
  std::set<std::pair<int, int>> directed;
  for (const auto& f : hull.faces) {
    for (size_t i = 0; i < f.size(); ++i) {
      EXPECT_TRUE(directed.insert({f[i], f[(i + 1) % f.size()]}).second);
    }
  }
  for (const auto& [a, b] : directed) EXPECT_TRUE(directed.count({b, a})) << a << " " << b;
  const int V = static_cast<int>(hull.vertices.cols());
  const int E = static_cast<int>(directed.size()) / 2;
  const int F = static_cast<int>(hull.faces.size());
  EXPECT_EQ(V - E + F, 2);
  // Outward: every input point lies on the inner side of every face (Newell normal).
  for (const auto& f : hull.faces) {
    Eigen::Vector3d n = Eigen::Vector3d::Zero();
    for (size_t i = 0; i < f.size(); ++i) {
      n += hull.vertices.col(f[i]).cross(hull.vertices.col(f[(i + 1) % f.size()]));
    }
    n.normalize();
    const double offset = n.dot(hull.vertices.col(f[0]));
    EXPECT_LE((n.transpose() * points).maxCoeff() - offset, 1e-9);
  }
}

TEST(HullFacesTest, CubeWithInteriorAndFacePoints) {
  Eigen::Matrix3Xd p(3, 11);
  p.leftCols(8) = BoxPoints(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones());
  p.col(8) << 0.5, 0.5, 0.5;  // interior
  p.col(9) << 0.5, 0.5, 1.0;  // on a face
  p.col(10) << 1.0, 0.5, 0.0;  // on an edge
  const internal::HullFaces hull = internal::ComputeHullFaces(p);
  EXPECT_EQ(hull.vertices.cols(), 8);
  EXPECT_EQ(hull.faces.size(), 6u);
  for (const auto& f : hull.faces) EXPECT_EQ(f.size(), 4u);
  ExpectValidHull(p, hull);
}

TEST(HullFacesTest, RandomCloudsGiveClosedOutwardHulls) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 30; ++trial) {
    Eigen::Matrix3Xd p(3, 5 + trial);
    for (int i = 0; i < p.cols(); ++i) p.col(i) << u(rng), u(rng), u(rng);
    ExpectValidHull(p, internal::ComputeHullFaces(p));
  }
}

TEST(HullFacesTest, ThrowsOnDegenerateInput) {
  Eigen::Matrix3Xd flat(3, 5);
  flat << 0, 1, 0, 1, 0.5, 0, 0, 1, 1, 0.5, 0, 0, 0, 0, 0;
  EXPECT_THAT([&] { (void)internal::ComputeHullFaces(flat); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("coplanar")));
  EXPECT_THAT([&] { (void)internal::ComputeHullFaces(flat.leftCols(3)); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("3 points; expected at least 4")));
}

// Lipschitz bound of |dp/ds| on each piece: degree times the longest control polygon leg.
double SpeedBoundPerUnitS(const PiecewisePolynomial& curve, int piece) {
  const Eigen::MatrixXd& P = curve.control_points(piece);
  double leg = 0.0;
  for (int i = 0; i + 1 < P.rows(); ++i) leg = std::max(leg, (P.row(i + 1) - P.row(i)).norm());
  return curve.degree() * leg;
}

TEST(SampledCheckTest, ExactCheckAndFclAgreeOnRandomCases) {
  // FCL distances converge to about 1e-9 m; the Lipschitz slack covers what lies between samples.
  constexpr double kFclTol = 1e-6;
  constexpr double kRadius = 0.05;
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  SampledCheckOptions options;
  options.samples_per_piece = 400;
  int clear = 0, penetrating = 0;
  for (int trial = 0; trial < 40; ++trial) {
    std::vector<Eigen::Matrix3Xd> obstacles;
    for (int k = 0; k < 5; ++k) {
      const Eigen::Vector3d c(u(rng), u(rng), u(rng));
      Eigen::Matrix3Xd p(3, 10);
      for (int i = 0; i < 10; ++i) p.col(i) = c + 0.08 * Eigen::Vector3d(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5);
      obstacles.push_back(p);
    }
    std::vector<Eigen::MatrixXd> pieces;
    for (int j = 0; j < 2; ++j) {
      Eigen::MatrixXd P(6, 3);
      for (int i = 0; i < 6; ++i) P.row(i) << u(rng), u(rng), u(rng);
      pieces.push_back(P);
    }
    const PiecewisePolynomial curve({0.7, 1.3}, pieces);
    double slack = 0.0;
    for (int j = 0; j < 2; ++j) {
      slack = std::max(slack, 0.5 * SpeedBoundPerUnitS(curve, j) / (options.samples_per_piece - 1));
    }
    const ClearanceResult exact = CheckClearance(curve, obstacles, kRadius);
    const SampledClearanceResult fcl = SampleClearanceFcl(curve, obstacles, kRadius, options);
    // Every sample is at least as far as the true minimum.
    EXPECT_GE(fcl.min_distance, exact.min_distance_lower - kFclTol) << trial;
    if (fcl.collision) {
      EXPECT_LE(exact.min_distance_lower, kRadius + kFclTol) << trial;
      EXPECT_NE(exact.verdict, ClearanceVerdict::kClear) << trial;
    } else {
      // The nearest sample is within half a sample spacing of the true closest point.
      EXPECT_LE(fcl.min_distance, exact.min_distance_upper + slack + kFclTol) << trial;
    }
    if (exact.min_distance_lower > kRadius + kFclTol) {
      EXPECT_FALSE(fcl.collision) << trial;
    }
    if (exact.min_distance_upper < kRadius - slack - kFclTol) {
      EXPECT_TRUE(fcl.collision) << trial;
    }
    clear += exact.verdict == ClearanceVerdict::kClear;
    penetrating += exact.verdict == ClearanceVerdict::kPenetrates;
  }
  EXPECT_GE(clear, 5);
  EXPECT_GE(penetrating, 5);
}

TEST(SampledCheckTest, HalfspaceSamplesSeeOnlyWhatTheySample) {
  HalfspaceObstacle slab;  // 2 mm thick wall x in [0.499, 0.501]
  slab.A.resize(2, 3);
  slab.b.resize(2);
  slab.A << 1, 0, 0, -1, 0, 0;
  slab.b << 0.501, -0.499;
  Eigen::MatrixXd P(2, 3);
  P << 0, 0, 0, 1, 0, 0;
  const PiecewisePolynomial line({1.0}, {P});
  SampledCheckOptions coarse;
  coarse.samples_per_piece = 10;  // s = i / 9: none falls in the wall
  EXPECT_FALSE(SampleInsideHalfspaces(line, {slab}, 0.0, coarse).collision);
  SampledCheckOptions fine;
  fine.samples_per_piece = 2001;  // spacing 0.5 mm
  const SampledContainmentResult r = SampleInsideHalfspaces(line, {slab}, 0.0, fine);
  EXPECT_TRUE(r.collision);
  EXPECT_EQ(r.first_collision_obstacle, 0);
  EXPECT_NEAR(r.first_collision_time, 0.4995, 1e-3);
}

TEST(SampledCheckTest, ThrowsOnBadArguments) {
  Eigen::MatrixXd P(2, 3);
  P << 0, 0, 0, 1, 0, 0;
  const PiecewisePolynomial line({1.0}, {P});
  const Eigen::Matrix3Xd box = BoxPoints(Eigen::Vector3d(2, 2, 2), Eigen::Vector3d(3, 3, 3));
  using Msg = std::invalid_argument;
  EXPECT_THAT([&] { (void)SampleClearanceFcl(line, {box}, 0.0); },
              ::testing::ThrowsMessage<Msg>(HasSubstr("radius = 0")));
  EXPECT_THAT([&] { (void)SampleClearanceFcl(PiecewisePolynomial(), {box}, 0.1); },
              ::testing::ThrowsMessage<Msg>(HasSubstr("trajectory has no piece")));
  SampledCheckOptions bad;
  bad.samples_per_piece = 1;
  EXPECT_THAT([&] { (void)SampleClearanceFcl(line, {box}, 0.1, bad); },
              ::testing::ThrowsMessage<Msg>(HasSubstr("samples_per_piece = 1")));
  EXPECT_THAT([&] { (void)SampleClearanceFcl(line, {box.leftCols(3)}, 0.1); },
              ::testing::ThrowsMessage<Msg>(HasSubstr("obstacle 0: ComputeHullFaces: 3 points")));
  HalfspaceObstacle mismatched;
  mismatched.A.resize(2, 3);
  mismatched.b.resize(3);
  EXPECT_THAT([&] { (void)SampleInsideHalfspaces(line, {mismatched}); },
              ::testing::ThrowsMessage<Msg>(HasSubstr("A with 2 rows and b of size 3")));
  EXPECT_THAT([&] { (void)SampleInsideHalfspaces(line, {}, -1.0); },
              ::testing::ThrowsMessage<Msg>(HasSubstr("inside_tolerance")));
}

}  // namespace
}  // namespace clutterfly::verification
