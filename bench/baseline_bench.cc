// Benchmarks of the verification and baseline modules, and the baseline comparison of issue 7.
//
//   baseline_bench                      Google Benchmark timings (exact check, GJK, min snap,
//                                       one RRT* + min-snap run per course)
//   baseline_bench --comparison [--runs N] [--iterations K] [--time-limit S] [--fields N]
//                  [--resolutions 0.01,0.025,0.05] [--strings 8,15]
//                                       the comparison table of bench/results/baseline.md
//                                       (resolution: the baseline's collision-check spacing as a
//                                       fraction of the bounds' diagonal)
//
// Seeded fixtures throughout; the timed loops hold only the call under test.

#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstring>
#include <iostream>
#include <map>
#include <random>
#include <string>

#include "clutterfly/baseline/comparison.h"
#include "clutterfly/baseline/min_snap.h"
#include "clutterfly/baseline/rrt_star_min_snap.h"
#include "clutterfly/environment/loaders.h"
#include "clutterfly/environment/random_fields.h"
#include "clutterfly/verification/clearance.h"
#include "clutterfly/verification/hull_distance.h"

#include "clutterfly/environment/mission.h"
#include "clutterfly/planning/pipeline.h"

namespace {

using namespace clutterfly;

const std::vector<std::string> kCourses = {"forest", "walls", "poles11", "strings"};

baseline::RrtStarMinSnapOptions BenchBaselineOptions(unsigned seed) {
  baseline::RrtStarMinSnapOptions o;
  o.seed = seed;
  o.max_iterations = 3000;
  o.time_limit = 10.0;
  return o;
}

// One baseline trajectory per course, made once (seed 1).
const baseline::RrtStarMinSnapResult& CourseBaseline(const std::string& course) {
  static std::map<std::string, baseline::RrtStarMinSnapResult> cache;
  auto it = cache.find(course);
  if (it == cache.end()) {
    it = cache.emplace(course, baseline::PlanRrtStarMinSnap(environment::LoadEnvironment(course),
                                                            BenchBaselineOptions(1)))
             .first;
  }
  return it->second;
}

void BM_CheckClearanceCourse(benchmark::State& state) {
  const std::string course = kCourses[state.range(0)];
  const environment::Environment env = environment::LoadEnvironment(course);
  const auto& r = CourseBaseline(course);
  if (r.trajectory.empty()) {
    state.SkipWithError("baseline found no trajectory");
    return;
  }
  int nodes = 0;
  for (auto _ : state) {
    const verification::ClearanceResult c =
        verification::CheckClearance(r.trajectory, env.obstacles, env.vehicle_radius);
    nodes = c.nodes;
    benchmark::DoNotOptimize(c);
  }
  state.SetLabel(course);
  state.counters["pieces"] = r.trajectory.num_pieces();
  state.counters["obstacles"] = static_cast<double>(env.obstacles.size());
  state.counters["nodes"] = nodes;
}
BENCHMARK(BM_CheckClearanceCourse)->DenseRange(0, 3)->Unit(benchmark::kMillisecond);

// Exact check against random string fields of growing size (one fixed polynomial).
void BM_CheckClearanceStringField(benchmark::State& state) {
  environment::RandomStringFieldOptions o;
  o.num_strings = static_cast<int>(state.range(0));
  o.seed = 5;
  const environment::Environment env = environment::GenerateRandomStringField(o);
  const std::vector<Eigen::Vector3d> w = {env.start, Eigen::Vector3d(0.3, 0.2, 0.7),
                                          Eigen::Vector3d(0.7, 0.8, 0.3), env.goal};
  const auto traj = baseline::MinimumSnapThroughWaypoints(w, baseline::DurationsFromNominalSpeed(w, 1.0)).trajectory;
  for (auto _ : state) {
    benchmark::DoNotOptimize(verification::CheckClearance(traj, env.obstacles, env.vehicle_radius));
  }
  state.counters["obstacles"] = o.num_strings;
}
BENCHMARK(BM_CheckClearanceStringField)->RangeMultiplier(10)->Range(10, 1000)->Unit(benchmark::kMillisecond);

void BM_HullDistance(benchmark::State& state) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  const int n = static_cast<int>(state.range(0));
  Eigen::Matrix3Xd a(3, 8), b(3, n);
  for (int i = 0; i < 8; ++i) a.col(i) << u(rng), u(rng), u(rng);
  for (int i = 0; i < n; ++i) b.col(i) << 3 + u(rng), u(rng), u(rng);
  for (auto _ : state) benchmark::DoNotOptimize(verification::DistanceBetweenHulls(a, b));
}
BENCHMARK(BM_HullDistance)->Arg(8)->Arg(32)->Arg(128);

void BM_MinimumSnap(benchmark::State& state) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Eigen::Vector3d> w;
  for (int i = 0; i < state.range(0); ++i) w.emplace_back(u(rng), u(rng), u(rng));
  const std::vector<double> T = baseline::DurationsFromNominalSpeed(w, 1.0);
  for (auto _ : state) benchmark::DoNotOptimize(baseline::MinimumSnapThroughWaypoints(w, T));
}
BENCHMARK(BM_MinimumSnap)->RangeMultiplier(4)->Range(4, 256)->Unit(benchmark::kMicrosecond);

