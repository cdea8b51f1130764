// System identification from the in-process simulator's logs (simulation::Simulate(), the
// dynamics engineer's closed loop of TVLQR, estimators and the on-board attitude loop): a plant
// that differs from the controllers' model is flown, and the fit finds the plant.

#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include <Eigen/Dense>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/control/tvlqr.h"
#include "clutterfly/simulation/simulator.h"
#include "clutterfly/sysid/simulation_import.h"
#include "clutterfly/sysid/sysid.h"
#include "clutterfly/testing/crazyflie.h"
#include "clutterfly/trajectory/piecewise_polynomial.h"

namespace clutterfly::sysid {
namespace {

using ::testing::HasSubstr;

// f(t) = w(t) a sin(k omega t + phi): derivatives 0..3 by Leibniz' rule; w is a quintic
// smoothstep window (0 -> 1 over `ramp` seconds at the start, 1 -> 0 at the end), so the
// manoeuvre starts and ends at rest.
std::array<double, 4> Windowed(double t, double total, double ramp, double a, double k,
                               double omega, double phi) {
  std::array<double, 4> w{1.0, 0.0, 0.0, 0.0};
  auto smooth = [](double s) -> std::array<double, 4> {
    return {10 * s * s * s - 15 * s * s * s * s + 6 * s * s * s * s * s,
            30 * s * s - 60 * s * s * s + 30 * s * s * s * s, 60 * s - 180 * s * s + 120 * s * s * s,
            60 - 360 * s + 360 * s * s};
  };
  if (t < ramp) {
    const auto s = smooth(t / ramp);
    for (int j = 0; j < 4; ++j) w[j] = s[j] / std::pow(ramp, j);
  } else if (t > total - ramp) {
    const auto s = smooth((total - t) / ramp);
    for (int j = 0; j < 4; ++j) w[j] = s[j] * std::pow(-1.0 / ramp, j);
  }
  std::array<double, 4> g;
  for (int j = 0; j < 4; ++j) {
    g[j] = a * std::pow(k * omega, j) * std::sin(k * omega * t + phi + j * std::numbers::pi / 2);
  }
  const int binom[4][4] = {{1, 0, 0, 0}, {1, 1, 0, 0}, {1, 2, 1, 0}, {1, 3, 3, 1}};
  std::array<double, 4> f{};
  for (int n = 0; n < 4; ++n) {
    for (int j = 0; j <= n; ++j) f[n] += binom[n][j] * w[j] * g[n - j];
  }
  return f;
}

// An identification manoeuvre: a 3-D Lissajous figure with yaw swings, degree-7 Hermite pieces.
trajectory::PiecewisePolynomial Manoeuvre(double total) {
  const double omega = 2.0 * std::numbers::pi / 4.0, ramp = 1.0, piece = 0.25;
  auto derivs = [&](double t) {
    std::array<Eigen::Vector4d, 4> d;
    const auto x = Windowed(t, total, ramp, 0.4, 1.0, omega, 0.0);
    const auto y = Windowed(t, total, ramp, 0.3, 2.0, omega, 0.5);
    const auto z = Windowed(t, total, ramp, 0.12, 3.0, omega, 0.0);
    const auto yaw = Windowed(t, total, ramp, 1.0, 1.5, omega, 0.0);
    for (int k = 0; k < 4; ++k) d[k] = Eigen::Vector4d(x[k], y[k], (k == 0 ? 1.0 : 0.0) + z[k], yaw[k]);
    return d;
  };
  const int n = static_cast<int>(std::round(total / piece));
  Eigen::Matrix<double, 8, 8> M = Eigen::Matrix<double, 8, 8>::Zero();
  for (int e = 0; e < 2; ++e) {
    for (int k = 0; k < 4; ++k) {
      for (int i = k; i < 8; ++i) {
        double f = 1.0;
        for (int m = 0; m < k; ++m) f *= (i - m);
        M(4 * e + k, i) = f * std::pow(e * piece, i - k);
      }
    }
  }
  const Eigen::PartialPivLU<Eigen::Matrix<double, 8, 8>> lu(M);
  std::vector<double> durations(n, piece);
  std::vector<Eigen::MatrixXd> coefficients;
  for (int j = 0; j < n; ++j) {
    const auto a = derivs(j * piece), b = derivs((j + 1) * piece);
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

TEST(SimulatorSysid, IdentifiesAMismatchedPlantFromTheSimulatorsLog) {
  const model::VehicleParameters nominal = clutterfly::testing::LoadCrazyflie();
  const control::TvlqrController controller =
      control::TvlqrController::Synthesize(Manoeuvre(8.0), nominal);
  simulation::SimulationOptions sim = simulation::SimulationOptions::Ideal();
  sim.hold_time = 0.0;
  sim.mismatch.kf_scale = 1.15;
  sim.mismatch.inertia_scale = 0.9;
  sim.mismatch.km_scale = 1.1;
  sim.mismatch.motor_time_constant_scale = 0.8;
  const simulation::SimulationResult flight = simulation::Simulate(controller, sim);
  ASSERT_EQ(flight.status, simulation::SimulationStatus::kCompleted);
  const model::VehicleParameters plant = simulation::ApplyMismatch(nominal, sim.mismatch);

  SimulationImportOptions import;
  import.position_noise = 5e-4;
  import.attitude_noise = 3e-3;
  import.gyro_noise = 5e-3;
  const FlightData data = FlightDataFromFlightLog(flight.log, import);
  const SysidResult r = RunSysid({data}, nominal);
  for (const ParameterEstimate& e : r.estimates) {
    const double want = GetParameter(plant, e.parameter);
    std::printf("  %-20s start %-12.6g fit %-12.6g +- %-10.3g plant %-12.6g error %+.3f %%\n",
                ParameterName(e.parameter), e.start, e.value, e.standard_error, want,
                100.0 * (e.value - want) / want);
  }
  std::printf("  %s\n", r.message.c_str());
  ASSERT_TRUE(r.status == SysidStatus::kConverged || r.status == SysidStatus::kFlagged)
      << r.message;
  for (Parameter p : kAllParameters) {
    const ParameterEstimate& e = r.estimates[static_cast<size_t>(p)];
    const double want = GetParameter(plant, p);
    EXPECT_LT(std::abs(e.value - want) / std::abs(want), 0.02) << ParameterName(p);
  }
}

TEST(SimulatorSysid, ImportErrors) {
  simulation::FlightLog log;
  log.samples.resize(2);
  log.samples[0].time = 0.1;
  log.samples[1].time = 0.1;
  EXPECT_THAT([&] {
    try {
      FlightDataFromFlightLog(log);
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string();
  }(),
              HasSubstr("sample 1 at t = 0.1"));
  SimulationImportOptions o;
  o.pose_rate_hz = 0.0;
  EXPECT_THAT([&] {
    try {
      FlightDataFromFlightLog(simulation::FlightLog{}, o);
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string();
  }(),
              HasSubstr("SimulationImportOptions.pose_rate_hz = 0"));
}

}  // namespace
}  // namespace clutterfly::sysid
