#include "clutterfly/verification/property_check.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/verification/sampled_check.h"

namespace clutterfly::verification {
namespace {

using ::testing::HasSubstr;
using trajectory::PiecewisePolynomial;

PiecewisePolynomial Constant(const Eigen::Vector3d& p) {
  Eigen::MatrixXd P(1, 3);
  P.row(0) = p.transpose();
  return PiecewisePolynomial({1.0}, {P});
}

PiecewisePolynomial StraightLine(const environment::Environment& env) {
  Eigen::MatrixXd P(2, 3);
  P.row(0) = env.start.transpose();
  P.row(1) = env.goal.transpose();
  return PiecewisePolynomial({1.0}, {P});
}

TEST(PropertyCheckTest, RandomProblemsAreDeterministicWithFreeStartAndGoal) {
  int forests = 0, strings = 0;
  for (std::uint32_t seed = 0; seed < 30; ++seed) {
    const environment::Environment env = RandomPlanningProblem(seed);
    const environment::Environment again = RandomPlanningProblem(seed);
    EXPECT_EQ(env.name, again.name);
    EXPECT_EQ(env.start, again.start);
    EXPECT_EQ(env.obstacles.size(), again.obstacles.size());
    forests += env.name.rfind("forest", 0) == 0;
    strings += env.name.rfind("strings", 0) == 0;
    EXPECT_TRUE(env.bounds.contains(env.start) && env.bounds.contains(env.goal)) << env.name;
    // Independent of the generator's own test: the exact check of a vehicle parked there.
    for (const Eigen::Vector3d& p : {env.start, env.goal}) {
      const ClearanceResult c = CheckClearance(Constant(p), env.obstacles, env.vehicle_radius);
      EXPECT_EQ(c.verdict, ClearanceVerdict::kClear) << env.name;
    }
    EXPECT_GE(env.vehicle_radius, 0.03);
    EXPECT_LE(env.vehicle_radius, 0.07);
  }
  EXPECT_EQ(forests, 15);
  EXPECT_EQ(strings, 15);
}

TEST(PropertyCheckTest, AStraightLinePlannerIsCaughtWhereFclSeesIt) {
  // The straight line start -> goal ignores the obstacles. The harness must count a
  // penetration wherever FCL's dense sampled check sees a collision, and nowhere FCL proves the
  // line clear by more than the sampling slack.
  SampledCheckOptions dense;
  dense.samples_per_piece = 3000;
  int fcl_collisions = 0, checked = 0;
  std::vector<bool> fcl_hit;
  PropertyCheckOptions options;
  options.on_problem = [&](std::uint32_t, const environment::Environment& env, const PlannerAnswer& a) {
    std::vector<Eigen::Matrix3Xd> points;
    for (const auto& o : env.obstacles) points.push_back(o.hull.vertices());
    const SampledClearanceResult s = SampleClearanceFcl(a.trajectory, points, env.vehicle_radius, dense);
    fcl_hit.push_back(s.collision);
    fcl_collisions += s.collision;
    ++checked;
  };
  const PropertyReport report = CheckPlannerOnRandomProblems(
      24, 1000,
      [](const environment::Environment& env) {
        return PlannerAnswer{true, StraightLine(env), "straight", ""};
      },
      options);
  EXPECT_EQ(report.problems, 24);
  EXPECT_EQ(report.trajectories, 24);
  EXPECT_EQ(checked, 24);
  EXPECT_GE(report.penetrations, fcl_collisions);
  EXPECT_GT(fcl_collisions, 3);   // the fixture does hit obstacles
  EXPECT_LT(report.penetrations, 24);  // and sometimes misses them
  EXPECT_FALSE(report.ok());
  EXPECT_EQ(static_cast<int>(report.violations.size()), std::min(20, report.penetrations + report.unproven + report.out_of_bounds));
  EXPECT_LT(report.min_clearance, 0.0);
}

TEST(PropertyCheckTest, FailuresMustBeExplained) {
  const PropertyReport silent = CheckPlannerOnRandomProblems(
      4, 0, [](const environment::Environment&) { return PlannerAnswer{false, {}, "", ""}; });
  EXPECT_EQ(silent.failures, 4);
  EXPECT_EQ(silent.unexplained_failures, 4);
  EXPECT_FALSE(silent.ok());
  const PropertyReport explained = CheckPlannerOnRandomProblems(
      4, 0, [](const environment::Environment& env) {
        if (env.name.rfind("forest", 0) == 0) throw std::invalid_argument("no forests today");
        return PlannerAnswer{false, {}, "infeasible", "goal region disconnected"};
      });
  EXPECT_EQ(explained.failures, 4);
  EXPECT_EQ(explained.unexplained_failures, 0);
  EXPECT_TRUE(explained.ok());
  ASSERT_EQ(explained.failure_statuses.size(), 2u);
  EXPECT_EQ(explained.failure_statuses[0].first, "rejected");
  EXPECT_EQ(explained.failure_statuses[0].second, 2);
  EXPECT_EQ(explained.failure_statuses[1].first, "infeasible");
}

TEST(PropertyCheckTest, ThrowsOnBadArguments) {
  auto none = [](const environment::Environment&) { return PlannerAnswer{}; };
  EXPECT_THAT([&] { (void)CheckPlannerOnRandomProblems(-1, 0, none); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("count = -1")));
  PropertyCheckOptions o;
  o.clearance_tolerance = -1;
  EXPECT_THAT([&] { (void)CheckPlannerOnRandomProblems(1, 0, none, o); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("clearance_tolerance")));
}

}  // namespace
}  // namespace clutterfly::verification
