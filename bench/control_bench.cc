// Benchmarks of the flatness and control modules: TVLQR synthesis for a 10 s trajectory (the
// issue's target: well under a second), against a gain-scheduled baseline that solves a CARE at
// every grid point of the same trajectory; and the building blocks (flatness map, cascade
// linearization, CARE at hover). Seeded, deterministic fixtures; the timed loops hold only the
// call under test.

#include <benchmark/benchmark.h>

#include "clutterfly/control/cascade.h"
#include "clutterfly/control/lqr.h"
#include "clutterfly/control/tvlqr.h"
#include "clutterfly/flatness/flatness.h"
#include "clutterfly/model/vehicle.h"
#include "clutterfly/simulation/test/test_trajectories.h"

namespace {

using namespace clutterfly;

// A 10 s horizontal circle at 1 m/s (0.5 m radius, smooth ramps), 4 outputs.
const trajectory::PiecewisePolynomial& TenSecondCircle() {
  static const trajectory::PiecewisePolynomial traj = [] {
    trajectory::PiecewisePolynomial c = testing::Circle(0.5, 1.0, 2.8);
    return c.ScaledToDuration(10.0).ScaledToPeakSpeed(1.0).ScaledToDuration(10.0);
  }();
  return traj;
}

void BM_TvlqrSynthesis10s(benchmark::State& state) {
  const model::VehicleParameters p;
  control::TvlqrOptions o;
  o.step = 1e-3 * static_cast<double>(state.range(0));
  for (auto _ : state) {
    control::TvlqrController c = control::TvlqrController::Synthesize(TenSecondCircle(), p, o);
    benchmark::DoNotOptimize(c);
  }
  state.counters["grid_points"] = static_cast<double>(TenSecondCircle().total_duration() / o.step + 1);
}
BENCHMARK(BM_TvlqrSynthesis10s)->Arg(1)->Arg(2)->Arg(5)->Unit(benchmark::kMillisecond);

// Baseline: frozen-time LQR (gain scheduling) on the same grid, one CARE per point.
void BM_GainScheduledLqr10s(benchmark::State& state) {
  const model::VehicleParameters p;
  const double step = 1e-3 * static_cast<double>(state.range(0));
  const Eigen::MatrixXd Q = control::DefaultTvlqrStateWeights().asDiagonal();
  const Eigen::MatrixXd R = control::DefaultTvlqrInputWeights().asDiagonal();
  const flatness::FlatOutputSampler sampler(TenSecondCircle());
  const double v = p.duty_map.nominal_voltage;
  for (auto _ : state) {
    double checksum = 0.0;
    for (double t = 0.0; t <= sampler.total_duration(); t += step) {
      const flatness::FlatState s = flatness::FlatStateAt(sampler, t, p);
      const control::AttitudeCommand u = control::NominalAttitudeCommand(p, s, v);
      const control::CascadeLinearization lin =
          control::LinearizeCascade(p, s.StateVector(), u.ToVector(), v);
      checksum += control::LinearQuadraticRegulator(lin.A, lin.B, Q, R).K(0, 0);
    }
    benchmark::DoNotOptimize(checksum);
  }
}
BENCHMARK(BM_GainScheduledLqr10s)->Arg(2)->Unit(benchmark::kMillisecond);

void BM_TvlqrSynthesisSmoke(benchmark::State& state) {
  const model::VehicleParameters p;
  const trajectory::PiecewisePolynomial short_traj = testing::Circle(0.5, 1.0, 0.4);
  for (auto _ : state) {
    control::TvlqrController c = control::TvlqrController::Synthesize(short_traj, p);
    benchmark::DoNotOptimize(c);
  }
}
BENCHMARK(BM_TvlqrSynthesisSmoke)->Unit(benchmark::kMillisecond);

void BM_FlatStateSmoke(benchmark::State& state) {
  const model::VehicleParameters p;
  const flatness::FlatOutputSampler sampler(TenSecondCircle());
  double t = 0.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(flatness::FlatStateAt(sampler, t, p));
    t = t > 9.9 ? 0.0 : t + 0.01;
  }
}
BENCHMARK(BM_FlatStateSmoke);

void BM_LinearizeCascadeSmoke(benchmark::State& state) {
  const model::VehicleParameters p;
  const flatness::FlatOutputSampler sampler(TenSecondCircle());
  const flatness::FlatState s = flatness::FlatStateAt(sampler, 3.3, p);
  const control::AttitudeCommand u = control::NominalAttitudeCommand(p, s, 4.0);
  for (auto _ : state) {
    benchmark::DoNotOptimize(control::LinearizeCascade(p, s.StateVector(), u.ToVector(), 4.0));
  }
}
BENCHMARK(BM_LinearizeCascadeSmoke);

void BM_CareAtHoverSmoke(benchmark::State& state) {
  const model::VehicleParameters p;
  const flatness::FlatState s = flatness::ComputeFlatState(flatness::HoverOutputs({0, 0, 1}), p);
  const control::AttitudeCommand u = control::NominalAttitudeCommand(p, s, 4.2);
  const control::CascadeLinearization lin =
      control::LinearizeCascade(p, s.StateVector(), u.ToVector(), 4.2);
  const Eigen::MatrixXd Q = control::DefaultTvlqrStateWeights().asDiagonal();
  const Eigen::MatrixXd R = control::DefaultTvlqrInputWeights().asDiagonal();
  for (auto _ : state) {
    benchmark::DoNotOptimize(control::LinearQuadraticRegulator(lin.A, lin.B, Q, R));
  }
}
BENCHMARK(BM_CareAtHoverSmoke)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
