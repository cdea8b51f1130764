#include "clutterfly/planning/time_allocation.h"

#include <cmath>
#include <functional>
#include <limits>
#include <numeric>
#include <stdexcept>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/planning/certificate.h"
#include "clutterfly/planning/dynamic_limits.h"
#include "clutterfly/planning/polish.h"
#include "clutterfly/trajectory/bernstein.h"
#include "oracles.h"

namespace clutterfly::planning {
namespace {

using ::testing::HasSubstr;
using testing::At;
using testing::Box;

constexpr double kGravity = 9.81;
constexpr double kInfinity = std::numeric_limits<double>::infinity();

ChainSpec OnePiece(int degree, const Eigen::Vector3d& goal) {
  ChainSpec spec;
  spec.num_pieces = 1;
  spec.degree = degree;
  spec.continuity_order = degree - 1;
  spec.cost_derivative = std::min(degree, 4);
  spec.constraints = {At(0, {0, 0, 0}), At(1, goal)};
  return spec;
}

std::vector<geometry::HPolytope> FreeSpace(int n) {
  return std::vector<geometry::HPolytope>(static_cast<size_t>(n), Box({-100, -100, -100}, {100, 100, 100}));
}

double Total(const std::vector<double>& durations) {
  return std::accumulate(durations.begin(), durations.end(), 0.0);
}

/** L-shaped box corridor (0.3 m tubes), two pieces per leg, corners as waypoints. */
struct Corridor {
  ChainSpec spec;
  std::vector<geometry::HPolytope> regions;
  std::vector<int> piece_regions{0, 0, 1, 1, 2, 2};
};

Corridor MakeCorridor() {
  Corridor c;
  c.spec.num_pieces = 6;
  c.spec.constraints = {At(0, {0, 0, 0}), At(2, {1, 0, 0}), At(4, {1, 1, 0}), At(6, {2, 1, 0})};
  c.regions = {Box({-0.15, -0.15, -0.15}, {1.15, 0.15, 0.15}), Box({0.85, -0.15, -0.15}, {1.15, 1.15, 0.15}),
               Box({0.85, 0.85, -0.15}, {2.15, 1.15, 0.15})};
  return c;
}

std::vector<geometry::HPolytope> PieceRegions(const Corridor& c) {
  std::vector<geometry::HPolytope> out;
  for (int r : c.piece_regions) out.push_back(c.regions[r]);
  return out;
}

TEST(TimeAllocationTest, OnePieceSpeedLimitedDurationScalesWithDistance) {
  // Rest to rest under max_speed only, J = sum T (w = 0): the fastest duration. A quintic is
  // fixed by its six end conditions, P = (0, 0, 0, D, D, D), whose velocity control points
  // peak at 5 D / T: T* = 5 D / vmax exactly. For degree 7 the optimum has no closed form, but
  // p -> c p, T -> c T maps feasible chains onto feasible chains: T* is linear in D / vmax.
  const double vmax = 1.5;
  TimeAllocationOptions o;
  o.method = TimeAllocationMethod::kSosCompassSearch;
  o.time_weight = 0.0;
  o.limits.max_speed = vmax;
  // The bisection's relative precision, plus the limit's 1e-6 tightening.
  const double kTol = 2 * o.scale_tolerance;
  for (int degree : {5, 7}) {
    std::vector<double> T;
    for (double D : {1.0, 3.0}) {
      const Eigen::Vector3d goal = D * Eigen::Vector3d(2, -1, 2) / 3.0;
      const TimeAllocationResult r = AllocateTime(OnePiece(degree, goal), FreeSpace(1), o);
      ASSERT_EQ(r.status, SolveStatus::kFeasible) << r.message;
      ASSERT_EQ(r.durations.size(), 1u);
      EXPECT_LE(r.sdp_solves, o.max_sdp_solves + 3) << r.message;
      const trajectory::PiecewisePolynomial traj(r.durations, r.control_points);
      EXPECT_TRUE(ProveDynamicLimits(traj, o.limits).within);
      if (degree == 5) {
        EXPECT_NEAR(r.durations[0], 5 * D / vmax, kTol * 5 * D / vmax);
      }
      T.push_back(r.durations[0]);
    }
    EXPECT_NEAR(T[1] / T[0], 3.0, 3.0 * kTol) << "degree " << degree;
    if (degree == 7) {
      EXPECT_LT(T[0], 5.0 / vmax);  // more freedom than the quintic
    }
  }
}

TEST(TimeAllocationTest, CorridorResultIsWithinLimitsAndCertified) {
  const Corridor c = MakeCorridor();
  TimeAllocationOptions o;
  o.method = TimeAllocationMethod::kSosCompassSearch;
  o.limits.max_speed = 1.0;
  o.limits.max_acceleration = 3.0;
  o.limits.max_thrust = 12.0;
  o.limits.max_tilt = 0.4;
  const TimeAllocationResult r = AllocateTime(c.spec, PieceRegions(c), o);
  ASSERT_EQ(r.status, SolveStatus::kFeasible) << r.message;
  ASSERT_EQ(r.durations.size(), 6u);
  EXPECT_LE(r.sdp_solves, o.max_sdp_solves + 3) << r.message;
  const trajectory::PiecewisePolynomial traj(r.durations, r.control_points);
  const DynamicLimitsReport limits = ProveDynamicLimits(traj, o.limits);
  EXPECT_TRUE(limits.within) << limits.summary;
  const Eigen::AlignedBox3d bounds(Eigen::Vector3d::Constant(-1), Eigen::Vector3d::Constant(3));
  const CertificateReport cert = CertifyTrajectory(traj, c.piece_regions, c.regions, {}, bounds);
  EXPECT_TRUE(cert.certified);
  // The refinement never makes J worse than the common-scale allocation it starts from, and that
  // one is no faster than the fastest feasible common scale.
  ASSERT_EQ(r.scaled_durations.size(), 6u);
  ASSERT_EQ(r.fastest_scaled_durations.size(), 6u);
  EXPECT_LE(r.cost, r.scaled_cost);
  EXPECT_GE(Total(r.scaled_durations), Total(r.fastest_scaled_durations) * (1 - 1e-12));
  // The fastest common scale violates a limit once shortened by more than the bisection's step.
  std::vector<double> faster = r.fastest_scaled_durations;
  for (double& t : faster) t /= 1.0 + 2 * o.scale_tolerance;
  ChainSpec s = c.spec;
  s.durations = faster;
  PolishOptions po;
  po.limits = o.limits;
  EXPECT_EQ(SolveSosPolish(s, PieceRegions(c), po).status, SolveStatus::kInfeasible);
  RecordProperty("sdp_solves", r.sdp_solves);
  RecordProperty("message", r.message);
  std::string durations;
  for (size_t j = 0; j < 6; ++j) {
    durations += std::to_string(r.fastest_scaled_durations[j]) + "/" + std::to_string(r.scaled_durations[j]) +
                 "/" + std::to_string(r.durations[j]) + " ";
  }
  RecordProperty("durations_fastest_scaled_refined", durations);
  RecordProperty("costs_scaled_refined", std::to_string(r.scaled_cost) + " " + std::to_string(r.cost));
}

TEST(TimeAllocationTest, HeavierSnapWeightGivesLongerDurations) {
  const Corridor c = MakeCorridor();
  for (TimeAllocationMethod method :
       {TimeAllocationMethod::kBernsteinDescent, TimeAllocationMethod::kSosCompassSearch}) {
    TimeAllocationOptions o;
    o.method = method;
    o.limits.max_speed = 2.0;
    std::vector<double> totals;
    for (double w : {1e-4, 1.0, 1e2}) {
      o.time_weight = w;
      const TimeAllocationResult r = AllocateTime(c.spec, PieceRegions(c), o);
      ASSERT_EQ(r.status, SolveStatus::kFeasible) << r.message;
      totals.push_back(Total(r.durations));
    }
    EXPECT_LT(totals[0], totals[1]);
    EXPECT_LT(totals[1], totals[2]);
  }
}

TEST(TimeAllocationTest, ImpossibleThrustCeilingIsInfeasibleAndNamed) {
  // A 1 m climb from rest with 0.01 m/s^2 of thrust above hover takes tens of seconds (the
  // quintic's acceleration control points peak at 20 D / T^2: T >= 45 s), more than allowed.
  TimeAllocationOptions o;
  o.method = TimeAllocationMethod::kSosCompassSearch;
  o.limits.max_speed = 2.0;
  o.limits.max_thrust = kGravity + 0.01;
  o.max_total_duration = 20.0;
  const TimeAllocationResult r = AllocateTime(OnePiece(5, {0, 0, 1}), FreeSpace(1), o);
  EXPECT_EQ(r.status, SolveStatus::kInfeasible);
  EXPECT_EQ(r.binding_limit, BindingLimit::kMaxThrust);
  EXPECT_THAT(r.message, HasSubstr("relaxing max_thrust alone helps"));
  // Given the time, the same climb is feasible.
  o.max_total_duration = 100.0;
  const TimeAllocationResult slow = AllocateTime(OnePiece(5, {0, 0, 1}), FreeSpace(1), o);
  ASSERT_EQ(slow.status, SolveStatus::kFeasible) << slow.message;
  EXPECT_GT(slow.durations[0], 44.0);
}

TEST(TimeAllocationTest, RegionsThatCannotHoldTheChainAreNamed) {
  ChainSpec spec = OnePiece(5, {1, 0, 0});
  const TimeAllocationResult r = AllocateTime(spec, {Box({0.5, -1, -1}, {2, 1, 1})});
  EXPECT_EQ(r.status, SolveStatus::kInfeasible);
  EXPECT_EQ(r.binding_limit, BindingLimit::kRegions);
}

TEST(TimeAllocationTest, ThrowsOnBadOptions) {
  const ChainSpec spec = OnePiece(5, {1, 0, 0});
  auto expect_throw = [&](const ChainSpec& s, const TimeAllocationOptions& o, const std::string& text) {
    EXPECT_THAT([&] { (void)AllocateTime(s, FreeSpace(1), o); },
                ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr(text)));
  };
  // One invalid setting each, and the message it must give.
  const std::vector<std::pair<std::function<void(TimeAllocationOptions*)>, std::string>> cases = {
      {[](TimeAllocationOptions* o) { o->time_weight = -1.0; },
       "options.time_weight must be >= 0 and finite, got -1"},
      {[](TimeAllocationOptions* o) { o->max_sdp_solves = 0; }, "options.max_sdp_solves must be >= 1, got 0"},
      {[](TimeAllocationOptions* o) { o->scale_tolerance = 0.0; }, "options.scale_tolerance must be positive"},
      {[](TimeAllocationOptions* o) { o->min_step = 0.5; }, "min_step <= initial_step"},
      {[](TimeAllocationOptions* o) { o->max_total_duration = -1.0; }, "options.max_total_duration must be positive"},
      {[](TimeAllocationOptions* o) { o->limits.max_tilt = -0.1; }, "max_tilt"},
      {[](TimeAllocationOptions* o) { o->max_convex_solves = 0; }, "options.max_convex_solves must be >= 1, got 0"},
      {[](TimeAllocationOptions* o) { o->limit_subdivisions = 5; },
       "options.limit_subdivisions must be in [0, 4], got 5"},
      {[](TimeAllocationOptions* o) { o->descent_tolerance = 0.0; }, "options.descent_tolerance must be positive"},
  };
  for (const auto& [edit, text] : cases) {
    TimeAllocationOptions o;
    edit(&o);
    expect_throw(spec, o, text);
  }
  ChainSpec s = spec;
  s.cost_derivative = 0;
  expect_throw(s, {}, "spec.cost_derivative must be >= 1, got 0");
  s = spec;
  s.num_pieces = 0;
  expect_throw(s, {}, "spec.num_pieces must be >= 1");
}

// --- kBernsteinDescent (the default) ---

TEST(BernsteinTimeAllocationTest, OnePieceClosedForms) {
  // Without subdivision the limits sit on the quintic's own velocity control points,
  // 5 D / T at the middle one (P = (0, 0, 0, D, D, D)): T* = 5 D / vmax, found in closed form by
  // step 2 with no search. With the halves (de Casteljau at 1/2 of the velocity's control points
  // (0, 0, 5, 0, 0) D / T: the left half's are (0, 0, 1.25, 1.875, 1.875) D / T) the bound is the
  // true peak speed 15 D / (8 T) at s = 1/2: T* = 15 D / (8 vmax).
  const double vmax = 1.5;
  for (double D : {1.0, 3.0}) {
    const Eigen::Vector3d goal = D * Eigen::Vector3d(2, -1, 2) / 3.0;
    TimeAllocationOptions o;
    o.time_weight = 0.0;
    o.limits.max_speed = vmax;
    o.limit_subdivisions = 0;
    const TimeAllocationResult r = AllocateTime(OnePiece(5, goal), FreeSpace(1), o);
    ASSERT_EQ(r.status, SolveStatus::kFeasible) << r.message;
    EXPECT_EQ(r.sdp_solves, 0);
    EXPECT_NEAR(r.durations[0], 5 * D / vmax, 1e-5 * 5 * D / vmax) << r.message;
    o.limit_subdivisions = 1;
    const TimeAllocationResult h = AllocateTime(OnePiece(5, goal), FreeSpace(1), o);
    ASSERT_EQ(h.status, SolveStatus::kFeasible) << h.message;
    EXPECT_NEAR(h.durations[0], 15 * D / (8 * vmax), 1e-5 * 15 * D / (8 * vmax)) << h.message;
    const DynamicLimitsReport proof =
        ProveDynamicLimits(trajectory::PiecewisePolynomial(h.durations, h.control_points), o.limits);
    EXPECT_TRUE(proof.within) << proof.summary;
    EXPECT_NEAR(proof.max_speed, vmax, 1e-5 * vmax);
    // The common-scale trials (one piece: no shape to choose) find the same closed form.
    for (const TrialChains chains : {TrialChains::kLeastSnapThenCommonScale, TrialChains::kCommonScale}) {
      o.trial_chains = chains;
      const TimeAllocationResult c = AllocateTime(OnePiece(5, goal), FreeSpace(1), o);
      ASSERT_EQ(c.status, SolveStatus::kFeasible) << c.message;
      EXPECT_NEAR(c.durations[0], 15 * D / (8 * vmax), 1e-5 * 15 * D / (8 * vmax)) << c.message;
    }
  }
}

TEST(BernsteinTimeAllocationTest, CorridorIsWithinLimitsCertifiedAndNearTheSpeedBound) {
  const Corridor c = MakeCorridor();
  TimeAllocationOptions o;
  o.limits.max_speed = 1.0;
  o.limits.max_acceleration = 3.0;
  o.limits.max_thrust = 12.0;
  o.limits.max_tilt = 0.4;
  const TimeAllocationResult r = AllocateTime(c.spec, PieceRegions(c), o);
  ASSERT_EQ(r.status, SolveStatus::kFeasible) << r.message;
  ASSERT_EQ(r.durations.size(), 6u);
  EXPECT_EQ(r.sdp_solves, 0);
  EXPECT_LE(r.convex_solves, o.max_convex_solves);
  const trajectory::PiecewisePolynomial traj(r.durations, r.control_points);
  const DynamicLimitsReport limits = ProveDynamicLimits(traj, o.limits);
  EXPECT_TRUE(limits.within) << limits.summary;
  const Eigen::AlignedBox3d bounds(Eigen::Vector3d::Constant(-1), Eigen::Vector3d::Constant(3));
  EXPECT_TRUE(CertifyTrajectory(traj, c.piece_regions, c.regions, {}, bounds).certified);
  EXPECT_LE(r.cost, r.scaled_cost);
  // An independent lower bound: the path passes through the waypoints, 1 m apart in a row of
  // three legs, so it is at least 3 m long and takes more than 3 s at 1 m/s. The descent must
  // come within 60 % of that, and be faster than the common scale it starts from.
  EXPECT_GT(Total(r.durations), 3.0);
  EXPECT_LT(Total(r.durations), 1.6 * 3.0) << r.message;
  EXPECT_LT(Total(r.durations), 0.95 * Total(r.scaled_durations));
  // And faster than the search by SOS polishes within its budget.
  TimeAllocationOptions sos = o;
  sos.method = TimeAllocationMethod::kSosCompassSearch;
  const TimeAllocationResult s = AllocateTime(c.spec, PieceRegions(c), sos);
  ASSERT_EQ(s.status, SolveStatus::kFeasible) << s.message;
  EXPECT_LT(Total(r.durations), Total(s.durations));
  RecordProperty("durations_bernstein_sos", std::to_string(Total(r.durations)) + " " + std::to_string(Total(s.durations)));
  RecordProperty("message", r.message);
}

TEST(BernsteinTimeAllocationTest, ImpossibleThrustCeilingIsInfeasibleAndNamed) {
  // The climb of ImpossibleThrustCeilingIsInfeasibleAndNamed: a rest-to-rest climb of D = 1 m
  // accelerating upwards by at most 0.01 m/s^2 takes at least sqrt(2 D / 0.01) = 14.1 s (bang
  // with an instant stop), and a quintic's true peak acceleration 10 D / (sqrt(3) T^2) at most
  // 0.01 needs T >= 24 s: infeasible within 20 s, feasible within 100 s.
  TimeAllocationOptions o;
  o.limits.max_speed = 2.0;
  o.limits.max_thrust = kGravity + 0.01;
  o.max_total_duration = 20.0;
  const TimeAllocationResult r = AllocateTime(OnePiece(5, {0, 0, 1}), FreeSpace(1), o);
  EXPECT_EQ(r.status, SolveStatus::kInfeasible);
  EXPECT_EQ(r.binding_limit, BindingLimit::kMaxThrust);
  EXPECT_THAT(r.message, HasSubstr("relaxing max_thrust alone helps"));
  o.max_total_duration = 100.0;
  const TimeAllocationResult slow = AllocateTime(OnePiece(5, {0, 0, 1}), FreeSpace(1), o);
  ASSERT_EQ(slow.status, SolveStatus::kFeasible) << slow.message;
  EXPECT_GT(slow.durations[0], 24.0);
  const DynamicLimitsReport proof =
      ProveDynamicLimits(trajectory::PiecewisePolynomial(slow.durations, slow.control_points), o.limits);
  EXPECT_TRUE(proof.within) << proof.summary;
}

TEST(TimeAllocationTest, BindingLimitNames) {
  EXPECT_EQ(ToString(BindingLimit::kNone), "none");
  EXPECT_EQ(ToString(BindingLimit::kRegions), "regions");
  EXPECT_EQ(ToString(BindingLimit::kSpeed), "max_speed");
  EXPECT_EQ(ToString(BindingLimit::kAcceleration), "max_acceleration");
  EXPECT_EQ(ToString(BindingLimit::kMaxThrust), "max_thrust");
  EXPECT_EQ(ToString(BindingLimit::kMinThrust), "min_thrust");
  EXPECT_EQ(ToString(BindingLimit::kTilt), "max_tilt");
  EXPECT_EQ(ToString(BindingLimit::kJerk), "max_jerk");
  EXPECT_EQ(ToString(BindingLimit::kSeveral), "several limits together");
}

// --- jerk and body rate (issue 14 item 2) ---

/** Largest jerk norm by dense sampling (independent of the program's control points). */
double SampledJerk(const trajectory::PiecewisePolynomial& t, int n = 4000) {
  double m = 0.0;
  for (int j = 0; j < t.num_pieces(); ++j) {
    for (int k = 0; k <= n; ++k) m = std::max(m, t.EvaluatePiece(j, static_cast<double>(k) / n, 3).head<3>().norm());
  }
  return m;
}

TEST(BernsteinTimeAllocationTest, JerkAndBodyRateLimitsHoldAndCostTime) {
  const Corridor c = MakeCorridor();
  TimeAllocationOptions o;
  o.time_weight = 0.0;
  o.limits.max_speed = 1.0;
  o.limits.min_thrust = 6.0;
  o.limits.max_thrust = 14.0;
  const TimeAllocationResult free = AllocateTime(c.spec, PieceRegions(c), o);
  ASSERT_EQ(free.status, SolveStatus::kFeasible) << free.message;
  const double free_jerk = SampledJerk(trajectory::PiecewisePolynomial(free.durations, free.control_points));
  // A jerk limit at a third of what the unconstrained allocation uses: it holds when sampled,
  // the proof agrees, and the allocation is slower.
  TimeAllocationOptions j = o;
  j.limits.max_jerk = free_jerk / 3;
  const TimeAllocationResult r = AllocateTime(c.spec, PieceRegions(c), j);
  ASSERT_EQ(r.status, SolveStatus::kFeasible) << r.message;
  const trajectory::PiecewisePolynomial traj(r.durations, r.control_points);
  EXPECT_LE(SampledJerk(traj), j.limits.max_jerk);
  const DynamicLimitsReport proof = ProveDynamicLimits(traj, j.limits);
  EXPECT_TRUE(proof.within) << proof.summary;
  EXPECT_GT(Total(r.durations), Total(free.durations));
  const Eigen::AlignedBox3d bounds(Eigen::Vector3d::Constant(-1), Eigen::Vector3d::Constant(3));
  EXPECT_TRUE(CertifyTrajectory(traj, c.piece_regions, c.regions, {}, bounds).certified);
  // A body-rate limit is imposed through the jerk: |omega| <= |j| / min_thrust.
  TimeAllocationOptions w = o;
  w.limits.max_body_rate = 0.5;
  const TimeAllocationResult b = AllocateTime(c.spec, PieceRegions(c), w);
  ASSERT_EQ(b.status, SolveStatus::kFeasible) << b.message;
  const trajectory::PiecewisePolynomial bt(b.durations, b.control_points);
  const DynamicLimitsReport bp = ProveDynamicLimits(bt, w.limits);
  EXPECT_TRUE(bp.within) << bp.summary;
  EXPECT_LE(SampledJerk(bt), 0.5 * w.limits.min_thrust);
}

TEST(BernsteinTimeAllocationTest, ImpossibleJerkLimitIsInfeasibleAndNamed) {
  // A rest-to-rest quintic over D = 1 m (the one piece is fixed by its ends): jerk
  // 60 D (1 - 6 s + 6 s^2) / T^3, largest 60 D / T^3 at the ends; at most 0.01 m/s^3 needs
  // T >= 18.2 s: infeasible within 10 s, feasible within 100 s.
  TimeAllocationOptions o;
  o.limits.max_speed = 2.0;
  o.limits.max_jerk = 0.01;
  o.max_total_duration = 10.0;
  const TimeAllocationResult r = AllocateTime(OnePiece(5, {1, 0, 0}), FreeSpace(1), o);
  EXPECT_EQ(r.status, SolveStatus::kInfeasible);
  EXPECT_EQ(r.binding_limit, BindingLimit::kJerk);
  EXPECT_THAT(r.message, HasSubstr("relaxing max_jerk alone helps"));
  o.max_total_duration = 100.0;
  const TimeAllocationResult slow = AllocateTime(OnePiece(5, {1, 0, 0}), FreeSpace(1), o);
  ASSERT_EQ(slow.status, SolveStatus::kFeasible) << slow.message;
  EXPECT_GT(slow.durations[0], std::cbrt(60.0 / 0.01));
}

// --- re-timing a planned chain with its assignment fixed (maxspeed, issue 14 item 4) ---

TEST(FixedAssignmentRetimeTest, ChainSpecOfTrajectoryFindsTheWaypointsBreakpoints) {
  const Corridor c = MakeCorridor();
  const PolishResult p = SolveSosPolish(c.spec, PieceRegions(c), PolishOptions{});
  ASSERT_EQ(p.status, SolveStatus::kOptimal) << p.message;
  const trajectory::PiecewisePolynomial plan(std::vector<double>(6, 1.0), p.control_points);
  const ChainSpec spec = ChainSpecOfTrajectory(plan, {{1, 0, 0}, {1, 1, 0}});
  ASSERT_EQ(spec.constraints.size(), 4u);
  EXPECT_EQ(spec.constraints[1].breakpoint, 2);
  EXPECT_EQ(spec.constraints[2].breakpoint, 4);
  EXPECT_EQ(spec.constraints[3].breakpoint, 6);
  EXPECT_LT((spec.constraints[3].position - Eigen::Vector3d(2, 1, 0)).norm(), 1e-6);
  EXPECT_EQ(spec.degree, plan.degree());
  EXPECT_EQ(spec.continuity_order, plan.degree() - 1);
  try {
    (void)ChainSpecOfTrajectory(plan, {{1, 1, 0}, {1, 0, 0}});  // out of order
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("waypoint 2"));
  }
}

