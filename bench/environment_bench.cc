// Environment benchmarks: loading the built-in courses (YAML and URDF), generating random fields
// and summarizing. "Smoke" variants run in ctest.

#include <string>

#include <benchmark/benchmark.h>

#include "clutterfly/environment/loaders.h"
#include "clutterfly/environment/mission.h"
#include "clutterfly/environment/random_fields.h"

namespace {

namespace env = clutterfly::environment;

const char* const kCourses[] = {"forest", "walls", "poles11", "strings"};

void BM_LoadBuiltinYaml(benchmark::State& state) {
  const std::string name = kCourses[state.range(0)];
  for (auto _ : state) benchmark::DoNotOptimize(env::LoadEnvironment(name));
  state.SetLabel(name);
}

void BM_LoadUrdf(benchmark::State& state) {
  const std::string path = std::string(CLUTTERFLY_DATA_DIR) + "/courses/" + kCourses[state.range(0)] + ".urdf";
  for (auto _ : state) benchmark::DoNotOptimize(env::LoadEnvironment(path));
  state.SetLabel(kCourses[state.range(0)]);
}

void BM_RandomForest(benchmark::State& state) {
  env::RandomForestOptions o;
  o.num_poles = static_cast<int>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(env::GenerateRandomForest(o));
}

void BM_RandomStringField(benchmark::State& state) {
  env::RandomStringFieldOptions o;
  o.num_strings = static_cast<int>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(env::GenerateRandomStringField(o));
}

void BM_ValidateAndSummarize(benchmark::State& state) {
  const env::Environment e = env::LoadEnvironment(kCourses[state.range(0)]);
  for (auto _ : state) {
    env::ValidateEnvironment(e);
    benchmark::DoNotOptimize(env::SummarizeEnvironment(e));
  }
  state.SetLabel(kCourses[state.range(0)]);
}

void BM_Smoke_Load(benchmark::State& state) { BM_LoadBuiltinYaml(state); }
void BM_Smoke_Urdf(benchmark::State& state) { BM_LoadUrdf(state); }
void BM_Smoke_Random(benchmark::State& state) { BM_RandomForest(state); }

BENCHMARK(BM_LoadBuiltinYaml)->DenseRange(0, 3)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LoadUrdf)->DenseRange(0, 3)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RandomForest)->Arg(100)->Arg(1000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RandomStringField)->Arg(100)->Arg(1000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ValidateAndSummarize)->DenseRange(0, 3)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Smoke_Load)->Arg(0);
BENCHMARK(BM_Smoke_Urdf)->Arg(0);
BENCHMARK(BM_Smoke_Random)->Arg(3);

}  // namespace

BENCHMARK_MAIN();
