#include "clutterfly/optimization/branch_and_bound.h"

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "clutterfly/optimization/qp.h"

namespace clutterfly::optimization {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
using Eigen::MatrixXd;
using Eigen::VectorXd;

/** A mixed-binary QP with indicator constraints: variables (x, b), x in R^k, b in {0,1}^k,
  minimize 1/2 (x - c)'Q(x - c) + f'b  s.t. -M b <= x <= M b, sum(b) >= min_on,
and optional pairwise conflicts b_i + b_j <= 1. Its relaxation (b in [0, 1]) is a QP. */
struct IndicatorProblem {
  int k{0};
  MatrixXd Q;
  VectorXd c;
  VectorXd f;
  double M{10.0};
  int min_on{0};
  std::vector<std::pair<int, int>> conflicts;

  QpProblem RelaxationQp(const BinaryFixings& fix) const {
    const int n = 2 * k;
    QpProblem p;
    MatrixXd P = MatrixXd::Zero(n, n);
    P.topLeftCorner(k, k) = Q;
    p.P = P.sparseView();
    p.q = VectorXd::Zero(n);
    p.q.head(k) = -Q * c;
    p.q.tail(k) = f;
    const int rows = 2 * k + k + 1 + static_cast<int>(conflicts.size());
    MatrixXd G = MatrixXd::Zero(rows, n);
    VectorXd l(rows), u(rows);
    int r = 0;
    for (int i = 0; i < k; ++i) {  // x_i - M b_i <= 0, x_i + M b_i >= 0
      G(r, i) = 1;
      G(r, k + i) = -M;
      l[r] = -kInf;
      u[r++] = 0;
      G(r, i) = 1;
      G(r, k + i) = M;
      l[r] = 0;
      u[r++] = kInf;
    }
    for (int i = 0; i < k; ++i) {  // bounds or fixings of b
      G(r, k + i) = 1;
      l[r] = fix[i] < 0 ? 0.0 : fix[i];
      u[r++] = fix[i] < 0 ? 1.0 : fix[i];
    }
    for (int i = 0; i < k; ++i) G(r, k + i) = 1;
    l[r] = min_on;
    u[r++] = kInf;
    for (auto [a, b] : conflicts) {
      G(r, k + a) = 1;
      G(r, k + b) = 1;
      l[r] = -kInf;
      u[r++] = 1;
    }
    p.G = G.sparseView();
    p.l = l;
    p.u = u;
    p.A.resize(0, n);
    return p;
  }

  double Constant() const { return 0.5 * c.dot(Q * c); }

  BranchAndBoundProblem AsBnb() const {
    BranchAndBoundProblem bnb;
    bnb.num_binaries = k;
    bnb.relax = [this](const BinaryFixings& fix, const Relaxation* parent, const RelaxationContext&) {
      const QpProblem qp = RelaxationQp(fix);
      QpWarmStart warm;
      // A failed root's stand-in (objective_lower_bound) has no payload.
      if (parent && parent->payload.has_value()) warm.x = std::any_cast<VectorXd>(parent->payload);
      const QpResult r = SolveQp(qp, {}, warm);
      Relaxation out;
      if (r.status == QpStatus::kPrimalInfeasible) {
        out.status = Relaxation::Status::kInfeasible;
        return out;
      }
      if (r.status != QpStatus::kOptimal && r.status != QpStatus::kOptimalInaccurate) return out;
      out.status = Relaxation::Status::kSolved;
      out.bound = std::min(r.objective, r.dual_objective) + Constant();
      out.binaries = r.x.tail(k);
      out.payload = r.x;
      return out;
    };
    return bnb;
  }
};

IndicatorProblem RandomIndicatorProblem(std::mt19937& rng, int k) {
  std::normal_distribution<double> N(0.0, 1.0);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  IndicatorProblem p;
  p.k = k;
  MatrixXd L(k, k);
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k; ++j) L(i, j) = N(rng);
  p.Q = L * L.transpose() / k + 0.2 * MatrixXd::Identity(k, k);
  p.c = VectorXd(k);
  p.f = VectorXd(k);
  for (int i = 0; i < k; ++i) {
    p.c[i] = 3.0 * N(rng);
    p.f[i] = 2.0 * U(rng);
  }
  p.min_on = 2;
  for (int i = 0; i + 1 < k; i += 3) p.conflicts.emplace_back(i, i + 1);
  return p;
}

