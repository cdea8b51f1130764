#pragma once
/** @file
The plant cascaded with the on-board attitude controller (Landry et al. section V): state
x = [p_W, rpy, v_W, w_B] (12), input u = eq. (18) [rpy_des, w_des, w0^2] (7). The squared speeds
are what the PD law of eq. (17) makes at x under u (CascadeSquaredSpeeds()), fed to the rigid body
(model::EulerStateDerivative()); motors at steady state, no clamps. Its linearization along the
nominal is the A(t), B(t) of eq. (21). */

#include <Eigen/Core>

#include "clutterfly/model/vehicle.h"

namespace clutterfly::control {

using StateVector = Eigen::Matrix<double, 12, 1>;
using InputVector = Eigen::Matrix<double, 7, 1>;

/** x' = f(x, u) of the cascade at measured voltage `voltage` (volts, > 0). */
StateVector CascadeDerivative(const model::VehicleParameters& params, const StateVector& x,
                              const InputVector& u, double voltage);

/** f and its Jacobians at (x, u), by forward-mode automatic differentiation (exact to rounding). */
struct CascadeLinearization {
  StateVector f;
  Eigen::Matrix<double, 12, 12> A;
  Eigen::Matrix<double, 12, 7> B;
};

/** @throws std::invalid_argument if voltage is not positive or w0^2 (u(6)) < beta. */
CascadeLinearization LinearizeCascade(const model::VehicleParameters& params, const StateVector& x,
                                      const InputVector& u, double voltage);

}  // namespace clutterfly::control
