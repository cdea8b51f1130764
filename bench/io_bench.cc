// Exporter and reader throughput: Crazyswarm CSV, poly4d, trajectory JSON, LCM flight events.
// Baselines measured in the same run: printf("%.17g") CSV writing and strtod CSV parsing (what a
// hand-written exporter does), against the module's shortest-round-trip writer and from_chars
// reader.

#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "clutterfly/io/crazyswarm_csv.h"
#include "clutterfly/io/flight_export.h"
#include "clutterfly/io/monomial_pieces.h"
#include "clutterfly/io/poly4d.h"
#include "clutterfly/io/trajectory_json.h"
#include "clutterfly/trajectory/piecewise_polynomial.h"

namespace {

using clutterfly::trajectory::PiecewisePolynomial;

PiecewisePolynomial Random(int pieces, int degree, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), d(0.2, 1.0);
  std::vector<double> durations;
  std::vector<Eigen::MatrixXd> points;
  for (int j = 0; j < pieces; ++j) {
    durations.push_back(d(rng));
    Eigen::MatrixXd P(degree + 1, 4);
    for (int i = 0; i < P.size(); ++i) P.data()[i] = u(rng);
    points.push_back(P);
  }
  return PiecewisePolynomial(durations, points);
}

void BM_CsvWrite(benchmark::State& state) {
  const auto traj = Random(static_cast<int>(state.range(0)), 7, 1);
  size_t bytes = 0;
  for (auto _ : state) {
    const std::string text = clutterfly::io::FormatCrazyswarmCsv(traj);
    bytes = text.size();
    benchmark::DoNotOptimize(text.data());
  }
  state.SetBytesProcessed(static_cast<int64_t>(bytes) * state.iterations());
}
BENCHMARK(BM_CsvWrite)->Arg(8)->Arg(100)->Arg(1000);

// Baseline: the same numbers printed with %.17g (round-trip but not shortest).
void BM_CsvWritePrintf17(benchmark::State& state) {
  const auto pieces = clutterfly::io::ToFirmwarePieces(Random(static_cast<int>(state.range(0)), 7, 1), "bench");
  size_t bytes = 0;
  for (auto _ : state) {
    std::string text = clutterfly::io::CrazyswarmHeader() + "\n";
    char buffer[32];
    for (size_t j = 0; j < pieces.durations.size(); ++j) {
      std::snprintf(buffer, sizeof buffer, "%.17g", pieces.durations[j]);
      text += buffer;
      for (int c = 0; c < 4; ++c) {
        for (int k = 0; k < 8; ++k) {
          std::snprintf(buffer, sizeof buffer, ",%.17g", pieces.coefficients[j](k, c));
          text += buffer;
        }
      }
      text += '\n';
    }
    bytes = text.size();
    benchmark::DoNotOptimize(text.data());
  }
  state.SetBytesProcessed(static_cast<int64_t>(bytes) * state.iterations());
}
BENCHMARK(BM_CsvWritePrintf17)->Arg(8)->Arg(100)->Arg(1000);

void BM_CsvRead(benchmark::State& state) {
  const std::string text = clutterfly::io::FormatCrazyswarmCsv(Random(static_cast<int>(state.range(0)), 7, 2));
  for (auto _ : state) {
    auto traj = clutterfly::io::ParseCrazyswarmCsv(text, "bench.csv");
    benchmark::DoNotOptimize(traj);
  }
  state.SetBytesProcessed(static_cast<int64_t>(text.size()) * state.iterations());
}
BENCHMARK(BM_CsvRead)->Arg(8)->Arg(100)->Arg(1000);

// Baseline: strtod over the same text, numbers only (no validation, no trajectory built).
void BM_CsvReadStrtod(benchmark::State& state) {
  const std::string text = clutterfly::io::FormatCrazyswarmCsv(Random(static_cast<int>(state.range(0)), 7, 2));
  const char* body = text.c_str() + text.find('\n') + 1;
  for (auto _ : state) {
    double sum = 0.0;
    const char* p = body;
    while (*p != '\0') {
      char* end = nullptr;
      sum += std::strtod(p, &end);
      p = end;
      while (*p == ',' || *p == '\n') ++p;
    }
    benchmark::DoNotOptimize(sum);
  }
  state.SetBytesProcessed(static_cast<int64_t>(text.size()) * state.iterations());
}
BENCHMARK(BM_CsvReadStrtod)->Arg(8)->Arg(100)->Arg(1000);

void BM_Poly4dEncode(benchmark::State& state) {
  const auto traj = Random(31, 7, 3);
  for (auto _ : state) benchmark::DoNotOptimize(clutterfly::io::EncodePoly4d(traj));
}
BENCHMARK(BM_Poly4dEncode)->Arg(31);

void BM_Poly4dDecode(benchmark::State& state) {
  const std::string bytes = clutterfly::io::EncodePoly4d(Random(31, 7, 3));
  for (auto _ : state) benchmark::DoNotOptimize(clutterfly::io::DecodePoly4d(bytes, "bench"));
}
BENCHMARK(BM_Poly4dDecode)->Arg(31);

void BM_TrajectoryJsonWrite(benchmark::State& state) {
  clutterfly::io::TrajectoryRecord record;
  record.trajectory = Random(static_cast<int>(state.range(0)), 5, 4);
  for (auto _ : state) benchmark::DoNotOptimize(clutterfly::io::FormatTrajectoryJson(record));
}
BENCHMARK(BM_TrajectoryJsonWrite)->Arg(8)->Arg(100);

void BM_TrajectoryJsonRead(benchmark::State& state) {
  clutterfly::io::TrajectoryRecord record;
  record.trajectory = Random(static_cast<int>(state.range(0)), 5, 4);
  const std::string text = clutterfly::io::FormatTrajectoryJson(record);
  for (auto _ : state) benchmark::DoNotOptimize(clutterfly::io::ParseTrajectoryJson(text, "bench.json"));
}
BENCHMARK(BM_TrajectoryJsonRead)->Arg(8)->Arg(100);

// LCM events of a flight: range(0) logged samples (10 s at 200 Hz = 2000).
void BM_FlightLcmEvents(benchmark::State& state) {
  clutterfly::simulation::FlightLog log;
  for (int i = 0; i < state.range(0); ++i) {
    clutterfly::simulation::FlightSample s;
    s.time = 0.005 * i;
    s.truth.position = Eigen::Vector3d(0.001 * i, 0, 1);
    s.command.rpy.y() = (i / 4) * 1e-3;  // a new command every 4 samples (120 Hz vs 500 Hz)
    log.samples.push_back(s);
  }
  const auto traj = Random(8, 5, 5);
  for (auto _ : state) benchmark::DoNotOptimize(clutterfly::io::FlightLcmEvents(log, traj));
  state.SetItemsProcessed(state.range(0) * state.iterations());
}
BENCHMARK(BM_FlightLcmEvents)->Arg(8)->Arg(2000);

}  // namespace

BENCHMARK_MAIN();
