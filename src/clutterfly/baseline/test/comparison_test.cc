#include "clutterfly/baseline/comparison.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/geometry/vpolytope.h"
#include "clutterfly/testing/test_utils.h"

namespace clutterfly::baseline {
namespace {

using ::testing::HasSubstr;

environment::Environment OnePole() {
  const geometry::VPolytope v(clutterfly::testing::BoxPoints(Eigen::Vector3d(0.45, 0.45, 0.0),
                                                            Eigen::Vector3d(0.55, 0.55, 1.0)));
  environment::Environment env;
  env.name = "one_pole";
  env.bounds = Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones());
  env.vehicle_radius = 0.05;
  env.start = Eigen::Vector3d(0.1, 0.5, 0.5);
  env.goal = Eigen::Vector3d(0.9, 0.5, 0.5);
  env.obstacles.push_back(environment::Obstacle{"pole", v, v.ToHPolytope()});
  return env;
}

TEST(ComparisonTest, CountsPenetrationsOfEveryPlanner) {
  // "straight" flies through the pole: every one of its trajectories penetrates by the radius
  // plus the pole's half-width at least. "nothing" never returns a trajectory.
  NamedPlanner straight{"straight", [](const environment::Environment& env) {
                          Eigen::MatrixXd P(2, 3);
                          P.row(0) = env.start.transpose();
                          P.row(1) = env.goal.transpose();
                          return PlannerOutcome{"ok", trajectory::PiecewisePolynomial({1.0}, {P}).Elevated(5), 0.01};
                        }};
  NamedPlanner nothing{"nothing", [](const environment::Environment&) {
                         return PlannerOutcome{"infeasible", std::nullopt, 0.02};
                       }};
  ComparisonOptions options;
  options.baseline_runs = 2;
  options.baseline.max_iterations = 800;
  options.baseline.time_limit = 30;
  int progress = 0;
  options.on_run = [&](const ComparisonRun&) { ++progress; };
  const std::vector<ComparisonRun> runs = RunComparison({OnePole()}, {straight, nothing}, options);
  ASSERT_EQ(runs.size(), 4u);
  EXPECT_EQ(progress, 4);
  EXPECT_EQ(runs[0].seed, 1u);
  EXPECT_EQ(runs[0].planner, "rrt*+min-snap");
  EXPECT_GT(runs[0].first_solution_seconds, 0.0);
  EXPECT_TRUE(std::isnan(runs[2].first_solution_seconds));
  EXPECT_GT(runs[0].planning_cpu_seconds, 0.0);
  ASSERT_TRUE(runs[0].exact_polyline.has_value());
  EXPECT_FALSE(runs[2].exact_polyline.has_value());
  EXPECT_GE(runs[2].planning_cpu_seconds, 0.0);
  EXPECT_EQ(runs[1].seed, 2u);
  EXPECT_TRUE(runs[2].has_trajectory);
  EXPECT_EQ(runs[2].exact.verdict, verification::ClearanceVerdict::kPenetrates);
  EXPECT_NEAR(runs[2].penetration_depth, 0.05, 1e-9);  // the centre passes through the pole
  EXPECT_NEAR(runs[2].path_length, 0.8, 1e-9);
  EXPECT_FALSE(runs[3].has_trajectory);

  const std::vector<ComparisonSummary> summary = SummarizeComparison(runs);
  ASSERT_EQ(summary.size(), 6u);  // 3 planners x (one_pole, all)
  const ComparisonSummary& s = summary[1];
  EXPECT_EQ(s.planner, "straight");
  EXPECT_EQ(s.penetrating, 1);
  EXPECT_DOUBLE_EQ(s.penetration_rate(), 1.0);
  EXPECT_NEAR(s.min_clearance, -0.05, 1e-9);
  EXPECT_EQ(summary[2].trajectories, 0);
  EXPECT_DOUBLE_EQ(summary[2].penetration_rate(), 0.0);
  EXPECT_DOUBLE_EQ(summary[2].median_planning_seconds, 0.02);
  EXPECT_EQ(summary[3].environment, "all");
  EXPECT_EQ(summary[3].runs, 2);
  const std::string table = FormatComparisonMarkdown(summary);
  EXPECT_THAT(table, HasSubstr("| straight | one_pole | 1 | 1 | 1 | 100 % | - | 50.00 | -50.00 | 0.010 |"));
  EXPECT_THAT(table, HasSubstr("| nothing | one_pole | 1 | 0 | 0 | 0 % | - | 0.00 | - |"));
}

TEST(ComparisonTest, ThrowsOnBadOptions) {
  ComparisonOptions o;
  o.baseline_runs = -1;
  EXPECT_THAT([&] { (void)RunComparison({}, {}, o); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("baseline_runs = -1")));
  o = {};
  o.reference_speed = 0;
  EXPECT_THAT([&] { (void)RunComparison({}, {}, o); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("reference_speed")));
}

}  // namespace
}  // namespace clutterfly::baseline