/** Every assignment, each solved as a QP. */
double BruteForce(const IndicatorProblem& p, std::vector<signed char>* best_b) {
  double best = kInf;
  for (int mask = 0; mask < (1 << p.k); ++mask) {
    BinaryFixings fix(p.k);
    for (int i = 0; i < p.k; ++i) fix[i] = (mask >> i) & 1;
    const QpResult r = SolveQp(p.RelaxationQp(fix));
    if (r.status != QpStatus::kOptimal && r.status != QpStatus::kOptimalInaccurate) continue;
    const double v = r.objective + p.Constant();
    if (v < best) {
      best = v;
      *best_b = fix;
    }
  }
  return best;
}

TEST(BranchAndBoundTest, MatchesBruteForceEnumeration) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 6; ++trial) {
    const IndicatorProblem ip = RandomIndicatorProblem(rng, 7);
    std::vector<signed char> bb;
    const double brute = BruteForce(ip, &bb);
    BranchAndBoundOptions o;
    o.relative_gap = 1e-9;
    o.absolute_gap = 1e-9;
    const BranchAndBoundResult r = SolveBranchAndBound(ip.AsBnb(), o);
    ASSERT_EQ(r.status, BranchAndBoundResult::Status::kOptimal) << "trial " << trial;
    ASSERT_TRUE(r.incumbent.has_value());
    constexpr double kTol = 1e-6;  // QP tolerances, relative
    EXPECT_NEAR(r.incumbent->objective, brute, kTol * std::max(1.0, std::abs(brute)));
    EXPECT_LE(r.lower_bound, r.incumbent->objective + 1e-12);
    EXPECT_LT(r.nodes_explored, 1 << ip.k) << "no pruning happened";
  }
}

TEST(BranchAndBoundTest, ProgressIsMonotoneAndDeterministic) {
  std::mt19937 rng(12);
  const IndicatorProblem ip = RandomIndicatorProblem(rng, 9);
  std::vector<BranchAndBoundProgress> log;
  BranchAndBoundOptions o;
  o.relative_gap = 1e-9;
  o.progress = [&](const BranchAndBoundProgress& p) { log.push_back(p); };
  const BranchAndBoundResult r1 = SolveBranchAndBound(ip.AsBnb(), o);
  ASSERT_GE(log.size(), 2u);
  for (size_t i = 1; i < log.size(); ++i) {
    EXPECT_LE(log[i].incumbent, log[i - 1].incumbent);
    EXPECT_GE(log[i].lower_bound, log[i - 1].lower_bound - 1e-9);
    EXPECT_GE(log[i].nodes_explored, log[i - 1].nodes_explored);
    if (std::isfinite(log[i].incumbent)) {
      EXPECT_LE(log[i].lower_bound, log[i].incumbent + 1e-12);
    }
  }
  o.progress = nullptr;
  const BranchAndBoundResult r2 = SolveBranchAndBound(ip.AsBnb(), o);
  EXPECT_EQ(r1.nodes_explored, r2.nodes_explored);
  EXPECT_EQ(r1.incumbent->binaries, r2.incumbent->binaries);
  EXPECT_EQ(r1.incumbent->objective, r2.incumbent->objective);
  // Children solved on two and three threads are filed in order: the same search, the same
  // progress reports.
  for (int threads : {2, 3}) {
    std::vector<BranchAndBoundProgress> threaded;
    o.num_threads = threads;
    o.progress = [&](const BranchAndBoundProgress& p) { threaded.push_back(p); };
    const BranchAndBoundResult rt = SolveBranchAndBound(ip.AsBnb(), o);
    EXPECT_EQ(rt.nodes_explored, r1.nodes_explored) << threads;
    EXPECT_EQ(rt.incumbent->binaries, r1.incumbent->binaries) << threads;
    EXPECT_EQ(rt.incumbent->objective, r1.incumbent->objective) << threads;
    ASSERT_EQ(threaded.size(), log.size()) << threads;
    for (size_t i = 0; i < log.size(); ++i) {
      EXPECT_EQ(threaded[i].lower_bound, log[i].lower_bound);
      EXPECT_EQ(threaded[i].open_nodes, log[i].open_nodes);
    }
  }
}

