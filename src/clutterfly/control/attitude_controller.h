#pragma once
/** @file
The Crazyflie's on-board attitude controller of Landry et al. section V: the nominal map of
eq. (16) and the PD law of eq. (17),

  u_D = -K [e_rpy; e_w] + u_D0,   e_rpy = rpy - rpy_des (wrapped),  e_w = w_B - w_des,
  u_D0 = (V_max / V_measured) k_d sqrt(w0^2 - beta) + alpha,

driven by the seven inputs of eq. (18): desired roll, pitch, yaw, desired body rates and the
squared-speed offset w0^2 common to all rotors. K (4 x 6) follows the "+" mixing of the paper's
W matrix (rotor 1 +x, 2 +y, 3 -x, 4 -y): a positive roll error lowers rotor 2 and raises rotor 4,
a positive pitch error raises rotor 1 and lowers rotor 3, a positive yaw error lowers rotors 1
and 3 and raises 2 and 4. Duty is clamped to [duty at min_squared_speed, 1]. */

#include <array>

#include <Eigen/Core>

#include "clutterfly/flatness/flatness.h"
#include "clutterfly/model/motor.h"
#include "clutterfly/model/vehicle.h"

namespace clutterfly::control {

/** The seven inputs of eq. (18). */
struct AttitudeCommand {
  /** Desired roll, pitch, yaw (Z-Y-X), radians. */
  Eigen::Vector3d rpy{Eigen::Vector3d::Zero()};
  /** Desired body rates, rad/s. */
  Eigen::Vector3d w_B{Eigen::Vector3d::Zero()};
  /** Squared-speed offset w0^2 for every rotor, u^2. */
  double omega0_squared{0.0};

  /** [rpy; w_B; omega0_squared]. */
  Eigen::Matrix<double, 7, 1> ToVector() const;
  static AttitudeCommand FromVector(const Eigen::Matrix<double, 7, 1>& u);
};

/** K of eq. (17): duty per [roll, pitch, yaw (rad), p, q, r (rad/s)] error, rows rotors 1-4. */
Eigen::Matrix<double, 4, 6> AttitudeGainMatrix(const model::VehicleParameters& params);

/** One evaluation of the on-board law. */
struct AttitudeControlOutput {
  /** Duty sent to each motor after clamping, fractions. */
  model::RotorArray duty{};
  /** Before clamping. */
  model::RotorArray unclamped_duty{};
  /** True where the clamp was active (rotor saturated). */
  std::array<bool, 4> saturated{false, false, false, false};
};

/** Eq. (16)-(17) with the vehicle's measured state. `rpy` (rad), `w_B` (rad/s) are the on-board
estimates, `measured_voltage` volts (> 0).
@throws std::invalid_argument if measured_voltage is not positive. */
AttitudeControlOutput ComputeAttitudeDuty(const model::VehicleParameters& params,
                                          const Eigen::Vector3d& rpy, const Eigen::Vector3d& w_B,
                                          const AttitudeCommand& command, double measured_voltage);

/** The feed-forward u0 of section V: the command under which the attitude controller, at the
nominal state, makes exactly the flatness squared speeds (ignoring clamps). rpy_des is the
nominal attitude; w0^2 = beta + s0^2 and w_des = w_nominal - e_w, where s_i = sqrt(w_i^2 - beta),
s0 = mean(s_i) and e_w solves -K_w e_w = (s - s0) k_d V_max / voltage (exact: the rate columns
of K span the differential patterns). Required squared speeds below beta are treated as beta.
@throws std::invalid_argument if kd_roll_pitch or kd_yaw is zero or voltage is not positive. */
AttitudeCommand NominalAttitudeCommand(const model::VehicleParameters& params,
                                       const flatness::FlatState& nominal, double voltage);

/** Squared speeds (u^2) that the PD law produces at 12-state x = [p, rpy, v, w_B] under command
u (eq. (18) vector), assuming the measured voltage is `voltage` and the motors at steady state;
smooth (no clamping, no angle wrapping), for linearization. */
template <typename T>
Eigen::Matrix<T, 4, 1> CascadeSquaredSpeeds(const model::VehicleParameters& params,
                                            const Eigen::Matrix<T, 12, 1>& x,
                                            const Eigen::Matrix<T, 7, 1>& u, double voltage) {
  using std::sqrt;
  Eigen::Matrix<T, 6, 1> e;
  e.template head<3>() = x.template segment<3>(3) - u.template head<3>();
  e.template tail<3>() = x.template segment<3>(9) - u.template segment<3>(3);
  const Eigen::Matrix<T, 4, 1> delta_duty = -(AttitudeGainMatrix(params).template cast<T>() * e);
  // (u_D - alpha) V / (V_max k_d) = sqrt(w0^2 - beta) + delta_duty V / (V_max k_d).
  const double scale = voltage / (params.duty_map.nominal_voltage * model::DutyPerSpeed(params));
  const T s0 = sqrt(u(6) - T(params.duty_map.beta));
  Eigen::Matrix<T, 4, 1> w2;
  for (int i = 0; i < 4; ++i) {
    const T s = s0 + delta_duty(i) * T(scale);
    w2(i) = T(params.duty_map.beta) + s * s;
  }
  return w2;
}

}  // namespace clutterfly::control
