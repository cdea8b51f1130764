// Benchmarks of the closed-loop simulator: real-time factor (simulated seconds per wall second,
// the "sim_s_per_s" counter) of a 10 s flight with the default Vicon-room settings, with logging
// off and in the ideal (noise-free) configuration; and one Monte-Carlo max-speed search.
// Seeded fixtures; the timed loops hold only the call under test.

#include <benchmark/benchmark.h>

#include "clutterfly/control/tvlqr.h"
#include "clutterfly/model/vehicle.h"
#include "clutterfly/simulation/max_speed.h"
#include "clutterfly/simulation/simulator.h"
#include "clutterfly/simulation/test/test_trajectories.h"

namespace {

using namespace clutterfly;

const control::TvlqrController& TenSecondController() {
  static const control::TvlqrController c = [] {
    const trajectory::PiecewisePolynomial traj =
        testing::Circle(0.5, 1.0, 2.8).ScaledToDuration(10.0);
    return control::TvlqrController::Synthesize(traj, model::VehicleParameters{});
  }();
  return c;
}

void RunSimulation(benchmark::State& state, simulation::SimulationOptions o) {
  const control::TvlqrController& c = TenSecondController();
  o.hold_time = 0.0;
  unsigned seed = 1;
  for (auto _ : state) {
    o.seed = seed++;
    simulation::SimulationResult r = simulation::Simulate(c, o);
    benchmark::DoNotOptimize(r);
  }
  state.counters["sim_s_per_s"] = benchmark::Counter(
      c.duration(), benchmark::Counter::kIsIterationInvariantRate);
}

void BM_Simulate10sDefault(benchmark::State& state) {
  RunSimulation(state, simulation::SimulationOptions{});
}
BENCHMARK(BM_Simulate10sDefault)->Unit(benchmark::kMillisecond);

void BM_Simulate10sNoLog(benchmark::State& state) {
  simulation::SimulationOptions o;
  o.log_rate_hz = 0.0;
  RunSimulation(state, o);
}
BENCHMARK(BM_Simulate10sNoLog)->Unit(benchmark::kMillisecond);

void BM_Simulate10sIdeal(benchmark::State& state) {
  RunSimulation(state, simulation::SimulationOptions::Ideal());
}
BENCHMARK(BM_Simulate10sIdeal)->Unit(benchmark::kMillisecond);

void BM_Simulate10sPhysics4kHz(benchmark::State& state) {
  simulation::SimulationOptions o;
  o.physics_rate_hz = 4000.0;
  RunSimulation(state, o);
}
BENCHMARK(BM_Simulate10sPhysics4kHz)->Unit(benchmark::kMillisecond);

void BM_SimulateSmoke(benchmark::State& state) {
  static const control::TvlqrController c = control::TvlqrController::Synthesize(
      testing::Circle(0.5, 1.0, 0.3), model::VehicleParameters{});
  simulation::SimulationOptions o;
  o.hold_time = 0.0;
  for (auto _ : state) {
    simulation::SimulationResult r = simulation::Simulate(c, o);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_SimulateSmoke)->Unit(benchmark::kMillisecond);

// One max-speed search on the 1-lap circle, 4 runs per candidate, 1 or 2 threads.
void BM_MaxSpeedCircle(benchmark::State& state) {
  const trajectory::PiecewisePolynomial circle = testing::Circle(0.5, 1.0, 1.0);
  simulation::MaxSpeedOptions o;
  o.runs = 4;
  o.threads = static_cast<int>(state.range(0));
  o.relative_tolerance = 0.05;
  double speed = 0.0;
  for (auto _ : state) {
    const simulation::MaxSpeedResult r =
        simulation::FindMaxSpeed(circle, model::VehicleParameters{}, o);
    speed = r.peak_speed;
    state.counters["evaluations"] = static_cast<double>(r.candidates.size());
  }
  state.counters["max_speed_m_s"] = speed;
}
BENCHMARK(BM_MaxSpeedCircle)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