TEST(BranchAndBoundTest, InfeasibleProblemIsReportedInfeasible) {
  std::mt19937 rng(13);
  IndicatorProblem ip = RandomIndicatorProblem(rng, 4);
  ip.min_on = 3;
  ip.conflicts = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};  // at most one on
  const BranchAndBoundResult r = SolveBranchAndBound(ip.AsBnb());
  EXPECT_EQ(r.status, BranchAndBoundResult::Status::kInfeasible);
  EXPECT_FALSE(r.incumbent.has_value());
}

TEST(BranchAndBoundTest, NodeLimitGivesFeasibleWithGapOrNodeLimit) {
  std::mt19937 rng(14);
  const IndicatorProblem ip = RandomIndicatorProblem(rng, 10);
  BranchAndBoundOptions o;
  o.max_nodes = 1;
  o.relative_gap = 0.0;
  BranchAndBoundProblem bnb = ip.AsBnb();
  const BranchAndBoundResult r0 = SolveBranchAndBound(bnb, o);
  EXPECT_EQ(r0.status, BranchAndBoundResult::Status::kNodeLimit);
  EXPECT_EQ(r0.nodes_explored, 1);
  // With a heuristic that rounds up every fractional binary (always feasible here when no
  // conflicts are violated; here we simply switch everything on that is not in conflict).
  bnb.heuristic = [&](const BinaryFixings& fix, const Relaxation&) -> std::optional<Incumbent> {
    BinaryFixings all(ip.k, 1);
    for (auto [a, b] : ip.conflicts) all[b] = 0;
    for (int i = 0; i < ip.k; ++i)
      if (fix[i] >= 0) all[i] = fix[i];
    const QpResult q = SolveQp(ip.RelaxationQp(all));
    if (q.status != QpStatus::kOptimal) return std::nullopt;
    Incumbent inc;
    inc.objective = q.objective + ip.Constant();
    inc.binaries.assign(all.begin(), all.end());
    return inc;
  };
  o.max_nodes = 3;
  const BranchAndBoundResult r1 = SolveBranchAndBound(bnb, o);
  ASSERT_TRUE(r1.incumbent.has_value());
  EXPECT_EQ(r1.status, BranchAndBoundResult::Status::kFeasible);
  EXPECT_GT(r1.gap, 0.0);
  EXPECT_LE(r1.lower_bound, r1.incumbent->objective);
  // The full search agrees the incumbent is no better than the optimum.
  o.max_nodes = 1000000;
  const BranchAndBoundResult full = SolveBranchAndBound(bnb, o);
  EXPECT_LE(full.incumbent->objective, r1.incumbent->objective + 1e-9);
  EXPECT_GE(full.incumbent->objective, r1.lower_bound - 1e-9);
}

/** The problem's relaxation, reported failed wherever `fails(number of fixed binaries)`. */
template <typename Predicate>
BranchAndBoundProblem FailingAtDepth(const IndicatorProblem& ip, Predicate fails) {
  BranchAndBoundProblem bnb = ip.AsBnb();
  bnb.relax = [inner = bnb.relax, fails](const BinaryFixings& fix, const Relaxation* parent,
                                         const RelaxationContext& context) {
    Relaxation r = inner(fix, parent, context);
    int fixed = 0;
    for (signed char f : fix) fixed += f >= 0;
    if (fails(fixed)) r.status = Relaxation::Status::kFailed;
    return r;
  };
  return bnb;
}

