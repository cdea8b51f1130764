#pragma once
// Test fixture: closed-loop flights of a vehicle with known ("true") parameters, flown by the
// on-board attitude controller of eq. (17) (control/attitude_controller.h) around an exciting
// schedule of attitude, rate and thrust set points, integrated with model::StepQuadrotor() (the
// model module's plant, not the sysid predictor), logged with seeded noise.

#include <cstdint>

#include <Eigen/Core>

#include "clutterfly/model/vehicle.h"
#include "clutterfly/sysid/flight_data.h"

namespace clutterfly::sysid::testing {

struct SyntheticFlightOptions {
  double duration{8.0};             // s
  int telemetry_period_us{2000};    // gyro + command, 500 Hz
  double mocap_rate_hz{120.0};      // poses on their own clock
  double physics_step{1e-3};        // s, upper bound (steps also stop at every event)
  double position_noise{5e-4};      // m, per axis
  double attitude_noise{3e-3};      // rad, per axis (small rotation)
  double gyro_noise{5e-3};          // rad/s, per axis
  Eigen::Vector3d gyro_bias{0.01, -0.02, 0.005};  // rad/s
  double excitation{1.0};           // 0: hover with noise only
  bool duty_commands{false};        // log duty + battery voltage instead of squared speeds
  double voltage{3.9};              // V, constant battery voltage seen by the motors
  uint32_t seed{1};
};

// The "true" vehicle of the identification tests: every fitted parameter 20 % away from `start`
// (k_f, J_xx, J_zz times 1.2; k_m, J_yy, the motor time constant times 0.8).
model::VehicleParameters PerturbedTruth(const model::VehicleParameters& start);

// Flies `truth` and returns the log (source "synthetic").
FlightData SimulateExcitingFlight(const model::VehicleParameters& truth,
                                  const SyntheticFlightOptions& options = {});

}  // namespace clutterfly::sysid::testing
