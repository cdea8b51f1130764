#pragma once
/** @file
Step one of the paper's identification (Landry et al. section III): direct measurements that give
the starting values of the grey-box fit.

- k_f from a thrust stand: the vehicle upside down on a scale, all four rotors at one command;
  thrust = k_f * (sum of the squared speeds), fitted by linear least squares (optionally with a
  tare offset), with its standard error from the residual variance.
- k_m from an opposite-pair test: one pair of opposite rotors (same spin direction) ramped slowly
  while the on-board gyro records the yaw rate; I_zz r' = k_m s(t) with
  s = w1^2 - w2^2 + w3^2 - w4^2 (the yaw row of eq. (5)). Integrated form, linear in the unknowns:
  r(t) = r0 + (k_m / I_zz) int_0^t s - d int_0^t r (d an optional yaw damping, 1/s), fitted by
  least squares; k_m follows with the inertia I_zz from CAD or the vehicle file, and its standard
  error combines the fit's and I_zz's. Integrating instead of differentiating the gyro keeps the
  noise from being amplified. */

#include <string>
#include <vector>

#include "clutterfly/model/motor.h"

namespace clutterfly::sysid {

/** One thrust-stand reading. */
struct ThrustStandSample {
  /** Sum over the four rotors of the commanded squared speed, u^2; >= 0. */
  double squared_speed_sum{0.0};
  /** Measured thrust, newtons. */
  double thrust{0.0};
};

/** Options of FitThrustCoefficient(). */
struct ThrustFitOptions {
  /** Also fit a constant offset (an untared scale). */
  bool fit_offset{false};
};

/** Result of FitThrustCoefficient(). */
struct ThrustFit {
  /** k_f, N/u^2, and its standard error. */
  double kf{0.0};
  double kf_standard_error{0.0};
  /** Offset, N (0 unless fitted), and its standard error. */
  double offset{0.0};
  double offset_standard_error{0.0};
  /** RMS of the residuals, N. */
  double residual_rms{0.0};
  int count{0};
};

/** Linear least squares thrust = k_f * squared_speed_sum (+ offset).
@throws std::invalid_argument if there are fewer samples than unknowns plus one, a value is not
finite or squared_speed_sum is negative, or the commands do not vary enough to separate k_f from
the offset (all equal), or all commands are zero. */
ThrustFit FitThrustCoefficient(const std::vector<ThrustStandSample>& samples,
                               const ThrustFitOptions& options = {});

/** Reads a thrust-stand CSV (docs/sysid.md): a header naming one command column (w2_sum: sum of
the four squared speeds; or w2: one rotor's, all four equal) and one force column (thrust_n:
newtons; or scale_g: grams on the scale, converted with standard gravity 9.80665 m/s^2).
@throws std::invalid_argument naming the file and line for unknown/missing columns, wrong field
counts and non-numbers. @throws io::FileError if the file cannot be read. */
std::vector<ThrustStandSample> ReadThrustStandCsv(const std::string& path);

/** As ReadThrustStandCsv(), from text. */
std::vector<ThrustStandSample> ParseThrustStandCsv(const std::string& text,
                                                   const std::string& source = "<string>");

/** One sample of the opposite-pair yaw test. */
struct YawTestSample {
  /** Seconds, increasing. */
  double t{0.0};
  /** Gyro z (body yaw rate), rad/s. */
  double yaw_rate{0.0};
  /** Commanded squared speeds of the four rotors, u^2 (held until the next sample). */
  model::RotorArray squared_speeds{};
};

/** Options of FitYawMomentCoefficient(). */
struct YawMomentFitOptions {
  /** I_zz, kg m^2 (CAD or the vehicle file); > 0. */
  double izz{3.2347e-5};
  /** Relative standard error of izz (0: treated as exact); >= 0. */
  double izz_relative_standard_error{0.0};
  /** Also fit a linear yaw damping d (1/s). */
  bool fit_damping{false};
  /** Motor time constant, seconds (>= 0; 0: none): when positive, the commanded speeds are
  passed through the first-order lag of model/rigid_body.h before s(t) is formed, so a fast ramp
  is not seen early. */
  double motor_time_constant{0.0};
};

/** Result of FitYawMomentCoefficient(). */
struct YawMomentFit {
  /** k_m, N m/u^2, and its standard error (fit and I_zz combined). */
  double km{0.0};
  double km_standard_error{0.0};
  /** k_m / I_zz, rad/s^2 per u^2. */
  double km_over_izz{0.0};
  /** Fitted initial yaw rate (rad/s) and damping (1/s, 0 unless fitted). */
  double initial_rate{0.0};
  double damping{0.0};
  /** RMS of the yaw-rate residuals, rad/s. */
  double residual_rms{0.0};
  int count{0};
};

/** Fits k_m from an opposite-pair test (see the file comment).
@throws std::invalid_argument if there are fewer samples than unknowns plus one, times do not
increase, a value is not finite, izz is not positive, izz_relative_standard_error or
motor_time_constant is negative, or the yaw command s(t) is zero throughout. */
YawMomentFit FitYawMomentCoefficient(const std::vector<YawTestSample>& samples,
                                     const YawMomentFitOptions& options = {});

/** Reads a yaw-test CSV (docs/sysid.md): columns t, gz, w2_1, w2_2, w2_3, w2_4.
@throws std::invalid_argument naming the file and line as ReadThrustStandCsv().
@throws io::FileError if the file cannot be read. */
std::vector<YawTestSample> ReadYawTestCsv(const std::string& path);

/** As ReadYawTestCsv(), from text. */
std::vector<YawTestSample> ParseYawTestCsv(const std::string& text,
                                           const std::string& source = "<string>");

}  // namespace clutterfly::sysid