// A failed interior node is branched through with its parent's bound: the tree still proves
// the brute-force optimum.
TEST(BranchAndBoundTest, FailedRelaxationsAreBranchedThrough) {
  std::mt19937 rng(15);
  for (int trial = 0; trial < 4; ++trial) {
    const IndicatorProblem ip = RandomIndicatorProblem(rng, 6);
    std::vector<signed char> best_b;
    const double truth = BruteForce(ip, &best_b);
    // Whole levels of the tree fail.
    const BranchAndBoundProblem bnb =
        FailingAtDepth(ip, [](int fixed) { return fixed == 1 || fixed == 3; });
    BranchAndBoundOptions o;
    o.relative_gap = 0.0;
    o.absolute_gap = 1e-9;
    const BranchAndBoundResult r = SolveBranchAndBound(bnb, o);
    EXPECT_GT(r.failed_nodes, 0) << trial;
    EXPECT_EQ(r.dropped_nodes, 0) << trial;
    ASSERT_EQ(r.status, BranchAndBoundResult::Status::kOptimal) << trial;
    EXPECT_NEAR(r.incumbent->objective, truth, 1e-6 * (1 + std::abs(truth))) << trial;
  }
}

// A failed leaf (every binary fixed) cannot be branched: it is dropped, its parent's bound stays
// in the global lower bound, and a result worse than the true optimum is never called optimal.
TEST(BranchAndBoundTest, FailedLeavesKeepTheBoundHonest) {
  std::mt19937 rng(15);
  const IndicatorProblem ip = RandomIndicatorProblem(rng, 6);
  std::vector<signed char> best_b;
  const double truth = BruteForce(ip, &best_b);
  // Deep nodes and leaves fail.
  const BranchAndBoundProblem bnb = FailingAtDepth(ip, [](int fixed) { return fixed >= 4; });
  BranchAndBoundOptions o;
  o.relative_gap = 0.0;
  o.absolute_gap = 1e-9;
  const BranchAndBoundResult r = SolveBranchAndBound(bnb, o);
  ASSERT_GT(r.dropped_nodes, 0);
  EXPECT_LE(r.lower_bound, truth + 1e-9);
  if (r.incumbent) {
    EXPECT_GT(r.incumbent->objective, truth - 1e-9);
    if (r.incumbent->objective > truth + 1e-6) {
      EXPECT_NE(r.status, BranchAndBoundResult::Status::kOptimal);
    }
  } else {
    EXPECT_EQ(r.status, BranchAndBoundResult::Status::kNumericalError);
  }
}

/** A random indicator problem and its optimum by enumeration. */
std::pair<IndicatorProblem, double> RandomProblemAndOptimum(std::mt19937& rng, int k) {
  IndicatorProblem ip = RandomIndicatorProblem(rng, k);
  std::vector<signed char> best_b;
  const double optimum = BruteForce(ip, &best_b);
  return {std::move(ip), optimum};
}

/** Each binary has cost c_i when on; a node's bound is the cost of its fixed binaries less |c_i|
for each free one (valid but loose, so that deeper nodes have larger bounds and best first goes
broad), its free binaries are reported at 1/2, so only a node with every binary fixed is
integral. Optimum: sum of min(0, c_i). */
BranchAndBoundProblem SeparableProblem(const std::vector<double>& c) {
  BranchAndBoundProblem bnb;
  bnb.num_binaries = static_cast<int>(c.size());
  bnb.relax = [c](const BinaryFixings& fix, const Relaxation*, const RelaxationContext&) {
    Relaxation r;
    r.status = Relaxation::Status::kSolved;
    r.binaries = VectorXd::Constant(static_cast<int>(c.size()), 0.5);
    for (size_t i = 0; i < c.size(); ++i) {
      if (fix[i] >= 0) {
        r.binaries[i] = fix[i];
        r.bound += fix[i] * c[i];
      } else {
        r.bound -= std::abs(c[i]);
      }
    }
    return r;
  };
  return bnb;
}

