#pragma once
/** @file
Flight logs of the in-process simulator (simulation::FlightLog) as system identification input.
A simulated log holds the true state, not measurements: poses are the true position and
attitude (decimated to a motion-capture rate), the gyro is the true body rate, each with optional
seeded noise; the command is the logged steady-state squared speed the motors head for
(FlightSample::commanded_squared_speed). */

#include <cstdint>

#include "clutterfly/simulation/flight_log.h"
#include "clutterfly/sysid/flight_data.h"

namespace clutterfly::sysid {

/** Options of FlightDataFromFlightLog(). */
struct SimulationImportOptions {
  /** Poses every round(log rate / pose_rate_hz) samples, Hz; > 0. */
  double pose_rate_hz{100.0};
  /** Noise added to the poses (metres, radians per axis) and gyro (rad/s); >= 0. */
  double position_noise{0.0};
  double attitude_noise{0.0};
  double gyro_noise{0.0};
  uint32_t seed{1};
};

/** Converts a simulator log (source "simulation:<vehicle>").
@throws std::invalid_argument if an option is out of range or the log's times do not increase. */
FlightData FlightDataFromFlightLog(const simulation::FlightLog& log,
                                   const SimulationImportOptions& options = {});

}  // namespace clutterfly::sysid
