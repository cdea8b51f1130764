#pragma once
/** @file
The quadrotor as one floating rigid body, eq. (3)-(5) of Landry et al. with world z up:

  m p'' = -m g e_z + (sum_i k_f w_i^2) z_B - c p' + f_ext           (3)
  w_B'  = I^{-1} (-w_B x I w_B + tau(w^2) + tau_ext)                (4), tau from W of (5)

plus first-order rotor lag, w_i' = (w_ss,i - w_i) / tau_m, on the rotor speeds. */

#include <functional>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "clutterfly/model/motor.h"
#include "clutterfly/model/rotation.h"
#include "clutterfly/model/vehicle.h"

namespace clutterfly::model {

/** Full plant state. */
struct QuadrotorState {
  /** Centre of mass in the world frame, metres. */
  Eigen::Vector3d p_W{Eigen::Vector3d::Zero()};
  /** Velocity in the world frame, m/s. */
  Eigen::Vector3d v_W{Eigen::Vector3d::Zero()};
  /** Attitude, body to world (unit quaternion). */
  Eigen::Quaterniond q_WB{Eigen::Quaterniond::Identity()};
  /** Angular velocity in the body frame, rad/s. */
  Eigen::Vector3d w_B{Eigen::Vector3d::Zero()};
  /** Rotor speeds w_i (not squared), speed units (see vehicle.h); >= 0. */
  RotorArray rotor_speed{0.0, 0.0, 0.0, 0.0};
};

/** Disturbances acting on the body. */
struct ExternalWrench {
  /** Force at the centre of mass, world frame, newtons. */
  Eigen::Vector3d force_W{Eigen::Vector3d::Zero()};
  /** Moment about the centre of mass, body frame, newton metres. */
  Eigen::Vector3d moment_B{Eigen::Vector3d::Zero()};
};

/** A hovering state at `position` (metres) with heading `yaw` (radians): rotors at the hover
squared speed. */
QuadrotorState HoverState(const VehicleParameters& params, const Eigen::Vector3d& position,
                          double yaw = 0.0);

/** One RK4 step of `dt` seconds of the rigid body with rotor lag. `steady_squared_speeds` (u^2,
per rotor, held over the step) are where the motors are heading (SteadyStateSquaredSpeed() of the
duty); with time_constant == 0 the rotors jump there. The quaternion is renormalized.
@throws std::invalid_argument if dt is not positive. */
QuadrotorState StepQuadrotor(const VehicleParameters& params, const QuadrotorState& state,
                             const RotorArray& steady_squared_speeds,
                             const ExternalWrench& wrench, double dt);

/** One RK4 step of the rigid body alone (eq. (3)-(5)), rotor squared speeds given as a function
of time (called at t, t + dt/2, t + dt); rotor_speed is set to the square root of the value at
t + dt. @throws std::invalid_argument if dt is not positive. */
QuadrotorState StepRigidBody(const VehicleParameters& params, const QuadrotorState& state,
                             const std::function<RotorArray(double)>& squared_speeds, double t,
                             const ExternalWrench& wrench, double dt);

/** Roll, pitch, yaw (ZYX, radians) of a state. */
Eigen::Vector3d StateRpy(const QuadrotorState& state);

/** The 12-state form used for linearization and control: x = [p_W (3), rpy (3), v_W (3),
w_B (3)], inputs the rotor squared speeds (u^2), no rotor lag, no external wrench:

  p' = v,  rpy' = E^{-1}(roll, pitch) w_B,  v' = (k_f sum w^2 / m) R e_z - g e_z - (c/m) v,
  w_B' = I^{-1}(tau - w_B x I w_B). */
template <typename T>
Eigen::Matrix<T, 12, 1> EulerStateDerivative(const VehicleParameters& params,
                                             const Eigen::Matrix<T, 12, 1>& x,
                                             const Eigen::Matrix<T, 4, 1>& squared_speeds) {
  const Eigen::Matrix<T, 3, 3> R = RotationFromRpy<T>(x(3), x(4), x(5));
  const Eigen::Matrix<T, 3, 1> v = x.template segment<3>(6);
  const Eigen::Matrix<T, 3, 1> w = x.template segment<3>(9);
  const Eigen::Matrix<T, 4, 4> M = MixerMatrix(params).template cast<T>();
  const Eigen::Matrix<T, 4, 1> wrench = M * squared_speeds;
  const Eigen::Matrix<T, 3, 3> I = params.inertia.template cast<T>();
  const Eigen::Matrix<T, 3, 3> I_inv = params.inertia.inverse().template cast<T>();
  Eigen::Matrix<T, 12, 1> xdot;
  xdot.template segment<3>(0) = v;
  xdot.template segment<3>(3) = EulerRatesFromBodyRates<T>(x(3), x(4), w);
  Eigen::Matrix<T, 3, 1> acc = R.col(2) * (wrench(0) / T(params.mass)) -
                               v * T(params.linear_drag / params.mass);
  acc(2) -= T(params.gravity);
  xdot.template segment<3>(6) = acc;
  const Eigen::Matrix<T, 3, 1> Iw = I * w;
  xdot.template segment<3>(9) = I_inv * (wrench.template tail<3>() - w.cross(Iw));
  return xdot;
}

}  // namespace clutterfly::model