// Until the first incumbent the search dives: root, then two children per level down one
// path, so the first incumbent comes after exactly 1 + 2k relaxations; best first needs more
// here, and both prove the optimum.
TEST(BranchAndBoundTest, DivesUntilTheFirstIncumbent) {
  const std::vector<double> c = {0.5, -1.0, 0.25, -0.75, 1.0, -0.5};
  const int k = static_cast<int>(c.size());
  double truth = 0.0;
  for (double ci : c) truth += std::min(0.0, ci);
  int first_incumbent_best_first = 0;
  for (bool dive : {false, true}) {
    BranchAndBoundOptions o;
    o.relative_gap = 0.0;
    o.dive_until_incumbent = dive;
    int first = -1;
    o.progress = [&](const BranchAndBoundProgress& p) {
      if (first < 0 && std::isfinite(p.incumbent)) first = p.nodes_explored;
    };
    const BranchAndBoundResult r = SolveBranchAndBound(SeparableProblem(c), o);
    ASSERT_EQ(r.status, BranchAndBoundResult::Status::kOptimal) << dive;
    EXPECT_DOUBLE_EQ(r.incumbent->objective, truth) << dive;
    if (dive) {
      EXPECT_EQ(first, 1 + 2 * k);
      EXPECT_LT(first, first_incumbent_best_first);
    } else {
      first_incumbent_best_first = first;
    }
  }
  // On the indicator problems diving changes the tree, not the optimum.
  std::mt19937 rng(16);
  for (int trial = 0; trial < 4; ++trial) {
    const auto [ip, brute] = RandomProblemAndOptimum(rng, 6);
    BranchAndBoundOptions o;
    o.relative_gap = 1e-9;
    o.dive_until_incumbent = true;
    const BranchAndBoundResult r = SolveBranchAndBound(ip.AsBnb(), o);
    ASSERT_EQ(r.status, BranchAndBoundResult::Status::kOptimal) << trial;
    EXPECT_NEAR(r.incumbent->objective, brute, 1e-6 * std::max(1.0, std::abs(brute))) << trial;
  }
}

/** Both binaries of the first free pair: four children (two at the last binary). */
std::vector<BinaryFixings> BranchOnPair(const BinaryFixings& fix, const Relaxation&) {
  std::vector<BinaryFixings> children;
  int i = 0;
  while (fix[i] >= 0) ++i;
  const int j = i + 1 < static_cast<int>(fix.size()) && fix[i + 1] < 0 ? i + 1 : -1;
  for (signed char a : {1, 0}) {
    for (signed char b : {1, 0}) {
      BinaryFixings child = fix;
      child[i] = a;
      if (j >= 0) child[j] = b;
      children.push_back(child);
      if (j < 0) break;
    }
  }
  return children;
}

// With a loose gap, nodes are pruned against an incumbent that may not be optimal: lower_bound
// counts them at the incumbent, min(lower_bound, pruned_bound) stays below the true optimum,
// with and without diving.
TEST(BranchAndBoundTest, PrunedBoundKeepsTheLowerBoundProven) {
  std::mt19937 rng(22);
  constexpr double kGap = 0.3;
  int pruned = 0;
  for (int trial = 0; trial < 4; ++trial) {
    const auto [ip, brute] = RandomProblemAndOptimum(rng, 7);
    BranchAndBoundProblem bnb = ip.AsBnb();
    if (trial % 2 == 1) bnb.branch = BranchOnPair;
    for (bool dive : {false, true}) {
      BranchAndBoundOptions o;
      o.relative_gap = kGap;
      o.dive_until_incumbent = dive;
      const BranchAndBoundResult r = SolveBranchAndBound(bnb, o);
      ASSERT_TRUE(r.incumbent.has_value());
      EXPECT_LE(std::min(r.lower_bound, r.pruned_bound), brute + 1e-6) << trial;
      EXPECT_LE(r.incumbent->objective, (brute + 1e-6) / (1 - kGap)) << trial;
      pruned += std::isfinite(r.pruned_bound);
    }
  }
  EXPECT_GT(pruned, 0) << "nothing was pruned against an incumbent";
}

