#include "clutterfly/planning/assignment.h"

#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "clutterfly/planning/test/box_world.h"
#include "clutterfly/trajectory/piecewise_polynomial.h"

namespace clutterfly::planning {
namespace {

using optimization::BranchAndBoundResult;
using optimization::QpStatus;
constexpr double kInf = std::numeric_limits<double>::infinity();

planning::ChainSpec RestToRest(int pieces, int degree, const Eigen::Vector3d& a,
                          const Eigen::Vector3d& b) {
  planning::ChainSpec s;
  s.num_pieces = pieces;
  s.degree = degree;
  s.continuity_order = degree - 1;
  s.cost_derivative = std::min(degree, 4);
  planning::BreakpointConstraint c0, c1;
  c0.breakpoint = 0;
  c0.position = a;
  c1.breakpoint = pieces;
  c1.position = b;
  s.constraints = {c0, c1};
  return s;
}

AssignmentProblem FromWorld(const testing::BoxWorld& w, int extra_pieces, int degree) {
  const PieceLayout layout =
      LayOutPieces(w.regions, w.graph, w.start, {}, w.goal, 1e-6, 0, extra_pieces);
  EXPECT_EQ(layout.disconnection, Disconnection::kNone) << layout.message;
  AssignmentProblem p;
  p.spec = RestToRest(layout.num_pieces, degree, w.start, w.goal);
  p.regions = w.regions;
  p.graph = w.graph;
  p.candidates = layout.candidates;
  return p;
}

/** Every chain of candidate regions with consecutive regions adjacent, each solved as a QP. */
double BruteForce(const AssignmentProblem& p, std::vector<int>* best_chain, int* count) {
  const int N = p.spec.num_pieces;
  std::vector<int> chain(N);
  double best = kInf;
  *count = 0;
  std::function<void(int)> rec = [&](int j) {
    if (j == N) {
      ++*count;
      const FixedAssignmentResult f = SolveFixedAssignment(p, chain);
      if (f.status == QpStatus::kOptimal && f.cost < best) {
        best = f.cost;
        *best_chain = chain;
      }
      return;
    }
    for (int r : p.candidates[j]) {
      if (j > 0 && !p.graph.Adjacent(chain[j - 1], r)) continue;
      chain[j] = r;
      rec(j + 1);
    }
  };
  rec(0);
  return best;
}

class BranchingTest : public ::testing::TestWithParam<AssignmentBranching> {};

TEST_P(BranchingTest, BranchAndBoundEqualsBruteForceOnRandomMazes) {
  std::mt19937 rng(7);
  int compared = 0;
  for (int trial = 0; trial < 12; ++trial) {
    const testing::BoxWorld w = testing::RandomMaze(rng, 2 + trial % 2, 3, 0.75);
    const AssignmentProblem p = FromWorld(w, 1, 5);
    std::vector<int> chain;
    int count = 0;
    const double brute = BruteForce(p, &chain, &count);
    AssignmentOptions o;
    o.relative_gap = 1e-7;
    o.branching = GetParam();
    const AssignmentResult r = SolveAssignment(p, o);
    SCOPED_TRACE("trial " + std::to_string(trial) + ", " + std::to_string(count) + " chains");
    if (!std::isfinite(brute)) {
      EXPECT_EQ(r.status, BranchAndBoundResult::Status::kInfeasible);
      continue;
    }
    ASSERT_EQ(r.status, BranchAndBoundResult::Status::kOptimal)
        << "cost " << r.cost << " brute " << brute << " lb " << r.lower_bound << " nodes "
        << r.nodes << " failed " << r.failed_nodes;
    constexpr double kTol = 1e-6;  // relative: QP tolerances
    EXPECT_NEAR(r.cost, brute, kTol * brute);
    EXPECT_LE(r.lower_bound, r.cost * (1 + 1e-9));
    EXPECT_GE(r.lower_bound, brute * (1 - 1e-6));
    EXPECT_LE(r.root_bound, brute * (1 + 1e-8));
    // Two threads solve the children at once and file them in order: the same search.
    o.num_threads = 2;
    const AssignmentResult two = SolveAssignment(p, o);
    EXPECT_EQ(two.assignment, r.assignment);
    EXPECT_EQ(two.nodes, r.nodes);
    EXPECT_EQ(two.cost, r.cost);
    EXPECT_EQ(two.qp_iterations, r.qp_iterations);
    ++compared;
  }
  EXPECT_GE(compared, 9);
}

INSTANTIATE_TEST_SUITE_P(Rules, BranchingTest,
                         ::testing::Values(AssignmentBranching::kSpread,
                                           AssignmentBranching::kMostAmbiguous),
                         [](const ::testing::TestParamInfo<AssignmentBranching>& info) {
                           return info.param == AssignmentBranching::kSpread
                                      ? std::string("Spread")
                                      : std::string("MostAmbiguous");
                         });

TEST(AssignmentTest, WindowedPassKeepsTheOptimumAndProvesOnlyWhatBruteForceFinds) {
  // The windowed consistency pass (forced on these short chains) against enumeration of every
  // chain: the same status, the same optimum (a region wrongly removed would raise it), the
  // windows' bound below the optimum, with 0 and 1 extra pieces.
  std::mt19937 rng(11);
  int compared = 0;
  for (int trial = 0; trial < 16; ++trial) {
    const testing::BoxWorld w = testing::RandomMaze(rng, 2 + trial % 3, 3, 0.75);
    const AssignmentProblem p = FromWorld(w, trial % 2, 5);
    if (p.spec.num_pieces < 3) continue;
    std::vector<int> chain;
    int count = 0;
    const double brute = BruteForce(p, &chain, &count);
    for (int width : {3, 5}) {
      AssignmentOptions o;
      o.relative_gap = 1e-7;
      o.window_pieces = width;
      o.window_min_pieces = 1;
      o.window_budget_per_piece = 1000;
      const AssignmentResult r = SolveAssignment(p, o);
      SCOPED_TRACE("trial " + std::to_string(trial) + ", width " + std::to_string(width) + ", " +
                   std::to_string(p.spec.num_pieces) + " pieces, " + std::to_string(count) +
                   " chains");
      EXPECT_GT(r.window_qps + r.window_resting, 0);
      if (!std::isfinite(brute)) {
        EXPECT_EQ(r.status, BranchAndBoundResult::Status::kInfeasible);
        continue;
      }
      ASSERT_EQ(r.status, BranchAndBoundResult::Status::kOptimal)
          << "cost " << r.cost << " brute " << brute << " lb " << r.lower_bound;
      EXPECT_NEAR(r.cost, brute, 1e-6 * brute);
      EXPECT_GE(r.lower_bound, brute * (1 - 1e-6));
      EXPECT_LE(r.lower_bound, r.cost * (1 + 1e-9));
      EXPECT_LE(r.window_bound, brute * (1 + 1e-7));
      EXPECT_LE(r.root_bound, brute * (1 + 1e-7));
      // Two threads solve the tuples at once, each into its own slot: the same pass and search.
      o.num_threads = 2;
      const AssignmentResult two = SolveAssignment(p, o);
      EXPECT_EQ(two.assignment, r.assignment);
      EXPECT_EQ(two.nodes, r.nodes);
      EXPECT_EQ(two.cost, r.cost);
      EXPECT_EQ(two.window_removed, r.window_removed);
      EXPECT_EQ(two.qp_iterations, r.qp_iterations);
      ++compared;
    }
  }
  EXPECT_GE(compared, 8);
}

TEST(AssignmentTest, WindowedPassProvesTooFewPiecesOnAZigzagWithoutASearch) {
  // A zigzag of thin corridors: with too few pieces a rest-to-rest quintic cannot turn its
  // corners inside them. Against enumeration of every chain, for 0 to 3 extra pieces: the same
  // status and optimum; at least one count is proven infeasible by the windows alone (no node).
  std::vector<Eigen::AlignedBox3d> boxes;
  constexpr double kLength = 2.2, kWidth = 0.2;
  for (int k = 0; k < 3; ++k) {
    const double x = (k + 1) / 2 * (kLength - kWidth), y = k / 2 * (kLength - kWidth);
    if (k % 2 == 0) {
      boxes.emplace_back(Eigen::Vector3d(x, y, 0), Eigen::Vector3d(x + kLength, y + kWidth, 0.2));
    } else {
      boxes.emplace_back(Eigen::Vector3d(x, y, 0), Eigen::Vector3d(x + kWidth, y + kLength, 0.2));
    }
  }
  const Eigen::Vector3d goal = boxes.back().max() - Eigen::Vector3d(0.05, kWidth / 2, 0.1);
  const testing::BoxWorld w =
      testing::MakeBoxWorld(boxes, Eigen::Vector3d(0.05, kWidth / 2, 0.1), goal);
  int proven = 0, feasible = 0;
  for (int extra = 0; extra <= 3; ++extra) {
    const AssignmentProblem p = FromWorld(w, extra, 5);
    std::vector<int> chain;
    int count = 0;
    const double brute = BruteForce(p, &chain, &count);
    AssignmentOptions o;
    o.relative_gap = 1e-7;
    o.window_pieces = 5;
    o.window_min_pieces = 1;
    o.window_budget_per_piece = 1000;
    const AssignmentResult r = SolveAssignment(p, o);
    SCOPED_TRACE(std::to_string(extra) + " extra pieces, " + std::to_string(count) + " chains");
    if (!std::isfinite(brute)) {
      EXPECT_EQ(r.status, BranchAndBoundResult::Status::kInfeasible);
      proven += r.nodes == 0;
      continue;
    }
    ++feasible;
    ASSERT_EQ(r.status, BranchAndBoundResult::Status::kOptimal);
    EXPECT_NEAR(r.cost, brute, 1e-6 * brute);
    EXPECT_LE(r.window_bound, brute * (1 + 1e-7));
  }
  EXPECT_GE(proven, 1);
  EXPECT_GE(feasible, 1);
}

TEST(AssignmentTest, SolutionIsContainedContinuousAndMeetsBoundaryConditions) {
  std::mt19937 rng(8);
  const testing::BoxWorld w = testing::RandomMaze(rng, 3, 3, 0.7);
  const AssignmentProblem p = FromWorld(w, 1, 5);
  AssignmentOptions o;
  o.margin = 1e-3;
  const AssignmentResult r = SolveAssignment(p, o);
  ASSERT_TRUE(r.status == BranchAndBoundResult::Status::kOptimal) << ToString(r.status);
  const trajectory::PiecewisePolynomial traj(std::vector<double>(p.spec.num_pieces, 1.0),
                                             r.control_points);
  EXPECT_LE(traj.ContinuityError(4), 1e-6);
  EXPECT_LE((traj.Position(0.0) - w.start).norm(), 1e-7);
  EXPECT_LE((traj.Position(traj.total_duration()) - w.goal).norm(), 1e-7);
  EXPECT_LE(traj.Position(0.0, 1).norm(), 1e-6);
  EXPECT_LE(traj.Position(traj.total_duration(), 2).norm(), 1e-5);
  for (int j = 0; j < p.spec.num_pieces; ++j) {
    const auto& R = p.regions[r.assignment[j]];
    for (int i = 0; i <= 5; ++i) {
      EXPECT_LE(R.MaxViolation(r.control_points[j].row(i).transpose()), -o.margin + 1e-8);
    }
    if (j > 0) {
      EXPECT_TRUE(p.graph.Adjacent(r.assignment[j - 1], r.assignment[j]));
    }
  }
}

TEST(AssignmentTest, RelaxationInsideOneRegionPerPieceClosesTheRoot) {
  // Three overlapping boxes, two of which contain the whole straight line from start to goal:
  // the relaxation's optimum is that line with its weight shared among the boxes (fractional),
  // yet every piece lies inside one box, so the root is already a solution (no branching).
  const testing::BoxWorld w = testing::MakeBoxWorld(
      {Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(4, 1, 1)),
       Eigen::AlignedBox3d(Eigen::Vector3d(0, -0.5, 0), Eigen::Vector3d(4, 1, 1.5)),
       Eigen::AlignedBox3d(Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(3, 2, 1))},
      Eigen::Vector3d(0.5, 0.5, 0.5), Eigen::Vector3d(3.5, 0.5, 0.5));
  AssignmentProblem p;
  p.spec = RestToRest(3, 5, w.start, w.goal);
  p.regions = w.regions;
  p.graph = w.graph;
  p.candidates = {{0, 1, 2}, {0, 1, 2}, {0, 1, 2}};
  std::vector<int> chain;
  int count = 0;
  const double brute = BruteForce(p, &chain, &count);
  ASSERT_TRUE(std::isfinite(brute));
  AssignmentOptions o;
  o.relative_gap = 1e-7;
  o.rounding = false;  // the root must close by itself, not by the heuristic's incumbent
  const AssignmentResult r = SolveAssignment(p, o);
  ASSERT_EQ(r.status, BranchAndBoundResult::Status::kOptimal);
  EXPECT_EQ(r.nodes, 1);
  EXPECT_EQ(r.heuristic_solves, 0);
  EXPECT_NEAR(r.cost, brute, 1e-6 * brute);
  EXPECT_GE(r.lower_bound, brute * (1 - 1e-6));
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i <= 5; ++i) {
      EXPECT_LE(p.regions[r.assignment[j]].MaxViolation(r.control_points[j].row(i).transpose()),
                -o.margin + 1e-8);
    }
  }
}