TEST(FixedAssignmentRetimeTest, ScaledLimitsHoldEveryUniformlySlowedTrajectory) {
  // The family generalizes the uniform time scale: a chain within the top limits, slowed by
  // 1/s, is proven within ScaledLimits(top, s) for every s (an independent proof per s).
  const Corridor c = MakeCorridor();
  const PolishResult p = SolveSosPolish(c.spec, PieceRegions(c), PolishOptions{});
  ASSERT_EQ(p.status, SolveStatus::kOptimal);
  DynamicLimits top;
  top.max_speed = 2.0;
  top.max_acceleration = 6.0;
  top.min_thrust = 5.0;
  top.max_thrust = 15.0;
  top.max_tilt = 0.5;
  top.max_jerk = 40.0;
  top.max_body_rate = 6.0;
  const UniformRetime fast = FastestUniformRetime(trajectory::PiecewisePolynomial(std::vector<double>(6, 1.0), p.control_points), top);
  ASSERT_TRUE(fast.report.within);
  for (double s : {1.0, 0.8, 0.5, 0.2}) {
    std::vector<double> T = fast.trajectory.durations();
    for (double& t : T) t /= s;
    const DynamicLimits l = ScaledLimits(top, s);
    const DynamicLimitsReport r = ProveDynamicLimits(trajectory::PiecewisePolynomial(T, p.control_points), l, 1e-9);
    EXPECT_TRUE(r.within) << s << ": " << r.summary;
  }
  EXPECT_THROW((void)ScaledLimits(top, 0.0), std::invalid_argument);
  EXPECT_THROW((void)ScaledLimits(top, 1.5), std::invalid_argument);
}

