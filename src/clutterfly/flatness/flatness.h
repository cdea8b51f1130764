#pragma once
/** @file
Differential flatness of the quadrotor (Mellinger and Kumar, ICRA 2011; Landry et al. section
III): from x, y, z, yaw and their derivatives up to snap, the full state and the inputs.

With world z up, f = p'' + g e_z + (c/m) p' (c the linear drag of vehicle.h) is the specific
thrust: thrust T = m |f| and z_B = f / |f|. Yaw is the Z-Y-X Euler yaw (model/rotation.h), so
x_B is the unit vector along y_C x z_B with y_C = (-sin yaw, cos yaw, 0), and y_B = z_B x x_B.
Body rates and body angular acceleration come from R^T R' and R^T R'' evaluated exactly by
truncated Taylor arithmetic (second order in time: jerk for rates, snap for accelerations), the
moments from Euler's equation, and the squared rotor speeds from the mixer of eq. (5).

Singularities: the thrust direction is undefined in free fall (|f| = 0), and the Z-Y-X angles at
roll or pitch of +-90 degrees. */

#include <stdexcept>
#include <vector>

#include <Eigen/Core>

#include "clutterfly/flatness/flat_outputs.h"
#include "clutterfly/model/motor.h"
#include "clutterfly/model/vehicle.h"
#include "clutterfly/trajectory/piecewise_polynomial.h"

namespace clutterfly::flatness {

/** Options of ComputeFlatState(). */
struct FlatnessOptions {
  /** Smallest |p'' + g e_z + (c/m) p'| (m/s^2) accepted: below it the thrust direction is
  numerically undefined (free fall). Must be > 0. */
  double min_specific_thrust{0.5};
  /** Smallest |cos(roll)| and |cos(pitch)| accepted (Euler-angle singularity). In (0, 1). */
  double min_euler_cosine{1e-3};
};

/** State and inputs along a trajectory at one instant. */
struct FlatState {
  Eigen::Vector3d position{Eigen::Vector3d::Zero()};      ///< m, world
  Eigen::Vector3d velocity{Eigen::Vector3d::Zero()};      ///< m/s, world
  Eigen::Vector3d acceleration{Eigen::Vector3d::Zero()};  ///< m/s^2, world
  Eigen::Matrix3d R_WB{Eigen::Matrix3d::Identity()};      ///< body to world
  Eigen::Vector3d rpy{Eigen::Vector3d::Zero()};        ///< Z-Y-X roll, pitch, yaw (rad); yaw unwrapped
  Eigen::Vector3d rpy_rates{Eigen::Vector3d::Zero()};  ///< rad/s
  Eigen::Vector3d w_B{Eigen::Vector3d::Zero()};        ///< body rates, rad/s
  Eigen::Vector3d w_dot_B{Eigen::Vector3d::Zero()};    ///< body angular acceleration, rad/s^2
  double thrust{0.0};                                  ///< total thrust, N
  Eigen::Vector3d moment_B{Eigen::Vector3d::Zero()};   ///< body moments, N m
  model::RotorArray squared_speeds{};                  ///< per rotor, u^2 (may be out of limits)

  /** The 12-state vector [p, rpy, v, w_B] of model::EulerStateDerivative(). */
  Eigen::Matrix<double, 12, 1> StateVector() const;
};

/** The flatness map at one instant.
@throws std::domain_error "thrust singularity" if |p'' + g e_z + (c/m) p'| <
options.min_specific_thrust, or "Euler-angle singularity" if |cos(roll)| or |cos(pitch)| <
options.min_euler_cosine; messages give the values.
@throws std::invalid_argument if an option is out of range. */
FlatState ComputeFlatState(const FlatOutputs& outputs, const model::VehicleParameters& params,
                           const FlatnessOptions& options = {});

/** As ComputeFlatState() at time t (seconds) of a sampler; singularity messages add the time. */
FlatState FlatStateAt(const FlatOutputSampler& sampler, double t,
                      const model::VehicleParameters& params, const FlatnessOptions& options = {});

/** Options of AnalyzeTrajectory(). */
struct FeasibilityOptions {
  FlatnessOptions flatness;
  /** Sampling step, seconds; > 0. Rotor-limit intervals are resolved to this step. */
  double sample_step{1e-3};
  /** Upper rotor limit used, u^2; 0 means the vehicle's max_squared_speed. Pass
  model::MaxSquaredSpeedAtVoltage() of a loaded voltage for a sagging battery. */
  double max_squared_speed{0.0};
};

/** What AnalyzeTrajectory() found. */
enum class FeasibilityStatus {
  kFeasible,              ///< every sample within the rotor limits
  kRotorLimitsExceeded,   ///< some sample needs a squared speed outside [min, max]
  kSingular,              ///< a thrust or Euler singularity (see first_singular_time)
};

/** A maximal run of samples during which at least one rotor is outside its limits. */
struct RotorLimitViolation {
  double start_time{0.0};  ///< s
  double end_time{0.0};    ///< s
  /** Largest required w^2 / max over the interval (> 1 when above the maximum). */
  double max_fraction{0.0};
  /** Smallest required w^2 / min over the interval (< 1 when below the minimum). */
  double min_fraction{1.0};
};

/** Where a trajectory needs more (or less) than the rotors can give. */
struct FeasibilityReport {
  FeasibilityStatus status{FeasibilityStatus::kFeasible};
  /** Over all samples: largest required squared speed / upper limit, and when. */
  double max_fraction{0.0};
  double max_fraction_time{0.0};
  /** Over all samples: smallest required squared speed / lower limit, and when. */
  double min_fraction{0.0};
  double min_fraction_time{0.0};
  /** Largest total thrust over weight required. */
  double max_thrust_to_weight{0.0};
  /** Largest tilt (angle between z_B and e_z), radians. */
  double max_tilt{0.0};
  std::vector<RotorLimitViolation> violations;
  /** First sample where the flatness map is singular (status kSingular), seconds; and why. */
  double first_singular_time{0.0};
  std::string singular_reason;
};

/** Samples the flatness map over [0, total_duration()] and reports rotor-limit violations.
Singular samples stop the analysis and are reported as a status, not thrown.
@throws std::invalid_argument if an option is out of range or the trajectory has fewer than 3
outputs. */
FeasibilityReport AnalyzeTrajectory(const trajectory::PiecewisePolynomial& trajectory,
                                    const model::VehicleParameters& params,
                                    const FeasibilityOptions& options = {});

}  // namespace clutterfly::flatness
