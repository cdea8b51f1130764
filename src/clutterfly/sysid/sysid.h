#pragma once
/** @file
Grey-box identification of the quadrotor model from flight logs: the second step of Landry et
al. section III ("we logged a series of flights ... and fit the model to the resulting data"),
done here by nonlinear least squares with Ceres and automatic derivatives.

Method: multiple shooting with free segment states (short-horizon prediction error). Each log is
cut into segments of segment_duration seconds that cross no time gap. Every segment has its own
initial state (position, velocity, attitude, body rates: 13 unknowns, the attitude on the
quaternion manifold), from which the model of prediction.h is integrated under the logged motor
commands; the residuals are the differences between the predicted and the measured poses and gyro
readings, each divided by the channel's noise level. The rotor speeds at a segment start are not
unknowns: they follow from a warm-up of the motor lag over the commands before it. Segments are
independent, so an open-loop prediction never runs longer than one segment (the attitude dynamics
are unstable in open loop), and the normal equations have the bundle-adjustment structure that
Ceres' Schur solver eliminates segment by segment.

Unknowns shared by all segments: the fitted parameters as log-multipliers of their starting values
(value = start * exp(x); keeps signs, scale-free) and a constant gyro bias per log.

Identifiability: from motion alone only ratios are observable (kf/m, kf L/I_xx, kf L/I_yy,
km/I_zz, the inertia ratios through the gyroscopic term, and the motor time constant), so one of
kf and mass must be held (the "anchor"; by default the mass, which a scale measures well).
I_zz is separated from km only through the gyroscopic coupling (I_yy - I_zz) q r / I_xx, which
needs flights that pitch or roll while yawing; otherwise hold I_zz (e.g. at its CAD value).

Passes: (0) the parameters held at their starting values, only the segment states and gyro bias
solved: the starting model's best prediction (its residuals are reported as the "start" column);
(1) everything; (2..) re-weighted: each channel's noise level re-estimated from its residuals and
the fit repeated (maximum likelihood with unknown per-channel variances). Standard errors come
from ceres::Covariance of the parameter blocks (the segment states marginalized), scaled by the
reduced chi-square. */

#include <array>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "clutterfly/model/vehicle.h"
#include "clutterfly/sysid/data_quality.h"
#include "clutterfly/sysid/flight_data.h"
#include "clutterfly/sysid/parameters.h"

