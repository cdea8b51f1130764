#include "clutterfly/model/vehicle.h"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

namespace clutterfly::model {
namespace {

[[noreturn]] void Fail(const std::string& field, double value, const std::string& expected) {
  std::ostringstream msg;
  msg.precision(10);
  msg << "vehicle parameter " << field << " = " << value << ": expected " << expected;
  throw std::invalid_argument(msg.str());
}

void Positive(const std::string& field, double value) {
  if (!(std::isfinite(value) && value > 0.0)) Fail(field, value, "a finite value > 0");
}

void NonNegative(const std::string& field, double value) {
  if (!(std::isfinite(value) && value >= 0.0)) Fail(field, value, "a finite value >= 0");
}

}  // namespace

void ValidateVehicle(const VehicleParameters& p) {
  Positive("mass", p.mass);
  Positive("arm_length", p.arm_length);
  Positive("gravity", p.gravity);
  NonNegative("linear_drag", p.linear_drag);
  if (!p.inertia.allFinite()) Fail("inertia", p.inertia.sum(), "finite entries");
  const double scale = p.inertia.cwiseAbs().maxCoeff();
  if ((p.inertia - p.inertia.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale) {
    Fail("inertia(0,1) - inertia(1,0)", p.inertia(0, 1) - p.inertia(1, 0), "a symmetric matrix");
  }
  Eigen::LLT<Eigen::Matrix3d> llt(p.inertia);
  if (scale <= 0.0 || llt.info() != Eigen::Success) {
    Fail("inertia (smallest eigenvalue)",
         Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(p.inertia).eigenvalues()(0),
         "a positive definite matrix");
  }
  Positive("rotor.kf", p.rotor.kf);
  if (!std::isfinite(p.rotor.km)) Fail("rotor.km", p.rotor.km, "a finite value");
  Positive("rotor.max_squared_speed", p.rotor.max_squared_speed);
  NonNegative("rotor.time_constant", p.rotor.time_constant);
  NonNegative("duty_map.beta", p.duty_map.beta);
  if (!(std::isfinite(p.duty_map.alpha) && p.duty_map.alpha >= 0.0 && p.duty_map.alpha < 1.0)) {
    Fail("duty_map.alpha", p.duty_map.alpha, "a value in [0, 1)");
  }
  Positive("duty_map.nominal_voltage", p.duty_map.nominal_voltage);
  if (!(std::isfinite(p.rotor.min_squared_speed) &&
        p.rotor.min_squared_speed >= p.duty_map.beta)) {
    Fail("rotor.min_squared_speed", p.rotor.min_squared_speed,
         "a value >= duty_map.beta = " + std::to_string(p.duty_map.beta));
  }
  if (!(p.rotor.max_squared_speed > p.rotor.min_squared_speed)) {
    Fail("rotor.max_squared_speed", p.rotor.max_squared_speed,
         "a value > rotor.min_squared_speed = " + std::to_string(p.rotor.min_squared_speed));
  }
  const double hover = HoverSquaredSpeed(p);
  if (!(hover < p.rotor.max_squared_speed)) {
    Fail("rotor.max_squared_speed", p.rotor.max_squared_speed,
         "more than the hover squared speed m g / (4 kf) = " + std::to_string(hover));
  }
  Positive("battery.full_voltage", p.battery.full_voltage);
  Positive("battery.empty_voltage", p.battery.empty_voltage);
  if (!(p.battery.empty_voltage < p.battery.full_voltage)) {
    Fail("battery.empty_voltage", p.battery.empty_voltage,
         "a value < battery.full_voltage = " + std::to_string(p.battery.full_voltage));
  }
  Positive("battery.capacity_mah", p.battery.capacity_mah);
  NonNegative("battery.internal_resistance", p.battery.internal_resistance);
  NonNegative("battery.max_current_per_motor", p.battery.max_current_per_motor);
  if (!(std::isfinite(p.battery.initial_charge) && p.battery.initial_charge > 0.0 &&
        p.battery.initial_charge <= 1.0)) {
    Fail("battery.initial_charge", p.battery.initial_charge, "a value in (0, 1]");
  }
  NonNegative("battery.measurement_time_constant", p.battery.measurement_time_constant);
  Positive("attitude_controller.rate_hz", p.attitude.rate_hz);
  NonNegative("attitude_controller.kp_roll_pitch", p.attitude.kp_roll_pitch);
  NonNegative("attitude_controller.kd_roll_pitch", p.attitude.kd_roll_pitch);
  NonNegative("attitude_controller.kp_yaw", p.attitude.kp_yaw);
  NonNegative("attitude_controller.kd_yaw", p.attitude.kd_yaw);
}

double HoverSquaredSpeed(const VehicleParameters& p) {
  return p.mass * p.gravity / (4.0 * p.rotor.kf);
}

double DutyPerSpeed(const VehicleParameters& p) {
  return (1.0 - p.duty_map.alpha) / std::sqrt(p.rotor.max_squared_speed - p.duty_map.beta);
}

Eigen::Matrix4d MixerMatrix(const VehicleParameters& p) {
  const double f = p.rotor.kf;
  const double fl = p.rotor.kf * p.arm_length;
  const double m = p.rotor.km;
  Eigen::Matrix4d M;
  M << f, f, f, f,
       0, fl, 0, -fl,
       -fl, 0, fl, 0,
       m, -m, m, -m;
  return M;
}

double ThrustToWeight(const VehicleParameters& p) {
  return 4.0 * p.rotor.kf * p.rotor.max_squared_speed / (p.mass * p.gravity);
}

ThrustRange CollectiveThrustRange(const VehicleParameters& p) {
  const double per_unit = 4.0 * p.rotor.kf / p.mass;
  return {per_unit * p.rotor.min_squared_speed, per_unit * p.rotor.max_squared_speed};
}

double MaxSquaredSpeedAtVoltage(const VehicleParameters& p, double voltage) {
  if (!(std::isfinite(voltage) && voltage > 0.0)) Fail("voltage", voltage, "a finite value > 0");
  const double s = (1.0 - p.duty_map.alpha) * voltage / (p.duty_map.nominal_voltage * DutyPerSpeed(p));
  return p.duty_map.beta + s * s;
}

}  // namespace clutterfly::model
