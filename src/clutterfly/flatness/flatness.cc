#include "clutterfly/flatness/flatness.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>
#include <Eigen/LU>

#include "clutterfly/model/rotation.h"

namespace clutterfly::flatness {
namespace {

// Truncated Taylor series in time about the current instant: c0 + c1 h + c2 h^2 (c2 = f''/2).
struct T2 {
  double c0{0.0}, c1{0.0}, c2{0.0};
};

T2 operator+(const T2& a, const T2& b) { return {a.c0 + b.c0, a.c1 + b.c1, a.c2 + b.c2}; }
T2 operator-(const T2& a, const T2& b) { return {a.c0 - b.c0, a.c1 - b.c1, a.c2 - b.c2}; }
T2 operator*(const T2& a, const T2& b) {
  return {a.c0 * b.c0, a.c0 * b.c1 + a.c1 * b.c0, a.c0 * b.c2 + a.c1 * b.c1 + a.c2 * b.c0};
}
T2 operator/(const T2& a, const T2& b) {
  const double q0 = a.c0 / b.c0;
  const double q1 = (a.c1 - q0 * b.c1) / b.c0;
  const double q2 = (a.c2 - q0 * b.c2 - q1 * b.c1) / b.c0;
  return {q0, q1, q2};
}
T2 Sqrt(const T2& a) {
  const double s0 = std::sqrt(a.c0);
  const double s1 = a.c1 / (2.0 * s0);
  const double s2 = (a.c2 - s1 * s1) / (2.0 * s0);
  return {s0, s1, s2};
}
T2 Sin(const T2& a) {
  const double s = std::sin(a.c0), c = std::cos(a.c0);
  return {s, c * a.c1, c * a.c2 - 0.5 * s * a.c1 * a.c1};
}
T2 Cos(const T2& a) {
  const double s = std::sin(a.c0), c = std::cos(a.c0);
  return {c, -s * a.c1, -s * a.c2 - 0.5 * c * a.c1 * a.c1};
}

struct V2 {
  T2 x, y, z;
};
V2 operator/(const V2& v, const T2& s) { return {v.x / s, v.y / s, v.z / s}; }
T2 Dot(const V2& a, const V2& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
V2 Cross(const V2& a, const V2& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
Eigen::Vector3d Coeff(const V2& v, int k) {
  auto c = [k](const T2& t) { return k == 0 ? t.c0 : (k == 1 ? t.c1 : t.c2); };
  return {c(v.x), c(v.y), c(v.z)};
}

void CheckOptions(const FlatnessOptions& o) {
  if (!(std::isfinite(o.min_specific_thrust) && o.min_specific_thrust > 0.0)) {
    throw std::invalid_argument("FlatnessOptions::min_specific_thrust = " +
                                std::to_string(o.min_specific_thrust) + ": expected > 0");
  }
  if (!(o.min_euler_cosine > 0.0 && o.min_euler_cosine < 1.0)) {
    throw std::invalid_argument("FlatnessOptions::min_euler_cosine = " +
                                std::to_string(o.min_euler_cosine) + ": expected a value in (0, 1)");
  }
}

}  // namespace

Eigen::Matrix<double, 12, 1> FlatState::StateVector() const {
  Eigen::Matrix<double, 12, 1> x;
  x << position, rpy, velocity, w_B;
  return x;
}

FlatState ComputeFlatState(const FlatOutputs& o, const model::VehicleParameters& params,
                           const FlatnessOptions& options) {
  CheckOptions(options);
  const double k = params.linear_drag / params.mass;
  // Specific thrust f = a + g e_z + k v and its first two derivatives (as Taylor coefficients).
  Eigen::Vector3d f0 = o.acceleration + k * o.velocity;
  f0.z() += params.gravity;
  const Eigen::Vector3d f1 = o.jerk + k * o.acceleration;
  const Eigen::Vector3d f2 = 0.5 * (o.snap + k * o.jerk);
  const double norm_f = f0.norm();
  if (!(norm_f >= options.min_specific_thrust)) {
    std::ostringstream msg;
    msg << "thrust singularity: |a + g e_z + (c/m) v| = " << norm_f
        << " m/s^2 is below min_specific_thrust = " << options.min_specific_thrust
        << " (free fall: the thrust direction, hence the attitude, is undefined)";
    throw std::domain_error(msg.str());
  }
  const V2 f{{f0.x(), f1.x(), f2.x()}, {f0.y(), f1.y(), f2.y()}, {f0.z(), f1.z(), f2.z()}};
  const T2 n = Sqrt(Dot(f, f));
  const V2 zb = f / n;
  const T2 yaw{o.yaw, o.yaw_rate, 0.5 * o.yaw_acceleration};
  const V2 yc{T2{} - Sin(yaw), Cos(yaw), T2{}};
  const V2 xb_raw = Cross(yc, zb);
  const double cos_roll = std::sqrt(Dot(xb_raw, xb_raw).c0);  // |y_C x z_B| = |cos(roll)|
  if (!(cos_roll >= options.min_euler_cosine)) {
    std::ostringstream msg;
    msg << "Euler-angle singularity: |cos(roll)| = " << cos_roll
        << " is below min_euler_cosine = " << options.min_euler_cosine
        << " (thrust axis along the lateral heading axis)";
    throw std::domain_error(msg.str());
  }
  const V2 xb = xb_raw / Sqrt(Dot(xb_raw, xb_raw));
  const V2 yb = Cross(zb, xb);

  FlatState s;
  s.position = o.position;
  s.velocity = o.velocity;
  s.acceleration = o.acceleration;
  Eigen::Matrix3d R[3];
  for (int kk = 0; kk < 3; ++kk) {
    R[kk].col(0) = Coeff(xb, kk);
    R[kk].col(1) = Coeff(yb, kk);
    R[kk].col(2) = Coeff(zb, kk);
  }
  s.R_WB = R[0];
  const double cos_pitch = std::sqrt(std::max(0.0, 1.0 - R[0](2, 0) * R[0](2, 0)));
  if (!(cos_pitch >= options.min_euler_cosine)) {
    std::ostringstream msg;
    msg << "Euler-angle singularity: |cos(pitch)| = " << cos_pitch
        << " is below min_euler_cosine = " << options.min_euler_cosine;
    throw std::domain_error(msg.str());
  }
  s.rpy = Eigen::Vector3d(std::atan2(R[0](2, 1), R[0](2, 2)),
                          -std::asin(std::clamp(R[0](2, 0), -1.0, 1.0)), o.yaw);
  s.w_B = model::VeeOfSkewPart(R[0].transpose() * R[1]);
  s.w_dot_B = model::VeeOfSkewPart(R[0].transpose() * (2.0 * R[2]));
  s.rpy_rates = model::EulerRatesFromBodyRates<double>(s.rpy(0), s.rpy(1), s.w_B);
  s.thrust = params.mass * norm_f;
  s.moment_B = params.inertia * s.w_dot_B + s.w_B.cross(params.inertia * s.w_B);
  Eigen::Vector4d wrench;
  wrench << s.thrust, s.moment_B;
  const Eigen::Vector4d w2 = model::MixerMatrix(params).partialPivLu().solve(wrench);
  for (int i = 0; i < 4; ++i) s.squared_speeds[i] = w2(i);
  return s;
}

FlatState FlatStateAt(const FlatOutputSampler& sampler, double t,
                      const model::VehicleParameters& params, const FlatnessOptions& options) {
  try {
    return ComputeFlatState(sampler.At(t), params, options);
  } catch (const std::domain_error& e) {
    std::ostringstream msg;
    msg << "at t = " << t << " s: " << e.what();
    throw std::domain_error(msg.str());
  }
}

FeasibilityReport AnalyzeTrajectory(const trajectory::PiecewisePolynomial& trajectory,
                                    const model::VehicleParameters& params,
                                    const FeasibilityOptions& options) {
  CheckOptions(options.flatness);
  if (!(std::isfinite(options.sample_step) && options.sample_step > 0.0)) {
    throw std::invalid_argument("FeasibilityOptions::sample_step = " +
                                std::to_string(options.sample_step) + ": expected > 0");
  }
  if (!(std::isfinite(options.max_squared_speed) && options.max_squared_speed >= 0.0)) {
    throw std::invalid_argument("FeasibilityOptions::max_squared_speed = " +
                                std::to_string(options.max_squared_speed) +
                                ": expected >= 0 (0: the vehicle's limit)");
  }
  const FlatOutputSampler sampler(trajectory);
  const double upper =
      options.max_squared_speed > 0.0 ? options.max_squared_speed : params.rotor.max_squared_speed;
  const double lower = params.rotor.min_squared_speed;
  const double weight = params.mass * params.gravity;
  const double total = sampler.total_duration();
  const int n = std::max(1, static_cast<int>(std::ceil(total / options.sample_step)));
  FeasibilityReport report;
  report.min_fraction = std::numeric_limits<double>::infinity();
  bool in_violation = false;
  for (int i = 0; i <= n; ++i) {
    const double t = std::min(total, i * total / n);
    FlatState s;
    try {
      s = ComputeFlatState(sampler.At(t), params, options.flatness);
    } catch (const std::domain_error& e) {
      report.status = FeasibilityStatus::kSingular;
      report.first_singular_time = t;
      report.singular_reason = e.what();
      return report;
    }
    const double hi = *std::max_element(s.squared_speeds.begin(), s.squared_speeds.end());
    const double lo = *std::min_element(s.squared_speeds.begin(), s.squared_speeds.end());
    const double hi_frac = hi / upper;
    const double lo_frac = lower > 0.0 ? lo / lower : std::numeric_limits<double>::infinity();
    if (hi_frac > report.max_fraction) {
      report.max_fraction = hi_frac;
      report.max_fraction_time = t;
    }
    if (lo_frac < report.min_fraction) {
      report.min_fraction = lo_frac;
      report.min_fraction_time = t;
    }
    report.max_thrust_to_weight = std::max(report.max_thrust_to_weight, s.thrust / weight);
    report.max_tilt = std::max(report.max_tilt, std::acos(std::clamp(s.R_WB(2, 2), -1.0, 1.0)));
    const bool violated = hi > upper || lo < lower;
    if (violated) {
      if (!in_violation) {
        report.violations.push_back({t, t, hi_frac, lo_frac});
        in_violation = true;
      }
      RotorLimitViolation& v = report.violations.back();
      v.end_time = t;
      v.max_fraction = std::max(v.max_fraction, hi_frac);
      v.min_fraction = std::min(v.min_fraction, lo_frac);
    } else {
      in_violation = false;
    }
  }
  if (!report.violations.empty()) report.status = FeasibilityStatus::kRotorLimitsExceeded;
  return report;
}

}  // namespace clutterfly::flatness