TEST(FixedAssignmentRetimeTest, RetimedChainIsCertifiedWithinLimitsAndNoSlowerThanUniform) {
  const Corridor c = MakeCorridor();
  const PolishResult p = SolveSosPolish(c.spec, PieceRegions(c), PolishOptions{});
  ASSERT_EQ(p.status, SolveStatus::kOptimal);
  const trajectory::PiecewisePolynomial plan(std::vector<double>(6, 1.0), p.control_points);
  DynamicLimits l;
  l.max_speed = 1.0;
  l.min_thrust = 6.0;
  l.max_thrust = 14.0;
  l.max_jerk = 20.0;
  const Eigen::AlignedBox3d bounds(Eigen::Vector3d::Constant(-1), Eigen::Vector3d::Constant(3));
  TimeAllocationOptions o;
  o.time_weight = 0.0;
  const FixedAssignmentRetime r = RetimeFixedAssignment(plan, ChainSpecOfTrajectory(plan, {{1, 0, 0}, {1, 1, 0}}),
                                                        c.piece_regions, c.regions, {}, bounds, l, {}, o);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_TRUE(r.allocated) << r.message;
  // Independent checks: the certificate again, the limits again, and the uniform timing.
  EXPECT_TRUE(CertifyTrajectory(r.trajectory, c.piece_regions, c.regions, {}, bounds).certified);
  EXPECT_TRUE(ProveDynamicLimits(r.trajectory, l, 1e-9).within);
  EXPECT_LE(SampledJerk(r.trajectory), l.max_jerk);
  EXPECT_NEAR(r.uniform_duration, FastestUniformRetime(plan, l).trajectory.total_duration(), 1e-9);
  EXPECT_LT(r.trajectory.total_duration(), r.uniform_duration);
  // The waypoints are kept.
  EXPECT_LT((r.trajectory.Evaluate(r.trajectory.durations()[0] + r.trajectory.durations()[1]).head<3>() -
             Eigen::Vector3d(1, 0, 0)).norm(), 1e-6);
}

