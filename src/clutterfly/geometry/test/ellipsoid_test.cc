#include "clutterfly/geometry/ellipsoid.h"

#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

#include <Eigen/Dense>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/geometry/hpolytope.h"
#include "random_polytopes.h"

namespace clutterfly::geometry {
namespace {

using ::testing::HasSubstr;

Eigen::Matrix3d RandomSpd(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::Matrix3d M;
  for (int i = 0; i < 9; ++i) M(i) = u(rng);
  return M * M.transpose() + 0.1 * Eigen::Matrix3d::Identity();
}

TEST(Ellipsoid, VolumeOfBallAndAxes) {
  EXPECT_NEAR(Ellipsoid().Volume(), 4.0 / 3.0 * std::numbers::pi, 1e-12);
  EXPECT_NEAR(Ellipsoid::Ball(Eigen::Vector3d(1, 2, 3), 0.5).Volume(),
              4.0 / 3.0 * std::numbers::pi * 0.125, 1e-12);
  const Ellipsoid e(Eigen::Vector3d(1, 2, 3).asDiagonal(), Eigen::Vector3d::Zero());
  EXPECT_NEAR(e.Volume(), 4.0 / 3.0 * std::numbers::pi * 6.0, 1e-12);
}

TEST(Ellipsoid, VolumeMatchesMonteCarlo) {
  std::mt19937 rng(1);
  const Eigen::Matrix3d C = RandomSpd(rng);
  const Ellipsoid e(C, Eigen::Vector3d(0.3, -0.2, 0.1));
  // Sample the bounding box of the ellipsoid: half-widths |C e_k| (rows of C).
  const Eigen::Vector3d half = C.rowwise().norm();
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const int samples = 200000;
  int hits = 0;
  for (int s = 0; s < samples; ++s) {
    const Eigen::Vector3d x = e.d() + half.cwiseProduct(Eigen::Vector3d(u(rng), u(rng), u(rng)));
    hits += e.Contains(x) ? 1 : 0;
  }
  const double box = 8.0 * half.prod();
  const double estimate = box * hits / samples;
  // Binomial standard error is below 0.5 % here; allow 2 %.
  EXPECT_NEAR(estimate / e.Volume(), 1.0, 0.02);
}

TEST(Ellipsoid, ContainsBoundaryPoints) {
  std::mt19937 rng(2);
  const Ellipsoid e(RandomSpd(rng), Eigen::Vector3d(1, 0, -1));
  for (int s = 0; s < 100; ++s) {
    const Eigen::Vector3d u = testing::RandomUnitVector(rng);
    EXPECT_TRUE(e.Contains(e.C() * u + e.d(), 1e-12));
    EXPECT_TRUE(e.Contains(e.C() * (0.99 * u) + e.d()));
    EXPECT_FALSE(e.Contains(e.C() * (1.01 * u) + e.d()));
  }
}

TEST(Ellipsoid, IsInsideMatchesSupportFunction) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 50; ++trial) {
    const Ellipsoid e(0.3 * RandomSpd(rng), 0.2 * testing::RandomUnitVector(rng));
    const HPolytope P = testing::RandomHPolytope(rng, 12);
    const bool inside = e.IsInside(P);
    // Independent check: the farthest point of the ellipsoid along each face normal a is
    // C (C a)/|C a| + d; sampled boundary points must all be inside when IsInside says so.
    bool all_support_inside = true;
    for (int i = 0; i < P.num_faces(); ++i) {
      const Eigen::Vector3d a = P.A().row(i).transpose();
      const Eigen::Vector3d ca = e.C() * a;
      const Eigen::Vector3d far = e.C() * ca.normalized() + e.d();
      all_support_inside = all_support_inside && P.Contains(far, 1e-12);
    }
    EXPECT_EQ(inside, all_support_inside) << "trial " << trial;
    if (inside) {
      for (int s = 0; s < 200; ++s) {
        EXPECT_TRUE(P.Contains(e.C() * testing::RandomUnitVector(rng) + e.d(), 1e-12));
      }
    }
  }
}

TEST(Ellipsoid, ThrowsOnBadInput) {
  Eigen::Matrix3d C = Eigen::Matrix3d::Identity();
  C(0, 1) = 0.5;
  EXPECT_THAT([&] { Ellipsoid(C, Eigen::Vector3d::Zero()); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("not symmetric")));
  EXPECT_THAT([&] { Ellipsoid(Eigen::Vector3d(1, -1, 1).asDiagonal(), Eigen::Vector3d::Zero()); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("not positive definite")));
  EXPECT_THAT([&] { Ellipsoid(Eigen::Vector3d(1, 0, 1).asDiagonal(), Eigen::Vector3d::Zero()); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("not positive definite")));
  EXPECT_THAT([&] { Ellipsoid(Eigen::Matrix3d::Identity(), Eigen::Vector3d::Constant(NAN)); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("must be finite")));
  EXPECT_THAT([&] { (void)Ellipsoid::Ball(Eigen::Vector3d::Zero(), 0.0); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("radius is 0")));
  EXPECT_THAT([&] { (void)Ellipsoid::Ball(Eigen::Vector3d::Zero(), -1.0); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("expected a finite value > 0")));
}

}  // namespace
}  // namespace clutterfly::geometry
