#pragma once
/** @file
Flat outputs of the quadrotor (x, y, z, yaw) and their time derivatives up to snap, read from a
trajectory. */

#include <vector>

#include <Eigen/Core>

#include "clutterfly/trajectory/piecewise_polynomial.h"

namespace clutterfly::flatness {

/** Position (metres, world frame, z up) and yaw (radians) with derivatives in physical time. */
struct FlatOutputs {
  Eigen::Vector3d position{Eigen::Vector3d::Zero()};      ///< m
  Eigen::Vector3d velocity{Eigen::Vector3d::Zero()};      ///< m/s
  Eigen::Vector3d acceleration{Eigen::Vector3d::Zero()};  ///< m/s^2
  Eigen::Vector3d jerk{Eigen::Vector3d::Zero()};          ///< m/s^3
  Eigen::Vector3d snap{Eigen::Vector3d::Zero()};          ///< m/s^4
  double yaw{0.0};               ///< rad
  double yaw_rate{0.0};          ///< rad/s
  double yaw_acceleration{0.0};  ///< rad/s^2
};

/** Hover at `position` with heading `yaw`: all derivatives zero. */
FlatOutputs HoverOutputs(const Eigen::Vector3d& position, double yaw = 0.0);

/** Fast repeated evaluation of a trajectory's flat outputs: caches monomial coefficients of each
piece once and evaluates all derivatives by Horner's rule. Outputs 0-2 are x, y, z; output 3
(if present) is yaw, otherwise yaw is 0. Outside [0, total_duration()] the trajectory is held at
its end value with zero derivatives (hover at the start or the end). */
class FlatOutputSampler {
 public:
  /** @throws std::invalid_argument if the trajectory is empty or has fewer than 3 outputs. */
  explicit FlatOutputSampler(const trajectory::PiecewisePolynomial& trajectory);

  FlatOutputs At(double t) const;
  double total_duration() const { return total_duration_; }

 private:
  std::vector<double> starts_;
  std::vector<double> durations_;
  std::vector<Eigen::MatrixXd> coefficients_;  // (d+1) x dim, ascending powers of local time
  double total_duration_{0.0};
  int dim_{0};
};

}  // namespace clutterfly::flatness