TEST(BernsteinTimeAllocationTest, SplitPiecesKeepTheirRegionsAndTheLimits) {
  // Every piece in two halves (TimeAllocationOptions::split_pieces): twice the pieces, each in
  // its piece's region (checked by the certificate with the mapped regions), the waypoints at the
  // doubled breakpoints, within the limits (proven again), and not slower than without the split.
  const Corridor c = MakeCorridor();
  TimeAllocationOptions o;
  o.time_weight = 0.0;
  o.limits.max_speed = 1.0;
  o.limits.min_thrust = 6.0;
  o.limits.max_thrust = 14.0;
  const TimeAllocationResult whole = AllocateTime(c.spec, PieceRegions(c), o);
  ASSERT_EQ(whole.status, SolveStatus::kFeasible) << whole.message;
  EXPECT_TRUE(whole.piece_of.empty());
  o.split_pieces = true;
  const TimeAllocationResult r = AllocateTime(c.spec, PieceRegions(c), o);
  ASSERT_EQ(r.status, SolveStatus::kFeasible) << r.message;
  ASSERT_EQ(r.durations.size(), 12u);
  ASSERT_EQ(r.piece_of.size(), 12u);
  std::vector<int> regions;
  for (size_t j = 0; j < 12; ++j) {
    EXPECT_EQ(r.piece_of[j], static_cast<int>(j / 2));
    regions.push_back(c.piece_regions[static_cast<size_t>(r.piece_of[j])]);
  }
  const trajectory::PiecewisePolynomial traj(r.durations, r.control_points);
  const Eigen::AlignedBox3d bounds(Eigen::Vector3d::Constant(-1), Eigen::Vector3d::Constant(3));
  EXPECT_TRUE(CertifyTrajectory(traj, regions, c.regions, {}, bounds).certified);
  EXPECT_TRUE(ProveDynamicLimits(traj, o.limits).within);
  const double t4 = r.durations[0] + r.durations[1] + r.durations[2] + r.durations[3];
  EXPECT_LT((traj.Evaluate(t4).head<3>() - Eigen::Vector3d(1, 0, 0)).norm(), 1e-6);
  EXPECT_LE(Total(r.durations), Total(whole.durations) * (1 + 1e-9));
  RecordProperty("durations_whole_split", std::to_string(Total(whole.durations)) + " " + std::to_string(Total(r.durations)));
}

