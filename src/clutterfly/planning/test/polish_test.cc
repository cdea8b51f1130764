#include "clutterfly/planning/polish.h"

#include <cmath>
#include <stdexcept>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/planning/chain_program.h"
#include "clutterfly/planning/dynamic_limits.h"
#include "clutterfly/planning/interval_sos.h"
#ifdef CLUTTERFLY_HAVE_DSDP
#include "dsdp_oracle.h"
#endif
#include "oracles.h"

namespace clutterfly::planning {
namespace {

using ::testing::HasSubstr;
using testing::At;
using testing::Box;

/** L-shaped corridor: the minimum-snap chain through the corners leaves the 0.2 m tubes. */
struct Corridor {
  ChainSpec spec;
  std::vector<geometry::HPolytope> regions;
};

Corridor MakeCorridor(int degree) {
  Corridor c;
  c.spec.degree = degree;
  c.spec.continuity_order = degree - 1;
  c.spec.cost_derivative = std::min(degree, 4);
  if (degree >= 5) {
    // Two pieces per leg, corners fixed: 3 free coefficients per axis.
    c.spec.num_pieces = 6;
    c.spec.constraints = {At(0, {0, 0, 0}), At(2, {1, 0, 0}), At(4, {1, 1, 0}), At(6, {2, 1, 0})};
    const auto a = Box({-0.05, -0.05, -0.05}, {1.05, 0.05, 0.05});
    const auto b = Box({0.95, -0.05, -0.05}, {1.05, 1.05, 0.05});
    const auto cc = Box({0.95, 0.95, -0.05}, {2.05, 1.05, 0.05});
    c.regions = {a, a, b, b, cc, cc};
  } else {
    // A cubic C2 chain has N+3 coefficients per axis: start and goal only (the paper's MISOCP).
    c.spec.num_pieces = 7;
    c.spec.constraints = {At(0, {0, 0, 0}), At(7, {2, 1, 0})};
    const auto a = Box({-0.3, -0.3, -0.3}, {1.3, 0.3, 0.3});
    const auto b = Box({0.7, -0.3, -0.3}, {1.3, 1.3, 0.3});
    const auto cc = Box({0.7, 0.7, -0.3}, {2.3, 1.3, 0.3});
    c.regions = {a, a, b, b, b, cc, cc};
  }
  return c;
}

std::vector<geometry::HPolytope> LooseBoxes(int n) {
  return std::vector<geometry::HPolytope>(static_cast<size_t>(n),
                                          Box({-100, -100, -100}, {100, 100, 100}));
}

double MaxDifference(const std::vector<Eigen::MatrixXd>& a, const std::vector<Eigen::MatrixXd>& b) {
  double m = 0.0;
  for (size_t j = 0; j < a.size(); ++j) m = std::max(m, (a[j] - b[j]).cwiseAbs().maxCoeff());
  return m;
}

TEST(PolishTest, LooseRegionsGiveUnconstrainedMinimumSnap) {
  for (int degree : {3, 5}) {
    Corridor c = MakeCorridor(degree);
    const auto kkt = testing::SolveChainKkt(c.spec);
    ASSERT_TRUE(kkt.solved);
    for (int variant = 0; variant < 4; ++variant) {
      const bool lazy = variant % 2 == 0;
      PolishOptions o;
      o.lazy_faces = lazy;
      o.solver = variant < 2 ? optimization::SdpSolver::kCsdp : optimization::SdpSolver::kNative;
      const PolishResult r = SolveSosPolish(c.spec, LooseBoxes(c.spec.num_pieces), o);
      ASSERT_EQ(r.status, SolveStatus::kOptimal) << r.message;
      // IPM tolerance 1e-8 relative on the cost; control points are O(1) metres.
      EXPECT_NEAR(r.cost, kkt.cost, 1e-6 * kkt.cost) << "degree " << degree << " lazy " << lazy;
      EXPECT_LT(MaxDifference(r.control_points, kkt.control_points), 1e-4);
      EXPECT_GT(r.min_face_slack, 90.0);
      EXPECT_EQ(r.faces_total, 6 * c.spec.num_pieces);
      EXPECT_EQ(r.faces_in_sdp, lazy ? 0 : 6 * c.spec.num_pieces);
      if (!lazy) {
        EXPECT_GT(r.min_gram_eigenvalue, 0.0);
      }
    }
  }
}

class PolishSolverTest : public ::testing::TestWithParam<optimization::SdpSolver> {};

TEST_P(PolishSolverTest, ActiveContainmentMatchesActiveSetKkt) {
  for (int degree : {3, 5}) {
    Corridor c = MakeCorridor(degree);
    const auto free_kkt = testing::SolveChainKkt(c.spec);
    PolishOptions o;
    o.solver = GetParam();
    const PolishResult r = SolveSosPolish(c.spec, c.regions, o);
    ASSERT_EQ(r.status, SolveStatus::kOptimal) << r.message;
    EXPECT_GT(r.cost, free_kkt.cost * (1.0 + 1e-3));  // containment is active
    // (a) Containment holds exactly and on dense samples, with the margin.
    EXPECT_GE(r.min_face_slack, o.margin - 1e-8);
    std::vector<testing::PointConstraint> active;
    const int N = c.spec.num_pieces;
    for (int j = 0; j < N; ++j) {
      const auto& reg = c.regions[j];
      for (int l = 0; l < reg.num_faces(); ++l) {
        const Eigen::Vector3d a = reg.A().row(l).transpose();
        const double b = reg.b()(l);
        EXPECT_GE(testing::SampledSlack(r.control_points[j], a, b), o.margin - 1e-8);
        EXPECT_NEAR(FaceSlack(r.control_points[j], a, b),
                    std::min(testing::SampledSlack(r.control_points[j], a, b), 1e9), 1e-6);
        for (const auto& [s, v] : testing::LowSlackPoints(r.control_points[j], a, b, o.margin + 1e-5)) {
          active.push_back({j, s, a, b - o.margin});
        }
      }
    }
    ASSERT_FALSE(active.empty());
    // (b) The equality-constrained QP on the touching points (independent basis and solver):
    // with nonnegative multipliers and feasible for every face, it is the exact optimum.
    const auto kkt = testing::SolveChainKkt(c.spec, active);
    ASSERT_TRUE(kkt.solved);
    EXPECT_GE(kkt.point_multipliers.minCoeff(), -1e-6);
    double kkt_slack = 1e9;
    for (int j = 0; j < N; ++j) kkt_slack = std::min(kkt_slack, MinFaceSlack(kkt.control_points[j], c.regions[j]));
    EXPECT_GE(kkt_slack, o.margin - 1e-6);
    EXPECT_NEAR(r.cost, kkt.cost, 1e-5 * kkt.cost) << "degree " << degree;
    EXPECT_LT(MaxDifference(r.control_points, kkt.control_points), 1e-3);
    // Gram blocks are recomputed from y; CSDP leaves a relative dual infeasibility of 1e-8.
    EXPECT_GE(r.min_gram_eigenvalue, -1e-7);
    // Lazy and all-faces formulations agree.
    o.lazy_faces = false;
    const PolishResult full = SolveSosPolish(c.spec, c.regions, o);
    ASSERT_EQ(full.status, SolveStatus::kOptimal) << full.message;
    EXPECT_NEAR(full.cost, r.cost, 1e-6 * r.cost);
    EXPECT_LT(MaxDifference(full.control_points, r.control_points), 1e-4);
    EXPECT_EQ(full.faces_in_sdp, full.faces_total);
    EXPECT_LT(r.faces_in_sdp, r.faces_total);
  }
}

TEST_P(PolishSolverTest, HintChangesTheRoundsNotTheAnswer) {
  for (int degree : {3, 5}) {
    Corridor c = MakeCorridor(degree);
    PolishOptions o;
    o.solver = GetParam();
    const PolishResult plain = SolveSosPolish(c.spec, c.regions, o);
    ASSERT_EQ(plain.status, SolveStatus::kOptimal) << plain.message;
    // Hints: the answer itself (one round), a straight chain far from it (its faces are not
    // the active ones) and the answer raised to degree + 2 (a hint of another degree).
    std::vector<std::vector<Eigen::MatrixXd>> hints;
    hints.push_back(plain.control_points);
    std::vector<Eigen::MatrixXd> straight;
    const int N = c.spec.num_pieces;
    for (int j = 0; j < N; ++j) {
      Eigen::MatrixXd p(degree + 1, 3);
      for (int i = 0; i <= degree; ++i) {
        const double s = (j + static_cast<double>(i) / degree) / N;
        p.row(i) << 2.0 * s, 1.0 * s, 0.0;
      }
      straight.push_back(p);
    }
    hints.push_back(straight);
    std::vector<Eigen::MatrixXd> raised;
    for (const Eigen::MatrixXd& p : plain.control_points) {
      Eigen::MatrixXd q = p;
      for (int e = 0; e < 2; ++e) {  // degree elevation: q_i = i/(m+1) q_{i-1} + (1 - i/(m+1)) q_i
        const int m = static_cast<int>(q.rows()) - 1;
        Eigen::MatrixXd up(m + 2, 3);
        up.row(0) = q.row(0);
        up.row(m + 1) = q.row(m);
        for (int i = 1; i <= m; ++i) {
          const double t = static_cast<double>(i) / (m + 1);
          up.row(i) = t * q.row(i - 1) + (1.0 - t) * q.row(i);
        }
        q = up;
      }
      raised.push_back(q);
    }
    hints.push_back(raised);
    for (size_t h = 0; h < hints.size(); ++h) {
      o.hint = hints[h];
      const PolishResult r = SolveSosPolish(c.spec, c.regions, o);
      ASSERT_EQ(r.status, SolveStatus::kOptimal) << "hint " << h << ": " << r.message;
      EXPECT_NEAR(r.cost, plain.cost, 1e-6 * plain.cost) << "degree " << degree << " hint " << h;
      EXPECT_LT(MaxDifference(r.control_points, plain.control_points), 1e-4) << "hint " << h;
      EXPECT_GE(r.min_face_slack, 0.9 * o.margin);  // CSDP: 0.986 margin on one hint
      if (h != 1) {
        EXPECT_EQ(r.sdp_solves, 1) << "degree " << degree << " hint " << h;
      }
    }
    EXPECT_GT(plain.sdp_solves, 1);
    o.hint = std::vector<Eigen::MatrixXd>(2, plain.control_points[0]);
    EXPECT_THROW((void)SolveSosPolish(c.spec, c.regions, o), std::invalid_argument);
  }
}

TEST(PolishTest, SameProgramSolvedByDsdp) {
#ifndef CLUTTERFLY_HAVE_DSDP
  GTEST_SKIP() << "DSDP (libdsdp-dev) not found at configure time";
#else
  Corridor c = MakeCorridor(5);
  ChainProgram chain(c.spec, "test");
  IntervalSosBasis basis(5);
  optimization::SdpProblem problem;
  chain.AddTo(&problem);
  constexpr double kMargin = 1e-6;
  for (int j = 0; j < c.spec.num_pieces; ++j) {
    for (int l = 0; l < c.regions[j].num_faces(); ++l) {
      AddIntervalNonnegativity(&problem, basis,
                               chain.FaceCoefficients(j, c.regions[j].A().row(l).transpose(),
                                                      c.regions[j].b()(l) - kMargin));
    }
  }
  const optimization::SdpSolution csdp = problem.Solve();
  ASSERT_EQ(csdp.status, optimization::SdpStatus::kOptimal);
  optimization::ReducedSdp reduced;
  ASSERT_EQ(problem.Reduce(&reduced), optimization::SdpStatus::kOptimal);
  Eigen::VectorXd x;
  double dsdp_objective = 0.0;
  ASSERT_TRUE(testing::SolveWithDsdp(reduced, &x, &dsdp_objective));
  // DSDP's gap tolerance 1e-9 relative; both near 1e-8 of a cost O(100).
  EXPECT_NEAR(dsdp_objective, csdp.objective, 1e-5 * std::abs(csdp.objective));
  Eigen::VectorXd y(problem.num_variables());
  for (int v = 0; v < problem.num_variables(); ++v) y(v) = reduced.expansion[v].Evaluate(x);
  EXPECT_LT(MaxDifference(chain.ControlPoints(y), chain.ControlPoints(csdp.y)), 1e-3);
  // And the module's polish returns the same chain.
  PolishOptions o;
  o.margin = kMargin;
  o.lazy_faces = false;
  const PolishResult r = SolveSosPolish(c.spec, c.regions, o);
  EXPECT_NEAR(r.cost, chain.Cost(chain.ControlPoints(csdp.y)), 1e-6 * r.cost);
#endif
}

TEST_P(PolishSolverTest, StartOutsideItsRegionIsInfeasible) {
  Corridor c = MakeCorridor(5);
  c.spec.constraints[0].position = {-0.5, 0, 0};
  for (bool lazy : {true, false}) {
    PolishOptions o;
    o.lazy_faces = lazy;
    o.solver = GetParam();
    const PolishResult r = SolveSosPolish(c.spec, c.regions, o);
    EXPECT_EQ(r.status, SolveStatus::kInfeasible) << r.message;
  }
}

INSTANTIATE_TEST_SUITE_P(Solvers, PolishSolverTest,
                         ::testing::Values(optimization::SdpSolver::kCsdp, optimization::SdpSolver::kNative),
                         [](const auto& info) {
                           return info.param == optimization::SdpSolver::kCsdp ? std::string("Csdp")
                                                                 : std::string("Native");
                         });

TEST(PolishTest, WaypointVelocityIsImposed) {
  Corridor c = MakeCorridor(5);
  c.spec.constraints[1].velocity = Eigen::Vector3d(0.5, 0.5, 0.0);  // breakpoint 2
  const PolishResult r = SolveSosPolish(c.spec, LooseBoxes(c.spec.num_pieces));
  ASSERT_EQ(r.status, SolveStatus::kOptimal) << r.message;
  const Eigen::MatrixXd& P0 = r.control_points[1];
  const Eigen::MatrixXd& P1 = r.control_points[2];
  const Eigen::Vector3d v_end = 5.0 * (P0.row(5) - P0.row(4)).transpose();
  const Eigen::Vector3d v_start = 5.0 * (P1.row(1) - P1.row(0)).transpose();
  EXPECT_LT((v_end - Eigen::Vector3d(0.5, 0.5, 0.0)).norm(), 1e-5);
  EXPECT_LT((v_start - v_end).norm(), 1e-6);
  const auto kkt = testing::SolveChainKkt(c.spec);
  ASSERT_TRUE(kkt.solved);
  EXPECT_NEAR(r.cost, kkt.cost, 1e-6 * kkt.cost);
}

trajectory::PiecewisePolynomial Timed(const std::vector<double>& durations,
                                      const std::vector<Eigen::MatrixXd>& control_points) {
  return trajectory::PiecewisePolynomial(durations, control_points);
}

TEST(PolishTest, UniformDurationsScaleTheUnitChain) {
  // With every piece c seconds long and rest-to-rest position constraints only, the optimum is
  // the unit-time chain (same control points) with cost c^(1-2k) times the unit cost.
  Corridor c = MakeCorridor(5);
  const PolishResult unit = SolveSosPolish(c.spec, c.regions);
  ASSERT_EQ(unit.status, SolveStatus::kOptimal) << unit.message;
  for (double T : {0.5, 2.0}) {
    ChainSpec timed = c.spec;
    timed.durations.assign(6, T);
    const PolishResult r = SolveSosPolish(timed, c.regions);
    ASSERT_EQ(r.status, SolveStatus::kOptimal) << r.message;
    // IPM tolerance 1e-8 relative on the cost; the control points agree to its square root.
    EXPECT_NEAR(r.cost, unit.cost * std::pow(T, -7), 1e-6 * r.cost) << T;
    EXPECT_LT(MaxDifference(r.control_points, unit.control_points), 1e-4) << T;
  }
}

TEST(PolishTest, DurationsGiveAChainContinuousInPhysicalTime) {
  Corridor c = MakeCorridor(5);
  c.spec.durations = {0.4, 0.7, 1.3, 0.5, 0.9, 2.0};
  c.spec.constraints[1].velocity = Eigen::Vector3d(0.3, 0.2, 0.0);  // m/s at breakpoint 2
  const PolishResult r = SolveSosPolish(c.spec, c.regions);
  ASSERT_EQ(r.status, SolveStatus::kOptimal) << r.message;
  const trajectory::PiecewisePolynomial traj = Timed(c.spec.durations, r.control_points);
  // Each derivative in its own units; the jumps are round-off of the basis (exact by construction).
  EXPECT_LT(traj.ContinuityError(4), 1e-6);
  EXPECT_LT((traj.Position(0.4 + 0.7, 1) - Eigen::Vector3d(0.3, 0.2, 0.0)).norm(), 1e-6);
  EXPECT_LT(traj.Position(0.0, 1).norm(), 1e-9);
  EXPECT_LT(traj.Position(traj.total_duration(), 2).norm(), 1e-6);
  // The reported cost is the physical-time snap integral: sampled independently.
  double sampled = 0.0;
  const int M = 4000;
  for (int j = 0; j < 6; ++j) {
    const double T = c.spec.durations[j];
    for (int i = 0; i < M; ++i) {
      const double s = (i + 0.5) / M;
      sampled += traj.EvaluatePiece(j, s, 4).squaredNorm() * T / M;
    }
  }
  EXPECT_NEAR(r.cost, sampled, 1e-4 * sampled);  // midpoint rule, M = 4000
}

/** Extremes over the derivative control points in physical time of a chain (what
ChainProgram::AddDynamicLimits constrains): speed, acceleration, thrust, thrust floor, tilt. */
struct ControlPointExtremes {
  double speed{0}, acceleration{0}, thrust{0}, floor{1e300}, tilt{0};
};

ControlPointExtremes Extremes(const std::vector<double>& durations,
                              const std::vector<Eigen::MatrixXd>& control_points, double g) {
  ControlPointExtremes e;
  for (size_t j = 0; j < control_points.size(); ++j) {
    const Eigen::MatrixXd& P = control_points[j];
    const int d = static_cast<int>(P.rows()) - 1;
    const double T = durations[j];
    const Eigen::MatrixXd V = d / T * trajectory::ForwardDifferenceMatrix(d, 1) * P;
    const Eigen::MatrixXd A = d * (d - 1) / (T * T) * trajectory::ForwardDifferenceMatrix(d, 2) * P;
    e.speed = std::max(e.speed, V.rowwise().norm().maxCoeff());
    e.acceleration = std::max(e.acceleration, A.rowwise().norm().maxCoeff());
    for (int i = 0; i < A.rows(); ++i) {
      const Eigen::Vector3d f = A.row(i).transpose() + Eigen::Vector3d(0, 0, g);
      e.thrust = std::max(e.thrust, f.norm());
      e.floor = std::min(e.floor, f.z());
      e.tilt = std::max(e.tilt, std::atan2(f.head<2>().norm(), f.z()));
    }
  }
  return e;
}

TEST(PolishTest, DynamicLimitsHoldForAllTime) {
  // Each limit below what the free chain's control points reach (so that the constraint is
  // active), alone and all together; ProveDynamicLimits must then find the chain within them.
  // (The control points bound the curve loosely: limits below the free chain's true extremes
  // are infeasible at these durations, ImpossibleLimitIsInfeasible.)
  // Six pieces through waypoints in 3-D (climbing and sinking, so that the thrust floor
  // matters), the regions the corridor's boxes grown large.
  Corridor c;
  c.spec.num_pieces = 6;
  c.spec.constraints = {At(0, {0, 0, 0}), At(2, {1, 0, 0.5}), At(4, {1, 1, 1}), At(6, {0, 1, 0})};
  c.spec.durations = {1.0, 1.2, 0.9, 1.1, 1.0, 1.3};
  c.regions = LooseBoxes(6);
  const double g = DynamicLimits{}.gravity;
  const PolishResult free_chain = SolveSosPolish(c.spec, c.regions);
  ASSERT_EQ(free_chain.status, SolveStatus::kOptimal) << free_chain.message;
  const ControlPointExtremes x = Extremes(c.spec.durations, free_chain.control_points, g);
  constexpr double kFraction = 0.95;
  std::vector<DynamicLimits> cases(6);
  cases[0].max_speed = kFraction * x.speed;
  cases[1].max_acceleration = kFraction * x.acceleration;
  cases[2].max_thrust = g + kFraction * (x.thrust - g);
  cases[3].min_thrust = g - kFraction * (g - x.floor);
  cases[4].max_tilt = kFraction * x.tilt;
  cases[5] = cases[0];
  cases[5].max_acceleration = cases[1].max_acceleration;
  cases[5].max_thrust = cases[2].max_thrust;
  cases[5].min_thrust = cases[3].min_thrust;
  cases[5].max_tilt = cases[4].max_tilt;
  for (size_t i = 0; i < cases.size(); ++i) {
    for (optimization::SdpSolver solver : {optimization::SdpSolver::kNative, optimization::SdpSolver::kCsdp}) {
      PolishOptions o;
      o.limits = cases[i];
      o.solver = solver;
      const PolishResult r = SolveSosPolish(c.spec, c.regions, o);
      ASSERT_EQ(r.status, SolveStatus::kOptimal) << i << ": " << r.message;
      const DynamicLimitsReport report =
          ProveDynamicLimits(Timed(c.spec.durations, r.control_points), cases[i]);
      EXPECT_TRUE(report.within) << i << ": " << report.summary;
      EXPECT_GT(r.cost, free_chain.cost * (1 + 1e-6)) << i;  // the limit is active
      EXPECT_GE(r.min_face_slack, 0.0);
    }
  }
}

TEST(PolishTest, ImpossibleLimitIsInfeasible) {
  // 2 m along x in 1 s from rest to rest: the mean speed alone is 2 m/s.
  ChainSpec spec;
  spec.num_pieces = 1;
  spec.constraints = {At(0, {0, 0, 0}), At(1, {2, 0, 0})};
  spec.durations = {1.0};
  PolishOptions o;
  o.limits.max_speed = 1.5;
  const PolishResult r = SolveSosPolish(spec, LooseBoxes(1), o);
  EXPECT_EQ(r.status, SolveStatus::kInfeasible) << r.message;
}

TEST(PolishTest, ThrowsOnBadInput) {
  Corridor c = MakeCorridor(5);
  auto with = [&](auto change) {
    ChainSpec s = c.spec;
    change(s);
    return s;
  };
  auto expect_throw = [&](const ChainSpec& s, const std::vector<geometry::HPolytope>& regions,
                          const PolishOptions& o, const std::string& text) {
    EXPECT_THAT([&] { (void)SolveSosPolish(s, regions, o); },
                ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr(text)));
  };
  const PolishOptions o;
  expect_throw(c.spec, LooseBoxes(2), o, "regions.size() must equal spec.num_pieces = 6, got 2");
  expect_throw(with([](ChainSpec& s) { s.num_pieces = 0; }), {}, o, "spec.num_pieces must be >= 1, got 0");
  expect_throw(with([](ChainSpec& s) { s.degree = 12; }), c.regions, o, "spec.degree must be in [1, 11], got 12");
  expect_throw(with([](ChainSpec& s) { s.continuity_order = 5; }), c.regions, o,
               "spec.continuity_order must be in [0, degree-1] = [0, 4], got 5");
  expect_throw(with([](ChainSpec& s) { s.cost_derivative = 6; }), c.regions, o,
               "spec.cost_derivative must be in [0, degree] = [0, 5], got 6");
  expect_throw(with([](ChainSpec& s) { s.constraints[1].breakpoint = 7; }), c.regions, o,
               "spec.constraints[1].breakpoint must be in [0, num_pieces] = [0, 6], got 7");
  expect_throw(with([](ChainSpec& s) { s.constraints[2].breakpoint = 2; }), c.regions, o,
               "breakpoint 2 is constrained twice");
  expect_throw(with([](ChainSpec& s) { s.constraints[0].position.x() = NAN; }), c.regions, o,
               "spec.constraints[0].position is not finite");
  expect_throw(with([](ChainSpec& s) { s.constraints[0].velocity = Eigen::Vector3d(INFINITY, 0, 0); }),
               c.regions, o, "spec.constraints[0].velocity is not finite");
  expect_throw(with([](ChainSpec& s) { s.constraints[0].acceleration = Eigen::Vector3d(NAN, 0, 0); }),
               c.regions, o, "spec.constraints[0].acceleration is not finite");
  PolishOptions bad;
  bad.margin = -1.0;
  expect_throw(c.spec, c.regions, bad, "options.margin must be >= 0");
  bad = PolishOptions();
  bad.relative_gap = 0.0;
  expect_throw(c.spec, c.regions, bad, "options.relative_gap must be positive");
  bad = PolishOptions();
  bad.limit_margin = 1.0;
  expect_throw(c.spec, c.regions, bad, "options.limit_margin must be in [0, 1), got 1");
  bad = PolishOptions();
  bad.limits.max_speed = -1.0;
  expect_throw(c.spec, c.regions, bad, "max_speed");
  expect_throw(with([](ChainSpec& s) { s.durations = {1.0, 1.0}; }), c.regions, o,
               "spec.durations must be empty or have num_pieces = 6 entries, got 2");
  expect_throw(with([](ChainSpec& s) { s.durations = {1, 1, 1, 0, 1, 1}; }), c.regions, o,
               "spec.durations[3] must be positive and finite (seconds), got 0");
}

TEST(PolishTest, ChainMustComeFirst) {
  Corridor c = MakeCorridor(5);
  ChainProgram chain(c.spec, "test");
  optimization::SdpProblem p;
  p.AddVariables(1);
  EXPECT_THAT([&] { chain.AddTo(&p); },
              ::testing::ThrowsMessage<std::logic_error>(HasSubstr("the problem must be empty")));
}

TEST(PolishTest, StatusNames) {
  EXPECT_EQ(ToString(SolveStatus::kOptimal), "optimal");
  EXPECT_EQ(ToString(SolveStatus::kFeasible), "feasible");
  EXPECT_EQ(ToString(SolveStatus::kInfeasible), "infeasible");
  EXPECT_EQ(ToString(SolveStatus::kTimeLimit), "time limit");
  EXPECT_EQ(ToString(SolveStatus::kNumericalError), "numerical error");
}

}  // namespace
}  // namespace clutterfly::planning