// A branching rule with four children (both binaries of the first free pair), solved on one to
// four threads: the optimum of brute force, and the same search whatever the thread count.
TEST(BranchAndBoundTest, ManyChildrenAreFiledInOrderOnAnyNumberOfThreads) {
  std::mt19937 rng(17);
  for (int trial = 0; trial < 3; ++trial) {
    const auto [ip, brute] = RandomProblemAndOptimum(rng, 8);
    BranchAndBoundProblem bnb = ip.AsBnb();
    bnb.branch = BranchOnPair;
    std::vector<std::vector<BranchAndBoundProgress>> logs;
    std::vector<BranchAndBoundResult> results;
    for (int threads : {1, 2, 3, 4}) {
      BranchAndBoundOptions o;
      o.relative_gap = 1e-9;
      o.num_threads = threads;
      logs.emplace_back();
      o.progress = [&](const BranchAndBoundProgress& p) { logs.back().push_back(p); };
      results.push_back(SolveBranchAndBound(bnb, o));
      const BranchAndBoundResult& r = results.back();
      ASSERT_EQ(r.status, BranchAndBoundResult::Status::kOptimal) << trial << " " << threads;
      EXPECT_NEAR(r.incumbent->objective, brute, 1e-6 * std::max(1.0, std::abs(brute)));
    }
    for (size_t t = 1; t < results.size(); ++t) {
      EXPECT_EQ(results[t].nodes_explored, results[0].nodes_explored);
      EXPECT_EQ(results[t].incumbent->binaries, results[0].incumbent->binaries);
      EXPECT_EQ(results[t].incumbent->objective, results[0].incumbent->objective);
      ASSERT_EQ(logs[t].size(), logs[0].size());
      for (size_t i = 0; i < logs[0].size(); ++i) {
        EXPECT_EQ(logs[t][i].lower_bound, logs[0][i].lower_bound);
        EXPECT_EQ(logs[t][i].open_nodes, logs[0][i].open_nodes);
      }
    }
  }
}

// The cutoff a relaxation is given is +infinity until an incumbent exists, then the incumbent
// less the gap allowance. A relaxation that stops at the cutoff (here: returns no binaries
// once its bound reaches it) gives the same search.
TEST(BranchAndBoundTest, RelaxationsSeeTheCutoffAndMayStopAtIt) {
  std::mt19937 rng(18);
  int stopped = 0;
  for (int trial = 0; trial < 4; ++trial) {
    const IndicatorProblem ip = RandomIndicatorProblem(rng, 7);
    BranchAndBoundOptions o;
    o.relative_gap = 1e-3;
    o.absolute_gap = 1e-6;
    const BranchAndBoundResult plain = SolveBranchAndBound(ip.AsBnb(), o);
    BranchAndBoundProblem bnb = ip.AsBnb();
    double incumbent = kInf;
    int checked = 0;
    o.progress = [&](const BranchAndBoundProgress& p) { incumbent = p.incumbent; };
    bnb.relax = [&, inner = bnb.relax](const BinaryFixings& fix, const Relaxation* parent,
                                       const RelaxationContext& context) {
      const double allowance =
          std::isfinite(incumbent) ? std::max(1e-6, 1e-3 * std::abs(incumbent)) : 0.0;
      EXPECT_EQ(context.cutoff, incumbent - allowance);
      int fixed = 0;
      for (signed char f : fix) fixed += f >= 0;
      EXPECT_LE(context.depth, fixed);
      EXPECT_EQ(context.depth == 0, parent == nullptr);
      ++checked;
      Relaxation r = inner(fix, parent, context);
      if (r.status == Relaxation::Status::kSolved && r.bound >= context.cutoff) {
        r.binaries.resize(0);
        r.payload.reset();
        ++stopped;
      }
      return r;
    };
    const BranchAndBoundResult cut = SolveBranchAndBound(bnb, o);
    EXPECT_GT(checked, 1);
    EXPECT_EQ(cut.nodes_explored, plain.nodes_explored) << trial;
    ASSERT_TRUE(cut.incumbent && plain.incumbent);
    EXPECT_EQ(cut.incumbent->binaries, plain.incumbent->binaries);
    EXPECT_EQ(cut.incumbent->objective, plain.incumbent->objective);
    EXPECT_EQ(cut.lower_bound, plain.lower_bound);
  }
  EXPECT_GT(stopped, 0) << "the test exercises no early stop";
}

