#include "clutterfly/model/motor.h"

#include <algorithm>
#include <cmath>

namespace clutterfly::model {

double DutyFromSquaredSpeed(const VehicleParameters& p, double squared_speed, double voltage) {
  const double excess = std::max(squared_speed - p.duty_map.beta, 0.0);
  return p.duty_map.nominal_voltage / voltage * DutyPerSpeed(p) * std::sqrt(excess) +
         p.duty_map.alpha;
}

double SteadyStateSquaredSpeed(const VehicleParameters& p, double duty, double voltage) {
  const double d = std::clamp(duty, 0.0, 1.0);
  if (d < p.duty_map.alpha) return 0.0;
  const double s =
      (d - p.duty_map.alpha) * voltage / (p.duty_map.nominal_voltage * DutyPerSpeed(p));
  return p.duty_map.beta + s * s;
}

double MotorCurrent(const VehicleParameters& p, const RotorArray& w2) {
  double total = 0.0;
  for (double v : w2) total += std::max(v, 0.0);
  return p.battery.max_current_per_motor * total / p.rotor.max_squared_speed;
}

Battery::Battery(const VehicleParameters& params)
    : p_(params.battery), charge_(params.battery.initial_charge) {
  measured_voltage_ = OpenCircuitVoltage();
}

double Battery::OpenCircuitVoltage() const {
  return p_.empty_voltage + (p_.full_voltage - p_.empty_voltage) * charge_;
}

double Battery::TerminalVoltage(double current) const {
  return std::max(OpenCircuitVoltage() - current * p_.internal_resistance, 0.0);
}

void Battery::Step(double current, double dt) {
  const double v = TerminalVoltage(current);
  const double coulombs = p_.capacity_mah * 3.6;  // mAh -> C
  charge_ = std::clamp(charge_ - current * dt / coulombs, 0.0, 1.0);
  if (p_.measurement_time_constant <= 0.0) {
    measured_voltage_ = v;
  } else {
    const double a = 1.0 - std::exp(-dt / p_.measurement_time_constant);
    measured_voltage_ += a * (v - measured_voltage_);
  }
}

}  // namespace clutterfly::model
