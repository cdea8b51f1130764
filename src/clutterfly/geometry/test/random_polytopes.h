#pragma once
// Seeded random test fixtures shared by the geometry tests.

#include <random>

#include <Eigen/Core>

#include "clutterfly/geometry/hpolytope.h"

namespace clutterfly::geometry::testing {

inline Eigen::Vector3d RandomUnitVector(std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::Vector3d v;
  do {
    v = Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
  } while (v.norm() < 1e-6);
  return v.normalized();
}

// Random points in the box [-1, 1]^3 scaled by `scale` and moved to `center`.
inline Eigen::Matrix3Xd RandomPoints(std::mt19937& rng, int n, double scale = 1.0,
                                     const Eigen::Vector3d& center = Eigen::Vector3d::Zero()) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::Matrix3Xd points(3, n);
  for (int j = 0; j < n; ++j) {
    points.col(j) = center + scale * Eigen::Vector3d(u(rng), u(rng), u(rng));
  }
  return points;
}

// A bounded random polytope: m tangent planes of spheres of radius 1 to 1.5 around `center`,
// completed by a bounding cube of half-side 3 so it is always bounded.
inline HPolytope RandomHPolytope(std::mt19937& rng, int m,
                                 const Eigen::Vector3d& center = Eigen::Vector3d::Zero()) {
  std::uniform_real_distribution<double> offset(1.0, 1.5);
  Eigen::MatrixX3d A(m + 6, 3);
  Eigen::VectorXd b(m + 6);
  for (int i = 0; i < m; ++i) {
    A.row(i) = RandomUnitVector(rng).transpose();
    b[i] = offset(rng) + A.row(i).dot(center);
  }
  for (int k = 0; k < 3; ++k) {
    for (int s = 0; s < 2; ++s) {
      const int row = m + 2 * k + s;
      A.row(row).setZero();
      A(row, k) = s == 0 ? 1.0 : -1.0;
      b[row] = 3.0 + A.row(row).dot(center);
    }
  }
  return HPolytope(A, b);
}

}  // namespace clutterfly::geometry::testing