// The relaxation decides what is feasible: declaring integral solutions infeasible until every
// binary is fixed still proves the brute-force optimum, and a feasible solution's objective is
// the one the relaxation reports, not its bound.
TEST(BranchAndBoundTest, RelaxationMayDecideFeasibility) {
  std::mt19937 rng(19);
  for (int trial = 0; trial < 4; ++trial) {
    const auto [ip, brute] = RandomProblemAndOptimum(rng, 6);
    constexpr double kOffset = 1e-3;  // the "true" objective above the relaxation's bound
    BranchAndBoundProblem bnb = ip.AsBnb();
    bnb.relax = [inner = bnb.relax](const BinaryFixings& fix, const Relaxation* parent,
                                    const RelaxationContext& context) {
      Relaxation r = inner(fix, parent, context);
      bool all_fixed = true;
      for (signed char f : fix) all_fixed = all_fixed && f >= 0;
      r.feasibility =
          all_fixed ? Relaxation::Feasibility::kFeasible : Relaxation::Feasibility::kNotFeasible;
      r.objective = r.bound + kOffset;
      return r;
    };
    BranchAndBoundOptions o;
    o.relative_gap = 0.0;
    o.absolute_gap = 2 * kOffset;
    const BranchAndBoundResult r = SolveBranchAndBound(bnb, o);
    ASSERT_EQ(r.status, BranchAndBoundResult::Status::kOptimal) << trial;
    EXPECT_NEAR(r.incumbent->objective, brute + kOffset, 1e-6 * std::max(1.0, std::abs(brute)));
    int fixed_leaf = 0;
    for (signed char b : r.incumbent->binaries) fixed_leaf += b == 0 || b == 1;
    EXPECT_EQ(fixed_leaf, ip.k);
  }
}

// A relaxation that stops on a deadline of its own ends the search like the time limit, with
// the node's parent's bound kept in the lower bound.
TEST(BranchAndBoundTest, StoppedRelaxationEndsTheSearch) {
  std::mt19937 rng(20);
  const auto [ip, brute] = RandomProblemAndOptimum(rng, 8);
  for (int budget : {1, 6}) {
    BranchAndBoundProblem bnb = ip.AsBnb();
    int calls = 0;
    bnb.relax = [&, inner = bnb.relax](const BinaryFixings& fix, const Relaxation* parent,
                                       const RelaxationContext& context) {
      if (++calls > budget) {
        Relaxation r;
        r.status = Relaxation::Status::kStopped;
        return r;
      }
      return inner(fix, parent, context);
    };
    BranchAndBoundOptions o;
    o.relative_gap = 0.0;
    const BranchAndBoundResult r = SolveBranchAndBound(bnb, o);
    EXPECT_EQ(r.failed_nodes, 0);
    EXPECT_LE(r.lower_bound, brute + 1e-9) << budget;
    if (r.incumbent) {
      EXPECT_EQ(r.status, BranchAndBoundResult::Status::kFeasible) << budget;
    } else {
      EXPECT_EQ(r.status, BranchAndBoundResult::Status::kTimeLimit) << budget;
    }
    // Budget 1: the root, then its two children are asked for (both stop) and the search ends.
    if (budget == 1) {
      EXPECT_EQ(r.nodes_explored, 3);
    }
  }
}

// A failed root is dropped unless the problem states a lower bound on its objective; with one
// it is branched through and the tree still proves the brute-force optimum.
TEST(BranchAndBoundTest, FailedRootIsBranchedThroughUnderAStatedBound) {
  std::mt19937 rng(21);
  const auto [ip, truth] = RandomProblemAndOptimum(rng, 6);
  BranchAndBoundProblem bnb = FailingAtDepth(ip, [](int fixed) { return fixed == 0; });
  BranchAndBoundOptions o;
  o.relative_gap = 0.0;
  o.absolute_gap = 1e-9;
  const BranchAndBoundResult dropped = SolveBranchAndBound(bnb, o);
  EXPECT_EQ(dropped.status, BranchAndBoundResult::Status::kNumericalError);
  EXPECT_EQ(dropped.nodes_explored, 1);
  EXPECT_EQ(dropped.dropped_nodes, 1);
  bnb.objective_lower_bound = 0.0;  // 1/2 (x - c)'Q(x - c) + f'b with f >= 0
  const BranchAndBoundResult r = SolveBranchAndBound(bnb, o);
  ASSERT_EQ(r.status, BranchAndBoundResult::Status::kOptimal);
  EXPECT_EQ(r.failed_nodes, 1);
  EXPECT_EQ(r.dropped_nodes, 0);
  EXPECT_NEAR(r.incumbent->objective, truth, 1e-6 * (1 + std::abs(truth)));
}

