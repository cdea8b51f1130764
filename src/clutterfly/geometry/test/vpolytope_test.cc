#include "clutterfly/geometry/vpolytope.h"

#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <stdexcept>
#include <string>

#include <Eigen/Dense>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/geometry/convex_hull.h"
#include "clutterfly/geometry/hpolytope.h"
#include "random_polytopes.h"

namespace clutterfly::geometry {
namespace {

using ::testing::HasSubstr;

Eigen::Matrix3Xd CubeCorners(double half = 0.5) {
  Eigen::Matrix3Xd P(3, 8);
  for (int i = 0; i < 8; ++i) {
    P.col(i) = half * Eigen::Vector3d(i & 1 ? 1 : -1, i & 2 ? 1 : -1, i & 4 ? 1 : -1);
  }
  return P;
}

TEST(VPolytope, ConstructorThrows) {
  EXPECT_THAT([] { VPolytope(Eigen::Matrix3Xd(3, 0)); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("no points")));
  Eigen::Matrix3Xd P = CubeCorners();
  P(0, 3) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT([&] { VPolytope{P}; },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("must be finite")));
}

TEST(VPolytope, CubeFacetsAreMerged) {
  const HPolytope H = VPolytope(CubeCorners()).ToHPolytope();
  ASSERT_EQ(H.num_faces(), 6);
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(H.A().row(i).cwiseAbs().maxCoeff(), 1.0, 1e-12);
    EXPECT_NEAR(H.b()[i], 0.5, 1e-12);
  }
  EXPECT_NEAR(VPolytope(CubeCorners()).Volume(), 1.0, 1e-12);
  const ConvexHullResult hull = ComputeConvexHull(CubeCorners());
  EXPECT_NEAR(hull.area, 6.0, 1e-12);
  for (const HullFacet& f : hull.facets) EXPECT_EQ(f.vertices.size(), 4u);
}

TEST(VPolytope, ReduceToHullVerticesDropsInteriorAndDuplicatePoints) {
  std::mt19937 rng(41);
  Eigen::Matrix3Xd P(3, 8 + 50 + 8);
  P.leftCols(8) = CubeCorners();
  P.middleCols(8, 50) = testing::RandomPoints(rng, 50, 0.49);
  P.rightCols(8) = CubeCorners();
  // Points on faces and edges are not extreme either.
  P.col(10) = Eigen::Vector3d(0.5, 0.1, -0.2);
  P.col(11) = Eigen::Vector3d(0.5, 0.5, 0.0);
  const VPolytope reduced = VPolytope(P).ReduceToHullVertices();
  EXPECT_EQ(reduced.num_vertices(), 8);
  EXPECT_NEAR(reduced.Volume(), 1.0, 1e-12);
}

TEST(VPolytope, HullToHullRoundTripOnRandomClouds) {
  std::mt19937 rng(42);
  for (int trial = 0; trial < 30; ++trial) {
    const VPolytope V = VPolytope(testing::RandomPoints(rng, 5 + trial * 3)).ReduceToHullVertices();
    const HPolytope H = V.ToHPolytope();
    const VPolytope V2 = H.ToVPolytope();
    ASSERT_EQ(V.num_vertices(), V2.num_vertices()) << "trial " << trial;
    // Same vertex set: match each vertex to its nearest counterpart.
    for (int j = 0; j < V.num_vertices(); ++j) {
      const Eigen::Vector3d v = V.vertices().col(j);
      const double nearest = (V2.vertices().colwise() - v).colwise().norm().minCoeff();
      EXPECT_LT(nearest, 1e-9) << "trial " << trial;
    }
    EXPECT_NEAR(V.Volume(), V2.Volume(), 1e-10);
  }
}

TEST(ConvexHull, PlanesOnlyAreTheFullHullsPlanes) {
  // ComputeHullPlanes() is the same qhull run without the vertex work: the same planes, in the
  // same order, bit for bit, and the same errors.
  std::mt19937 rng(47);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Matrix3Xd P = testing::RandomPoints(rng, 4 + trial);
    const ConvexHullResult hull = ComputeConvexHull(P);
    const std::vector<HullFacet> planes = ComputeHullPlanes(P);
    const ConvexHullResult both = ComputeHullVerticesAndPlanes(P);
    EXPECT_EQ(both.vertices, hull.vertices);
    ASSERT_EQ(both.facets.size(), hull.facets.size());
    for (std::size_t f = 0; f < both.facets.size(); ++f) {
      EXPECT_EQ(both.facets[f].normal, hull.facets[f].normal);
      EXPECT_EQ(both.facets[f].offset, hull.facets[f].offset);
      EXPECT_TRUE(both.facets[f].vertices.empty());
    }
    ASSERT_EQ(planes.size(), hull.facets.size());
    for (std::size_t f = 0; f < planes.size(); ++f) {
      EXPECT_EQ(planes[f].normal, hull.facets[f].normal);
      EXPECT_EQ(planes[f].offset, hull.facets[f].offset);
      EXPECT_TRUE(planes[f].vertices.empty());
    }
  }
  // The cube's corners, merged into its 6 faces.
  EXPECT_EQ(ComputeHullPlanes(CubeCorners()).size(), 6u);
  EXPECT_THAT([] { (void)ComputeHullPlanes(Eigen::Matrix3Xd::Zero(3, 5)); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("degenerate hull")));
}

