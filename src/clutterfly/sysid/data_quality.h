#pragma once
/** @file
Checks a flight log before fitting: missing samples (time gaps), stuck sensors (a channel that
repeats exactly), missing channels. Problems that can be worked around are warnings (time gaps:
no prediction segment crosses one; stuck runs: those measurements are left out) and flag the fit;
problems that cannot are errors and reject the log. Either way they are reported, never silently
absorbed. */

#include <string>
#include <vector>

#include "clutterfly/sysid/flight_data.h"

namespace clutterfly::sysid {

/** Options of CheckFlightData(). */
struct DataQualityOptions {
  /** An interval between consecutive motor commands longer than gap_factor times the median
  command interval is a time gap: the commands in it are unknown and no prediction segment
  crosses it; > lost_sample_factor. The default 3 splits at three or more lost packets in a row
  (6 ms at 500 Hz, a third of the motor time constant). */
  double gap_factor{3.0};
  /** A shorter interval longer than lost_sample_factor times the median is a lost command
  sample (one or two radio packets): bridged by holding the previous command (what the motors
  would see for a few milliseconds is then approximate), and reported; > 1. */
  double lost_sample_factor{1.5};
  /** Poses and gyro readings: an interval longer than lost_sample_factor times the channel's
  median is reported as a dropout (a warning; measurements are simply absent there). */
  bool report_measurement_dropouts{true};
  /** This many or more consecutive samples with exactly the same value in one sensor component
  (a position coordinate, the whole quaternion, a gyro axis) are a stuck sensor; >= 2. A real
  noisy sensor does not repeat itself 20 times running. */
  int stuck_run_length{20};
  /** More than this fraction of a channel's samples stuck rejects the log; in [0, 1]. */
  double max_stuck_fraction{0.5};
};

/** What kind of problem. */
enum class IssueKind {
  kTimeGap,           ///< commands missing over an interval (segments split there)
  kDropout,           ///< poses or gyro readings missing, or single command samples bridged
  kStuckSensor,       ///< a sensor channel repeats exactly (measurements left out)
  kMissingChannel,    ///< no poses, no gyro or no commands at all
  kNonMonotonicTime,  ///< times decrease
  kTooLittleData,     ///< no usable prediction segment
  kPoorlyDetermined,  ///< a fitted parameter's relative standard error is over the bound
  kNotIdentifiable,   ///< the covariance could not be computed (rank-deficient Jacobian)
  kImplausibleFit,    ///< the fitted vehicle fails model::ValidateVehicle()
};

/** Warnings flag a fit; errors reject the log. */
enum class IssueSeverity { kWarning, kError };

/** One problem found in the data or the fit. */
struct DataIssue {
  IssueKind kind{IssueKind::kTimeGap};
  IssueSeverity severity{IssueSeverity::kWarning};
  /** The log (FlightData::source) or "fit". */
  std::string source;
  /** The channel: "command", "pose", "gyro", "gyro.x", "pose.px", a parameter name. */
  std::string channel;
  /** Time span concerned, seconds (0, 0 if none). */
  double t_begin{0.0};
  double t_end{0.0};
  /** One line saying what was found and what was done. */
  std::string message;
};

/** Name of an issue kind ("time_gap", "dropout", "stuck_sensor", "missing_channel",
"non_monotonic_time", "too_little_data", "poorly_determined", "not_identifiable",
"implausible_fit"). */
const char* IssueKindName(IssueKind kind);

/** A time interval, seconds. */
struct TimeInterval {
  double begin{0.0};
  double end{0.0};
};

/** What CheckFlightData() found. */
struct DataQualityReport {
  std::vector<DataIssue> issues;
  /** Per sample of the log: whether its pose / gyro reading may be used (false where absent or
  in a stuck run). */
  std::vector<bool> pose_usable;
  std::vector<bool> gyro_usable;
  /** Intervals over which the commands are unknown; no prediction segment may overlap one. */
  std::vector<TimeInterval> command_gaps;
  /** Median interval between motor commands, seconds (0 if fewer than two). */
  double command_period{0.0};
  /** True if an issue is an error. */
  bool rejected() const;
};

/** Checks `data`. Never throws on bad data: problems are returned as issues.
@throws std::invalid_argument if an option is out of range (names the option). */
DataQualityReport CheckFlightData(const FlightData& data, const DataQualityOptions& options = {});

}  // namespace clutterfly::sysid
