#include "clutterfly/optimization/sdp_csdp.h"
#include "clutterfly/optimization/sdp_native.h"
#include "clutterfly/optimization/sdp.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <stdexcept>
#include <thread>
#include <vector>

#include <Eigen/Eigenvalues>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

namespace clutterfly::optimization {
namespace {

using ::testing::HasSubstr;

// CSDP stops at relative gap 1e-8; objective values here are O(1).
constexpr double kTol = 1e-6;

Eigen::MatrixXd RandomSymmetric(int n, std::mt19937& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixXd m(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j <= i; ++j) m(i, j) = m(j, i) = g(rng);
  }
  return m;
}

/** minimize t subject to t I - M psd: the largest eigenvalue of M. */
SdpProblem LargestEigenvalueProblem(const Eigen::MatrixXd& m) {
  SdpProblem p;
  const int t = p.AddVariables(1);
  p.AddObjective(t, 1.0);
  const int n = static_cast<int>(m.rows());
  const int b = p.AddPsdBlock(n);
  for (int i = 0; i < n; ++i) {
    for (int j = i; j < n; ++j) {
      AffineExpr e(-m(i, j));
      if (i == j) e.Add(t, 1.0);
      p.AddToBlock(b, i, j, e);
    }
  }
  return p;
}

class SdpSolverTest : public ::testing::TestWithParam<SdpSolver> {
 protected:
  SdpOptions Opt() const {
    SdpOptions o;
    o.solver = GetParam();
    return o;
  }
};

TEST_P(SdpSolverTest, LinearProgram) {
  // minimize x + 2 y  s.t.  x >= 1, y >= 2, x + y >= 4  ->  x = 2, y = 2, objective 6.
  SdpProblem p;
  const int x = p.AddVariables(2);
  const int y = x + 1;
  p.AddObjective(x, 1.0);
  p.AddObjective(y, 2.0);
  p.AddNonnegative(AffineExpr(-1.0).Add(x, 1.0));
  p.AddNonnegative(AffineExpr(-2.0).Add(y, 1.0));
  p.AddNonnegative(AffineExpr(-4.0).Add(x, 1.0).Add(y, 1.0));
  const SdpSolution s = p.Solve(Opt());
  ASSERT_EQ(s.status, SdpStatus::kOptimal) << s.message;
  EXPECT_NEAR(s.objective, 6.0, kTol);
  EXPECT_NEAR(s.y(x), 2.0, kTol);
  EXPECT_NEAR(s.y(y), 2.0, kTol);
  EXPECT_NEAR(s.dual_bound, 6.0, kTol);
  ASSERT_EQ(s.inequality_values.size(), 3);
  EXPECT_NEAR(s.inequality_values(2), 0.0, kTol);
}

TEST_P(SdpSolverTest, LargestEigenvalueMatchesEigen) {
  std::mt19937 rng(7);
  for (int n : {2, 3, 5, 8}) {
    const Eigen::MatrixXd m = RandomSymmetric(n, rng);
    const SdpSolution s = LargestEigenvalueProblem(m).Solve(Opt());
    ASSERT_EQ(s.status, SdpStatus::kOptimal) << s.message;
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(m);
    EXPECT_NEAR(s.objective, es.eigenvalues().maxCoeff(), kTol) << "n = " << n;
    // The block value t I - M is PSD and singular at the optimum.
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eb(s.block_values[0]);
    EXPECT_NEAR(eb.eigenvalues().minCoeff(), 0.0, kTol);
  }
}

TEST_P(SdpSolverTest, EqualitiesAreEliminated) {
  // minimize x1 + x2 s.t. [[x1, 1], [1, x2]] psd, x1 - 4 x2 == 0  ->  x1 = 2, x2 = 1/2.
  SdpProblem p;
  const int x1 = p.AddVariables(2);
  const int x2 = x1 + 1;
  p.AddObjective(x1, 1.0);
  p.AddObjective(x2, 1.0);
  const int b = p.AddPsdBlock(2);
  p.AddToBlock(b, 0, 0, AffineExpr::Variable(x1));
  p.AddToBlock(b, 0, 1, AffineExpr(1.0));
  p.AddToBlock(b, 1, 1, AffineExpr::Variable(x2));
  p.AddEquality(AffineExpr().Add(x1, 1.0).Add(x2, -4.0));
  // A redundant copy of the same equality is dropped.
  p.AddEquality(AffineExpr().Add(x1, 2.0).Add(x2, -8.0));
  const SdpSolution s = p.Solve(Opt());
  ASSERT_EQ(s.status, SdpStatus::kOptimal) << s.message;
  EXPECT_EQ(s.reduced_variables, 1);
  EXPECT_NEAR(s.y(x1), 2.0, kTol);
  EXPECT_NEAR(s.y(x2), 0.5, kTol);
  EXPECT_NEAR(s.objective, 2.5, kTol);
}

TEST_P(SdpSolverTest, ChainedEqualitiesAndUnusedVariables) {
  // y0 = y1 + 1, y1 = y2 + 1, y2 >= 0, minimize y0; y3 appears nowhere (value 0).
  SdpProblem p;
  p.AddVariables(4);
  p.AddObjective(0, 1.0);
  p.AddEquality(AffineExpr(-1.0).Add(0, 1.0).Add(1, -1.0));
  p.AddEquality(AffineExpr(-1.0).Add(1, 1.0).Add(2, -1.0));
  p.AddNonnegative(AffineExpr::Variable(2));
  const SdpSolution s = p.Solve(Opt());
  ASSERT_EQ(s.status, SdpStatus::kOptimal) << s.message;
  EXPECT_NEAR(s.y(0), 2.0, kTol);
  EXPECT_NEAR(s.y(1), 1.0, kTol);
  EXPECT_NEAR(s.y(2), 0.0, kTol);
  EXPECT_EQ(s.y(3), 0.0);
}

TEST_P(SdpSolverTest, InfeasibleLmi) {
  // [[-1, x], [x, -1]] can never be PSD.
  SdpProblem p;
  const int x = p.AddVariables(1);
  p.AddObjective(x, 1.0);
  const int b = p.AddPsdBlock(2);
  p.AddToBlock(b, 0, 0, AffineExpr(-1.0));
  p.AddToBlock(b, 0, 1, AffineExpr::Variable(x));
  p.AddToBlock(b, 1, 1, AffineExpr(-1.0));
  EXPECT_EQ(p.Solve(Opt()).status, SdpStatus::kInfeasible);
}

TEST_P(SdpSolverTest, InfeasibleInequalities) {
  SdpProblem p;
  const int x = p.AddVariables(1);
  p.AddNonnegative(AffineExpr(-1.0).Add(x, 1.0));  // x >= 1
  p.AddNonnegative(AffineExpr().Add(x, -1.0));     // x <= 0
  p.AddObjective(x, 1.0);
  EXPECT_EQ(p.Solve(Opt()).status, SdpStatus::kInfeasible);
}

TEST(SdpTest, EmptyProblemsAreTrivial) {
  SdpProblem p;
  p.AddObjectiveConstant(2.5);
  const SdpSolution s = p.Solve();
  EXPECT_EQ(s.status, SdpStatus::kOptimal);
  EXPECT_EQ(s.objective, 2.5);
  // Only constant blocks: checked directly.
  const int b = p.AddPsdBlock(2);
  p.AddToBlock(b, 0, 0, AffineExpr(1.0));
  p.AddToBlock(b, 1, 1, AffineExpr(1.0));
  EXPECT_EQ(p.Solve().status, SdpStatus::kOptimal);
  p.AddToBlock(b, 0, 1, AffineExpr(3.0));
  EXPECT_EQ(p.Solve().status, SdpStatus::kInfeasible);
}

TEST(SdpTest, InconsistentEqualities) {
  SdpProblem p;
  const int x = p.AddVariables(1);
  p.AddNonnegative(AffineExpr::Variable(x));
  p.AddEquality(AffineExpr(-1.0).Add(x, 1.0));
  p.AddEquality(AffineExpr(-2.0).Add(x, 1.0));
  const SdpSolution s = p.Solve();
  EXPECT_EQ(s.status, SdpStatus::kInfeasible);
  EXPECT_THAT(s.message, HasSubstr("infeasible"));
  EXPECT_EQ(s.csdp_return_code, -1);
}

TEST_P(SdpSolverTest, ConstantBlockViolated) {
  SdpProblem p;
  const int x = p.AddVariables(1);
  p.AddNonnegative(AffineExpr::Variable(x));
  p.AddObjective(x, 1.0);
  const int b = p.AddPsdBlock(2);
  p.AddToBlock(b, 0, 0, AffineExpr(1.0));
  p.AddToBlock(b, 0, 1, AffineExpr(2.0));
  p.AddToBlock(b, 1, 1, AffineExpr(1.0));
  EXPECT_EQ(p.Solve(Opt()).status, SdpStatus::kInfeasible);
}

TEST_P(SdpSolverTest, Unbounded) {
  {
    SdpProblem p;  // a free variable with a cost and no constraint
    const int x = p.AddVariables(1);
    p.AddObjective(x, 1.0);
    EXPECT_EQ(p.Solve(Opt()).status, SdpStatus::kUnbounded);
  }
  {
    SdpProblem p;  // minimize -x subject to x >= 0
    const int x = p.AddVariables(1);
    p.AddObjective(x, -1.0);
    p.AddNonnegative(AffineExpr::Variable(x));
    EXPECT_EQ(p.Solve(Opt()).status, SdpStatus::kUnbounded);
  }
}

TEST_P(SdpSolverTest, PrintsNothing) {
  std::mt19937 rng(3);
  const SdpProblem p = LargestEigenvalueProblem(RandomSymmetric(6, rng));
  testing::internal::CaptureStdout();
  const SdpSolution s = p.Solve(Opt());
  const std::string out = testing::internal::GetCapturedStdout();
  EXPECT_EQ(s.status, SdpStatus::kOptimal);
  EXPECT_EQ(out, "");
}

TEST_P(SdpSolverTest, IgnoresParamFileInWorkingDirectory) {
  // A param.csdp with maxiter=1 would stop CSDP after one iteration if it were read.
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("sos_param_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  {
    std::ofstream f(dir / "param.csdp");
    f << "axtol=1.0e-8\natytol=1.0e-8\nobjtol=1.0e-8\npinftol=1.0e8\ndinftol=1.0e8\n"
         "maxiter=1\nminstepfrac=0.90\nmaxstepfrac=0.97\nminstepp=1.0e-8\nminstepd=1.0e-8\n"
         "usexzgap=1\ntweakgap=0\naffine=0\nprintlevel=3\nperturbobj=1\nfastmode=0\n";
  }
  const std::filesystem::path old = std::filesystem::current_path();
  std::filesystem::current_path(dir);
  std::mt19937 rng(5);
  const Eigen::MatrixXd m = RandomSymmetric(5, rng);
  testing::internal::CaptureStdout();
  const SdpSolution s = LargestEigenvalueProblem(m).Solve(Opt());
  const std::string out = testing::internal::GetCapturedStdout();
  std::filesystem::current_path(old);
  std::filesystem::remove_all(dir);
  EXPECT_EQ(s.status, SdpStatus::kOptimal);
  EXPECT_EQ(out, "");
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(m);
  EXPECT_NEAR(s.objective, es.eigenvalues().maxCoeff(), kTol);
}

TEST_P(SdpSolverTest, IterationLimitIsReported) {
  std::mt19937 rng(9);
  SdpOptions o = Opt();
  o.max_iterations = 1;
  const SdpSolution s = LargestEigenvalueProblem(RandomSymmetric(6, rng)).Solve(o);
  EXPECT_EQ(s.status, SdpStatus::kIterationLimit);
  if (GetParam() == SdpSolver::kCsdp) {
    EXPECT_EQ(s.csdp_return_code, 4);
  }
}

TEST_P(SdpSolverTest, ConcurrentSolvesAgree) {
  std::mt19937 rng(11);
  std::vector<Eigen::MatrixXd> mats;
  for (int i = 0; i < 8; ++i) mats.push_back(RandomSymmetric(6, rng));
  std::vector<double> serial(mats.size()), parallel(mats.size());
  for (size_t i = 0; i < mats.size(); ++i) serial[i] = LargestEigenvalueProblem(mats[i]).Solve(Opt()).objective;
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t]() {
      for (size_t i = t; i < mats.size(); i += 4) {
        parallel[i] = LargestEigenvalueProblem(mats[i]).Solve(Opt()).objective;
      }
    });
  }
  for (auto& th : threads) th.join();
  // BLAS kernels may take alignment-dependent paths, so allow round-off differences.
  for (size_t i = 0; i < mats.size(); ++i) EXPECT_NEAR(serial[i], parallel[i], 1e-12 * (1.0 + std::abs(serial[i])));
}

