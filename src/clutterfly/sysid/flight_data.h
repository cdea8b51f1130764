#pragma once
/** @file
Flight logs as system identification reads them: one time-ordered stream of samples, each
carrying any of a motion-capture pose, a gyro reading and a motor command. The CSV form is
documented in docs/sysid.md; LCM logs are read by lcm_log_import.h.

Conventions (as the model module, model/vehicle.h): world frame z up, body frame "+"
configuration, quaternions body to world (w x y z), rotor order of the paper's W matrix.
A motor command holds (zero-order hold) from its sample until the next command; the command is
either the squared rotor speeds the motors head for (u^2, the steady state of eq. (16)) or the
duty fractions sent to the motors together with the battery voltage they were sent at. */

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "clutterfly/model/motor.h"

namespace clutterfly::sysid {

/** A motion-capture measurement of the vehicle's pose. */
struct PoseMeasurement {
  /** Centre of mass, world frame, metres. */
  Eigen::Vector3d p_W{Eigen::Vector3d::Zero()};
  /** Attitude, body to world (unit quaternion). */
  Eigen::Quaterniond q_WB{Eigen::Quaterniond::Identity()};
};

/** A motor command: exactly one of squared_speeds or duty is set. */
struct MotorCommand {
  /** Steady-state squared rotor speeds the motors head for, u^2 per rotor. */
  std::optional<model::RotorArray> squared_speeds;
  /** Duty fractions in [0, 1] per rotor, converted with the vehicle's duty map (eq. (16)) at
  battery_voltage. */
  std::optional<model::RotorArray> duty;
  /** Battery voltage the duty was applied at, volts (> 0; used only with duty). */
  double battery_voltage{0.0};
};

/** One sample of a flight log: a time and whichever measurements arrived then. */
struct FlightSample {
  /** Seconds, on one clock for the whole log. */
  double t{0.0};
  std::optional<PoseMeasurement> pose;
  /** Body angular velocity from the gyro, rad/s, body frame. */
  std::optional<Eigen::Vector3d> gyro;
  std::optional<MotorCommand> command;
};

/** A flight log: samples with non-decreasing times. */
struct FlightData {
  /** Where the data came from (a file name), used in messages. */
  std::string source;
  std::vector<FlightSample> samples;
};

/** Reads the flight-log CSV of docs/sysid.md.
@throws std::invalid_argument naming the file and the 1-based line for: an unknown or repeated
column, a missing required column (t; px py pz qw qx qy qz; gx gy gz; and w2_1..w2_4 or
duty_1..duty_4 with battery_v), a row with the wrong number of fields, a field that is not a
finite number, a group (pose, gyro, command) only partly filled, a quaternion whose norm is not
within 1e-2 of 1, a non-positive battery voltage, a duty outside [0, 1], or a time that
decreases.
@throws io::FileError if the file cannot be read. */
FlightData ReadFlightDataCsv(const std::string& path);

/** As ReadFlightDataCsv(), from text; `source` names it in messages. */
FlightData ParseFlightDataCsv(const std::string& text, const std::string& source = "<string>");

/** The CSV text of `data` (full precision); reads back to the same samples. The command columns
are w2_* if any sample has squared speeds, duty_* and battery_v if any has duty (both sets if
both occur). */
std::string FlightDataToCsv(const FlightData& data);

/** Writes FlightDataToCsv() atomically. @throws io::FileError if it cannot be written. */
void WriteFlightDataCsv(const std::string& path, const FlightData& data);

}  // namespace clutterfly::sysid
