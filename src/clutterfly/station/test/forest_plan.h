#pragma once
// Test fixture: a smooth trajectory through the forest course (data/courses/forest.yaml) from
// its start to its goal, weaving through the gaps between the poles at x = 0.4, 0.7, 1.0, 1.25.
// Until the planner lands it stands in for the planned forest trajectory: degree-7 pieces
// through hand-placed waypoints in the gaps, Catmull-Rom velocities, zero acceleration and jerk
// at the waypoints (C3), at rest at both ends.

#include <cmath>
#include <vector>

#include <Eigen/Dense>

#include "clutterfly/trajectory/piecewise_polynomial.h"

namespace clutterfly::station::testing {

inline trajectory::PiecewisePolynomial ForestWeave(double speed = 0.5) {
  const std::vector<Eigen::Vector3d> p = {
      {0.10, 0.500, 0.5}, {0.40, 0.335, 0.5}, {0.70, 0.565, 0.55},
      {1.00, 0.335, 0.5}, {1.25, 0.500, 0.45}, {1.50, 0.500, 0.5}};
  const size_t n = p.size();
  std::vector<double> t(n, 0.0);
  for (size_t i = 1; i < n; ++i) {
    // The end pieces start or stop at rest: give them more time.
    const bool end = i == 1 || i == n - 1;
    t[i] = t[i - 1] + (end ? 1.6 : 1.0) * (p[i] - p[i - 1]).norm() / speed;
  }
  std::vector<Eigen::Vector3d> v(n, Eigen::Vector3d::Zero());
  for (size_t i = 1; i + 1 < n; ++i) v[i] = (p[i + 1] - p[i - 1]) / (t[i + 1] - t[i - 1]);
  std::vector<double> durations;
  std::vector<Eigen::MatrixXd> coefficients;
  for (size_t j = 0; j + 1 < n; ++j) {
    const double T = t[j + 1] - t[j];
    // Rows: position, velocity, acceleration, jerk at tau = 0 and tau = T of sum c_i tau^i.
    Eigen::Matrix<double, 8, 8> M = Eigen::Matrix<double, 8, 8>::Zero();
    for (int e = 0; e < 2; ++e) {
      const double tau = e * T;
      for (int k = 0; k < 4; ++k) {
        for (int i = k; i < 8; ++i) {
          double f = 1.0;
          for (int m = 0; m < k; ++m) f *= (i - m);
          M(4 * e + k, i) = f * std::pow(tau, i - k);
        }
      }
    }
    Eigen::MatrixXd C(8, 4);
    for (int d = 0; d < 3; ++d) {
      Eigen::Matrix<double, 8, 1> rhs = Eigen::Matrix<double, 8, 1>::Zero();
      rhs(0) = p[j](d);
      rhs(1) = v[j](d);
      rhs(4) = p[j + 1](d);
      rhs(5) = v[j + 1](d);
      C.col(d) = M.partialPivLu().solve(rhs);
    }
    C.col(3).setZero();  // yaw 0
    durations.push_back(T);
    coefficients.push_back(C);
  }
  return trajectory::PiecewisePolynomial::FromMonomial(durations, coefficients);
}

}  // namespace clutterfly::station::testing
