#pragma once
/** @file
Motors and battery: the duty-cycle map of eq. (16) (Landry et al.), its inverse as the motors'
steady state, and a battery whose terminal voltage sags with current and charge used. */

#include <array>

#include "clutterfly/model/vehicle.h"

namespace clutterfly::model {

/** Four values, one per rotor in the order of the paper's W matrix. */
using RotorArray = std::array<double, 4>;

/** Eq. (16): duty fraction that holds squared speed `squared_speed` (u^2) at battery voltage
`voltage` (volts), (V_max / V) k_d sqrt(w^2 - beta) + alpha; w^2 below beta maps to alpha. Not
clamped to [0, 1]. */
double DutyFromSquaredSpeed(const VehicleParameters& params, double squared_speed, double voltage);

/** The motors' steady state, eq. (16) solved for w^2: beta + ((u_D - alpha) V / (V_max k_d))^2
for duty u_D >= alpha, 0 below (the rotor stalls). `duty` is clamped to [0, 1] first. u^2. */
double SteadyStateSquaredSpeed(const VehicleParameters& params, double duty, double voltage);

/** Current drawn by the four motors at squared speeds w^2 (u^2), amperes. */
double MotorCurrent(const VehicleParameters& params, const RotorArray& squared_speeds);

/** Battery state: charge used and the on-board voltage measurement. */
class Battery {
 public:
  /** Starts at params.battery.initial_charge, with the measurement equal to the open-circuit
  voltage. */
  explicit Battery(const VehicleParameters& params);

  /** Open-circuit voltage from the state of charge (linear between empty and full), volts. */
  double OpenCircuitVoltage() const;
  /** Terminal voltage under `current` amperes: open circuit minus I R, volts (not below 0). */
  double TerminalVoltage(double current) const;
  /** Draws `current` amperes for `dt` seconds and low-pass filters the terminal voltage into the
  on-board measurement. */
  void Step(double current, double dt);
  /** Sets the on-board measurement (volts), e.g. to the loaded voltage of a vehicle already
  flying when a simulation starts. */
  void SetMeasuredVoltage(double volts) { measured_voltage_ = volts; }
  /** What the on-board ADC reports (filtered terminal voltage), volts. */
  double measured_voltage() const { return measured_voltage_; }
  /** State of charge in [0, 1]. */
  double charge() const { return charge_; }

 private:
  BatteryParameters p_;
  double charge_;
  double measured_voltage_;
};

}  // namespace clutterfly::model
