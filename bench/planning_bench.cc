// Benchmarks of the planner (issue 4): the whole pipeline on the four courses with the time of
// every stage, the assignment on random pole fields of 10 to 100 regions, and the formulations
// side by side on the same instance (tight at degree 5 and 3, the paper's MISOCP with SOS and
// with Bernstein containment, and Bonmin on the big-M program with Bernstein containment).
//
// Every fixture is seeded and deterministic; regions are grown once per fixture, outside the
// timed loop, except in BM_Course where segmentation is one of the stages being timed.
// Counters carry the per-stage times (ms), so one run gives the table of bench/results/planning.md.

#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "clutterfly/environment/loaders.h"
#include "clutterfly/environment/random_fields.h"
#include "clutterfly/planning/pipeline.h"
#include "clutterfly/planning/planner.h"
#include "clutterfly/regions/seeding.h"
#ifdef CLUTTERFLY_PLANNING_BENCH_BONMIN
#include "../src/clutterfly/planning/test/bonmin_oracle.h"
#endif

namespace {

using namespace clutterfly;

const char* const kCourses[] = {"forest", "walls", "poles11", "strings"};

void StageCounters(benchmark::State& state, const planning::PlanResult& plan) {
  state.counters["regions"] = plan.stats.num_regions;
  state.counters["pieces"] = plan.stats.num_pieces;
  state.counters["binaries"] = plan.stats.assignment.binaries;
  state.counters["nodes"] = plan.stats.assignment.nodes;
  state.counters["gap_pct"] = 100.0 * plan.stats.assignment.gap;
  state.counters["root_bound"] = plan.stats.assignment.root_bound;
  state.counters["cost"] = plan.stats.cost;
  state.counters["assign_ms"] = 1e3 * plan.stats.assignment.seconds;
  state.counters["polish_ms"] = 1e3 * plan.stats.polish.seconds;
  state.counters["cert_ms"] = 1e3 * plan.stats.certificate_seconds;
  state.counters["certified"] = plan.certificate.certified ? 1 : 0;
}

bool Certified(const planning::PlanResult& plan) {
  return (plan.status == planning::PlanStatus::kOptimal ||
          plan.status == planning::PlanStatus::kFeasible) &&
         plan.certificate.certified;
}

/** The mission of `env` through `regions`, certified against `inflated`. */
planning::PlanningProblem ProblemOf(const environment::Environment& env,
                                    const std::vector<environment::Obstacle>& inflated,
                                    const regions::RegionSet& regions) {
  planning::PlanningProblem problem;
  problem.start = env.start;
  problem.goal = env.goal;
  problem.waypoints = env.waypoints;
  problem.regions = &regions;
  problem.inflated_obstacles = inflated;
  problem.bounds = env.bounds;
  return problem;
}

/** Times PlanTrajectory(problem, o) and sets the stage counters; an error unless certified. */
planning::PlanResult TimePlan(benchmark::State& state, const planning::PlanningProblem& problem,
                              const planning::PlannerOptions& o) {
  planning::PlanResult r;
  for (auto _ : state) {
    r = planning::PlanTrajectory(problem, o);
    benchmark::DoNotOptimize(r);
  }
  if (!Certified(r)) state.SkipWithError(r.message.c_str());
  StageCounters(state, r);
  return r;
}

// The whole pipeline on a course, as `clutterfly plan --course <name>` runs it (one thread).
void BM_Course(benchmark::State& state) {
  const std::string name = kCourses[state.range(0)];
  state.SetLabel(name);
  const environment::Environment env = environment::LoadEnvironment(name);
  planning::PipelineOptions options;
  options.segmentation.num_threads = 1;
  options.planner.time_limit = 30.0;
  planning::PipelineResult r;
  for (auto _ : state) {
    r = planning::PlanThroughEnvironment(env, options);
    benchmark::DoNotOptimize(r);
  }
  if (!Certified(r.plan)) state.SkipWithError((name + ": " + r.plan.message).c_str());
  StageCounters(state, r.plan);
  state.counters["obstacles"] = static_cast<double>(env.obstacles.size());
  state.counters["regions_ms"] = 1e3 * (r.inflation_seconds + r.segmentation_seconds);
  state.counters["total_ms"] = 1e3 * r.total_seconds;
}
BENCHMARK(BM_Course)->DenseRange(0, 3)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()
    ->UseRealTime()->Iterations(3);

/** Grows the course's regions once with `options`, then times the planning through them
(everything after the segmentation) and sets the stage counters; an error unless certified. */
void TimeWithRegionsGrownOnce(benchmark::State& state, const std::string& name,
                              planning::PipelineOptions options) {
  const environment::Environment env = environment::LoadEnvironment(name);
  planning::PipelineResult r = planning::PlanThroughEnvironment(env, options);
  options.regions = &r.regions;
  for (auto _ : state) {
    r.plan = planning::PlanThroughEnvironment(env, options).plan;
    benchmark::DoNotOptimize(r);
  }
  if (!Certified(r.plan)) state.SkipWithError((name + ": " + r.plan.message).c_str());
  StageCounters(state, r.plan);
}

// The tight formulation's relaxation options on a course: range(1) = 0 plain (default),
// 1 perspective cost per copy, 2 edge flows with junction copies, 3 both; plus 4: the same
// without warm starts. Assignment only.
void BM_TightOptions(benchmark::State& state) {
  const std::string name = kCourses[state.range(0)];
  const int variant = static_cast<int>(state.range(1));
  static const char* const kVariant[] = {"plain", "perspective", "flows", "perspective+flows"};
  state.SetLabel(name + "," + kVariant[variant & 3] + ((variant & 4) != 0 ? ",cold" : ",warm"));
  planning::PipelineOptions options;
  options.segmentation.num_threads = 1;
  options.planner.polish = false;
  options.planner.time_limit = 60.0;
  options.planner.tight_perspective_cost = (variant & 1) != 0;
  options.planner.tight_junction_flows = (variant & 2) != 0;
  options.planner.tight_warm_start = (variant & 4) == 0;
  TimeWithRegionsGrownOnce(state, name, options);
}
BENCHMARK(BM_TightOptions)->ArgsProduct({{0, 1, 2, 3}, {0, 4, 1, 5, 2, 6, 3, 7}})->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()->UseRealTime()->Iterations(1);

/** A field of `poles` random vertical poles in a 4 m x 4 m x 1 m box, segmented up to `regions`
regions (coverage target 1, so the budget is what stops it). Cached: each size is grown once. */
struct Field {
  environment::Environment env;
  std::vector<environment::Obstacle> inflated;
  regions::RegionSet regions;
  double segmentation_seconds{0.0};
};

const Field& RandomField(int max_regions) {
  static std::map<int, std::unique_ptr<Field>> cache;
  auto& slot = cache[max_regions];
  if (!slot) {
    slot = std::make_unique<Field>();
    environment::RandomForestOptions fo;
    fo.num_poles = 40;
    fo.region = Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(4, 4, 1));
    fo.min_radius = 0.03;
    fo.max_radius = 0.08;
    fo.vehicle_radius = 0.1;
    fo.seed = 11;
    slot->env = environment::GenerateRandomForest(fo);
    regions::SegmentationOptions so;
    so.max_regions = max_regions;
    so.coverage_target = 1.0;
    so.samples = 20000;
    so.num_threads = 1;
    slot->inflated = environment::InflateObstacles(slot->env.obstacles, slot->env.vehicle_radius);
    const auto t0 = std::chrono::steady_clock::now();
    slot->regions = regions::SegmentFreeSpace(slot->inflated, slot->env.bounds,
                                              regions::SeedsOf(slot->env), so);
    slot->segmentation_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  return *slot;
}

// Assignment, polish and certificate on a random field with `range(0)` regions at most;
// range(1): 0 spread branching (default), 1 most-ambiguous branching.
void BM_RandomField(benchmark::State& state) {
  const Field& f = RandomField(static_cast<int>(state.range(0)));
  const planning::PlanningProblem problem = ProblemOf(f.env, f.inflated, f.regions);
  planning::PlannerOptions o;
  o.time_limit = 60.0;
  o.tight_branching = state.range(1) == 0 ? planning::AssignmentBranching::kSpread
                                          : planning::AssignmentBranching::kMostAmbiguous;
  state.SetLabel(state.range(1) == 0 ? "spread" : "most-ambiguous");
  const planning::PlanResult r = TimePlan(state, problem, o);
  state.counters["regions_ms"] = 1e3 * f.segmentation_seconds;
  state.counters["num_regions"] = static_cast<double>(f.regions.size());
}
BENCHMARK(BM_RandomField)->ArgsProduct({{10, 25, 50, 100}, {0, 1}})
    ->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime()->Iterations(1);

// The branching rules on a course (regions grown once; assignment, polish and certificate
// timed): range(0) course, range(1) 0 spread (default), 1 most ambiguous.
void BM_Branching(benchmark::State& state) {
  const std::string name = kCourses[state.range(0)];
  const bool spread = state.range(1) == 0;
  state.SetLabel(name + (spread ? ",spread" : ",most-ambiguous"));
  planning::PipelineOptions options;
  options.segmentation.num_threads = 1;
  options.planner.time_limit = 30.0;
  options.planner.tight_branching =
      spread ? planning::AssignmentBranching::kSpread : planning::AssignmentBranching::kMostAmbiguous;
  TimeWithRegionsGrownOnce(state, name, options);
}
BENCHMARK(BM_Branching)->ArgsProduct({{0, 1, 2, 3}, {0, 1}})->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()->UseRealTime()->Iterations(3);

/** The instance every formulation solves: a course's regions, grown once, and its start and
goal. */
struct Instance {
  environment::Environment env;
  std::vector<environment::Obstacle> inflated;
  regions::RegionSet regions;
};

const Instance& CourseInstance(const std::string& name) {
  static std::map<std::string, std::unique_ptr<Instance>> cache;
  auto& slot = cache[name];
  if (!slot) {
    slot = std::make_unique<Instance>();
    slot->env = environment::LoadEnvironment(name);
    regions::SegmentationOptions so;
    so.num_threads = 1;
    slot->inflated = environment::InflateObstacles(slot->env.obstacles, slot->env.vehicle_radius);
    slot->regions = regions::SegmentFreeSpace(slot->inflated, slot->env.bounds,
                                              regions::SeedsOf(slot->env), so);
  }
  return *slot;
}

enum Mode { kTight5, kTight3, kPaperSos, kPaperBernstein, kBonminOa, kBonminHyb };
const char* const kModeNames[] = {"tight-deg5",      "tight-deg3",     "paper-sos-deg3",
                                  "paper-bernstein-deg3", "bonmin-B-OA", "bonmin-B-Hyb"};

// One course instance and one piece count for every formulation: range(0) course, range(1)
// mode, range(2) extra pieces per leg. Degree 3 modes solve the same program (C2, minimum jerk,
// rest to rest) without the polish, so their costs compare directly.
void BM_Formulation(benchmark::State& state) {
  const std::string course = kCourses[state.range(0)];
  const Mode mode = static_cast<Mode>(state.range(1));
  const Instance& in = CourseInstance(course);
  state.SetLabel(course + "," + kModeNames[mode]);
  const planning::PlanningProblem problem = ProblemOf(in.env, in.inflated, in.regions);
  planning::PlannerOptions o;
  o.time_limit = 120.0;
  o.polish = false;
  o.extra_pieces_per_leg = static_cast<int>(state.range(2));
  o.assignment_degree = mode == kTight5 ? 5 : 3;
  if (mode == kPaperSos || mode == kPaperBernstein) o.formulation = planning::Formulation::kPaper;
  if (mode == kPaperBernstein) o.paper_containment = planning::MisocpContainment::kBernstein;
  if (mode == kBonminOa || mode == kBonminHyb) {
#ifdef CLUTTERFLY_PLANNING_BENCH_BONMIN
    // The same pieces and regions as the paper's program; Bonmin gets the plain big-M model
    // (every piece may use every region), the M our solver uses, and 120 s.
    o.formulation = planning::Formulation::kPaper;
    o.paper_containment = planning::MisocpContainment::kBernstein;
    const planning::PlanResult ours = planning::PlanTrajectory(problem, o);
    planning::testing::BonminInstance bi;
    bi.num_pieces = ours.stats.num_pieces;
    bi.start = problem.start;
    bi.goal = problem.goal;
    for (const auto& r : in.regions.regions()) bi.regions.push_back(r.polytope);
    bi.big_m = 2.0 * in.env.bounds.sizes().norm();
    bi.margin = o.margin;
    planning::testing::BonminResult br;
    for (auto _ : state) {
      br = planning::testing::SolveWithBonmin(bi, mode == kBonminOa ? "B-OA" : "B-Hyb", 120.0);
      benchmark::DoNotOptimize(br);
    }
    state.counters["pieces"] = bi.num_pieces;
    state.counters["binaries"] = static_cast<double>(bi.num_pieces * bi.regions.size());
    state.counters["cost"] = br.solved ? br.cost : std::nan("");
    state.counters["ours_cost"] = ours.stats.assignment.cost;
    state.counters["solved"] = br.solved ? 1 : 0;
    // Kept as a row (not an error) so that the time Bonmin spent shows in the table.
    if (!br.solved) state.SetLabel(course + "," + kModeNames[mode] + ",UNSOLVED:" + br.status);
    return;
#else
    state.SkipWithError("built without Bonmin (coinor-libbonmin-dev)");
    return;
#endif
  }
  const planning::PlanResult r = TimePlan(state, problem, o);
  state.counters["cost"] = r.stats.assignment.cost;
}
// Forest and strings; degree-3 modes need extra pieces (see planner.h), so 3 per leg for all.
BENCHMARK(BM_Formulation)
    ->ArgsProduct({{0, 3}, {kTight5, kTight3, kPaperSos, kPaperBernstein, kBonminOa, kBonminHyb},
                   {3}})
    ->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime()->Iterations(1);

// ctest smoke: the smallest course end to end, once.
void BM_Smoke_Forest(benchmark::State& state) {
  const environment::Environment env = environment::LoadEnvironment("forest");
  planning::PipelineOptions options;
  options.segmentation.num_threads = 1;
  planning::PipelineResult r;
  for (auto _ : state) {
    r = planning::PlanThroughEnvironment(env, options);
    benchmark::DoNotOptimize(r);
  }
  if (!Certified(r.plan)) state.SkipWithError(r.plan.message.c_str());
  StageCounters(state, r.plan);
}
BENCHMARK(BM_Smoke_Forest)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
