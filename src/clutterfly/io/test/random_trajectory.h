#pragma once
// Seeded random trajectories for the io tests.

#include <random>
#include <vector>

#include <Eigen/Core>

#include "clutterfly/trajectory/piecewise_polynomial.h"

namespace clutterfly::io::testing {

/** `pieces` pieces of `degree` with `dim` outputs; control points uniform in [-1, 1] (yaw in
[-3, 3]), durations uniform in [0.2, 1.5] s. */
inline trajectory::PiecewisePolynomial RandomTrajectory(int pieces, int degree, int dim,
                                                        unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> point(-1.0, 1.0);
  std::uniform_real_distribution<double> duration(0.2, 1.5);
  std::vector<double> durations;
  std::vector<Eigen::MatrixXd> control_points;
  for (int j = 0; j < pieces; ++j) {
    durations.push_back(duration(rng));
    Eigen::MatrixXd P(degree + 1, dim);
    for (int i = 0; i <= degree; ++i) {
      for (int c = 0; c < dim; ++c) P(i, c) = (c == 3 ? 3.0 : 1.0) * point(rng);
    }
    control_points.push_back(P);
  }
  return trajectory::PiecewisePolynomial(durations, control_points);
}

}  // namespace clutterfly::io::testing