TEST(ConvexHull, FacetsAreOrderedCounterClockwise) {
  std::mt19937 rng(43);
  const Eigen::Matrix3Xd P = testing::RandomPoints(rng, 40);
  const ConvexHullResult hull = ComputeConvexHull(P);
  double fan_volume = 0.0;
  for (const HullFacet& f : hull.facets) {
    ASSERT_GE(f.vertices.size(), 3u);
    for (std::size_t i = 1; i + 1 < f.vertices.size(); ++i) {
      const Eigen::Vector3d a = P.col(f.vertices[0]);
      const Eigen::Vector3d b = P.col(f.vertices[i]);
      const Eigen::Vector3d c = P.col(f.vertices[i + 1]);
      EXPECT_GT((b - a).cross(c - a).dot(f.normal), 0.0);
      fan_volume += a.dot(b.cross(c)) / 6.0;  // divergence theorem over outward triangles
    }
    for (int id : f.vertices) EXPECT_NEAR(f.normal.dot(P.col(id)), f.offset, 1e-12);
  }
  EXPECT_NEAR(fan_volume, hull.volume, 1e-12);
}

TEST(ConvexHull, AffineDimension) {
  Eigen::Matrix3Xd P = Eigen::Matrix3Xd::Zero(3, 5);
  EXPECT_EQ(AffineDimension(P), 0);
  P.row(0) << 0, 1, 2, 3, 4;
  EXPECT_EQ(AffineDimension(P), 1);
  P.row(1) << 0, 0, 1, 0, 2;
  EXPECT_EQ(AffineDimension(P), 2);
  P(2, 4) = 1e-3;
  EXPECT_EQ(AffineDimension(P), 3);
  EXPECT_EQ(AffineDimension(Eigen::Matrix3Xd(3, 0)), -1);
}

TEST(VPolytope, DegenerateHullThrowsClearly) {
  // Coplanar points (a square and its centre).
  Eigen::Matrix3Xd square(3, 5);
  square << 0, 1, 1, 0, 0.5, 0, 0, 1, 1, 0.5, 0.2, 0.2, 0.2, 0.2, 0.2;
  EXPECT_THAT([&] { (void)VPolytope(square).ToHPolytope(); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("degenerate hull: the points span only 2 dimensions")));
  Eigen::Matrix3Xd line(3, 4);
  line << 0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3;
  EXPECT_THAT([&] { (void)VPolytope(line).ReduceToHullVertices(); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("the points span only 1 dimensions")));
  Eigen::Matrix3Xd three(3, 3);
  three << 0, 1, 0, 0, 0, 1, 0, 0, 0;
  EXPECT_THAT([&] { (void)VPolytope(three).Volume(); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("3 points")));
  Eigen::Matrix3Xd one = Eigen::Matrix3Xd::Ones(3, 4);
  EXPECT_THAT([&] { (void)VPolytope(one).Volume(); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("the points span only 0 dimensions")));
  EXPECT_THAT([] { (void)ComputeConvexHull(Eigen::Matrix3Xd::Constant(3, 4, NAN)); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("must be finite")));
}

TEST(VPolytope, QhullNeverPrints) {
  // Degenerate, nearly degenerate and ordinary inputs: nothing may reach stdout or stderr.
  ::testing::internal::CaptureStdout();
  ::testing::internal::CaptureStderr();
  Eigen::Matrix3Xd sliver = CubeCorners();
  sliver.row(2) *= 1e-7;  // a sliver 1e-7 thick: still solid at the 1e-9 relative threshold
  (void)VPolytope(sliver).ToHPolytope();
  Eigen::Matrix3Xd flat = CubeCorners();
  flat.row(2).setZero();
  EXPECT_THROW((void)VPolytope(flat).ToHPolytope(), std::invalid_argument);
  std::mt19937 rng(44);
  (void)VPolytope(testing::RandomPoints(rng, 100)).ToHPolytope().ToVPolytope();
  const std::string out = ::testing::internal::GetCapturedStdout();
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(out, "");
  EXPECT_EQ(err, "");
}

TEST(VPolytope, ClosestSupportBoxCentroid) {
  const VPolytope V(CubeCorners());
  const VPolytope::ClosestPoint c = V.Closest(Eigen::Vector3d(2, 0.1, 0));
  EXPECT_NEAR((c.point - Eigen::Vector3d(0.5, 0.1, 0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(c.distance, 1.5, 1e-12);
  EXPECT_NEAR(V.Closest(Eigen::Vector3d(0.1, 0.1, 0.1)).distance, 0.0, 1e-12);
  EXPECT_EQ(V.Support(Eigen::Vector3d(1, -1, 1)), Eigen::Vector3d(0.5, -0.5, 0.5));
  EXPECT_EQ(V.BoundingBox().min(), Eigen::Vector3d::Constant(-0.5));
  EXPECT_NEAR(V.Centroid().norm(), 0.0, 1e-15);
}

}  // namespace
}  // namespace clutterfly::geometry