TEST(BernsteinTimeAllocationTest, CommonScaleTrialsAreProvenCertifiedAndNoSlowerThanLeastSnapTrials) {
  // Time-optimal (w = 0): the least-snap descent followed by trials of the fastest common scale
  // of their duration ratios, the chain's shape a decision (what the pipeline uses), against the
  // least-snap descent alone (the second method). Both are proven and certified, sampled densely
  // within every limit, above the corridor's lower bound of 3 s, and the common-scale trials are
  // no slower.
  const Corridor c = MakeCorridor();
  TimeAllocationOptions o;
  o.time_weight = 0.0;
  o.limits.max_speed = 1.0;
  o.limits.max_acceleration = 3.0;
  o.limits.min_thrust = 6.0;
  o.limits.max_thrust = 12.0;
  o.limits.max_tilt = 0.4;
  o.trial_chains = TrialChains::kLeastSnapThenCommonScale;
  const TimeAllocationResult r = AllocateTime(c.spec, PieceRegions(c), o);
  TimeAllocationOptions snap_trials = o;
  snap_trials.trial_chains = TrialChains::kLeastSnap;
  const TimeAllocationResult s = AllocateTime(c.spec, PieceRegions(c), snap_trials);
  ASSERT_EQ(r.status, SolveStatus::kFeasible) << r.message;
  ASSERT_EQ(s.status, SolveStatus::kFeasible) << s.message;
  const Eigen::AlignedBox3d bounds(Eigen::Vector3d::Constant(-1), Eigen::Vector3d::Constant(3));
  for (const TimeAllocationResult* a : {&r, &s}) {
    const trajectory::PiecewisePolynomial traj(a->durations, a->control_points);
    EXPECT_TRUE(ProveDynamicLimits(traj, o.limits).within);
    EXPECT_TRUE(CertifyTrajectory(traj, c.piece_regions, c.regions, {}, bounds).certified);
    double speed = 0.0, acceleration = 0.0, thrust_high = 0.0, thrust_low = kInfinity, tilt = 0.0;
    for (int j = 0; j < traj.num_pieces(); ++j) {
      for (int k = 0; k <= 2000; ++k) {
        const double t = static_cast<double>(k) / 2000;
        speed = std::max(speed, traj.EvaluatePiece(j, t, 1).head<3>().norm());
        const Eigen::Vector3d acc = traj.EvaluatePiece(j, t, 2).head<3>();
        const Eigen::Vector3d f = acc + Eigen::Vector3d(0, 0, kGravity);
        acceleration = std::max(acceleration, acc.norm());
        thrust_high = std::max(thrust_high, f.norm());
        thrust_low = std::min(thrust_low, f.norm());
        tilt = std::max(tilt, std::atan2(f.head<2>().norm(), f.z()));
      }
    }
    EXPECT_LE(speed, o.limits.max_speed * (1 + 1e-9));
    EXPECT_LE(acceleration, o.limits.max_acceleration * (1 + 1e-9));
    EXPECT_LE(thrust_high, o.limits.max_thrust * (1 + 1e-9));
    EXPECT_GE(thrust_low, o.limits.min_thrust * (1 - 1e-9));
    EXPECT_LE(tilt, o.limits.max_tilt + 1e-9);
    EXPECT_GT(Total(a->durations), 3.0);
  }
  EXPECT_LE(Total(r.durations), Total(s.durations) * (1 + 1e-9));
  RecordProperty("durations_common_scale_least_snap",
                 std::to_string(Total(r.durations)) + " " + std::to_string(Total(s.durations)));
  RecordProperty("solves_common_scale_least_snap",
                 std::to_string(r.convex_solves) + " " + std::to_string(s.convex_solves));
}