TEST(AssignmentTest, FixedAssignmentWithNonAdjacentRegionsIsInfeasible) {
  const testing::BoxWorld w = testing::MakeBoxWorld(
      {Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 1, 1)),
       Eigen::AlignedBox3d(Eigen::Vector3d(2, 0, 0), Eigen::Vector3d(3, 1, 1))},
      Eigen::Vector3d(0.5, 0.5, 0.5), Eigen::Vector3d(2.5, 0.5, 0.5));
  AssignmentProblem p;
  p.spec = RestToRest(2, 5, w.start, w.goal);
  p.regions = w.regions;
  p.graph = w.graph;
  p.candidates = {{0}, {1}};
  EXPECT_EQ(SolveFixedAssignment(p, {0, 1}).status, QpStatus::kPrimalInfeasible);
}

TEST(AssignmentTest, TooFewPiecesForTheDynamicsIsInfeasibleNotATimeout) {
  // An L-shaped corridor of two thin boxes: with one piece per box a rest-to-rest quintic
  // spline cannot turn the corner inside the boxes; the relaxation proves it.
  const testing::BoxWorld w = testing::MakeBoxWorld(
      {Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(4, 0.2, 0.2)),
       Eigen::AlignedBox3d(Eigen::Vector3d(3.8, 0, 0), Eigen::Vector3d(4, 4, 0.2))},
      Eigen::Vector3d(0.1, 0.1, 0.1), Eigen::Vector3d(3.9, 3.9, 0.1));
  AssignmentProblem p;
  p.spec = RestToRest(2, 5, w.start, w.goal);
  p.regions = w.regions;
  p.graph = w.graph;
  p.candidates = {{0}, {1}};
  const AssignmentResult r = SolveAssignment(p);
  EXPECT_EQ(r.status, BranchAndBoundResult::Status::kInfeasible);
}

