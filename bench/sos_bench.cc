// Benchmarks of the sum-of-squares programs: the fixed-assignment polish (degree 5, 3x3 Gram
// blocks) for 8/16/32 pieces, the paper's MISOCP on a forest of vertical poles, and Bonmin on the
// same big-M program (Bernstein containment). Seeded, deterministic fixtures; the timed loop holds
// only the call under test. Smoke variants run tiny instances as a ctest check.

#include <cmath>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "clutterfly/planning/paper_misocp.h"
#include "clutterfly/planning/polish.h"
#ifdef CLUTTERFLY_SOS_BENCH_BONMIN
#include "../src/clutterfly/planning/test/bonmin_oracle.h"
#endif

namespace {

using clutterfly::geometry::HPolytope;
using namespace clutterfly::planning;
using namespace clutterfly::optimization;

HPolytope Box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  return HPolytope::FromBox(Eigen::AlignedBox3d(lo, hi));
}

BreakpointConstraint At(int k, const Eigen::Vector3d& p) {
  BreakpointConstraint c;
  c.breakpoint = k;
  c.position = p;
  return c;
}

/** Zigzag corridor: piece j runs 1 m along +x (j even) or +y (j odd) inside a 0.3 m wide box. */
struct Zigzag {
  ChainSpec spec;
  std::vector<HPolytope> regions;
};

Zigzag MakeZigzag(int n) {
  Zigzag z;
  z.spec.num_pieces = n;
  z.spec.degree = 5;
  z.spec.continuity_order = 4;
  z.spec.cost_derivative = 4;
  Eigen::Vector3d p(0, 0, 0);
  for (int j = 0; j < n; ++j) {
    const Eigen::Vector3d q = p + (j % 2 == 0 ? Eigen::Vector3d(1, 0, 0) : Eigen::Vector3d(0, 1, 0));
    const Eigen::Vector3d pad(0.15, 0.15, 0.15);
    z.regions.push_back(Box(p.cwiseMin(q) - pad, p.cwiseMax(q) + pad));
    p = q;
  }
  z.spec.constraints = {At(0, {0, 0, 0}), At(n, p)};
  return z;
}

/** Forest of poles x poles vertical poles (inflated radius 0.2 m) on a 1 m grid; the free
space is covered by the lanes between pole rows and columns (2 (poles+1) boxes, each row lane
meets each column lane). Start and goal at opposite corners, z in [0.2, 2]. */
struct Forest {
  ChainSpec spec;
  std::vector<HPolytope> regions;
};

Forest MakeForest(int poles, int pieces) {
  Forest f;
  constexpr double kRadius = 0.2;
  const double w = poles + 1;
  for (int k = 0; k <= poles; ++k) f.regions.push_back(Box({0, k + kRadius, 0.2}, {w, k + 1 - kRadius, 2.0}));
  for (int k = 0; k <= poles; ++k) f.regions.push_back(Box({k + kRadius, 0, 0.2}, {k + 1 - kRadius, w, 2.0}));
  f.spec.num_pieces = pieces;
  f.spec.degree = 3;
  f.spec.continuity_order = 2;
  f.spec.cost_derivative = 3;
  f.spec.constraints = {At(0, {0.5, 0.5, 1.0}), At(pieces, {w - 0.5, w - 0.5, 1.0})};
  return f;
}

/** The 16-binary L-bend of the Bonmin oracle test. */
Forest MakeBend() {
  Forest f;
  f.regions = {Box({-0.3, -0.3, -0.3}, {1.2, 0.4, 0.4}), Box({0.6, -0.3, -0.3}, {1.5, 1.2, 0.5}),
               Box({0.9, 0.8, -0.3}, {2.4, 1.9, 0.5}), Box({-0.3, -0.3, -0.3}, {2.4, 0.25, 0.2})};
  f.spec.num_pieces = 4;
  f.spec.degree = 3;
  f.spec.continuity_order = 2;
  f.spec.cost_derivative = 3;
  f.spec.constraints = {At(0, {0, 0, 0}), At(4, {1.6, 1.2, 0.1})};
  return f;
}

void RunPolish(benchmark::State& state, int n, bool lazy, SdpSolver solver) {
  const Zigzag z = MakeZigzag(n);
  PolishOptions o;
  o.lazy_faces = lazy;
  o.solver = solver;
  state.SetLabel(solver == SdpSolver::kCsdp ? "csdp" : "native");
  PolishResult r;
  for (auto _ : state) {
    r = SolveSosPolish(z.spec, z.regions, o);
    benchmark::DoNotOptimize(r);
  }
  if (r.status != SolveStatus::kOptimal) state.SkipWithError(("polish: " + r.message).c_str());
  state.counters["sdp_solves"] = r.sdp_solves;
  state.counters["faces_in_sdp"] = r.faces_in_sdp;
  state.counters["gram_blocks"] = 2 * r.faces_in_sdp;
  state.counters["faces_total"] = r.faces_total;
  state.counters["cost"] = r.cost;
}