TEST_P(SdpSolverTest, ZeroRowsOfABlockAreDropped) {
  // Block [[x, 0, 0], [0, 0, 0], [0, 0, 1]]: row 1 is identically zero.
  SdpProblem p;
  const int x = p.AddVariables(1);
  p.AddObjective(x, 1.0);
  const int b = p.AddPsdBlock(3);
  p.AddToBlock(b, 0, 0, AffineExpr(-3.0).Add(x, 1.0));
  p.AddToBlock(b, 2, 2, AffineExpr(1.0));
  const SdpSolution s = p.Solve(Opt());
  ASSERT_EQ(s.status, SdpStatus::kOptimal) << s.message;
  EXPECT_NEAR(s.y(x), 3.0, kTol);
  EXPECT_EQ(s.block_values[0].rows(), 3);
}

TEST(SdpTest, ThrowsOnBadInput) {
  SdpProblem p;
  EXPECT_THAT([&] { p.AddVariables(-1); },
              testing::ThrowsMessage<std::invalid_argument>(HasSubstr("count must be >= 0")));
  p.AddVariables(2);
  EXPECT_THAT([&] { p.AddObjective(2, 1.0); },
              testing::ThrowsMessage<std::invalid_argument>(HasSubstr("variable 2 out of range")));
  EXPECT_THAT([&] { p.AddObjective(0, NAN); },
              testing::ThrowsMessage<std::invalid_argument>(HasSubstr("not finite")));
  EXPECT_THAT([&] { p.AddObjectiveConstant(INFINITY); },
              testing::ThrowsMessage<std::invalid_argument>(HasSubstr("not finite")));
  EXPECT_THAT([&] { p.AddPsdBlock(0); },
              testing::ThrowsMessage<std::invalid_argument>(HasSubstr("size must be >= 1")));
  const int b = p.AddPsdBlock(2);
  EXPECT_THAT([&] { p.AddToBlock(b + 1, 0, 0, AffineExpr(1.0)); },
              testing::ThrowsMessage<std::invalid_argument>(HasSubstr("block 1 out of range")));
  EXPECT_THAT([&] { p.AddToBlock(b, 0, 2, AffineExpr(1.0)); },
              testing::ThrowsMessage<std::invalid_argument>(HasSubstr("entry (0, 2) out of range")));
  EXPECT_THAT([&] { p.AddToBlock(b, 0, 0, AffineExpr::Variable(5)); },
              testing::ThrowsMessage<std::invalid_argument>(HasSubstr("variable 5 out of range")));
  EXPECT_THAT([&] { p.AddNonnegative(AffineExpr(NAN)); },
              testing::ThrowsMessage<std::invalid_argument>(HasSubstr("constant is not finite")));
  EXPECT_THAT([&] { p.AddEquality(AffineExpr::Variable(0, INFINITY)); },
              testing::ThrowsMessage<std::invalid_argument>(HasSubstr("coefficient of variable 0")));
  EXPECT_THAT([&] { (void)p.EvaluateConstraints(Eigen::VectorXd(1), nullptr, nullptr); },
              testing::ThrowsMessage<std::invalid_argument>(HasSubstr("expected 2")));
  SdpOptions o;
  o.relative_gap = 0.0;
  EXPECT_THAT([&] { (void)p.Solve(o); },
              testing::ThrowsMessage<std::invalid_argument>(HasSubstr("relative_gap")));
  o = SdpOptions();
  o.feasibility_tolerance = -1.0;
  EXPECT_THAT([&] { (void)p.Solve(o); },
              testing::ThrowsMessage<std::invalid_argument>(HasSubstr("feasibility_tolerance")));
  o = SdpOptions();
  o.max_iterations = 0;
  EXPECT_THAT([&] { (void)p.Solve(o); },
              testing::ThrowsMessage<std::invalid_argument>(HasSubstr("max_iterations")));
}