TEST(AssignmentTest, ThrowsOnInconsistentInput) {
  const testing::BoxWorld w = testing::MakeBoxWorld(
      {Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 1, 1))},
      Eigen::Vector3d(0.2, 0.2, 0.2), Eigen::Vector3d(0.8, 0.8, 0.8));
  AssignmentProblem p;
  p.spec = RestToRest(1, 5, w.start, w.goal);
  p.regions = w.regions;
  p.graph = w.graph;
  p.candidates = {{0}};
  auto expect = [&](const AssignmentProblem& q, const std::string& what,
                    const AssignmentOptions& o = {}) {
    try {
      (void)SolveAssignment(q, o);
      ADD_FAILURE() << "no throw: " << what;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  AssignmentProblem q = p;
  q.candidates = {{0}, {0}};
  expect(q, "SolveAssignment: candidates has 2 entries; expected 1 (spec.num_pieces)");
  q = p;
  q.candidates = {{3}};
  expect(q, "candidates[0] holds region 3; expected 0..0");
  q = p;
  q.graph.neighbors.push_back({});
  expect(q, "graph has 2 regions; expected 1 (the size of regions)");
  q = p;
  q.spec.degree = 0;
  expect(q, "spec.degree is 0; expected 1..15");
  q = p;
  q.spec.continuity_order = 5;
  expect(q, "spec.continuity_order is 5; expected 0..4");
  q = p;
  q.spec.cost_derivative = 6;
  expect(q, "spec.cost_derivative is 6; expected 0..5");
  q = p;
  q.spec.num_pieces = 0;
  expect(q, "spec.num_pieces is 0; expected >= 1");
  q = p;
  q.spec.constraints[1].breakpoint = 4;
  expect(q, "spec.constraints has breakpoint 4; expected 0..1");
  AssignmentOptions o;
  o.margin = -1;
  expect(p, "options.margin is -1.000000", o);
  try {
    (void)SolveFixedAssignment(p, {0, 0});
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("assignment has 2 entries; expected 1"),
              std::string::npos);
  }
  try {
    (void)SolveFixedAssignment(p, {2});
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("assignment[0] is 2; expected 0..0"), std::string::npos);
  }
}

}  // namespace
}  // namespace clutterfly::planning