/** Largest relative jump of the derivatives of orders 0..max_order across the breakpoints of
`traj`, each order relative to its own largest value at the breakpoints (evaluated, not read off
the control points). */
double ContinuityJump(const trajectory::PiecewisePolynomial& traj, int max_order) {
  double worst = 0.0;
  for (int order = 0; order <= max_order; ++order) {
    double scale = 1e-12;
    double jump = 0.0;
    for (int j = 0; j + 1 < traj.num_pieces(); ++j) {
      const Eigen::Vector3d left = traj.EvaluatePiece(j, 1.0, order).head<3>();
      const Eigen::Vector3d right = traj.EvaluatePiece(j + 1, 0.0, order).head<3>();
      scale = std::max({scale, left.norm(), right.norm()});
      jump = std::max(jump, (left - right).norm());
    }
    worst = std::max(worst, jump / scale);
  }
  return worst;
}

TEST(BernsteinTimeAllocationTest, ElevatedDegreeKeepsContinuityWaypointsAndTheLimits) {
  // degree_elevation 2: the corridor's C^4 quintic chain allocated as a C^4 chain of degree 7
  // (the pipeline's trials). Checked apart from the program: C^4 at every breakpoint by
  // evaluation, the waypoints at their breakpoints, certified, proven, sampled at 2000 points a
  // piece within every limit, above the corridor's lower bound of 3 s.
  const Corridor c = MakeCorridor();
  TimeAllocationOptions o;
  o.time_weight = 0.0;
  o.limits.max_speed = 1.0;
  o.limits.max_acceleration = 3.0;
  o.limits.min_thrust = 6.0;
  o.limits.max_thrust = 12.0;
  o.limits.max_tilt = 0.4;
  o.trial_chains = TrialChains::kLeastSnapThenCommonScale;
  const TimeAllocationResult quintic = AllocateTime(c.spec, PieceRegions(c), o);
  o.degree_elevation = 2;
  const TimeAllocationResult r = AllocateTime(c.spec, PieceRegions(c), o);
  ASSERT_EQ(quintic.status, SolveStatus::kFeasible) << quintic.message;
  ASSERT_EQ(r.status, SolveStatus::kFeasible) << r.message;
  ASSERT_EQ(r.control_points.size(), 6u);
  for (const Eigen::MatrixXd& P : r.control_points) EXPECT_EQ(P.rows(), 8);
  const trajectory::PiecewisePolynomial traj(r.durations, r.control_points);
  EXPECT_LT(ContinuityJump(traj, 4), 1e-6);
  // The elevated chain is not C^5: a check that could not fail would prove nothing.
  EXPECT_GT(ContinuityJump(traj, 5), 1e-6);
  const double t2 = r.durations[0] + r.durations[1];
  const double t4 = t2 + r.durations[2] + r.durations[3];
  EXPECT_LT((traj.Evaluate(t2).head<3>() - Eigen::Vector3d(1, 0, 0)).norm(), 1e-6);
  EXPECT_LT((traj.Evaluate(t4).head<3>() - Eigen::Vector3d(1, 1, 0)).norm(), 1e-6);
  const Eigen::AlignedBox3d bounds(Eigen::Vector3d::Constant(-1), Eigen::Vector3d::Constant(3));
  EXPECT_TRUE(CertifyTrajectory(traj, c.piece_regions, c.regions, {}, bounds).certified);
  EXPECT_TRUE(ProveDynamicLimits(traj, o.limits).within);
  double speed = 0.0, acceleration = 0.0, thrust_high = 0.0, thrust_low = kInfinity, tilt = 0.0;
  for (int j = 0; j < traj.num_pieces(); ++j) {
    for (int k = 0; k <= 2000; ++k) {
      const double t = static_cast<double>(k) / 2000;
      speed = std::max(speed, traj.EvaluatePiece(j, t, 1).head<3>().norm());
      const Eigen::Vector3d acc = traj.EvaluatePiece(j, t, 2).head<3>();
      const Eigen::Vector3d f = acc + Eigen::Vector3d(0, 0, kGravity);
      acceleration = std::max(acceleration, acc.norm());
      thrust_high = std::max(thrust_high, f.norm());
      thrust_low = std::min(thrust_low, f.norm());
      tilt = std::max(tilt, std::atan2(f.head<2>().norm(), f.z()));
    }
  }
  EXPECT_LE(speed, o.limits.max_speed * (1 + 1e-9));
  EXPECT_LE(acceleration, o.limits.max_acceleration * (1 + 1e-9));
  EXPECT_LE(thrust_high, o.limits.max_thrust * (1 + 1e-9));
  EXPECT_GE(thrust_low, o.limits.min_thrust * (1 - 1e-9));
  EXPECT_LE(tilt, o.limits.max_tilt + 1e-9);
  EXPECT_GT(Total(r.durations), 3.0);
  // Re-timing reads the continuity the chain has (C^4), not C^(d-1); a degree-7 chain that is
  // C^6 (a quintic split by de Casteljau, elevated) reads as C^6.
  EXPECT_EQ(ChainSpecOfTrajectory(traj, {}).continuity_order, 4);
  EXPECT_EQ(ChainSpecOfTrajectory(trajectory::PiecewisePolynomial(quintic.durations, quintic.control_points), {})
                .continuity_order,
            4);
  const trajectory::BernsteinSplit halves = trajectory::SplitBernstein(quintic.control_points[0], 0.5);
  const trajectory::PiecewisePolynomial smooth(
      {0.5 * quintic.durations[0], 0.5 * quintic.durations[0]},
      {trajectory::ElevateBernstein(halves.left, 7), trajectory::ElevateBernstein(halves.right, 7)});
  EXPECT_EQ(ChainSpecOfTrajectory(smooth, {}).continuity_order, 6);
  RecordProperty("durations_quintic_degree7",
                 std::to_string(Total(quintic.durations)) + " " + std::to_string(Total(r.durations)));
  o.degree_elevation = 5;
  EXPECT_THAT([&] { (void)AllocateTime(c.spec, PieceRegions(c), o); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("degree_elevation")));
}

