#include "clutterfly/verification/hull_distance.h"

#include <memory>
#include <random>

#include <fcl/geometry/shape/convex.h>
#include <fcl/narrowphase/collision_object.h>
#include <fcl/narrowphase/distance.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/geometry/closest_point.h"
#include "clutterfly/testing/test_utils.h"
#include "clutterfly/verification/sampled_check.h"

namespace clutterfly::verification {
namespace {

using ::testing::HasSubstr;
using clutterfly::testing::BoxPoints;

// Distance between axis-aligned boxes: the norm of the per-axis gaps (independent formula).
double BoxBoxDistance(const Eigen::Vector3d& alo, const Eigen::Vector3d& ahi,
                      const Eigen::Vector3d& blo, const Eigen::Vector3d& bhi) {
  return (alo - bhi).cwiseMax(blo - ahi).cwiseMax(Eigen::Vector3d::Zero()).norm();
}

TEST(HullDistanceTest, AxisAlignedBoxesMatchTheGapFormula) {
  // Exact arithmetic would give the formula's value; 1e-12 allows rounding on unit-scale data.
  constexpr double kTol = 1e-12;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> centre(-2.0, 2.0), half(0.01, 0.8);
  int separated = 0;
  for (int trial = 0; trial < 500; ++trial) {
    Eigen::Vector3d ca, cb, ha, hb;
    for (int i = 0; i < 3; ++i) {
      ca[i] = centre(rng);
      cb[i] = centre(rng);
      ha[i] = half(rng);
      hb[i] = half(rng);
    }
    const double expected = BoxBoxDistance(ca - ha, ca + ha, cb - hb, cb + hb);
    const HullDistance d =
        DistanceBetweenHulls(BoxPoints(ca - ha, ca + ha), BoxPoints(cb - hb, cb + hb));
    EXPECT_LE(d.lower, expected + kTol) << trial;
    EXPECT_GE(d.upper, expected - kTol) << trial;
    EXPECT_LE(d.upper - d.lower, 1e-9) << trial;
    EXPECT_NEAR((d.point_a - d.point_b).norm(), d.upper, kTol);
    if (expected > 0) ++separated;
  }
  EXPECT_GT(separated, 100);  // the fixture exercises both cases
}

TEST(HullDistanceTest, OverlappingHullsHaveZeroDistance) {
  const Eigen::Matrix3Xd a = BoxPoints(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 1, 1));
  const Eigen::Matrix3Xd b = BoxPoints(Eigen::Vector3d(0.5, 0.5, 0.5), Eigen::Vector3d(2, 2, 2));
  const HullDistance d = DistanceBetweenHulls(a, b);
  EXPECT_EQ(d.lower, 0.0);
  EXPECT_LE(d.upper, 1e-12);
}

TEST(HullDistanceTest, PointInsideAndOutsideABox) {
  const Eigen::Matrix3Xd box = BoxPoints(Eigen::Vector3d(-1, -1, -1), Eigen::Vector3d(1, 1, 1));
  const Eigen::Vector3d inside(0.3, -0.2, 0.9);
  EXPECT_LE(DistanceBetweenHulls(inside, box).upper, 1e-12);
  const Eigen::Vector3d corner(2, 3, -1.5);  // gaps 1, 2, 0.5
  const HullDistance d = DistanceBetweenHulls(corner, box);
  EXPECT_NEAR(d.upper, std::sqrt(1.0 + 4.0 + 0.25), 1e-12);
  EXPECT_NEAR(d.lower, std::sqrt(1.0 + 4.0 + 0.25), 1e-9);
  EXPECT_TRUE(d.point_b.isApprox(Eigen::Vector3d(1, 1, -1), 1e-12));
}

TEST(HullDistanceTest, DegenerateSetsSegmentsAndTriangles) {
  // Skew segments, one along x at z = 0 and one along y at z = 1: distance 1.
  Eigen::Matrix3Xd s1(3, 2), s2(3, 2);
  s1 << -1, 1, 0, 0, 0, 0;
  s2 << 0.2, 0.2, -1, 1, 1, 1;
  EXPECT_NEAR(DistanceBetweenHulls(s1, s2).upper, 1.0, 1e-12);
  EXPECT_NEAR(DistanceBetweenHulls(s1, s2).lower, 1.0, 1e-9);
  // Parallel overlapping segments 0.5 apart (affinely dependent simplices arise).
  Eigen::Matrix3Xd s3(3, 2);
  s3 << -0.5, 3, 0.5, 0.5, 0, 0;
  EXPECT_NEAR(DistanceBetweenHulls(s1, s3).upper, 0.5, 1e-12);
  EXPECT_NEAR(DistanceBetweenHulls(s1, s3).lower, 0.5, 1e-9);
  // A triangle above a square, parallel to it: distance 0.25 everywhere on the overlap.
  Eigen::Matrix3Xd tri(3, 3), square(3, 4);
  tri << 0, 1, 0, 0, 0, 1, 0.25, 0.25, 0.25;
  square << -1, 1, 1, -1, -1, -1, 1, 1, 0, 0, 0, 0;
  EXPECT_NEAR(DistanceBetweenHulls(tri, square).upper, 0.25, 1e-12);
  EXPECT_NEAR(DistanceBetweenHulls(tri, square).lower, 0.25, 1e-9);
  // Repeated points.
  Eigen::Matrix3Xd rep(3, 4);
  rep << 3, 3, 3, 3, 0, 0, 0, 0, 0, 0, 0, 0;
  EXPECT_NEAR(DistanceBetweenHulls(rep, s1).upper, 2.0, 1e-12);
}

Eigen::Matrix3Xd RandomCloud(std::mt19937& rng, const Eigen::Vector3d& centre, double size,
                             int n) {
  std::uniform_real_distribution<double> u(-size, size);
  Eigen::Matrix3Xd p(3, n);
  for (int i = 0; i < n; ++i) p.col(i) = centre + Eigen::Vector3d(u(rng), u(rng), u(rng));
  return p;
}

std::shared_ptr<fcl::Convexd> ToFclConvex(const Eigen::Matrix3Xd& points) {
  const internal::HullFaces hull = internal::ComputeHullFaces(points);
  auto vertices = std::make_shared<std::vector<fcl::Vector3d>>();
  for (int i = 0; i < hull.vertices.cols(); ++i) vertices->push_back(hull.vertices.col(i));
  auto faces = std::make_shared<std::vector<int>>();
  for (const auto& f : hull.faces) {
    faces->push_back(static_cast<int>(f.size()));
    faces->insert(faces->end(), f.begin(), f.end());
  }
  return std::make_shared<fcl::Convexd>(vertices, static_cast<int>(hull.faces.size()), faces);
}

TEST(HullDistanceTest, RandomPolytopesAgreeWithFcl) {
  // FCL's libccd GJK stops at its own tolerance; 1e-6 m is far below anything this module
  // decides and far above both solvers' rounding.
  constexpr double kFclTol = 1e-6;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> c(-1.0, 1.0);
  std::uniform_int_distribution<int> count(4, 16);
  int compared = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Matrix3Xd a = RandomCloud(rng, Eigen::Vector3d(c(rng), c(rng), c(rng)), 0.4, count(rng));
    const Eigen::Matrix3Xd b = RandomCloud(rng, Eigen::Vector3d(c(rng), c(rng), c(rng)), 0.4, count(rng));
    const HullDistance d = DistanceBetweenHulls(a, b);
    EXPECT_LE(d.lower, d.upper);
    EXPECT_LE(d.upper - d.lower, 1e-9 + 1e-10 * d.upper) << trial;
    fcl::CollisionObjectd oa(ToFclConvex(a), fcl::Transform3d::Identity());
    fcl::CollisionObjectd ob(ToFclConvex(b), fcl::Transform3d::Identity());
    fcl::DistanceRequestd request;
    request.gjk_solver_type = fcl::GST_LIBCCD;
    request.distance_tolerance = 1e-12;
    fcl::DistanceResultd result;
    fcl::distance(&oa, &ob, request, result);
    if (result.min_distance > kFclTol) {
      EXPECT_NEAR(d.upper, result.min_distance, kFclTol) << trial;
      ++compared;
    } else {
      EXPECT_LE(d.lower, kFclTol) << trial;  // FCL: touching or overlapping
    }
  }
  EXPECT_GT(compared, 50);
}