INSTANTIATE_TEST_SUITE_P(Solvers, SdpSolverTest,
                         ::testing::Values(SdpSolver::kCsdp, SdpSolver::kNative),
                         [](const auto& info) {
                           return info.param == SdpSolver::kCsdp ? std::string("Csdp")
                                                                 : std::string("Native");
                         });

TEST(SdpTest, NativeMatchesCsdpOnRandomLmis) {
  // Random LMIs sum_i x_i A_i + B psd with several blocks, objective c = tr(A_i W) for a PSD W
  // (so the problem is bounded), and B = I - sum_i x0_i A_i (so x0 is strictly feasible).
  std::mt19937 rng(13);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int trial = 0; trial < 10; ++trial) {
    const int k = 3 + trial % 5;
    const std::vector<int> sizes = {2, 3, 1 + trial % 4, 5};
    SdpProblem p;
    p.AddVariables(k);
    Eigen::VectorXd x0(k);
    for (int i = 0; i < k; ++i) x0(i) = g(rng);
    for (int size : sizes) {
      const int b = p.AddPsdBlock(size);
      std::vector<Eigen::MatrixXd> A;
      for (int i = 0; i < k; ++i) A.push_back(RandomSymmetric(size, rng));
      const Eigen::MatrixXd W = RandomSymmetric(size, rng) * RandomSymmetric(size, rng).transpose() +
                                Eigen::MatrixXd::Identity(size, size);
      Eigen::MatrixXd B = Eigen::MatrixXd::Identity(size, size);
      for (int i = 0; i < k; ++i) B -= x0(i) * A[i];
      for (int r = 0; r < size; ++r) {
        for (int cc = r; cc < size; ++cc) {
          AffineExpr e(B(r, cc));
          for (int i = 0; i < k; ++i) e.Add(i, A[i](r, cc));
          p.AddToBlock(b, r, cc, e);
        }
      }
      const Eigen::MatrixXd Wsym = 0.5 * (W + W.transpose());
      for (int i = 0; i < k; ++i) p.AddObjective(i, (A[i].array() * Wsym.array()).sum());
    }
    // A few scalar inequalities as well.
    for (int q = 0; q < 3; ++q) {
      AffineExpr e(1.0);
      for (int i = 0; i < k; ++i) e.Add(i, 0.3 * g(rng));
      AffineExpr shifted = e;
      for (const auto& [v, cc] : e.terms) shifted.constant -= cc * x0(v);
      p.AddNonnegative(shifted);
    }
    SdpOptions oc, on;
    on.solver = SdpSolver::kNative;
    const SdpSolution a = p.Solve(oc);
    const SdpSolution b = p.Solve(on);
    ASSERT_EQ(a.status, SdpStatus::kOptimal) << trial;
    ASSERT_EQ(b.status, SdpStatus::kOptimal) << trial << " " << b.message;
    EXPECT_NEAR(a.objective, b.objective, 1e-6 * (1.0 + std::abs(a.objective))) << trial;
    EXPECT_GT(b.iterations, 0);
  }
}