TEST(BernsteinTimeAllocationTest, DenseAndSparseTrialSolversAgree) {
  // Every trial by the dense interior point (the default) against every trial by the sparse
  // homogeneous solver of optimization/qp.h (the second method; the solvers themselves are
  // compared on random programs in dense_cone_qp_test): both allocations proven and certified,
  // and the dense one no longer than the sparse one by more than 2 % (measured: 4.11 s against
  // 4.36 s, the sparse solver's 20-iteration cap rejecting trials the dense one settles).
  const Corridor c = MakeCorridor();
  TimeAllocationOptions o;
  o.time_weight = 0.0;
  o.limits.max_speed = 1.0;
  o.limits.min_thrust = 6.0;
  o.limits.max_thrust = 14.0;
  o.trial_chains = TrialChains::kLeastSnapThenCommonScale;
  const TimeAllocationResult dense = AllocateTime(c.spec, PieceRegions(c), o);
  o.dense_solver_max_variables = 0;
  const TimeAllocationResult sparse = AllocateTime(c.spec, PieceRegions(c), o);
  ASSERT_EQ(dense.status, SolveStatus::kFeasible) << dense.message;
  ASSERT_EQ(sparse.status, SolveStatus::kFeasible) << sparse.message;
  const Eigen::AlignedBox3d bounds(Eigen::Vector3d::Constant(-1), Eigen::Vector3d::Constant(3));
  for (const TimeAllocationResult* a : {&dense, &sparse}) {
    const trajectory::PiecewisePolynomial traj(a->durations, a->control_points);
    EXPECT_TRUE(ProveDynamicLimits(traj, o.limits).within);
    EXPECT_TRUE(CertifyTrajectory(traj, c.piece_regions, c.regions, {}, bounds).certified);
    EXPECT_GT(Total(a->durations), 3.0);
  }
  EXPECT_LE(Total(dense.durations), 1.02 * Total(sparse.durations));
  RecordProperty("durations_dense_sparse",
                 std::to_string(Total(dense.durations)) + " " + std::to_string(Total(sparse.durations)));
}

}  // namespace
}  // namespace clutterfly::planning
