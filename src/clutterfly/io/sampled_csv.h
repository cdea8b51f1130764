#pragma once
/** @file
Sampled time series as CSV: one header line of column names (units in brackets, e.g.
`x [m]`), then one row per sample, first column time in seconds. Used for planned flat outputs,
the full state and inputs from the flatness map, and simulated flights. Layout:
docs/sampled_csv.md. */

#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "clutterfly/trajectory/piecewise_polynomial.h"

namespace clutterfly::io {

/** A table of samples: `values` has one row per sample and one column per name. */
struct TimeSeries {
  std::vector<std::string> columns;
  Eigen::MatrixXd values;

  int num_samples() const { return static_cast<int>(values.rows()); }
  /** Index of the column called `name`. @throws std::invalid_argument listing the columns. */
  int Column(std::string_view name) const;
};

/** The table as CSV text (numbers in shortest round-trip form).
@throws std::invalid_argument if there are no columns, the column count disagrees with
`values`, a name is empty or holds a comma, quote or line break, or a value is not finite. */
std::string FormatTimeSeriesCsv(const TimeSeries& series);

/** FormatTimeSeriesCsv() written atomically. @throws as it (nothing written); FileError. */
void WriteTimeSeriesCsv(const std::string& path, const TimeSeries& series);

/** Parses a table written by FormatTimeSeriesCsv() (or by hand: blank lines and '#' lines are
skipped). @throws std::invalid_argument naming `source`, the line, the column and what was
expected. */
TimeSeries ParseTimeSeriesCsv(std::string_view text, std::string_view source);

/** Reads and parses. @throws FileError; as ParseTimeSeriesCsv(). */
TimeSeries ReadTimeSeriesCsv(const std::string& path);

/** Sample times 0, 1/rate, 2/rate, ... and the end time itself (seconds).
@throws std::invalid_argument if rate_hz is not positive and finite or duration is negative. */
std::vector<double> SampleTimes(double duration, double rate_hz);

/** The planned flat outputs at `rate_hz`: columns `t [s]`, position x, y, z [m], yaw [rad],
velocity vx, vy, vz [m/s], acceleration ax, ay, az [m/s^2], jerk jx, jy, jz [m/s^3] and snap sx,
sy, sz [m/s^4]. @throws std::invalid_argument if the trajectory is empty or has fewer than 3
outputs, or as SampleTimes(). */
TimeSeries SampleFlatOutputs(const trajectory::PiecewisePolynomial& trajectory, double rate_hz);

}  // namespace clutterfly::io