TEST(SdpTest, NativeFallsBackOnCsdp) {
  std::mt19937 rng(17);
  const SdpProblem p = LargestEigenvalueProblem(RandomSymmetric(6, rng));
  SdpOptions o;
  o.solver = SdpSolver::kNative;
  o.max_iterations = 1;
  const SdpSolution with = p.Solve(o);
  EXPECT_THAT(with.message, HasSubstr("after the native solver"));
  EXPECT_EQ(with.csdp_return_code, 4);  // CSDP's own iteration limit, reported as such
  o.fallback_to_csdp = false;
  const SdpSolution without = p.Solve(o);
  EXPECT_EQ(without.status, SdpStatus::kIterationLimit);
  EXPECT_EQ(without.csdp_return_code, -1);
}

/** Reads a reduced SDP written as: "k blocks has_lp c0", the block sizes, the k objective
coefficients, the constant entries (count, then "block row col value" lines) and for each
variable its entries (count, then lines). */
ReducedSdp ReadReducedSdp(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  ReducedSdp r;
  size_t blocks = 0;
  int lp = 0;
  in >> r.num_variables >> blocks >> lp >> r.objective_constant;
  r.has_lp_block = lp != 0;
  r.block_sizes.resize(blocks);
  for (int& b : r.block_sizes) in >> b;
  r.objective.resize(r.num_variables);
  for (int i = 0; i < r.num_variables; ++i) in >> r.objective(i);
  auto entries = [&](std::vector<ReducedSdp::Entry>* out) {
    size_t n = 0;
    in >> n;
    out->resize(n);
    for (ReducedSdp::Entry& e : *out) in >> e.block >> e.row >> e.col >> e.value;
  };
  entries(&r.constant);
  r.coefficients.resize(r.num_variables);
  for (auto& c : r.coefficients) entries(&c);
  if (!in) throw std::runtime_error("truncated " + path);
  return r;
}

