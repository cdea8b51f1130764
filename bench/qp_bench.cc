// Benchmarks of the interior-point QP (optimization/qp.h) and its sparse LDL' kernels
// (optimization/sparse_ldl.h) on recorded relaxations of the tight assignment: the root node of
// the 6 x 6 maze (1146 variables) and a 100-obstacle string field node (281 variables), both
// under src/clutterfly/optimization/test/, and an infeasible node of the dense forest (1265
// variables) with and without the planner's stated bound. The kernel benchmarks factorize and
// solve the augmented KKT matrix [P + r I, A', G'; A, -r I, 0; G, 0, -D] of a node (D = I,
// r = 1e-7), the pattern SolveQp factorizes some twenty times per solve. The timed loops hold
// only the call under test. The smoke variant solves the string field node once as a ctest check.

#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "clutterfly/optimization/qp.h"
#include "clutterfly/optimization/sparse_ldl.h"
#include "clutterfly/optimization/test/qp_fixture.h"

namespace {

using namespace clutterfly::optimization;

QpProblem ReadQp(const std::string& name) { return testing::ReadQpFixture(name); }

const char* Fixture(int which) {
  return which == 0 ? "qp_maze_root.txt" : "qp_string_field_node.txt";
}

/** The options of the assignment's first attempt (planning/assignment.cc, SolveRobustly). */
QpOptions FirstAttempt() {
  QpOptions o;
  o.max_iterations = 50;
  o.regularization = 1e-7;
  return o;
}

void BM_SolveQp(benchmark::State& state) {
  const QpProblem p = ReadQp(Fixture(static_cast<int>(state.range(0))));
  const QpOptions o = FirstAttempt();
  int iterations = 0;
  for (auto _ : state) {
    const QpResult r = SolveQp(p, o);
    if (r.status != QpStatus::kOptimal) state.SkipWithError(("not optimal: " + r.message).c_str());
    iterations = r.iterations;
    benchmark::DoNotOptimize(r.objective);
  }
  state.counters["variables"] = p.num_variables();
  state.counters["ipm_iterations"] = iterations;
}
BENCHMARK(BM_SolveQp)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

/** An infeasible node of the dense forest (test/qp_dense_forest_infeasible_large.txt) until the
verdict: Arg 0 without a stated bound (the relative test), Arg 1 with the x_bound = 10 the
planner states for it. */
void BM_SolveQpInfeasible(benchmark::State& state) {
  QpProblem p = ReadQp("qp_dense_forest_infeasible_large.txt");
  if (state.range(0) == 1) p.x_bound = 10.0;
  const QpOptions o = FirstAttempt();
  int iterations = 0;
  for (auto _ : state) {
    const QpResult r = SolveQp(p, o);
    if (r.status != QpStatus::kPrimalInfeasible) state.SkipWithError("not proven infeasible");
    iterations = r.iterations;
    benchmark::DoNotOptimize(r.infeasibility_radius);
  }
  state.counters["variables"] = p.num_variables();
  state.counters["ipm_iterations"] = iterations;
}
BENCHMARK(BM_SolveQpInfeasible)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_Smoke_SolveQp(benchmark::State& state) {
  const QpProblem p = ReadQp(Fixture(1));
  for (auto _ : state) {
    const QpResult r = SolveQp(p, FirstAttempt());
    if (r.status != QpStatus::kOptimal) state.SkipWithError("not optimal");
    benchmark::DoNotOptimize(r.objective);
  }
}
BENCHMARK(BM_Smoke_SolveQp)->Iterations(1)->Unit(benchmark::kMillisecond);

/** The node's augmented KKT matrix (both triangles), with D = I and r = 1e-7, and the expected
pivot signs. */
struct Kkt {
  Eigen::SparseMatrix<double, Eigen::ColMajor, int> K;
  Eigen::VectorXi signs;
};

Kkt MakeKkt(const QpProblem& p) {
  const int n = p.num_variables(), me = static_cast<int>(p.A.rows());
  const int mi = static_cast<int>(p.G.rows());
  constexpr double r = 1e-7;
  std::vector<Eigen::Triplet<double>> t;
  for (int i = 0; i < n; ++i) t.emplace_back(i, i, r);
  for (int i = 0; i < me; ++i) t.emplace_back(n + i, n + i, -r);
  for (int i = 0; i < mi; ++i) t.emplace_back(n + me + i, n + me + i, -1.0);
  for (int k = 0; k < n; ++k) {
    for (SparseMatrix::InnerIterator e(p.P, k); e; ++e) t.emplace_back(e.row(), k, e.value());
    for (SparseMatrix::InnerIterator e(p.A, k); e; ++e) {
      t.emplace_back(n + e.row(), k, e.value());
      t.emplace_back(k, n + e.row(), e.value());
    }
    for (SparseMatrix::InnerIterator e(p.G, k); e; ++e) {
      t.emplace_back(n + me + e.row(), k, e.value());
      t.emplace_back(k, n + me + e.row(), e.value());
    }
  }
  Kkt kkt;
  kkt.K.resize(n + me + mi, n + me + mi);
  kkt.K.setFromTriplets(t.begin(), t.end());
  kkt.K.makeCompressed();
  kkt.signs = Eigen::VectorXi::Ones(n + me + mi);
  kkt.signs.tail(me + mi).setConstant(-1);
  return kkt;
}

void BM_KktAnalyze(benchmark::State& state) {
  const Kkt kkt = MakeKkt(ReadQp(Fixture(static_cast<int>(state.range(0)))));
  QuasiDefiniteLdl ldl;
  for (auto _ : state) ldl.Analyze(kkt.K);
  state.counters["dim"] = ldl.size();
  state.counters["factor_nonzeros"] = ldl.factor_nonzeros();
}
BENCHMARK(BM_KktAnalyze)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

void BM_KktFactorize(benchmark::State& state) {
  const Kkt kkt = MakeKkt(ReadQp(Fixture(static_cast<int>(state.range(0)))));
  QuasiDefiniteLdl ldl;
  ldl.Analyze(kkt.K);
  for (auto _ : state) benchmark::DoNotOptimize(ldl.Factorize(kkt.K, kkt.signs, 1e-13, 2e-7));
}
BENCHMARK(BM_KktFactorize)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

/** range(1): 1 solves one right-hand side, 2 two at once (Solve(a, b)). */
void BM_KktSolve(benchmark::State& state) {
  const Kkt kkt = MakeKkt(ReadQp(Fixture(static_cast<int>(state.range(0)))));
  QuasiDefiniteLdl ldl;
  ldl.Analyze(kkt.K);
  (void)ldl.Factorize(kkt.K, kkt.signs, 1e-13, 2e-7);
  Eigen::VectorXd a = Eigen::VectorXd::Ones(ldl.size()), b = a;
  for (auto _ : state) {
    if (state.range(1) == 2) {
      ldl.Solve(a, b);
    } else {
      ldl.Solve(a);
    }
    benchmark::DoNotOptimize(a.data());
    benchmark::DoNotOptimize(b.data());
  }
}
BENCHMARK(BM_KktSolve)->ArgsProduct({{0, 1}, {1, 2}})->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
