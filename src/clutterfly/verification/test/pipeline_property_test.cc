// The guarantee at scale (issue 7, item 4): the planning pipeline on seeded random forests and
// string fields; every trajectory it returns is checked exactly against the TRUE obstacles and
// the vehicle radius (CheckClearance, written apart from the planner's certificate), and every
// failure must carry a status and an explanation. The planner certifies against the inflated
// obstacles, which contain the Minkowski sum of the true ones with the ball, so the true
// clearance must be >= radius (up to 1e-6 m of numerical slack).
//
// Default suite: 20 problems. LONG target (CLUTTERFLY_LONG_TESTS=ON): 1000 problems, seeds from
// CLUTTERFLY_PROPERTY_FIRST_SEED (default 0), count from CLUTTERFLY_PROPERTY_COUNT.
#include <cstdio>
#include <cstdlib>

#include <gtest/gtest.h>

#include "clutterfly/environment/mission.h"
#include "clutterfly/planning/pipeline.h"
#include "clutterfly/verification/property_check.h"

#ifndef CLUTTERFLY_PROPERTY_PROBLEMS
#define CLUTTERFLY_PROPERTY_PROBLEMS 20
#endif

namespace clutterfly::verification {
namespace {

PlannerAnswer PlanWithPipeline(const environment::Environment& env) {
  environment::ValidateEnvironment(env);  // throws std::invalid_argument: an explained failure
  const planning::PipelineResult r = planning::PlanThroughEnvironment(env);
  PlannerAnswer a;
  a.status = planning::ToString(r.plan.status);
  a.explanation = r.plan.message;
  a.returned_trajectory = (r.plan.status == planning::PlanStatus::kOptimal ||
                           r.plan.status == planning::PlanStatus::kFeasible) &&
                          !r.plan.trajectory.empty();
  if (a.returned_trajectory) a.trajectory = r.plan.trajectory;
  return a;
}

int EnvInt(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v ? std::atoi(v) : fallback;
}

TEST(PipelinePropertyTest, NoReturnedTrajectoryPenetratesAndEveryFailureIsExplained) {
  const int count = EnvInt("CLUTTERFLY_PROPERTY_COUNT", CLUTTERFLY_PROPERTY_PROBLEMS);
  const auto first = static_cast<std::uint32_t>(EnvInt("CLUTTERFLY_PROPERTY_FIRST_SEED", 0));
  const PropertyReport report = CheckPlannerOnRandomProblems(count, first, PlanWithPipeline);
  std::printf("problems %d, trajectories %d, penetrations %d, unproven %d, out of bounds %d, "
              "failures %d (unexplained %d), least clearance %.6g m\n",
              report.problems, report.trajectories, report.penetrations, report.unproven,
              report.out_of_bounds, report.failures, report.unexplained_failures,
              report.min_clearance);
  for (const auto& [status, n] : report.failure_statuses) std::printf("  %s: %d\n", status.c_str(), n);
  for (const std::string& v : report.violations) ADD_FAILURE() << v;
  EXPECT_EQ(report.penetrations, 0);
  EXPECT_EQ(report.unproven, 0);
  EXPECT_EQ(report.out_of_bounds, 0);
  EXPECT_EQ(report.unexplained_failures, 0);
  EXPECT_EQ(report.problems, count);
}

}  // namespace
}  // namespace clutterfly::verification
