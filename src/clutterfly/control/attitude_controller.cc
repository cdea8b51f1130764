#include "clutterfly/control/attitude_controller.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>

#include "clutterfly/model/rotation.h"

namespace clutterfly::control {

Eigen::Matrix<double, 7, 1> AttitudeCommand::ToVector() const {
  Eigen::Matrix<double, 7, 1> u;
  u << rpy, w_B, omega0_squared;
  return u;
}

AttitudeCommand AttitudeCommand::FromVector(const Eigen::Matrix<double, 7, 1>& u) {
  AttitudeCommand c;
  c.rpy = u.head<3>();
  c.w_B = u.segment<3>(3);
  c.omega0_squared = u(6);
  return c;
}

Eigen::Matrix<double, 4, 6> AttitudeGainMatrix(const model::VehicleParameters& params) {
  const auto& g = params.attitude;
  const double kp = g.kp_roll_pitch, kd = g.kd_roll_pitch, kpy = g.kp_yaw, kdy = g.kd_yaw;
  Eigen::Matrix<double, 4, 6> K;
  // columns: roll, pitch, yaw errors (rad), p, q, r errors (rad/s); u_D = -K e.
  K << 0, -kp, kpy, 0, -kd, kdy,
       kp, 0, -kpy, kd, 0, -kdy,
       0, kp, kpy, 0, kd, kdy,
       -kp, 0, -kpy, -kd, 0, -kdy;
  return K;
}

AttitudeControlOutput ComputeAttitudeDuty(const model::VehicleParameters& params,
                                          const Eigen::Vector3d& rpy, const Eigen::Vector3d& w_B,
                                          const AttitudeCommand& command,
                                          double measured_voltage) {
  if (!(std::isfinite(measured_voltage) && measured_voltage > 0.0)) {
    throw std::invalid_argument("ComputeAttitudeDuty: measured_voltage = " +
                                std::to_string(measured_voltage) + ": expected > 0");
  }
  Eigen::Matrix<double, 6, 1> e;
  for (int i = 0; i < 3; ++i) e(i) = model::WrapAngle(rpy(i) - command.rpy(i));
  e.tail<3>() = w_B - command.w_B;
  const Eigen::Vector4d delta = -(AttitudeGainMatrix(params) * e);
  const double u0 = model::DutyFromSquaredSpeed(params, command.omega0_squared, measured_voltage);
  const double lo =
      model::DutyFromSquaredSpeed(params, params.rotor.min_squared_speed, measured_voltage);
  AttitudeControlOutput out;
  for (int i = 0; i < 4; ++i) {
    const double d = u0 + delta(i);
    out.unclamped_duty[i] = d;
    out.duty[i] = std::clamp(d, std::min(lo, 1.0), 1.0);
    out.saturated[i] = d > 1.0 || d < lo;
  }
  return out;
}

AttitudeCommand NominalAttitudeCommand(const model::VehicleParameters& params,
                                       const flatness::FlatState& nominal, double voltage) {
  if (!(params.attitude.kd_roll_pitch > 0.0 && params.attitude.kd_yaw > 0.0)) {
    throw std::invalid_argument(
        "NominalAttitudeCommand: attitude_controller.kd_roll_pitch and kd_yaw must be > 0 (got " +
        std::to_string(params.attitude.kd_roll_pitch) + ", " +
        std::to_string(params.attitude.kd_yaw) + ") to realise the nominal moments");
  }
  if (!(std::isfinite(voltage) && voltage > 0.0)) {
    throw std::invalid_argument("NominalAttitudeCommand: voltage = " + std::to_string(voltage) +
                                ": expected > 0");
  }
  const double beta = params.duty_map.beta;
  Eigen::Vector4d s;
  for (int i = 0; i < 4; ++i) s(i) = std::sqrt(std::max(nominal.squared_speeds[i] - beta, 0.0));
  const double s0 = s.mean();
  const double to_duty = params.duty_map.nominal_voltage * model::DutyPerSpeed(params) / voltage;
  const Eigen::Vector4d delta_duty = (s.array() - s0).matrix() * to_duty;
  const Eigen::Matrix<double, 4, 3> Kw = AttitudeGainMatrix(params).rightCols<3>();
  // Columns of Kw are mutually orthogonal: least squares is exact on their span.
  const Eigen::Vector3d e_w = (Kw.transpose() * Kw).ldlt().solve(-(Kw.transpose() * delta_duty));
  AttitudeCommand c;
  c.rpy = nominal.rpy;
  c.w_B = nominal.w_B - e_w;
  c.omega0_squared = beta + s0 * s0;
  return c;
}

}  // namespace clutterfly::control
