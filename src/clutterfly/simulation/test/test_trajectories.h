#pragma once
// Test and benchmark fixtures: smooth reference trajectories built by degree-7 Hermite
// interpolation of analytic curves (position, velocity, acceleration and jerk matched at every
// breakpoint), and a tiny reader for Crazyswarm CSV files.

#include <array>
#include <cmath>
#include <fstream>
#include <functional>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "clutterfly/trajectory/piecewise_polynomial.h"

namespace clutterfly::testing {

// derivs[k] = k-th time derivative (k = 0..3) of (x, y, z, yaw) at t.
using CurveDerivatives = std::array<Eigen::Vector4d, 4>;

inline trajectory::PiecewisePolynomial HermiteFit(
    const std::function<CurveDerivatives(double)>& curve, double duration, double piece) {
  const int n = std::max(1, static_cast<int>(std::ceil(duration / piece - 1e-9)));
  const double T = duration / n;
  // Rows: value and derivatives 0..3 at tau = 0 and tau = T of sum_i c_i tau^i.
  Eigen::Matrix<double, 8, 8> M = Eigen::Matrix<double, 8, 8>::Zero();
  for (int end = 0; end < 2; ++end) {
    const double tau = end * T;
    for (int k = 0; k < 4; ++k) {
      for (int i = k; i < 8; ++i) {
        double f = 1.0;
        for (int m = 0; m < k; ++m) f *= (i - m);
        M(4 * end + k, i) = f * std::pow(tau, i - k);
      }
    }
  }
  const Eigen::PartialPivLU<Eigen::Matrix<double, 8, 8>> lu(M);
  std::vector<double> durations(n, T);
  std::vector<Eigen::MatrixXd> coefficients;
  for (int j = 0; j < n; ++j) {
    const CurveDerivatives a = curve(j * T), b = curve((j + 1) * T);
    Eigen::MatrixXd C(8, 4);
    for (int d = 0; d < 4; ++d) {
      Eigen::Matrix<double, 8, 1> rhs;
      for (int k = 0; k < 4; ++k) {
        rhs(k) = a[k](d);
        rhs(4 + k) = b[k](d);
      }
      C.col(d) = lu.solve(rhs);
    }
    coefficients.push_back(C);
  }
  return trajectory::PiecewisePolynomial::FromMonomial(durations, coefficients);
}

// Angle along a path whose rate ramps 0 -> rate -> 0 with quintic smoothsteps of `ramp` seconds.
// Returns phi and its derivatives 1..3.
inline std::array<double, 4> RampedAngle(double t, double duration, double rate, double ramp) {
  auto s = [](double u) { return u * u * u * (10 - 15 * u + 6 * u * u); };
  auto ds = [](double u) { return 30 * u * u * (1 - u) * (1 - u); };
  auto dds = [](double u) { return 60 * u * (1 - u) * (1 - 2 * u); };
  auto S = [](double u) { return u * u * u * u * (2.5 - 3 * u + u * u); };  // int_0^u s
  const double cruise_end = duration - ramp;
  std::array<double, 4> phi{};
  if (t <= ramp) {
    const double u = t / ramp;
    phi = {rate * ramp * S(u), rate * s(u), rate * ds(u) / ramp, rate * dds(u) / (ramp * ramp)};
  } else if (t <= cruise_end) {
    phi = {rate * ramp * S(1.0) + rate * (t - ramp), rate, 0.0, 0.0};
  } else {
    const double u = std::min((duration - t) / ramp, 1.0);
    const double total = 2 * rate * ramp * S(1.0) + rate * (cruise_end - ramp);
    phi = {total - rate * ramp * S(u), rate * s(u), -rate * ds(u) / ramp,
           rate * dds(u) / (ramp * ramp)};
  }
  return phi;
}

// Horizontal circle of `radius` at height `height`, `laps` laps at cruise `speed` (m/s), with
// smooth 1 s ramps at both ends; yaw fixed at 0.
inline trajectory::PiecewisePolynomial Circle(double radius, double speed, double laps,
                                              double height = 1.0, double ramp = 1.0) {
  const double rate = speed / radius;
  const double cruise_angle = 2 * std::numbers::pi * laps;
  // Ramps each cover rate * ramp / 2 radians.
  const double duration = (cruise_angle - rate * ramp) / rate + 2 * ramp;
  auto curve = [=](double t) {
    const std::array<double, 4> p = RampedAngle(t, duration, rate, ramp);
    const double c = std::cos(p[0]), s = std::sin(p[0]);
    CurveDerivatives d;
    d[0] = {radius * c, radius * s, height, 0};
    d[1] = {-radius * s * p[1], radius * c * p[1], 0, 0};
    d[2] = {-radius * c * p[1] * p[1] - radius * s * p[2],
            -radius * s * p[1] * p[1] + radius * c * p[2], 0, 0};
    d[3] = {radius * s * p[1] * p[1] * p[1] - 3 * radius * c * p[1] * p[2] - radius * s * p[3],
            -radius * c * p[1] * p[1] * p[1] - 3 * radius * s * p[1] * p[2] + radius * c * p[3], 0,
            0};
    return d;
  };
  return HermiteFit(curve, duration, 0.2);
}

// Lemniscate of Gerono (a figure eight): x = a sin(phi), y = a sin(phi) cos(phi).
inline trajectory::PiecewisePolynomial FigureEight(double size, double angular_rate, double laps,
                                                   double height = 1.0, double ramp = 1.0) {
  const double cruise_angle = 2 * std::numbers::pi * laps;
  const double duration = (cruise_angle - angular_rate * ramp) / angular_rate + 2 * ramp;
  auto curve = [=](double t) {
    const std::array<double, 4> p = RampedAngle(t, duration, angular_rate, ramp);
    // f(phi) = a sin(phi), g(phi) = a/2 sin(2 phi); chain rule to third order.
    const double s1 = std::sin(p[0]), c1 = std::cos(p[0]);
    const double s2 = std::sin(2 * p[0]), c2 = std::cos(2 * p[0]);
    const double f0 = size * s1, f1 = size * c1, f2 = -size * s1, f3 = -size * c1;
    const double g0 = 0.5 * size * s2, g1 = size * c2, g2 = -2 * size * s2, g3 = -4 * size * c2;
    auto chain = [&](double d0, double d1, double d2, double d3) {
      return std::array<double, 4>{
          d0, d1 * p[1], d2 * p[1] * p[1] + d1 * p[2],
          d3 * p[1] * p[1] * p[1] + 3 * d2 * p[1] * p[2] + d1 * p[3]};
    };
    const std::array<double, 4> X = chain(f0, f1, f2, f3), Y = chain(g0, g1, g2, g3);
    CurveDerivatives d;
    for (int k = 0; k < 4; ++k) d[k] = {X[k], Y[k], k == 0 ? height : 0.0, 0.0};
    return d;
  };
  return HermiteFit(curve, duration, 0.2);
}

// Crazyswarm CSV: a header line, then per row duration and 4 x 8 ascending coefficients; rows may
// end with a trailing comma. `offset` is added to the position (constant terms).
inline trajectory::PiecewisePolynomial ReadCrazyswarmCsv(const std::string& path,
                                                         const Eigen::Vector3d& offset) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  std::string line;
  std::getline(in, line);  // header
  std::vector<double> durations;
  std::vector<Eigen::MatrixXd> coefficients;
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) {
      if (!cell.empty()) v.push_back(std::stod(cell));
    }
    if (v.empty()) continue;
    if (v.size() < 33) throw std::runtime_error("short row in " + path);
    durations.push_back(v[0]);
    Eigen::MatrixXd C(8, 4);
    for (int d = 0; d < 4; ++d) {
      for (int k = 0; k < 8; ++k) C(k, d) = v[1 + 8 * d + k];
    }
    for (int d = 0; d < 3; ++d) C(0, d) += offset(d);
    coefficients.push_back(C);
  }
  return trajectory::PiecewisePolynomial::FromMonomial(durations, coefficients);
}

}  // namespace clutterfly::testing
