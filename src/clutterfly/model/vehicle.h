#pragma once
/** @file
Parameters of a quadrotor in the paper's model (Landry et al., section III, eq. (1)-(5) and
Table I) plus the parts the paper leaves implicit: rotor limits, motor lag, battery and the
duty-cycle map of eq. (16), and the gains of the on-board attitude PD law of eq. (17).

Frames and conventions used throughout clutterfly's dynamics modules:
- World frame W: z points up, gravity is -g e_z. (The paper writes m r'' = m g z_W + F z_B with
  z_W "a unit vector in the direction of gravity"; with z up that term is -m g e_z.)
- Body frame B: x forward through rotor 1, y left through rotor 2, z along the propeller axes.
  "+" configuration as in the paper's W matrix: rotor 1 at +x, 2 at +y, 3 at -x, 4 at -y, each at
  distance L from the centre of mass; rotors 1 and 3 produce +k_m w^2 of yaw moment, 2 and 4
  -k_m w^2.
- Inputs are squared rotor speeds in the units of Table I ("speed units", written u below): a
  rotor at squared speed w^2 gives thrust k_f w^2 newtons and yaw moment k_m w^2 newton metres.
  Table I prints k_f as N s^2, but with w in rad/s a 34 g vehicle would hover at 4 rad/s; the
  identified model measures w in a command-proportional unit (hover near w^2 = 16.6 u^2, the
  authors' URDF limits 2.8 to 40.87 u^2). Only products k_f w^2 have physical meaning.
- Duty cycles are fractions of full PWM in [0, 1]. */

#include <array>
#include <string>

#include <Eigen/Core>

namespace clutterfly::model {

/** Rotor and motor parameters. */
struct RotorParameters {
  /** Thrust coefficient k_f of eq. (1): newtons per squared speed unit. */
  double kf{0.005022};
  /** Yaw-moment coefficient k_m of eq. (2): newton metres per squared speed unit. */
  double km{1.8580e-5};
  /** Lowest squared speed the firmware commands while flying (idle floor), u^2; >= beta. */
  double min_squared_speed{2.8};
  /** Squared speed at full duty and nominal voltage, u^2; > min_squared_speed. */
  double max_squared_speed{40.87};
  /** First-order lag of the rotor speed w (not w^2) towards its steady state, seconds; >= 0
  (0: no lag). */
  double time_constant{0.02};
};

/** The duty-cycle map of eq. (16), u_D0 = (V_max / V_actual) k_d sqrt(w0^2 - beta) + alpha.
The paper measures duty in speed units (k_d = 1); clutterfly measures duty as a PWM fraction, so
the factor k_d = (1 - alpha) / sqrt(max_squared_speed - beta) (DutyPerSpeed()) appears. The
same map, inverted, is the motors' steady state: w^2 = beta + ((u_D - alpha) V / (V_max k_d))^2
for u_D >= alpha, and 0 below. */
struct DutyMapParameters {
  /** alpha: the smallest duty fraction that turns the rotor, in [0, 1). */
  double alpha{0.05};
  /** beta: the squared speed the rotor jumps to at duty alpha, u^2; >= 0. */
  double beta{1.0};
  /** V_max: battery voltage at which max_squared_speed is reached at full duty, volts; > 0. */
  double nominal_voltage{4.2};
};

/** A one-cell LiPo with a linear open-circuit curve and an internal resistance: the voltage sag
that eq. (16) compensates. Current drawn by rotor i is max_current_per_motor * w_i^2 /
max_squared_speed. */
struct BatteryParameters {
  /** Open-circuit voltage when full, volts. */
  double full_voltage{4.2};
  /** Open-circuit voltage when empty, volts; < full_voltage. */
  double empty_voltage{3.3};
  /** Capacity, milliamp hours; > 0. */
  double capacity_mah{250.0};
  /** Internal resistance (cell, connector and wiring), ohms; >= 0. */
  double internal_resistance{0.1};
  /** Current one motor draws at max_squared_speed, amperes; >= 0. */
  double max_current_per_motor{1.4};
  /** State of charge at the start of a flight, in (0, 1]. */
  double initial_charge{0.9};
  /** Time constant of the on-board voltage measurement's low-pass filter, seconds; >= 0. */
  double measurement_time_constant{0.1};
};

/** Gains of the on-board PD attitude law of eq. (17), u_D = -K [e_rpy; e_w] + u_D0, in duty
fractions. K is assembled from these by the "+" mixing (control/attitude_controller.h). */
struct AttitudeGains {
  /** Rate of the on-board loop, hertz; > 0. */
  double rate_hz{500.0};
  /** Roll and pitch: duty per radian of angle error, >= 0. */
  double kp_roll_pitch{0.45};
  /** Roll and pitch: duty per rad/s of body-rate error, >= 0. */
  double kd_roll_pitch{0.030};
  /** Yaw: duty per radian of angle error, >= 0. */
  double kp_yaw{0.30};
  /** Yaw: duty per rad/s of body-rate error, >= 0. */
  double kd_yaw{0.08};
};

/** Everything that describes one vehicle; defaults are the paper's Crazyflie
(data/vehicles/crazyflie.yaml documents each value and its source). */
struct VehicleParameters {
  std::string name{"crazyflie"};
  /** Mass with markers, kilograms; > 0. */
  double mass{0.034};
  /** Inertia about the centre of mass in body axes, kg m^2; symmetric positive definite. */
  Eigen::Matrix3d inertia{Eigen::Vector3d(2.3951e-5, 2.3951e-5, 3.2347e-5).asDiagonal()};
  /** Distance from the centre of mass to each rotor axis (L of eq. (5)), metres; > 0.
  92 mm rotor to rotor across the vehicle gives 0.046. */
  double arm_length{0.046};
  /** Gravity, m/s^2; > 0. */
  double gravity{9.81};
  /** Isotropic linear drag coefficient c (force -c v in the world frame), kg/s; >= 0. The paper's
  model has none (0). */
  double linear_drag{0.0};
  RotorParameters rotor;
  DutyMapParameters duty_map;
  BatteryParameters battery;
  AttitudeGains attitude;
};

/** Checks every documented range.
@throws std::invalid_argument naming the field, its value and the expected range. */
void ValidateVehicle(const VehicleParameters& params);

/** Squared speed per rotor at hover, m g / (4 k_f), u^2. */
double HoverSquaredSpeed(const VehicleParameters& params);

/** k_d of the duty map: duty fraction per speed unit at nominal voltage. */
double DutyPerSpeed(const VehicleParameters& params);

/** The 4 x 4 matrix M with [thrust (N); moment_B (N m)] = M w^2 (eq. (1), (5)). */
Eigen::Matrix4d MixerMatrix(const VehicleParameters& params);

/** Total thrust over weight with every rotor at max_squared_speed. */
double ThrustToWeight(const VehicleParameters& params);

/** Mass-normalized collective thrust (m/s^2) with all four rotors at min_squared_speed and at
max_squared_speed (nominal voltage): the range a flat trajectory's |a + g e_z| must stay in. */
struct ThrustRange {
  double min{0.0};
  double max{0.0};
};
ThrustRange CollectiveThrustRange(const VehicleParameters& params);

/** Largest squared speed reachable at battery voltage `voltage` (volts, > 0) at full duty:
beta + ((1 - alpha) V / (V_max k_d))^2. */
double MaxSquaredSpeedAtVoltage(const VehicleParameters& params, double voltage);

}  // namespace clutterfly::model
