#include "clutterfly/simulation/limits_search.h"

#include <cmath>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/environment/mission.h"
#include "clutterfly/planning/certificate.h"
#include "clutterfly/planning/pipeline.h"
#include "clutterfly/simulation/flights.h"
#include "clutterfly/verification/clearance.h"

namespace clutterfly::simulation {
namespace {

using ::testing::HasSubstr;

/** The forest course planned with `clutterfly plan`'s defaults, and the checks of its plan. */
struct Planned {
  environment::Environment env;
  trajectory::PiecewisePolynomial plan;
  PlanChecks checks;
};

const Planned& Forest() {
  static const Planned p = [] {
    Planned out;
    out.env = environment::LoadValidEnvironment("forest");
    const planning::PlanSettings settings;
    const planning::PipelineResult r = planning::PlanThroughEnvironment(out.env, planning::PipelineOptionsOf(settings));
    out.plan = planning::TimedTrajectory(r.plan.trajectory, settings);
    out.checks.piece_regions = r.plan.piece_regions;
    for (const auto& region : r.regions.regions()) out.checks.regions.push_back(region.polytope);
    out.checks.inflated_obstacles = r.inflated_obstacles;
    out.checks.bounds = out.env.bounds;
    out.checks.certificate_margin = settings.require_margin;
    out.checks.waypoints = out.env.waypoints;
    return out;
  }();
  return p;
}

LimitsSearchOptions IdealOptions(double max_error) {
  LimitsSearchOptions o;
  o.flights.runs = 1;
  o.flights.threads = 1;
  o.flights.max_error = max_error;
  o.flights.relative_tolerance = 0.1;
  o.flights.simulation = SimulationOptions::Ideal();
  // No top body rate, as `clutterfly maxspeed` by default: the search's second rung finds one.
  planning::PlanSettings top;
  top.max_body_rate.reset();
  o.top = MaxSpeedTopLimits(top, false, model::VehicleParameters{});
  return o;
}

/** The pass criteria of the search, applied to flights flown here (FlyMonteCarlo, not the
search's EvaluateDuration). */
bool FliesWithin(const trajectory::PiecewisePolynomial& t, const LimitsSearchOptions& o,
                 const ObstacleClearance& clearance) {
  FlightsOptions f;
  f.runs = o.flights.runs;
  f.seed = o.flights.seed;
  f.simulation = o.flights.simulation;
  f.simulation.log_rate_hz = 0.0;
  const FlightsResult flown = FlyMonteCarlo(t, model::VehicleParameters{}, f, &clearance);
  if (flown.status != FlightsStatus::kFlown) return false;
  for (const SimulationResult& r : flown.runs) {
    if (r.status == SimulationStatus::kDiverged || r.metrics.max_position_error > o.flights.max_error ||
        r.metrics.saturation_time > 0.0 || !(r.metrics.min_clearance > 0.0)) {
      return false;
    }
  }
  return true;
}

// At a 2 mm bound (ideal flights) the forest's candidates split into passing and failing ones:
// each flown candidate, re-timed and flown again here with the same seed, passes exactly when the
// search said it did; the chosen plan is certified again in its regions, proven within its
// limits, and its exact clearance to the inflated obstacles is non-negative.
TEST(LimitsSearchTest, AcceptedAndRejectedCandidatesFlyAsTheSearchSaid) {
  const Planned& f = Forest();
  const LimitsSearchOptions o = IdealOptions(0.002);
  const ObstacleClearance clearance(f.env.obstacles, f.env.vehicle_radius);
  const LimitsSearchResult r = SearchLimits(f.plan, &f.checks, model::VehicleParameters{}, o, &clearance);
  ASSERT_TRUE(r.limits_run) << r.not_run;
  ASSERT_TRUE(r.found);
  int accepted = 0, rejected_in_flight = 0;
  planning::CertificateOptions co;
  co.margin = f.checks.certificate_margin;
  for (const LimitsCandidate& c : r.candidates) {
    ASSERT_TRUE(c.certified) << c.problem;
    if (!c.passed() && c.flights.reason != "error" && c.flights.reason != "saturation" &&
        c.flights.reason != "clearance" && c.flights.reason != "diverged") {
      continue;  // refused before any flight (rotor limits of the nominal)
    }
    // The candidate again, from its limits alone.
    planning::TimeAllocationOptions ta;
    ta.time_weight = 0.0;  // time-optimal, as the search's
    ta.polish.margin = o.polish_margin;
    const planning::FixedAssignmentRetime rt = planning::RetimeFixedAssignment(
        f.plan, planning::ChainSpecOfTrajectory(f.plan, f.checks.waypoints), f.checks.piece_regions,
        f.checks.regions, f.checks.inflated_obstacles, f.checks.bounds, c.limits, co, ta);
    ASSERT_TRUE(rt.ok);
    EXPECT_NEAR(rt.trajectory.total_duration(), c.duration, 1e-12);
    EXPECT_EQ(FliesWithin(rt.trajectory, o, clearance), c.passed())
        << "scale " << c.scale << ", body rate " << c.top_body_rate << ": " << c.problem;
    (c.passed() ? accepted : rejected_in_flight) += 1;
  }
  EXPECT_GT(accepted, 0);
  EXPECT_GT(rejected_in_flight, 0) << "the field no longer tells the bound apart";
  // The answer: the shortest passing candidate, chosen over the slower uniform retime.
  for (const LimitsCandidate& c : r.candidates) {
    if (c.passed()) EXPECT_GE(c.duration, r.duration());
  }
  ASSERT_EQ(r.choice, LimitsSearchChoice::kLimits);
  EXPECT_LT(r.duration(), r.uniform_duration());
  const trajectory::PiecewisePolynomial& best = r.trajectory;
  EXPECT_TRUE(planning::CertifyTrajectory(best, f.checks.piece_regions, f.checks.regions,
                                          f.checks.inflated_obstacles, f.checks.bounds, co).certified);
  planning::DynamicLimits limits = planning::ScaledLimits(r.top, r.scale);
  EXPECT_TRUE(planning::ProveDynamicLimits(best, limits, 1e-9).within);
  // The exact clearance (written apart from the certificate): the vehicle ball off the true
  // obstacles.
  EXPECT_EQ(verification::CheckClearance(best, f.env.obstacles, f.env.vehicle_radius).verdict,
            verification::ClearanceVerdict::kClear);
  EXPECT_TRUE(FliesWithin(best, o, clearance));
}

// The uniform half is FindMaxSpeed() on the same plan and options, candidate for candidate.
TEST(LimitsSearchTest, UniformHalfIsFindMaxSpeed) {
  const Planned& f = Forest();
  LimitsSearchOptions o = IdealOptions(0.05);
  o.search_limits = false;
  const ObstacleClearance clearance(f.env.obstacles, f.env.vehicle_radius);
  const LimitsSearchResult r = SearchLimits(f.plan, &f.checks, model::VehicleParameters{}, o, &clearance);
  EXPECT_FALSE(r.limits_run);
  EXPECT_TRUE(r.candidates.empty());
  const MaxSpeedResult direct = FindMaxSpeed(f.plan, model::VehicleParameters{}, o.flights, &clearance);
  ASSERT_EQ(r.uniform.candidates.size(), direct.candidates.size());
  for (size_t i = 0; i < direct.candidates.size(); ++i) {
    EXPECT_EQ(r.uniform.candidates[i].duration, direct.candidates[i].duration);
    EXPECT_EQ(r.uniform.candidates[i].passed, direct.candidates[i].passed);
    EXPECT_EQ(r.uniform.candidates[i].worst_max_error, direct.candidates[i].worst_max_error);
  }
  ASSERT_GT(direct.duration, 0.0);
  EXPECT_EQ(r.choice, LimitsSearchChoice::kUniform);
  EXPECT_NEAR(r.trajectory.total_duration(), direct.duration, 1e-12);
  // The uniform retime keeps the path: the same point at the same fraction of the time.
  EXPECT_LT((r.trajectory.Position(0.3 * direct.duration) - f.plan.Position(0.3 * f.plan.total_duration())).norm(),
            1e-9);
}

// Known answers at the ends: gentle top limits and a loose bound pass at s = 1 (one candidate,
// the re-timing under the top itself); a bound no flight can meet passes nothing.
TEST(LimitsSearchTest, KnownAnswersAtTheEnds) {
  const Planned& f = Forest();
  const ObstacleClearance clearance(f.env.obstacles, f.env.vehicle_radius);
  LimitsSearchOptions gentle = IdealOptions(0.5);
  planning::PlanSettings s;
  s.max_speed = 0.5;
  s.max_acceleration = 1.0;
  gentle.top = MaxSpeedTopLimits(s, true, model::VehicleParameters{});
  EXPECT_EQ(gentle.top.max_speed, 0.5);
  const LimitsSearchResult easy = SearchLimits(f.plan, &f.checks, model::VehicleParameters{}, gentle, &clearance);
  ASSERT_TRUE(easy.found);
  ASSERT_EQ(easy.candidates.size(), 1u);
  EXPECT_EQ(easy.scale, 1.0);
  EXPECT_LE(easy.best.proof.max_speed, 0.5 + 1e-9);
  EXPECT_LE(easy.best.proof.max_acceleration, 1.0 + 1e-9);

  LimitsSearchOptions impossible = IdealOptions(1e-7);
  impossible.flights.max_duration_factor = 2.0;  // the uniform search's longest flight: 4.7 s
  const LimitsSearchResult none =
      SearchLimits(f.plan, &f.checks, model::VehicleParameters{}, impossible, &clearance);
  EXPECT_FALSE(none.found);
  EXPECT_EQ(none.uniform.status, MaxSpeedStatus::kNeverPasses);
  EXPECT_EQ(none.choice, LimitsSearchChoice::kNone);
  EXPECT_TRUE(none.trajectory.empty());
  for (const LimitsCandidate& c : none.candidates) EXPECT_FALSE(c.passed());
}

// Common random numbers: the same limits give the same plan and the same flights whatever the
// bound, so every candidate two searches share flies with the same error, and one that passes a
// 2 mm bound passes a 5 cm bound, where the answer is at least as fast as every shared candidate
// that passed (the searches' paths differ after their first differing verdict, so only the
// shared candidates are compared).
TEST(LimitsSearchTest, LooserBoundKeepsEveryPassingCandidate) {
  const Planned& f = Forest();
  const ObstacleClearance clearance(f.env.obstacles, f.env.vehicle_radius);
  const LimitsSearchResult tight =
      SearchLimits(f.plan, &f.checks, model::VehicleParameters{}, IdealOptions(0.002), &clearance);
  const LimitsSearchResult loose =
      SearchLimits(f.plan, &f.checks, model::VehicleParameters{}, IdealOptions(0.05), &clearance);
  ASSERT_TRUE(tight.found && loose.found);
  int shared = 0;
  for (const LimitsCandidate& a : tight.candidates) {
    for (const LimitsCandidate& b : loose.candidates) {
      if (a.scale != b.scale || a.top_body_rate != b.top_body_rate) continue;
      ++shared;
      EXPECT_EQ(a.duration, b.duration);
      EXPECT_EQ(a.flights.worst_max_error, b.flights.worst_max_error);
      if (a.passed()) EXPECT_TRUE(b.passed()) << "scale " << a.scale << ", rate " << a.top_body_rate;
      if (b.passed()) EXPECT_LE(loose.duration(), b.duration);
    }
  }
  EXPECT_GE(shared, 3);
}

TEST(LimitsSearchTest, BadInputNamesTheField) {
  const Planned& f = Forest();
  LimitsSearchOptions o = IdealOptions(0.05);
  o.min_scale = 0.0;
  EXPECT_THAT([&] { (void)SearchLimits(f.plan, &f.checks, model::VehicleParameters{}, o); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("min_scale")));
  o = IdealOptions(0.05);
  o.body_rate_floor = 32.0;
  EXPECT_THAT([&] { (void)SearchLimits(f.plan, &f.checks, model::VehicleParameters{}, o); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("body_rate_floor")));
  o = IdealOptions(0.05);
  o.flights.runs = 0;
  EXPECT_THAT([&] { (void)SearchLimits(f.plan, &f.checks, model::VehicleParameters{}, o); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("runs")));
  PlanChecks short_checks = f.checks;
  short_checks.piece_regions.pop_back();
  EXPECT_THAT([&] { (void)SearchLimits(f.plan, &short_checks, model::VehicleParameters{}, IdealOptions(0.05)); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("one per piece")));
  planning::PlanSettings s;
  s.max_jerk = -1.0;
  EXPECT_THAT([&] { (void)MaxSpeedTopLimits(s, false, model::VehicleParameters{}); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("max_jerk")));
  s = planning::PlanSettings{};
  s.thrust_margin = 0.49;
  EXPECT_THAT([&] { (void)MaxSpeedTopLimits(s, false, model::VehicleParameters{}); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("hover")));
}

}  // namespace
}  // namespace clutterfly::simulation