TEST(HullDistanceTest, RandomPolytopesAgreeWithWolfesMinimumNormPoint) {
  // geometry::HullDistance is an independent implementation (Wolfe's algorithm, geometry/);
  // both are exact up to rounding, so the bracket is tight.
  constexpr double kTol = 1e-9;
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> c(-1.0, 1.0);
  std::uniform_int_distribution<int> count(1, 20);
  for (int trial = 0; trial < 300; ++trial) {
    const Eigen::Matrix3Xd a = RandomCloud(rng, Eigen::Vector3d(c(rng), c(rng), c(rng)), 0.5, count(rng));
    const Eigen::Matrix3Xd b = RandomCloud(rng, Eigen::Vector3d(c(rng), c(rng), c(rng)), 0.5, count(rng));
    const HullDistance d = DistanceBetweenHulls(a, b);
    const double wolfe = geometry::HullDistance(a, b).distance;
    EXPECT_LE(d.lower, wolfe + kTol) << trial;
    EXPECT_GE(d.upper, wolfe - kTol) << trial;
  }
}

TEST(HullDistanceTest, StopAboveEndsEarlyWithAValidBound) {
  const Eigen::Matrix3Xd a = BoxPoints(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 1, 1));
  const Eigen::Matrix3Xd b = BoxPoints(Eigen::Vector3d(5, 0.2, 0.3), Eigen::Vector3d(6, 2, 2));
  HullDistanceOptions options;
  options.stop_above = 1.0;
  const HullDistance d = DistanceBetweenHulls(a, b, options);
  EXPECT_GE(d.lower, 1.0);
  EXPECT_LE(d.lower, 4.0 + 1e-12);
  EXPECT_GE(d.upper, 4.0 - 1e-12);
}

TEST(HullDistanceTest, ThrowsOnBadArguments) {
  const Eigen::Matrix3Xd box = BoxPoints(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 1, 1));
  const Eigen::Matrix3Xd empty(3, 0);
  EXPECT_THAT([&] { (void)DistanceBetweenHulls(empty, box); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("point set 'a' is empty")));
  Eigen::Matrix3Xd bad = box;
  bad(1, 3) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT([&] { (void)DistanceBetweenHulls(box, bad); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("'b' has a non-finite")));
  HullDistanceOptions o;
  o.absolute_tolerance = -1;
  EXPECT_THAT([&] { (void)DistanceBetweenHulls(box, box, o); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("absolute_tolerance")));
  o = {};
  o.relative_tolerance = std::numeric_limits<double>::infinity();
  EXPECT_THAT([&] { (void)DistanceBetweenHulls(box, box, o); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("relative_tolerance")));
  o = {};
  o.max_iterations = 0;
  EXPECT_THAT([&] { (void)DistanceBetweenHulls(box, box, o); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("max_iterations = 0")));
}

}  // namespace
}  // namespace clutterfly::verification