void BM_RrtStarMinSnapCourse(benchmark::State& state) {
  const std::string course = kCourses[state.range(0)];
  const environment::Environment env = environment::LoadEnvironment(course);
  for (auto _ : state) benchmark::DoNotOptimize(baseline::PlanRrtStarMinSnap(env, BenchBaselineOptions(1)));
  state.SetLabel(course + " (3000 RRT* iterations)");
}
BENCHMARK(BM_RrtStarMinSnapCourse)->DenseRange(0, 3)->Iterations(1)->Unit(benchmark::kSecond);

// Tiny problems so the smoke run (ctest) exercises every code path in well under a second.
void BM_Smoke(benchmark::State& state) {
  environment::RandomForestOptions o;
  o.num_poles = 3;
  o.seed = 2;
  const environment::Environment env = environment::GenerateRandomForest(o);
  baseline::RrtStarMinSnapOptions b = BenchBaselineOptions(1);
  b.max_iterations = 200;
  for (auto _ : state) benchmark::DoNotOptimize(baseline::PlanRrtStarMinSnap(env, b));
}
BENCHMARK(BM_Smoke)->Iterations(1);

// Comma-separated numbers.
std::vector<double> ParseList(const char* text) {
  std::vector<double> out;
  std::string item;
  for (const char* c = text;; ++c) {
    if (*c == ',' || *c == '\0') {
      if (!item.empty()) out.push_back(std::atof(item.c_str()));
      item.clear();
      if (*c == '\0') break;
    } else {
      item += *c;
    }
  }
  return out;
}

int RunComparisonMode(int argc, char** argv) {
  int runs = 10, iterations = 3000, fields = 10;
  double time_limit = 10.0;
  std::vector<double> resolutions = {0.01, 0.025, 0.05};
  std::vector<double> string_counts = {8, 15};
  for (int i = 1; i < argc; ++i) {
    auto next = [&](const char* flag) -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", flag);
        std::exit(2);
      }
      return argv[++i];
    };
    if (!std::strcmp(argv[i], "--runs")) runs = std::atoi(next("--runs"));
    else if (!std::strcmp(argv[i], "--iterations")) iterations = std::atoi(next("--iterations"));
    else if (!std::strcmp(argv[i], "--time-limit")) time_limit = std::atof(next("--time-limit"));
    else if (!std::strcmp(argv[i], "--fields")) fields = std::atoi(next("--fields"));
    else if (!std::strcmp(argv[i], "--resolutions")) resolutions = ParseList(next("--resolutions"));
    else if (!std::strcmp(argv[i], "--strings")) string_counts = ParseList(next("--strings"));
  }
  std::vector<environment::Environment> envs;
  for (const std::string& c : kCourses) envs.push_back(environment::LoadEnvironment(c));
  for (double count : string_counts) {
    for (int f = 0; f < fields; ++f) {
      environment::RandomStringFieldOptions o;
      o.num_strings = static_cast<int>(count);
      o.seed = 100 + f;
      environment::Environment env = environment::GenerateRandomStringField(o);
      env.name = "strings" + std::to_string(o.num_strings) + "_seed" + std::to_string(o.seed);
      envs.push_back(env);
    }
  }
  auto progress = [](const baseline::ComparisonRun& r) {
    std::fprintf(stderr, "%s %s seed %u: %s, %s, %.3f s\n", r.planner.c_str(), r.environment.c_str(),
                 r.seed, r.status.c_str(),
                 r.has_trajectory ? std::string(verification::ToString(r.exact.verdict)).c_str() : "-",
                 r.planning_seconds);
  };
  std::vector<baseline::ComparisonRun> all;
  for (size_t k = 0; k < resolutions.size(); ++k) {
    std::vector<baseline::NamedPlanner> others;
    if (k == 0) {  // ours once: it is deterministic and does not depend on the resolution
      others.push_back({"clutterfly (IRIS + MIQP + SOS, certified)", [](const environment::Environment& env) {
                          environment::ValidateEnvironment(env);
                          const planning::PipelineResult r = planning::PlanThroughEnvironment(env);
                          baseline::PlannerOutcome out;
                          out.status = planning::ToString(r.plan.status);
                          out.planning_seconds = r.total_seconds;
                          if (r.plan.status == planning::PlanStatus::kOptimal ||
                              r.plan.status == planning::PlanStatus::kFeasible) {
                            out.trajectory = r.plan.trajectory;
                          }
                          return out;
                        }});
    }
    baseline::ComparisonOptions options;
    options.baseline_runs = runs;
    options.baseline.max_iterations = iterations;
    options.baseline.time_limit = time_limit;
    options.baseline.collision_resolution = resolutions[k];
    char name[64];
    std::snprintf(name, sizeof name, "rrt*+min-snap (check every %.1f%%)", 100.0 * resolutions[k]);
    options.baseline_name = name;
    options.on_run = progress;
    for (const environment::Environment& env : envs) {
      try {
        auto part = baseline::RunComparison({env}, others, options);
        all.insert(all.end(), part.begin(), part.end());
      } catch (const std::invalid_argument& e) {
        std::fprintf(stderr, "skipping %s: %s\n", env.name.c_str(), e.what());
      }
    }
  }
  std::cout << baseline::FormatComparisonMarkdown(baseline::SummarizeComparison(all));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--comparison")) return RunComparisonMode(argc, argv);
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
