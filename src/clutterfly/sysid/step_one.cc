#include "clutterfly/sysid/step_one.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>

#include <Eigen/Dense>

#include "clutterfly/io/atomic_file.h"
#include "clutterfly/io/text_fields.h"

namespace clutterfly::sysid {
namespace {

constexpr double kStandardGravity = 9.80665;

std::string Num(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

struct LeastSquares {
  Eigen::VectorXd x;
  Eigen::VectorXd standard_error;
  double residual_rms{0.0};
};

// Ordinary least squares with standard errors from the residual variance (n - k dof).
// Returns false if A does not have full column rank.
bool SolveLeastSquares(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, LeastSquares* out) {
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
  if (qr.rank() < A.cols()) return false;
  // Rank from the QR's threshold can pass nearly collinear columns; also check conditioning.
  const Eigen::MatrixXd N = A.transpose() * A;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(N);
  const double cond = svd.singularValues()(0) / svd.singularValues().tail(1)(0);
  if (!(cond < 1e14)) return false;
  out->x = qr.solve(b);
  const Eigen::VectorXd r = A * out->x - b;
  const double n = static_cast<double>(A.rows()), k = static_cast<double>(A.cols());
  const double s2 = r.squaredNorm() / (n - k);
  out->residual_rms = std::sqrt(r.squaredNorm() / n);
  out->standard_error = (N.inverse().diagonal() * s2).cwiseSqrt();
  return true;
}

[[noreturn]] void Fail(const std::string& source, size_t line, const std::string& what) {
  throw std::invalid_argument(source + ":" + std::to_string(line) + ": " + what);
}

// Reads a header and rows of numbers; `allowed` lists the known column names.
struct Table {
  std::map<std::string, size_t> column;  // name -> field index
  std::vector<std::vector<double>> rows;
  std::vector<size_t> row_line;
  size_t header_line{1};
};

Table ReadTable(const std::string& text, const std::string& source,
                const std::vector<std::string>& allowed) {
  Table table;
  bool header = false;
  size_t width = 0;
  const std::vector<std::string_view> lines = io::SplitLines(text);
  for (size_t li = 0; li < lines.size(); ++li) {
    const std::string_view line = io::Trim(lines[li]);
    if (line.empty() || line.front() == '#') continue;
    const std::vector<std::string_view> f = io::SplitCsvFields(line);
    if (!header) {
      header = true;
      table.header_line = li + 1;
      width = f.size();
      for (size_t i = 0; i < f.size(); ++i) {
        const std::string name(f[i]);
        bool ok = false;
        std::string list;
        for (const std::string& a : allowed) {
          ok = ok || a == name;
          list += (list.empty() ? "" : ", ") + a;
        }
        if (!ok) Fail(source, li + 1, "unknown column '" + name + "': expected one of " + list);
        if (table.column.count(name)) Fail(source, li + 1, "column '" + name + "' appears twice");
        table.column[name] = i;
      }
      continue;
    }
    if (f.size() != width) {
      Fail(source, li + 1,
           "expected " + std::to_string(width) + " fields, got " + std::to_string(f.size()));
    }
    std::vector<double> row(width);
    for (size_t i = 0; i < width; ++i) {
      if (!io::ParseFiniteDouble(f[i], &row[i])) {
        Fail(source, li + 1, "field " + std::to_string(i + 1) + " = '" + std::string(f[i]) +
                                 "': expected a finite number");
      }
    }
    table.rows.push_back(row);
    table.row_line.push_back(li + 1);
  }
  if (!header) Fail(source, lines.size(), "no header line naming the columns");
  return table;
}

}  // namespace

ThrustFit FitThrustCoefficient(const std::vector<ThrustStandSample>& samples,
                               const ThrustFitOptions& options) {
  const int k = options.fit_offset ? 2 : 1;
  if (static_cast<int>(samples.size()) < k + 1) {
    throw std::invalid_argument("FitThrustCoefficient: " + std::to_string(samples.size()) +
                                " samples: expected at least " + std::to_string(k + 1) +
                                (options.fit_offset ? " (k_f and an offset)" : " (k_f)"));
  }
  Eigen::MatrixXd A(samples.size(), k);
  Eigen::VectorXd b(samples.size());
  for (size_t i = 0; i < samples.size(); ++i) {
    const ThrustStandSample& s = samples[i];
    if (!(std::isfinite(s.squared_speed_sum) && s.squared_speed_sum >= 0.0 &&
          std::isfinite(s.thrust))) {
      throw std::invalid_argument("FitThrustCoefficient: sample " + std::to_string(i) +
                                  " (squared_speed_sum = " + Num(s.squared_speed_sum) +
                                  ", thrust = " + Num(s.thrust) +
                                  "): expected finite values, squared_speed_sum >= 0");
    }
    const Eigen::Index r = static_cast<Eigen::Index>(i);
    A(r, 0) = s.squared_speed_sum;
    if (options.fit_offset) A(r, 1) = 1.0;
    b(r) = s.thrust;
  }
  LeastSquares ls;
  if (!SolveLeastSquares(A, b, &ls)) {
    throw std::invalid_argument(
        "FitThrustCoefficient: the commands do not determine k_f (all zero" +
        std::string(options.fit_offset ? ", or all equal so that k_f and the offset cannot be "
                                         "separated"
                                       : "") +
        "): expected readings at several different commands");
  }
  ThrustFit fit;
  fit.kf = ls.x(0);
  fit.kf_standard_error = ls.standard_error(0);
  if (options.fit_offset) {
    fit.offset = ls.x(1);
    fit.offset_standard_error = ls.standard_error(1);
  }
  fit.residual_rms = ls.residual_rms;
  fit.count = static_cast<int>(samples.size());
  return fit;
}

std::vector<ThrustStandSample> ParseThrustStandCsv(const std::string& text,
                                                   const std::string& source) {
  const Table t = ReadTable(text, source, {"w2_sum", "w2", "thrust_n", "scale_g"});
  const bool sum = t.column.count("w2_sum") > 0, one = t.column.count("w2") > 0;
  const bool newton = t.column.count("thrust_n") > 0, grams = t.column.count("scale_g") > 0;
  if (sum == one) {
    Fail(source, t.header_line, "expected exactly one command column: w2_sum (sum of the four squared "
                    "speeds) or w2 (one rotor's squared speed, all four equal)");
  }
  if (newton == grams) {
    Fail(source, t.header_line, "expected exactly one force column: thrust_n (newtons) or scale_g (grams)");
  }
  std::vector<ThrustStandSample> out;
  for (const std::vector<double>& row : t.rows) {
    ThrustStandSample s;
    s.squared_speed_sum = sum ? row[t.column.at("w2_sum")] : 4.0 * row[t.column.at("w2")];
    s.thrust = newton ? row[t.column.at("thrust_n")]
                      : row[t.column.at("scale_g")] * 1e-3 * kStandardGravity;
    out.push_back(s);
  }
  return out;
}

std::vector<ThrustStandSample> ReadThrustStandCsv(const std::string& path) {
  return ParseThrustStandCsv(io::ReadFile(path), path);
}

YawMomentFit FitYawMomentCoefficient(const std::vector<YawTestSample>& samples,
                                     const YawMomentFitOptions& options) {
  if (!(std::isfinite(options.izz) && options.izz > 0.0)) {
    throw std::invalid_argument("YawMomentFitOptions.izz = " + Num(options.izz) +
                                ": expected a finite value > 0 (kg m^2)");
  }
  if (!(std::isfinite(options.izz_relative_standard_error) &&
        options.izz_relative_standard_error >= 0.0)) {
    throw std::invalid_argument("YawMomentFitOptions.izz_relative_standard_error = " +
                                Num(options.izz_relative_standard_error) +
                                ": expected a finite value >= 0");
  }
  if (!(std::isfinite(options.motor_time_constant) && options.motor_time_constant >= 0.0)) {
    throw std::invalid_argument("YawMomentFitOptions.motor_time_constant = " +
                                Num(options.motor_time_constant) +
                                ": expected a finite value >= 0 (seconds)");
  }
  const int k = options.fit_damping ? 3 : 2;
  if (static_cast<int>(samples.size()) < k + 1) {
    throw std::invalid_argument("FitYawMomentCoefficient: " + std::to_string(samples.size()) +
                                " samples: expected at least " + std::to_string(k + 1));
  }
  for (size_t i = 0; i < samples.size(); ++i) {
    const YawTestSample& s = samples[i];
    bool finite = std::isfinite(s.t) && std::isfinite(s.yaw_rate);
    for (double w : s.squared_speeds) finite = finite && std::isfinite(w);
    if (!finite) {
      throw std::invalid_argument("FitYawMomentCoefficient: sample " + std::to_string(i) +
                                  " has a value that is not finite");
    }
    if (i > 0 && !(s.t > samples[i - 1].t)) {
      throw std::invalid_argument("FitYawMomentCoefficient: sample " + std::to_string(i) +
                                  " at t = " + Num(s.t) + " s does not come after t = " +
                                  Num(samples[i - 1].t) + " s: expected increasing times");
    }
  }
  // Rotor speeds: the commands themselves, or passed through the motor lag (exact for a command
  // held over each interval; starting at the first command's steady state). Over an interval the
  // squared speed of a lagged rotor is integrated in closed form:
  // w(t) = c + (w0 - c) e^{-t/tau}, int_0^h w^2 = c^2 h + 2 c (w0 - c) tau (1 - e^{-h/tau})
  //                                              + (w0 - c)^2 tau/2 (1 - e^{-2h/tau}).
  const size_t n = samples.size();
  const double tau = options.motor_time_constant;
  std::array<double, 4> speed{};
  for (int r = 0; r < 4; ++r) speed[r] = std::sqrt(std::max(samples[0].squared_speeds[r], 0.0));
  Eigen::MatrixXd A(n, k);
  Eigen::VectorXd b(n);
  double int_s = 0.0, int_r = 0.0, max_abs_s = 0.0;
  const std::array<double, 4> sign = {1.0, -1.0, 1.0, -1.0};
  for (size_t i = 0; i < n; ++i) {
    const YawTestSample& s = samples[i];
    if (i > 0) {
      const YawTestSample& p = samples[i - 1];
      const double h = s.t - p.t;
      for (int r = 0; r < 4; ++r) {
        const double c = std::sqrt(std::max(p.squared_speeds[r], 0.0));
        double integral = c * c * h;
        if (tau > 0.0) {
          const double d = speed[r] - c;
          const double e1 = std::exp(-h / tau);
          integral += 2.0 * c * d * tau * (1.0 - e1) + d * d * 0.5 * tau * (1.0 - e1 * e1);
          speed[r] = c + d * e1;
        } else {
          speed[r] = c;
        }
        int_s += sign[r] * integral;
      }
      int_r += 0.5 * h * (p.yaw_rate + s.yaw_rate);
    }
    const auto& w = s.squared_speeds;
    max_abs_s = std::max(max_abs_s, std::abs(w[0] - w[1] + w[2] - w[3]));
    const Eigen::Index r = static_cast<Eigen::Index>(i);
    A(r, 0) = 1.0;
    A(r, 1) = int_s;
    if (options.fit_damping) A(r, 2) = -int_r;
    b(r) = s.yaw_rate;
  }
  if (!(max_abs_s > 0.0)) {
    throw std::invalid_argument(
        "FitYawMomentCoefficient: the yaw command w1^2 - w2^2 + w3^2 - w4^2 is zero throughout: "
        "expected one opposite pair (1 and 3, or 2 and 4) driven harder than the other");
  }
  LeastSquares ls;
  if (!SolveLeastSquares(A, b, &ls)) {
    throw std::invalid_argument(
        "FitYawMomentCoefficient: the yaw command does not vary enough to separate k_m from the "
        "initial rate" +
        std::string(options.fit_damping ? " and the damping" : ""));
  }
  YawMomentFit fit;
  fit.initial_rate = ls.x(0);
  fit.km_over_izz = ls.x(1);
  fit.damping = options.fit_damping ? ls.x(2) : 0.0;
  fit.km = fit.km_over_izz * options.izz;
  const double from_fit = ls.standard_error(1) * options.izz;
  const double from_izz = std::abs(fit.km) * options.izz_relative_standard_error;
  fit.km_standard_error = std::hypot(from_fit, from_izz);
  fit.residual_rms = ls.residual_rms;
  fit.count = static_cast<int>(n);
  return fit;
}

std::vector<YawTestSample> ParseYawTestCsv(const std::string& text, const std::string& source) {
  const std::vector<std::string> cols = {"t", "gz", "w2_1", "w2_2", "w2_3", "w2_4"};
  const Table t = ReadTable(text, source, cols);
  for (const std::string& c : cols) {
    if (!t.column.count(c)) Fail(source, t.header_line, "missing column '" + c + "'");
  }
  std::vector<YawTestSample> out;
  for (const std::vector<double>& row : t.rows) {
    YawTestSample s;
    s.t = row[t.column.at("t")];
    s.yaw_rate = row[t.column.at("gz")];
    for (int i = 0; i < 4; ++i) {
      s.squared_speeds[static_cast<size_t>(i)] = row[t.column.at("w2_" + std::to_string(i + 1))];
    }
    out.push_back(s);
  }
  return out;
}

std::vector<YawTestSample> ReadYawTestCsv(const std::string& path) {
  return ParseYawTestCsv(io::ReadFile(path), path);
}

}  // namespace clutterfly::sysid
