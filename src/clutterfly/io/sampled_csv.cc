#include "clutterfly/io/sampled_csv.h"

#include <cmath>
#include <stdexcept>

#include "clutterfly/io/atomic_file.h"
#include "clutterfly/io/text_fields.h"

namespace clutterfly::io {

int TimeSeries::Column(std::string_view name) const {
  for (size_t i = 0; i < columns.size(); ++i) {
    if (columns[i] == name) return static_cast<int>(i);
  }
  std::string list;
  for (const auto& c : columns) list += (list.empty() ? "" : ", ") + c;
  throw std::invalid_argument("time series: no column '" + std::string(name) + "', columns are: " +
                              list);
}

std::string FormatTimeSeriesCsv(const TimeSeries& series) {
  if (series.columns.empty()) {
    throw std::invalid_argument("time series: no columns, expected at least one");
  }
  if (static_cast<int>(series.columns.size()) != series.values.cols()) {
    throw std::invalid_argument("time series: " + std::to_string(series.columns.size()) +
                                " column names but values have " +
                                std::to_string(series.values.cols()) + " columns");
  }
  std::string text;
  for (size_t c = 0; c < series.columns.size(); ++c) {
    const std::string& name = series.columns[c];
    if (name.empty() || name.find_first_of(",\"\r\n") != std::string::npos) {
      throw std::invalid_argument("time series: column " + std::to_string(c) + " name '" + name +
                                  "' is empty or holds a comma, quote or line break");
    }
    if (c > 0) text += ',';
    text += name;
  }
  text += '\n';
  for (int i = 0; i < series.values.rows(); ++i) {
    for (int c = 0; c < series.values.cols(); ++c) {
      const double v = series.values(i, c);
      if (!std::isfinite(v)) {
        throw std::invalid_argument("time series: sample " + std::to_string(i) + ", column '" +
                                    series.columns[c] + "' is " + FormatDouble(v) +
                                    ", expected a finite number");
      }
      if (c > 0) text += ',';
      text += FormatDouble(v);
    }
    text += '\n';
  }
  return text;
}

void WriteTimeSeriesCsv(const std::string& path, const TimeSeries& series) {
  WriteFileAtomically(path, FormatTimeSeriesCsv(series));
}

TimeSeries ParseTimeSeriesCsv(std::string_view text, std::string_view source) {
  const std::string file(source);
  const auto lines = SplitLines(text);
  TimeSeries series;
  std::vector<std::vector<double>> rows;
  size_t i = 0;
  for (; i < lines.size(); ++i) {
    const auto line = Trim(lines[i]);
    if (line.empty() || line.front() == '#') continue;
    for (auto f : SplitCsvFields(line)) series.columns.emplace_back(f);
    ++i;
    break;
  }
  if (series.columns.empty()) {
    throw std::invalid_argument(file + ": no header line, expected column names such as 't [s]'");
  }
  for (; i < lines.size(); ++i) {
    const auto line = Trim(lines[i]);
    if (line.empty() || line.front() == '#') continue;
    const auto fields = SplitCsvFields(line);
    const std::string where = file + " line " + std::to_string(i + 1);
    if (fields.size() != series.columns.size()) {
      throw std::invalid_argument(where + ": expected " + std::to_string(series.columns.size()) +
                                  " numbers (one per header column), got " +
                                  std::to_string(fields.size()));
    }
    std::vector<double> row(fields.size());
    for (size_t c = 0; c < fields.size(); ++c) {
      if (!ParseFiniteDouble(fields[c], &row[c])) {
        throw std::invalid_argument(where + ", column " + std::to_string(c + 1) + " (" +
                                    series.columns[c] + "): '" + std::string(fields[c]) +
                                    "' is not a finite number");
      }
    }
    rows.push_back(std::move(row));
  }
  series.values.resize(static_cast<Eigen::Index>(rows.size()),
                       static_cast<Eigen::Index>(series.columns.size()));
  for (size_t r = 0; r < rows.size(); ++r) {
    for (size_t c = 0; c < rows[r].size(); ++c) series.values(r, c) = rows[r][c];
  }
  return series;
}

TimeSeries ReadTimeSeriesCsv(const std::string& path) {
  return ParseTimeSeriesCsv(ReadFile(path), path);
}

std::vector<double> SampleTimes(double duration, double rate_hz) {
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz)) {
    throw std::invalid_argument("sample rate " + FormatDouble(rate_hz) +
                                " Hz, expected a positive finite rate");
  }
  if (!(duration >= 0.0) || !std::isfinite(duration)) {
    throw std::invalid_argument("duration " + FormatDouble(duration) +
                                " s, expected a finite number >= 0");
  }
  std::vector<double> times;
  const double step = 1.0 / rate_hz;
  const long n = static_cast<long>(std::floor(duration * rate_hz + 1e-9));
  times.reserve(n + 2);
  for (long k = 0; k <= n; ++k) times.push_back(std::min(duration, k * step));
  if (duration - times.back() > 1e-9 * std::max(1.0, duration)) times.push_back(duration);
  return times;
}

TimeSeries SampleFlatOutputs(const trajectory::PiecewisePolynomial& trajectory, double rate_hz) {
  if (trajectory.empty() || trajectory.dim() < 3) {
    throw std::invalid_argument("SampleFlatOutputs: expected a trajectory with at least 3 outputs "
                                "(x, y, z), got " + std::to_string(trajectory.dim()));
  }
  const std::vector<double> times = SampleTimes(trajectory.total_duration(), rate_hz);
  TimeSeries s;
  s.columns = {"t [s]",      "x [m]",      "y [m]",      "z [m]",      "yaw [rad]",
               "vx [m/s]",   "vy [m/s]",   "vz [m/s]",   "ax [m/s^2]", "ay [m/s^2]",
               "az [m/s^2]", "jx [m/s^3]", "jy [m/s^3]", "jz [m/s^3]", "sx [m/s^4]",
               "sy [m/s^4]", "sz [m/s^4]"};
  s.values.resize(static_cast<Eigen::Index>(times.size()), 17);
  for (size_t i = 0; i < times.size(); ++i) {
    const double t = times[i];
    s.values(i, 0) = t;
    s.values.block<1, 3>(i, 1) = trajectory.Position(t).transpose();
    s.values(i, 4) = trajectory.Yaw(t);
    for (int order = 1; order <= 4; ++order) {
      s.values.block<1, 3>(i, 2 + 3 * order) = trajectory.Position(t, order).transpose();
    }
  }
  return s;
}

}  // namespace clutterfly::io