TEST(BranchAndBoundTest, ThrowsOnBadInput) {
  auto expect_throw = [](const BranchAndBoundProblem& p, const BranchAndBoundOptions& o,
                         const std::string& what) {
    try {
      (void)SolveBranchAndBound(p, o);
      ADD_FAILURE() << "no throw, expected: " << what;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  BranchAndBoundProblem p;
  expect_throw(p, {}, "BranchAndBoundProblem.relax is empty");
  p.num_binaries = -1;
  p.relax = [](const BinaryFixings&, const Relaxation*, const RelaxationContext&) { return Relaxation{}; };
  expect_throw(p, {}, "BranchAndBoundProblem.num_binaries is -1; expected >= 0");
  p.num_binaries = 2;
  BranchAndBoundOptions o;
  o.relative_gap = -1;
  expect_throw(p, o, "BranchAndBoundOptions.relative_gap is -1.000000");
  o = {};
  o.absolute_gap = std::nan("");
  expect_throw(p, o, "BranchAndBoundOptions.absolute_gap");
  o = {};
  o.time_limit = 0;
  expect_throw(p, o, "BranchAndBoundOptions.time_limit is 0.000000; expected a positive number");
  o = {};
  o.max_nodes = 0;
  expect_throw(p, o, "BranchAndBoundOptions.max_nodes is 0; expected >= 1");
  o = {};
  o.integrality_tolerance = 0.5;
  expect_throw(p, o, "BranchAndBoundOptions.integrality_tolerance is 0.500000");
  o = {};
  o.heuristic_period = -2;
  expect_throw(p, o, "BranchAndBoundOptions.heuristic_period is -2; expected >= 0");
  o = {};
  o.num_threads = 0;
  expect_throw(p, o, "BranchAndBoundOptions.num_threads is 0; expected >= 1");
  o = {};
  p.objective_lower_bound = std::nan("");
  expect_throw(p, o, "BranchAndBoundProblem.objective_lower_bound is nan; expected a number below +infinity");
  p.objective_lower_bound.reset();
  p.relax = [](const BinaryFixings&, const Relaxation*, const RelaxationContext&) {
    Relaxation r;
    r.status = Relaxation::Status::kSolved;
    r.binaries = VectorXd::Constant(2, 1.0);
    r.feasibility = Relaxation::Feasibility::kFeasible;
    r.objective = kInf;
    return r;
  };
  expect_throw(p, o, "a relaxation reported a feasible solution with objective inf; expected a finite number");
  p.relax = [](const BinaryFixings&, const Relaxation*, const RelaxationContext&) {
    Relaxation r;
    r.status = Relaxation::Status::kSolved;
    r.binaries = VectorXd::Constant(3, 0.5);
    return r;
  };
  expect_throw(p, o, "a relaxation returned 3 binaries; expected 2");
  p.relax = [](const BinaryFixings&, const Relaxation*, const RelaxationContext&) {
    Relaxation r;
    r.status = Relaxation::Status::kSolved;
    r.binaries = VectorXd::Constant(2, 0.5);
    return r;
  };
  p.branch = [](const BinaryFixings& f, const Relaxation&) {
    return std::vector<BinaryFixings>{f};
  };
  expect_throw(p, o, "a branching rule returned a child that fixes no new binary");
  p.branch = [](const BinaryFixings&, const Relaxation&) {
    return std::vector<BinaryFixings>{BinaryFixings{1, -1, -1}};
  };
  expect_throw(p, o, "a branching rule returned a child with 3 fixings; expected 2");
  p.branch = [](const BinaryFixings& f, const Relaxation&) {
    BinaryFixings c = f;
    if (c[0] < 0) {
      c[0] = 1;
    } else {
      c[0] = 1 - c[0];
      c[1] = 1;
    }
    return std::vector<BinaryFixings>{c};
  };
  expect_throw(p, o, "a branching rule returned a child that changes fixed binary 0");
}

}  // namespace
}  // namespace clutterfly::optimization