namespace clutterfly::sysid {

/** Progress of RunSysid(), reported after every solver iteration. */
struct SysidProgress {
  /** 0: starting model (states only), 1: full fit, 2 and on: re-weighted fits. */
  int pass{0};
  int iteration{0};
  /** Half the sum of squared weighted residuals. */
  double cost{0.0};
};

/** Options of RunSysid(). */
struct SysidOptions {
  /** Which parameters are estimated (indexed by Parameter); the rest are held at the starting
  vehicle's values. Default: all but the mass (the anchor). kf and mass cannot both be fitted;
  a fitted parameter needs a non-zero starting value. */
  std::array<bool, kNumParameters> fit{true, true, true, true, true, true, false};
  /** Estimate a constant gyro bias (rad/s) for each log. */
  bool fit_gyro_bias{true};
  /** Length of a prediction segment, seconds; > 0. */
  double segment_duration{0.25};
  /** Motor-lag warm-up before each segment, seconds; >= 0 (5 motor time constants makes the
  unknown initial rotor speeds irrelevant). */
  double motor_warmup{0.15};
  /** Largest integration step, seconds; > 0 (steps also end at every sample). */
  double max_step{0.002};
  /** Segments with fewer usable poses are dropped; >= 2. */
  int min_poses_per_segment{5};
  /** Starting noise levels (residual weights): position m, attitude rad, gyro rad/s; > 0. */
  double position_sigma{1e-3};
  double attitude_sigma{5e-3};
  double gyro_sigma{1e-2};
  /** Re-weighted passes after the first full fit; >= 0. */
  int reweighting_passes{1};
  /** A fitted parameter whose relative standard error exceeds this is reported as poorly
  determined (the fit is flagged); > 0. */
  double max_relative_standard_error{0.05};
  DataQualityOptions quality;
  /** Ceres: iteration limit per pass (> 0), relative cost-change tolerance (> 0), threads (>= 1). */
  int max_iterations{100};
  double function_tolerance{1e-12};
  int num_threads{1};
  /** Keep the measured-vs-predicted samples of every segment for plots. */
  bool keep_predictions{true};
  /** Called after every solver iteration (may be empty). */
  std::function<void(const SysidProgress&)> progress;
};

/** Outcome of RunSysid(). */
enum class SysidStatus {
  kConverged,     ///< converged, clean data, every fitted parameter well determined
  kFlagged,       ///< converged, but see issues (data worked around, or parameters poorly determined)
  kNotConverged,  ///< the solver stopped without converging (iteration limit, numerical failure)
  kRejected,      ///< the data cannot be used (see issues); no fit
};

/** "converged", "flagged", "not_converged", "rejected". */
const char* SysidStatusName(SysidStatus status);

/** One parameter's estimate. */
struct ParameterEstimate {
  Parameter parameter{Parameter::kThrustCoefficient};
  bool fitted{false};
  /** Starting value (from the vehicle file) and the estimate, in ParameterUnit(). */
  double start{0.0};
  double value{0.0};
  /** One standard error of value (NaN if not fitted or not computable). */
  double standard_error{0.0};
};

/** Residuals of one measurement channel. */
struct ChannelResidual {
  /** "position" (m), "attitude" (rad), "gyro" (rad/s). */
  std::string channel;
  std::string unit;
  /** Number of measurements (each a 3-vector). */
  int count{0};
  /** RMS of the per-component error with the starting parameters (pass 0) and after the fit. */
  double rms_start{0.0};
  double rms_fit{0.0};
};

/** Measured against predicted at one sample time (for the report's plots). NaN where the sample
has no such measurement. */
struct PredictionSample {
  int log{0};
  int segment{0};
  /** Seconds, the log's clock. */
  double t{0.0};
  Eigen::Vector3d measured_position{Eigen::Vector3d::Constant(NAN)};
  Eigen::Vector3d predicted_position{Eigen::Vector3d::Zero()};
  /** Roll, pitch, yaw (Z-Y-X), radians. */
  Eigen::Vector3d measured_rpy{Eigen::Vector3d::Constant(NAN)};
  Eigen::Vector3d predicted_rpy{Eigen::Vector3d::Zero()};
  /** Gyro reading and the predicted reading (body rates plus the fitted bias), rad/s. */
  Eigen::Vector3d measured_gyro{Eigen::Vector3d::Constant(NAN)};
  Eigen::Vector3d predicted_gyro{Eigen::Vector3d::Zero()};
};

/** Everything RunSysid() found. */
struct SysidResult {
  SysidStatus status{SysidStatus::kRejected};
  /** One line: what happened. */
  std::string message;
  /** Data problems and fit warnings, in the order found. */
  std::vector<DataIssue> issues;
  /** The starting vehicle and the vehicle with the fitted values. */
  model::VehicleParameters start;
  model::VehicleParameters fitted;
  /** Indexed by Parameter. */
  std::array<ParameterEstimate, kNumParameters> estimates{};
  /** Correlation matrix of the fitted parameters, in the order of fitted_parameters. */
  std::vector<Parameter> fitted_parameters;
  Eigen::MatrixXd correlation;
  /** Gyro bias per log and its standard error, rad/s. */
  std::vector<Eigen::Vector3d> gyro_bias;
  std::vector<Eigen::Vector3d> gyro_bias_standard_error;
  /** Residuals per channel, and the reduced chi-square of the final pass. */
  std::vector<ChannelResidual> residuals;
  double reduced_chi_square{0.0};
  /** Final noise levels used as weights: position m, attitude rad, gyro rad/s. */
  double position_sigma{0.0};
  double attitude_sigma{0.0};
  double gyro_sigma{0.0};
  int num_segments{0};
  int num_residuals{0};
  /** Solver iterations over all passes. */
  int iterations{0};
  double initial_cost{0.0};
  double final_cost{0.0};
  /** Wall-clock seconds spent in the solver and in the covariance. */
  double solve_seconds{0.0};
  double covariance_seconds{0.0};
  std::vector<PredictionSample> predictions;
};

/** Fits the model to `logs` starting from `start` (the step-one values of the vehicle file).
Data problems never throw: they are issues, and errors give status kRejected.
@throws std::invalid_argument if `logs` is empty, an option is out of range (named), no parameter
is fitted, kf and mass are both fitted, a fitted parameter starts at zero, or `start` fails
model::ValidateVehicle(). */
SysidResult RunSysid(const std::vector<FlightData>& logs, const model::VehicleParameters& start,
                     const SysidOptions& options = {});

}  // namespace clutterfly::sysid