TEST(SdpTest, NativeStopsWhenItMakesNoProgress) {
  // A polish SDP of the strings course (the 7 pieces of its assignment, 17 faces: the faces
  // within 5 cm of the assignment's chain) on which the native solver reached the optimum to
  // a gap of 1e-10 by iteration 24, then had its primal steps blocked at 0 with the dual
  // residual stuck at 5.4e-8 (tolerance 1e-8) until the 100-iteration limit. It must stop
  // after a few iterations without progress and return its best iterate, which CSDP confirms.
  const ReducedSdp r = ReadReducedSdp(std::string(CLUTTERFLY_SDP_TEST_DATA) + "/stalling_polish_sdp.txt");
  ASSERT_EQ(r.num_variables, 127);
  SdpOptions o;
  Eigen::VectorXd x;
  SdpSolution native;
  SolveReducedNative(r, o, &x, &native);
  EXPECT_LT(native.iterations, 50) << native.message;
  ASSERT_TRUE(native.status == SdpStatus::kOptimal || native.status == SdpStatus::kReducedAccuracy)
      << native.message;
  Eigen::VectorXd xc;
  SdpSolution csdp;
  SolveReducedWithCsdp(r, o, &xc, &csdp);
  ASSERT_TRUE(csdp.status == SdpStatus::kOptimal || csdp.status == SdpStatus::kReducedAccuracy)
      << csdp.message;
  EXPECT_NEAR(native.objective, csdp.objective, 1e-6 * std::abs(csdp.objective));
}

TEST(SdpTest, StatusNames) {
  EXPECT_EQ(ToString(SdpStatus::kOptimal), "optimal");
  EXPECT_EQ(ToString(SdpStatus::kInfeasible), "infeasible");
  EXPECT_EQ(ToString(SdpStatus::kNumericalError), "numerical error");
}

}  // namespace
}  // namespace clutterfly::optimization
