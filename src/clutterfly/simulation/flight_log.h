#pragma once
/** @file
What a closed-loop flight leaves behind: one plain record per logged instant. Shared with the
report, system identification and base station modules (simulated and real flights use the
same layout; fields a real flight cannot know are left at their defaults). */

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "clutterfly/control/attitude_controller.h"
#include "clutterfly/model/motor.h"

namespace clutterfly::simulation {

/** Rigid-body state in the 12-state convention of control/cascade.h. */
struct StateSample {
  Eigen::Vector3d position{Eigen::Vector3d::Zero()};  ///< m, world (z up)
  Eigen::Vector3d velocity{Eigen::Vector3d::Zero()};  ///< m/s, world
  Eigen::Vector3d rpy{Eigen::Vector3d::Zero()};       ///< Z-Y-X roll, pitch, yaw, rad
  Eigen::Vector3d w_B{Eigen::Vector3d::Zero()};       ///< body rates, rad/s

  /** [position, rpy, velocity, w_B]. */
  Eigen::Matrix<double, 12, 1> ToVector() const;
  static StateSample FromVector(const Eigen::Matrix<double, 12, 1>& x);
};

/** One logged instant. */
struct FlightSample {
  /** Seconds from the start of the trajectory. */
  double time{0.0};
  /** The simulated vehicle. */
  StateSample truth;
  /** The off-board estimate used by the latest TVLQR update (at the command's lead time). */
  StateSample estimate;
  /** The nominal (flatness) state at `time`. */
  StateSample reference;
  /** Eq. (18) command the on-board controller is executing (latest one received). */
  control::AttitudeCommand command;
  /** Duty sent to each motor (after clamping), fractions. */
  model::RotorArray duty{};
  /** Squared speed the motors are heading to at the present voltage (steady state of `duty`),
  u^2. */
  model::RotorArray commanded_squared_speed{};
  /** Actual rotor squared speeds (after the motor lag), u^2. */
  model::RotorArray squared_speed{};
  /** True where the on-board duty clamp was active. */
  std::array<bool, 4> saturated{false, false, false, false};
  /** Battery terminal voltage, volts. */
  double battery_voltage{0.0};
  /** Wind force on the body, world frame, newtons. */
  Eigen::Vector3d wind_force{Eigen::Vector3d::Zero()};
};

/** A whole flight. */
struct FlightLog {
  /** Vehicle name (VehicleParameters::name). */
  std::string vehicle;
  /** Duration of the planned trajectory, seconds (the log may run longer: hold at the end). */
  double trajectory_duration{0.0};
  /** Samples in increasing time. */
  std::vector<FlightSample> samples;
};

}  // namespace clutterfly::simulation