// arg0: pieces; arg1: 0 = CSDP, 1 = native solver.
void BM_PolishLazy(benchmark::State& state) {
  RunPolish(state, static_cast<int>(state.range(0)), true, static_cast<SdpSolver>(state.range(1)));
}
void BM_PolishAllFaces(benchmark::State& state) {
  RunPolish(state, static_cast<int>(state.range(0)), false, static_cast<SdpSolver>(state.range(1)));
}
void BM_Smoke_Polish(benchmark::State& state) { RunPolish(state, 2, true, SdpSolver::kNative); }
BENCHMARK(BM_PolishLazy)->ArgsProduct({{8, 16, 32}, {0, 1}})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PolishAllFaces)->ArgsProduct({{8, 16, 32}, {0, 1}})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Smoke_Polish)->Unit(benchmark::kMillisecond);

void RunMisocp(benchmark::State& state, const Forest& f, MisocpContainment containment,
               MisocpBranching branching, SdpSolver solver = SdpSolver::kNative) {
  PaperMisocpOptions o;
  o.containment = containment;
  o.branching = branching;
  o.solver = solver;
  state.SetLabel(std::string(containment == MisocpContainment::kSumOfSquares ? "sos" : "bernstein") +
                 (branching == MisocpBranching::kMostFractional ? ",most-fractional" : ",piece-region") +
                 (solver == SdpSolver::kCsdp ? ",csdp" : ",native"));
  o.time_limit = 120.0;
  PaperMisocpResult r;
  for (auto _ : state) {
    r = SolvePaperMisocp(f.spec, f.regions, o);
    benchmark::DoNotOptimize(r);
  }
  if (r.status != SolveStatus::kOptimal) state.SkipWithError(("misocp: " + r.message).c_str());
  state.counters["nodes"] = r.nodes_explored;
  state.counters["sdp_solves"] = r.sdp_solves;
  state.counters["cost"] = r.cost;
  state.counters["gap"] = r.relative_gap;
  state.counters["binaries"] = static_cast<double>(f.spec.num_pieces * f.regions.size());
}

// arg0: 0 = SOS (paper), 1 = Bernstein; arg1: 0 = most fractional, 1 = piece region;
// arg2: 0 = CSDP, 1 = native.
void BM_PaperMisocpForest(benchmark::State& state) {
  RunMisocp(state, MakeForest(3, 7), static_cast<MisocpContainment>(state.range(0)),
            static_cast<MisocpBranching>(state.range(1)), static_cast<SdpSolver>(state.range(2)));
}
void BM_PaperMisocpBend(benchmark::State& state) {
  RunMisocp(state, MakeBend(), static_cast<MisocpContainment>(state.range(0)),
            static_cast<MisocpBranching>(state.range(1)), static_cast<SdpSolver>(state.range(2)));
}
void BM_Smoke_PaperMisocp(benchmark::State& state) {
  RunMisocp(state, MakeForest(1, 4), MisocpContainment::kSumOfSquares, MisocpBranching::kPieceRegion);
}
BENCHMARK(BM_PaperMisocpForest)
    ->ArgsProduct({{0, 1}, {0, 1}, {0, 1}})
    ->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_PaperMisocpBend)
    ->ArgsProduct({{0, 1}, {0, 1}, {0, 1}})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Smoke_PaperMisocp)->Unit(benchmark::kMillisecond);

#ifdef CLUTTERFLY_SOS_BENCH_BONMIN
void RunBonmin(benchmark::State& state, const Forest& f, const std::string& algorithm) {
  PaperMisocpOptions o;
  o.containment = MisocpContainment::kBernstein;
  const PaperMisocpResult ref = SolvePaperMisocp(f.spec, f.regions, o);
  clutterfly::planning::testing::BonminInstance in;
  in.num_pieces = f.spec.num_pieces;
  in.start = f.spec.constraints.front().position;
  in.goal = f.spec.constraints.back().position;
  in.regions = f.regions;
  in.big_m = ref.big_m_used;
  in.margin = o.margin;
  clutterfly::planning::testing::BonminResult r;
  for (auto _ : state) {
    r = clutterfly::planning::testing::SolveWithBonmin(in, algorithm, 300.0);
    benchmark::DoNotOptimize(r);
  }
  if (!r.solved) state.SkipWithError(("bonmin: " + r.status).c_str());
  state.counters["cost"] = r.cost;
  state.counters["bb_cost"] = ref.cost;
}
void BM_BonminBend(benchmark::State& state) {
  static const char* kAlgorithms[] = {"B-BB", "B-OA", "B-Hyb"};
  state.SetLabel(kAlgorithms[state.range(0)]);
  RunBonmin(state, MakeBend(), kAlgorithms[state.range(0)]);
}
void BM_BonminForest(benchmark::State& state) {
  static const char* kAlgorithms[] = {"B-BB", "B-OA", "B-Hyb"};
  state.SetLabel(kAlgorithms[state.range(0)]);
  RunBonmin(state, MakeForest(3, 7), kAlgorithms[state.range(0)]);
}
BENCHMARK(BM_BonminBend)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_BonminForest)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->Iterations(1);
#endif

}  // namespace

BENCHMARK_MAIN();
